// Fig. 6: the radii of the crushed particles before, during and after a stress drop. In
// fragments mode the sets show whether, once the band has formed, it is fragments that crush.
#pragma once
#include <cstddef>
#include <vector>

#include "crushes.h"
#include "stats.h"
#include "stress_drops.h"

namespace dem::analysis {

struct RadiusSet {
  std::size_t crushes = 0;
  std::size_t fragments = 0;  // of them, particles a crush had inserted (CrushPoint::fragment)
  double mean_radius = 0;     // [m], NaN for an empty set
  Histogram counts;           // crushes per bin
  Histogram pdf;              // [1/m], integral 1; all 0 for an empty set
};

struct CrushedRadii {
  std::size_t drop = 0;  // 1-based index of the drop the crushes are split at; 0 = none
  RadiusSet before, during, after;
};

// Splits the crushes at drops[drop - 1] (during: strain_start <= strain <= strain_end, as
// StressDrop::crushes counts them); with drop 0 every crush is before, as no drop has come yet.
// All sets share bins `bin` [m] wide from 0 to the largest crushed radius, so they compare.
CrushedRadii crushed_radii(const std::vector<CrushPoint>& crushes,
                           const std::vector<StressDrop>& drops, std::size_t drop, double bin);

}  // namespace dem::analysis
