// Rolling resistance, the elastic-perfectly-plastic law of PFC's rolling-resistance linear model
// (rrlinear) and LIGGGHTS' epsd2: a moment spring on the pair's relative rolling, k_r = ks R*^2
// (R* the effective radius, R1 R2 / (R1 + R2); a ball on a wall: its radius), capped at
// mu_r R* Fn. A law on a page: one update per contact and step, tested alone
// (tests/test_rolling_resistance.cpp) against the closed forms it must follow.
#pragma once
#include <cmath>

#include "core/tangent_plane.h"
#include "core/vec.h"

namespace dem {

struct RollingLaw {
  // Updates `m`, the rolling moment on i (the contact's history), over a step dt: carried into
  // this step's contact plane (unit normal n, twist about n), then loaded by the relative
  // rolling rotation of i against j, (w_rel - (w_rel . n) n) dt, w_rel = w_i - w_j, and capped
  // at mu_r R* fn. j takes -m. Returns the energy the cap dissipated [J]. Apart (fn <= 0): zero.
  static double update(const Vec3& n, double twist, const Vec3& w_rel, double r_eff, double ks,
                       double fn, double mu_r, double dt, Vec3& m) {
    if (!(fn > 0)) {
      m.setZero();
      return 0;
    }
    carry_into_plane(n[0], n[1], n[2], twist, m[0], m[1], m[2]);
    const double kr = stiffness(ks, r_eff);
    const Vec3 rolling = w_rel - w_rel.dot(n) * n;
    m -= kr * dt * rolling;
    const double limit = mu_r * r_eff * fn, size = m.norm();
    if (size <= limit) return 0;
    m *= limit / size;
    return (size - limit) * limit / kr;
  }
  // [N m/rad]
  static double stiffness(double ks, double r_eff) { return ks * r_eff * r_eff; }
  // [m] of two balls; a ball on a wall has its own radius.
  static double effective_radius(double ra, double rb) { return ra * rb / (ra + rb); }
};

}  // namespace dem
