// Crushing-front tracking; see front.h.
#include "front.h"

#include <algorithm>
#include <cmath>
#include <map>

namespace dem::analysis {

std::vector<MeanHeight> mean_height_per_interval(const std::vector<CrushPoint>& c, double bin) {
  std::map<long long, std::pair<double, std::size_t>> acc;
  if (!(bin > 0)) return {};
  for (const CrushPoint& p : c) {
    auto& a = acc[static_cast<long long>(std::floor(p.strain / bin))];
    a.first += p.z;
    a.second += 1;
  }
  std::vector<MeanHeight> out;
  for (const auto& [k, a] : acc) {
    MeanHeight m;
    m.strain_lo = static_cast<double>(k) * bin;
    m.strain_hi = m.strain_lo + bin;
    m.mean_z = a.first / static_cast<double>(a.second);
    m.crushes = a.second;
    out.push_back(m);
  }
  return out;
}

double olsson_ratio(double phi_before, double phi_after) {
  if (!(phi_before > phi_after)) return std::numeric_limits<double>::quiet_NaN();
  return (1 - phi_after) / (phi_before - phi_after);
}

Front fit_front(const std::vector<CrushPoint>& c, const FrontOptions& opt, double H0, double v_platen,
                const std::vector<double>& macro_strain, const std::vector<double>& macro_porosity) {
  Front f;
  std::vector<double> s, z;
  for (const CrushPoint& p : c)
    if (p.strain >= opt.start && p.strain <= opt.end) s.push_back(p.strain), z.push_back(p.z);
  f.fit = fit_line(s, z);
  if (!f.fit.ok) return f;
  f.ok = true;
  f.strain_from = *std::min_element(s.begin(), s.end());
  f.strain_to = *std::max_element(s.begin(), s.end());
  f.dz_dstrain = f.fit.slope;
  if (H0 > 0) {
    f.ratio_to_platen = f.dz_dstrain / H0;
    f.dz_dt = f.ratio_to_platen * v_platen;
  }
  if (!macro_strain.empty() && macro_strain.size() == macro_porosity.size()) {
    f.porosity_before = interpolate(macro_strain, macro_porosity, f.strain_from);
    f.porosity_after = interpolate(macro_strain, macro_porosity, f.strain_to);
    f.olsson_ratio = olsson_ratio(f.porosity_before, f.porosity_after);
  }
  return f;
}

HalfFront fit_half_front(const std::vector<CrushPoint>& c, Half half, const FrontOptions& opt, double bin,
                         double H0, double v_platen, const std::vector<double>& macro_strain,
                         const std::vector<double>& macro_porosity) {
  HalfFront h;
  if (!(H0 > 0)) return h;
  // Half the current height, not H0 / 2: the top platen comes down 15 % over a run, and with it
  // the upper front; H0 / 2 would count the last upper crushes as lower ones.
  std::vector<CrushPoint> in_half;
  for (const CrushPoint& p : c)
    if ((p.z < 0.5 * H0 * (1 - p.strain)) == (half == Half::lower)) in_half.push_back(p);
  h.mean_heights = mean_height_per_interval(in_strain_window(in_half, opt.start, opt.end), bin);
  h.front = fit_front(in_half, opt, H0, v_platen, macro_strain, macro_porosity);
  h.found = h.front.ok && h.mean_heights.size() >= 2;
  if (!h.found) return h;
  // The top platen is at H = H0 (1 - strain), so H - z changes by -H0 - dz/dstrain.
  h.away_dz_dstrain = half == Half::lower ? h.front.dz_dstrain : -H0 - h.front.dz_dstrain;
  h.away_ratio_to_platen = h.away_dz_dstrain / H0;
  h.away_dz_dt = h.away_ratio_to_platen * v_platen;
  return h;
}

}  // namespace dem::analysis
