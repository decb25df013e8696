// Packing statistics from geometry alone (no solver): what make-sample reports and the
// pluviation test checks.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <unordered_map>

#include "core/sphere.h"
#include "sample/packing.h"

namespace dem {

double Coordination::share(std::size_t lo, std::size_t hi) const {
  std::size_t n = 0, all = 0;
  for (std::size_t c = 0; c < grains_with.size(); ++c) {
    all += grains_with[c];
    if (c >= lo && c <= hi) n += grains_with[c];
  }
  return all ? static_cast<double>(n) / static_cast<double>(all) : 0;
}

namespace {

// Counts one pair into a coordination tally.
struct Tally {
  Coordination c;
  std::vector<std::size_t> per;
  std::size_t vertical = 0;
  explicit Tally(std::size_t n) : per(n, 0) {}
  void add(std::size_t a, std::size_t b, const Vec3& d) {
    ++c.contacts, ++per[a], ++per[b];
    vertical += std::abs(d[2]) >= std::cos(std::numbers::pi / 6) * d.norm();
  }
  Coordination done() {
    std::size_t top = 0;
    for (std::size_t k : per) top = std::max(top, k);
    c.grains_with.assign(top + 1, 0);
    for (std::size_t k : per) ++c.grains_with[k];
    c.vertical_share = c.contacts ? static_cast<double>(vertical) / static_cast<double>(c.contacts) : 0;
    return c;
  }
};

}  // namespace

PackingStats packing_stats(const Packing& pk, double box_x, double box_y) {
  PackingStats st;
  const std::size_t n = pk.centre.size();
  st.grains = n;
  st.height = pk.height;
  double solid = 0, r_max = 0, r_sum = 0;
  for (double r : pk.radius) {
    solid += sphere_volume(r);
    r_max = std::max(r_max, r);
    r_sum += r;
  }
  st.porosity = 1.0 - solid / (box_x * box_y * pk.height);
  st.touching_tolerance = n ? 0.01 * r_sum / static_cast<double>(n) : 0;
  const double tol = st.touching_tolerance;

  const double cell = 2 * r_max + tol;
  auto key = [](std::int64_t a, std::int64_t b, std::int64_t c) {
    return (static_cast<std::uint64_t>(a + 2) << 42) | (static_cast<std::uint64_t>(b + 2) << 21) |
           static_cast<std::uint64_t>(c + 2);
  };
  auto cell_of = [&](double v) { return static_cast<std::int64_t>(std::floor(v / cell)); };
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> grid;
  for (std::size_t q = 0; q < n; ++q)
    grid[key(cell_of(pk.centre[q][0]), cell_of(pk.centre[q][1]), cell_of(pk.centre[q][2]))].push_back(
        static_cast<std::uint32_t>(q));
  Tally overlapping(n), touching(n);
  double sum_ratio = 0;
  for (std::size_t q = 0; q < n; ++q) {
    const Vec3& c = pk.centre[q];
    const std::int64_t ci = cell_of(c[0]), cj = cell_of(c[1]), ck = cell_of(c[2]);
    for (std::int64_t a = ci - 1; a <= ci + 1; ++a)
      for (std::int64_t b = cj - 1; b <= cj + 1; ++b)
        for (std::int64_t e = ck - 1; e <= ck + 1; ++e) {
          auto it = grid.find(key(a, b, e));
          if (it == grid.end()) continue;
          for (std::uint32_t o : it->second) {
            if (o <= q) continue;
            const Vec3 d = pk.centre[o] - c;
            const double overlap = pk.radius[q] + pk.radius[o] - d.norm();
            if (overlap < -tol) continue;
            touching.add(q, o, d);
            if (overlap <= 0) continue;
            overlapping.add(q, o, d);
            const double ratio = overlap / std::min(pk.radius[q], pk.radius[o]);
            st.max_overlap_ratio = std::max(st.max_overlap_ratio, ratio);
            sum_ratio += ratio;
          }
        }
    const double r = pk.radius[q];
    st.wall_contacts += (c[0] < r) + (c[0] > box_x - r) + (c[1] < r) + (c[1] > box_y - r) + (c[2] < r) +
                        (c[2] > pk.height - r);
    st.top_grains += c[2] + r >= pk.height - 20 * tol;  // 20 x 1 % of R: a tenth of D
    // A grain may press into a wall by a contact's overlap; more than a tenth of its radius is out.
    const double out = 0.1 * r;
    st.outside += c[0] < r - out || c[0] > box_x - r + out || c[1] < r - out || c[1] > box_y - r + out ||
                  c[2] < r - out || c[2] > pk.height - r + out;
  }
  st.overlapping = overlapping.done();
  st.touching = touching.done();
  st.mean_overlap_ratio = st.overlapping.contacts ? sum_ratio / static_cast<double>(st.overlapping.contacts) : 0;
  return st;
}

std::string describe(const PackingStats& st) {
  std::ostringstream s;
  const auto line = [&](const char* what, const Coordination& c) {
    s << what << c.contacts << " grain-grain, mean coordination " << c.mean(st.grains) << ", "
      << 100 * c.share(4, 6) << " % of grains with 4-6, " << 100 * c.vertical_share
      << " % of normals within 30 deg of z (isotropic 13.4 %)\n";
  };
  s << "grains           " << st.grains << "\n"
    << "height H0        " << st.height << " m (top of the highest grain); the tops of " << st.top_grains
    << " grains within " << 20 * st.touching_tolerance << " m (0.1 D) of it\n"
    << "porosity         " << st.porosity << " (voids ratio " << st.porosity / (1 - st.porosity) << ")\n";
  line("overlapping      ", st.overlapping);
  line("touching         ", st.touching);
  s << "                 (touching: surfaces at most " << st.touching_tolerance << " m apart, 1 % of the mean radius)\n"
    << "wall contacts    " << st.wall_contacts << "\n"
    << "overlap / radius max " << st.max_overlap_ratio << ", mean " << st.mean_overlap_ratio << "\n"
    << "coordination     n: grains overlapping, touching\n";
  const std::size_t rows = std::max(st.overlapping.grains_with.size(), st.touching.grains_with.size());
  const auto at = [](const Coordination& c, std::size_t k) { return k < c.grains_with.size() ? c.grains_with[k] : 0; };
  for (std::size_t c = 0; c < rows; ++c)
    s << "                 " << c << ": " << at(st.overlapping, c) << ", " << at(st.touching, c) << "\n";
  if (st.outside) s << "warning          " << st.outside << " grains lie outside the box\n";
  return s.str();
}

}  // namespace dem
