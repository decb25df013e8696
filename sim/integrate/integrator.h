// PFC's explicit scheme: velocities live at half steps, positions at whole steps,
//   v(t+dt/2) = v(t-dt/2) + (F + F_damp) dt / m,   x(t+dt) = x(t) + v(t+dt/2) dt,
// and the same for spin with the moment and I. Local damping (Cundall) acts per component:
// F_damp = -alpha |F| sign(v), so it removes energy only where a particle accelerates.
#pragma once
#include <cmath>

#include "core/particles.h"

namespace dem {

struct IntegrationResult {
  double max_disp2 = 0;  // [m^2] largest squared displacement from the reference positions
  double max_step2 = 0;  // [m^2] largest squared displacement in this step (NaN if any is)
};

namespace detail {
inline double sign(double v) { return (v > 0) - (v < 0); }
}  // namespace detail

template <bool Damped>
IntegrationResult integrate(Particles& p, const std::vector<Vec3>& x_ref, double alpha, double dt) {
  const std::ptrdiff_t np = static_cast<std::ptrdiff_t>(p.size());
  double max_disp2 = 0, max_step2 = 0;
  bool finite = true;
#pragma omp parallel for schedule(static) reduction(max : max_disp2, max_step2) reduction(&& : finite)
  for (std::ptrdiff_t q = 0; q < np; ++q) {
    Vec3 f = p.f[q], m = p.torque[q];
    Vec3& v = p.v[q];
    Vec3& w = p.w[q];
    if constexpr (Damped) {
      for (int a = 0; a < 3; ++a) {
        f[a] -= alpha * std::abs(f[a]) * detail::sign(v[a]);
        m[a] -= alpha * std::abs(m[a]) * detail::sign(w[a]);
      }
    }
    v += f * (p.inv_mass[q] * dt);
    w += m * (p.inv_inertia[q] * dt);
    const Vec3 dx = v * dt;
    p.x[q] += dx;
    const double step2 = dx.squaredNorm();
    finite = finite && std::isfinite(step2) && std::isfinite(w.squaredNorm());
    max_step2 = std::max(max_step2, step2);
    max_disp2 = std::max(max_disp2, (p.x[q] - x_ref[q]).squaredNorm());
  }
  if (!finite) max_step2 = std::nan("");
  return {max_disp2, max_step2};
}

}  // namespace dem
