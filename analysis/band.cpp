// Band detection; the definition is in band.h.
#include "band.h"

#include <algorithm>
#include <cmath>

namespace dem::analysis {

std::vector<CrushPoint> in_strain_window(const std::vector<CrushPoint>& c, double from, double to) {
  std::vector<CrushPoint> out;
  for (const CrushPoint& p : c)
    if (p.strain >= from && p.strain <= to) out.push_back(p);
  return out;
}

Band find_band(const std::vector<CrushPoint>& crushes, const BandOptions& opt) {
  Band b;
  b.total = crushes.size();
  if (crushes.empty() || !(opt.bin > 0)) return b;
  double top = opt.z_top;
  for (const CrushPoint& c : crushes) top = std::max(top, c.z);
  std::vector<double> z;
  z.reserve(crushes.size());
  for (const CrushPoint& c : crushes) z.push_back(c.z);
  b.hist = histogram(z, 0.0, top, opt.bin);
  const auto& h = b.hist.counts;
  if (h.empty()) return b;
  const std::size_t imax = static_cast<std::size_t>(std::max_element(h.begin(), h.end()) - h.begin());
  const double cut = opt.fraction * h[imax];
  std::size_t i0 = imax, i1 = imax;
  while (i0 > 0 && h[i0 - 1] >= cut && h[i0 - 1] > 0) --i0;
  while (i1 + 1 < h.size() && h[i1 + 1] >= cut && h[i1 + 1] > 0) ++i1;
  b.lo = b.hist.bin_lo(i0);
  b.hi = (i1 + 1 == h.size()) ? top : b.hist.bin_hi(i1);
  // Sub-bin edges from the excess in the neighbouring bins (see band.h, point 2).
  double bg = 0, inner = 0;
  std::size_t nbg = 0;
  for (std::size_t i = 0; i < h.size(); ++i) {
    if (i >= i0 && i <= i1) inner += h[i];
    else if (i + 1 < i0 || i > i1 + 1) bg += h[i], ++nbg;
  }
  b.background = nbg ? bg / static_cast<double>(nbg) : 0;
  const double plateau = inner / static_cast<double>(i1 - i0 + 1) - b.background;
  if (plateau > 0) {
    auto share = [&](std::size_t i) { return std::clamp((h[i] - b.background) / plateau, 0.0, 1.0); };
    if (i0 > 0) b.lo -= opt.bin * share(i0 - 1);
    if (i1 + 1 < h.size()) b.hi = std::min(top, b.hi + opt.bin * share(i1 + 1));
  }
  b.width = b.hi - b.lo;
  b.found = true;

  double zsum = 0;
  std::vector<char> in(crushes.size(), 0);
  for (std::size_t i = 0; i < crushes.size(); ++i)
    if (b.contains(crushes[i].z)) in[i] = 1, ++b.inside, zsum += crushes[i].z;
  b.centre = b.inside ? zsum / static_cast<double>(b.inside) : 0.5 * (b.lo + b.hi);
  b.share = static_cast<double>(b.inside) / static_cast<double>(b.total);

  // Onset: the first window of W crushes that is mostly inside the band (W shrinks for short runs).
  const std::size_t w = std::max<std::size_t>(1, std::min(opt.onset_window, crushes.size()));
  std::size_t window_in = 0;
  for (std::size_t i = 0; i < w; ++i) window_in += in[i];
  for (std::size_t i = 0; i + w <= crushes.size(); ++i) {
    if (i > 0) window_in = window_in - in[i - 1] + in[i + w - 1];
    if (static_cast<double>(window_in) >= opt.onset_share * static_cast<double>(w) && in[i]) {
      b.onset_found = true;
      b.onset_index = i;
      b.onset_strain = crushes[i].strain;
      break;
    }
  }
  if (!b.onset_found) return b;
  std::size_t after = 0, after_in = 0;
  for (std::size_t i = b.onset_index; i < crushes.size(); ++i) ++after, after_in += in[i];
  b.share_after_onset = static_cast<double>(after_in) / static_cast<double>(after);
  std::vector<double> z_after;
  for (std::size_t i = b.onset_index; i < crushes.size(); ++i) z_after.push_back(crushes[i].z);
  std::sort(z_after.begin(), z_after.end());
  const std::size_t in_5d = std::count_if(z_after.begin(), z_after.end(), [&](double z) {
    return std::abs(z - b.centre) <= 2.5 * opt.bin;
  });
  b.share_after_onset_5d = static_cast<double>(in_5d) / static_cast<double>(z_after.size());
  const std::size_t keep = static_cast<std::size_t>(std::ceil(0.99 * static_cast<double>(z_after.size())));
  b.width99_after_onset = z_after.back() - z_after.front();
  for (std::size_t i = 0; i + keep <= z_after.size(); ++i)
    b.width99_after_onset = std::min(b.width99_after_onset, z_after[i + keep - 1] - z_after[i]);

  std::vector<double> nx, ny, nz;
  for (std::size_t i = b.onset_index; i < crushes.size() && nx.size() < std::max<std::size_t>(1, opt.nucleus_count); ++i) {
    if (!in[i]) continue;
    nx.push_back(crushes[i].x), ny.push_back(crushes[i].y), nz.push_back(crushes[i].z);
    b.nucleus_strain = crushes[i].strain;
  }
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const std::size_t m = v.size() / 2;
    return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
  };
  b.nucleus_x = median(nx), b.nucleus_y = median(ny), b.nucleus_z = median(nz);
  for (std::size_t i = b.onset_index; i < crushes.size(); ++i) {
    if (!in[i]) continue;
    GrowthPoint g;
    g.order = b.growth.size();
    g.crush = crushes[i];
    g.r_xy = std::hypot(crushes[i].x - b.nucleus_x, crushes[i].y - b.nucleus_y);
    b.growth.push_back(g);
  }
  return b;
}

}  // namespace dem::analysis
