// Packing statistics from geometry alone (no solver): what make-sample reports and the
// pluviation test checks. A contact is an overlapping pair, as the solver counts it (fn > 0).
#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <unordered_map>

#include "sample/packing.h"

namespace dem {

double PackingStats::share(std::size_t lo, std::size_t hi) const {
  std::size_t n = 0;
  for (std::size_t c = lo; c <= hi && c < coordination.size(); ++c) n += coordination[c];
  return grains ? static_cast<double>(n) / static_cast<double>(grains) : 0;
}

PackingStats packing_stats(const Packing& pk, double box_x, double box_y) {
  PackingStats st;
  const std::size_t n = pk.centre.size();
  st.grains = n;
  st.height = pk.height;
  double solid = 0, r_max = 0;
  for (double r : pk.radius) {
    solid += 4.0 / 3.0 * std::numbers::pi * r * r * r;
    r_max = std::max(r_max, r);
  }
  st.porosity = 1.0 - solid / (box_x * box_y * pk.height);

  const double cell = 2 * r_max;
  auto key = [](std::int64_t a, std::int64_t b, std::int64_t c) {
    return (static_cast<std::uint64_t>(a + 2) << 42) | (static_cast<std::uint64_t>(b + 2) << 21) |
           static_cast<std::uint64_t>(c + 2);
  };
  auto cell_of = [&](double v) { return static_cast<std::int64_t>(std::floor(v / cell)); };
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> grid;
  for (std::size_t q = 0; q < n; ++q)
    grid[key(cell_of(pk.centre[q][0]), cell_of(pk.centre[q][1]), cell_of(pk.centre[q][2]))].push_back(
        static_cast<std::uint32_t>(q));
  std::vector<std::size_t> per(n, 0);
  double sum_ratio = 0;
  for (std::size_t q = 0; q < n; ++q) {
    const Vec3& c = pk.centre[q];
    const std::int64_t ci = cell_of(c[0]), cj = cell_of(c[1]), ck = cell_of(c[2]);
    for (std::int64_t a = ci - 1; a <= ci + 1; ++a)
      for (std::int64_t b = cj - 1; b <= cj + 1; ++b)
        for (std::int64_t d = ck - 1; d <= ck + 1; ++d) {
          auto it = grid.find(key(a, b, d));
          if (it == grid.end()) continue;
          for (std::uint32_t o : it->second) {
            if (o <= q) continue;
            const double overlap = pk.radius[q] + pk.radius[o] - (pk.centre[o] - c).norm();
            if (overlap <= 0) continue;
            ++st.contacts;
            ++per[q];
            ++per[o];
            const double ratio = overlap / std::min(pk.radius[q], pk.radius[o]);
            st.max_overlap_ratio = std::max(st.max_overlap_ratio, ratio);
            sum_ratio += ratio;
          }
        }
    const double r = pk.radius[q];
    st.wall_contacts += (c[0] < r) + (c[0] > box_x - r) + (c[1] < r) + (c[1] > box_y - r) + (c[2] < r) +
                        (c[2] > pk.height - r);
    // A grain may press into a wall by a contact's overlap; more than a tenth of its radius is out.
    const double tol = 0.1 * r;
    st.outside += c[0] < r - tol || c[0] > box_x - r + tol || c[1] < r - tol || c[1] > box_y - r + tol ||
                  c[2] < r - tol || c[2] > pk.height - r + tol;
  }
  st.mean_overlap_ratio = st.contacts ? sum_ratio / static_cast<double>(st.contacts) : 0;
  std::size_t top = 0;
  for (std::size_t k : per) top = std::max(top, k);
  st.coordination.assign(top + 1, 0);
  for (std::size_t k : per) ++st.coordination[k];
  return st;
}

std::string describe(const PackingStats& st) {
  std::ostringstream s;
  s << "grains           " << st.grains << "\n"
    << "height H0        " << st.height << " m (top of the highest grain)\n"
    << "porosity         " << st.porosity << " (voids ratio " << st.porosity / (1 - st.porosity) << ")\n"
    << "contacts         " << st.contacts << " grain-grain, mean coordination " << st.mean_coordination()
    << "; " << st.wall_contacts << " grain-wall\n"
    << "overlap / radius max " << st.max_overlap_ratio << ", mean " << st.mean_overlap_ratio << "\n"
    << "grains with 4, 5 or 6 contacts  " << 100 * st.share(4, 6) << " %\n"
    << "coordination     n: grains (share)\n";
  for (std::size_t c = 0; c < st.coordination.size(); ++c)
    s << "                 " << c << ": " << st.coordination[c] << " ("
      << 100.0 * static_cast<double>(st.coordination[c]) / static_cast<double>(std::max<std::size_t>(st.grains, 1))
      << " %)\n";
  if (st.outside) s << "warning          " << st.outside << " grains lie outside the box\n";
  return s.str();
}

}  // namespace dem
