// Peak and stress-drop detection; see stress_drops.h.
#include "stress_drops.h"

#include <algorithm>

namespace dem::analysis {

Peak find_peak(const std::vector<double>& strain, const std::vector<double>& stress) {
  Peak p;
  for (std::size_t i = 0; i < stress.size() && i < strain.size(); ++i)
    if (!p.ok || stress[i] > p.stress) p = Peak{i, strain[i], stress[i], true};
  return p;
}

std::vector<StressDrop> find_drops(const std::vector<double>& strain,
                                   const std::vector<double>& stress, double threshold) {
  std::vector<StressDrop> out;
  const std::size_t n = std::min(strain.size(), stress.size());
  if (n == 0) return out;
  bool falling = false;
  std::size_t imax = 0, imin = 0;
  auto close = [&] {
    StressDrop d;
    d.i_start = imax;
    d.i_end = imin;
    d.strain_start = strain[imax];
    d.strain_end = strain[imin];
    d.stress_start = stress[imax];
    d.stress_end = stress[imin];
    out.push_back(d);
  };
  for (std::size_t i = 1; i < n; ++i) {
    if (!falling) {
      if (stress[i] >= stress[imax]) imax = i;
      else if (stress[imax] - stress[i] > threshold) falling = true, imin = i;
    } else {
      if (stress[i] < stress[imin]) imin = i;
      else if (stress[i] - stress[imin] > threshold) {
        close();
        falling = false;
        imax = i;
      }
    }
    if (!falling && stress[i] >= stress[imax]) imax = i;
  }
  if (falling) close();
  return out;
}

std::size_t largest_drop(const std::vector<StressDrop>& drops) {
  auto it = std::max_element(drops.begin(), drops.end(),
                             [](const StressDrop& a, const StressDrop& b) { return a.size() < b.size(); });
  return it == drops.end() ? 0 : static_cast<std::size_t>(it - drops.begin()) + 1;
}

std::size_t instability_drop(const std::vector<StressDrop>& drops) {
  const std::size_t largest = largest_drop(drops);
  if (largest == 0) return 0;
  // The largest drop itself passes, so one is always found.
  const double half = 0.5 * drops[largest - 1].size();
  const auto first = std::find_if(drops.begin(), drops.end(), [half](const StressDrop& d) { return d.size() >= half; });
  return static_cast<std::size_t>(first - drops.begin()) + 1;
}

void count_crushes(std::vector<StressDrop>& drops, const std::vector<double>& crush_strains) {
  for (StressDrop& d : drops) {
    d.crushes = 0;
    for (double s : crush_strains)
      if (s >= d.strain_start && s <= d.strain_end) ++d.crushes;
  }
}

}  // namespace dem::analysis
