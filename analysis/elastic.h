// The elastic range before the first break: K0 = mean lateral stress / axial stress there, and
// the first crush's strain and stress.
//
// K0 definition: the mean of (stress_xx + stress_yy) / 2 / stress_zz over the macro rows with
// strain below the first break (first crush or first bond break, whichever is earlier) and
// stress_zz between lo_fraction and hi_fraction of the stress at that break; the lower cut skips
// seating, the upper the onset of damage. Without any break the reference stress is the peak.
#pragma once
#include <cstddef>
#include <limits>
#include <vector>

namespace dem::analysis {

struct K0Result {
  bool ok = false;
  double K0 = std::numeric_limits<double>::quiet_NaN();
  double K0_min = 0, K0_max = 0;  // spread over the rows used
  std::size_t rows = 0;
  double stress_from = 0, stress_to = 0;  // [Pa] the stress_zz range used
  double strain_limit = 0;                // rows below this strain (the first break)
};

K0Result k0_elastic(const std::vector<double>& strain, const std::vector<double>& stress_zz,
                    const std::vector<double>& stress_xx, const std::vector<double>& stress_yy,
                    double first_break_strain, double lo_fraction = 0.1, double hi_fraction = 0.9);

}  // namespace dem::analysis
