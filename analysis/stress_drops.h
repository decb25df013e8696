// The stress-strain curve's landmarks: the peak and each stress drop (a local maximum to the
// following local minimum, larger than a threshold), with the crushes that happened during it.
#pragma once
#include <cstddef>
#include <vector>

namespace dem::analysis {

struct Peak {
  std::size_t index = 0;  // into the curve
  double strain = 0;
  double stress = 0;      // [Pa]
  bool ok = false;        // false for an empty curve
};
Peak find_peak(const std::vector<double>& strain, const std::vector<double>& stress);

struct StressDrop {
  std::size_t i_start = 0, i_end = 0;  // curve indices of the local max and the following min
  double strain_start = 0, strain_end = 0;
  double stress_start = 0, stress_end = 0;  // [Pa]
  std::size_t crushes = 0;                  // crushes with strain_start <= strain <= strain_end
  double size() const { return stress_start - stress_end; }  // [Pa], > 0
};

// Finds drops with hysteresis: a drop starts at the running maximum once the stress has fallen
// more than `threshold` [Pa] below it, and ends at the lowest point reached before the stress
// rises more than `threshold` above that minimum again (or the curve ends). So wiggles smaller
// than the threshold neither start nor end a drop.
std::vector<StressDrop> find_drops(const std::vector<double>& strain,
                                   const std::vector<double>& stress, double threshold);

// The 1-based index of the largest drop, 0 if there is none (the numbering of --drop).
std::size_t largest_drop(const std::vector<StressDrop>& drops);
// The instability: the first drop at least half as large as the largest, 0 if there is none. A
// sample that collapses again later, harder, keeps its first instability (Fig. 5, 6 compare it).
std::size_t instability_drop(const std::vector<StressDrop>& drops);

// Fills StressDrop::crushes from the strains of the crushes (any order).
void count_crushes(std::vector<StressDrop>& drops, const std::vector<double>& crush_strains);

}  // namespace dem::analysis
