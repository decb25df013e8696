// The paper's crushing criterion (Eq. 1), a law on a page: a grain breaks when its
// characteristic stress sigma_ch = F_max / D^2 (F_max its largest normal contact force, walls
// included; D its diameter) reaches its strength. A strength of +infinity never breaks.
#pragma once

namespace dem {

struct CrushCriterion {
  static double characteristic_stress(double fmax, double radius) { return fmax / (4 * radius * radius); }
  // Written as a product, so that a strength of +infinity is never reached and no division is
  // needed for the grains that hold.
  static bool breaks(double fmax, double radius, double strength) { return fmax >= strength * (4 * radius * radius); }
};

}  // namespace dem
