// Crushed-radius sets; see crushed_radius.h.
#include "crushed_radius.h"

#include <algorithm>

namespace dem::analysis {
namespace {

RadiusSet radius_set(const std::vector<CrushPoint>& crushes, double r_max, double bin) {
  RadiusSet s;
  std::vector<double> radii;
  for (const CrushPoint& c : crushes) radii.push_back(c.radius), s.fragments += c.fragment;
  s.crushes = radii.size();
  s.mean_radius = mean(radii);
  s.counts = histogram(radii, 0, r_max, bin);
  s.pdf = density(radii, 0, r_max, bin);
  return s;
}

}  // namespace

CrushedRadii crushed_radii(const std::vector<CrushPoint>& crushes,
                           const std::vector<StressDrop>& drops, std::size_t drop, double bin) {
  CrushedRadii out;
  out.drop = drop;
  std::vector<CrushPoint> before, during, after;
  for (const CrushPoint& c : crushes) {
    if (drop == 0 || c.strain < drops[drop - 1].strain_start) before.push_back(c);
    else if (c.strain <= drops[drop - 1].strain_end) during.push_back(c);
    else after.push_back(c);
  }
  double r_max = 0;
  for (const CrushPoint& c : crushes) r_max = std::max(r_max, c.radius);
  out.before = radius_set(before, r_max, bin);
  out.during = radius_set(during, r_max, bin);
  out.after = radius_set(after, r_max, bin);
  return out;
}

}  // namespace dem::analysis
