// A grain's crushing strength sigma_crush [Pa], the right-hand side of the paper's Eq. 1.
// Uniform: every grain has sigma0. Weibull with modulus m and McDowell's size effect:
//   sigma = sigma0 * (D / D0)^(-3/m) * (-ln U)^(1/m),   U uniform in (0, 1),
// so a grain of diameter D survives a characteristic stress s with probability
//   P_s(s) = exp(-(D / D0)^3 (s / sigma0)^m)
// (the weakest-link law with flaw density proportional to volume). sigma0 is the 37 %
// survival stress of a grain of diameter D0, not the mean: the mean is sigma0 (D/D0)^(-3/m)
// Gamma(1 + 1/m), the median sigma0 (D/D0)^(-3/m) (ln 2)^(1/m).
#pragma once
#include <cmath>
#include <optional>

#include "core/random.h"

namespace dem {

struct StrengthLaw {
  double sigma0 = 0;                 // [Pa]
  std::optional<double> modulus;     // Weibull m; absent: uniform
  double reference_diameter = 0;     // [m] D0

  // The strength of a grain of diameter d [m] for the uniform number u in (0, 1).
  double strength(double d, double u) const {
    if (!modulus) return sigma0;
    const double m = *modulus;
    return sigma0 * std::pow(d / reference_diameter, -3.0 / m) * std::pow(-std::log(u), 1.0 / m);
  }
  // Draws the strength of a grain of diameter d. Uniform strength draws nothing, so a scene
  // that switches Weibull off keeps the same random stream for the fragments' rotations.
  double draw(double d, Random& rng) const {
    if (!modulus) return sigma0;
    // Strictly inside (0, 1): u = 0 would give infinite strength, u = 1 zero strength.
    const double u = (static_cast<double>(rng.next() >> 11) + 0.5) * 0x1.0p-53;
    return strength(d, u);
  }
};

}  // namespace dem
