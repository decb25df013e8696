// K0 over the elastic range; see elastic.h.
#include "elastic.h"

#include <algorithm>
#include <cmath>

#include "stats.h"

namespace dem::analysis {

K0Result k0_elastic(const std::vector<double>& strain, const std::vector<double>& stress_zz,
                    const std::vector<double>& stress_xx, const std::vector<double>& stress_yy,
                    double first_break_strain, double lo_fraction, double hi_fraction) {
  K0Result r;
  const std::size_t n = std::min({strain.size(), stress_zz.size(), stress_xx.size(), stress_yy.size()});
  if (n == 0) return r;
  double ref;
  if (std::isfinite(first_break_strain)) {
    ref = interpolate(strain, stress_zz, first_break_strain);
    r.strain_limit = first_break_strain;
  } else {
    ref = *std::max_element(stress_zz.begin(), stress_zz.begin() + static_cast<long>(n));
    r.strain_limit = strain[n - 1];
  }
  r.stress_from = lo_fraction * ref;
  r.stress_to = hi_fraction * ref;
  double sum = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (strain[i] > r.strain_limit || stress_zz[i] <= 0) continue;
    if (stress_zz[i] < r.stress_from || stress_zz[i] > r.stress_to) continue;
    double k = 0.5 * (stress_xx[i] + stress_yy[i]) / stress_zz[i];
    if (r.rows == 0) r.K0_min = r.K0_max = k;
    r.K0_min = std::min(r.K0_min, k);
    r.K0_max = std::max(r.K0_max, k);
    sum += k;
    ++r.rows;
  }
  if (r.rows == 0) return r;
  r.K0 = sum / static_cast<double>(r.rows);
  r.ok = true;
  return r;
}

}  // namespace dem::analysis
