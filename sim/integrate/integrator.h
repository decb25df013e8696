// PFC's explicit scheme: velocities live at half steps, positions at whole steps,
//   v(t+dt/2) = v(t-dt/2) + (F + F_damp) dt / m,   x(t+dt) = x(t) + v(t+dt/2) dt,
// and the same for spin with the moment and I. Local damping (Cundall) acts per component:
// F_damp = -alpha |F| sign(v), so it removes energy only where a particle accelerates.
#pragma once
#include <omp.h>

#include <cmath>
#include <vector>

#include "core/parallel.h"
#include "core/particles.h"

namespace dem {

struct IntegrationResult {
  double max_disp2 = 0;     // [m^2] largest squared displacement from the reference positions
  double max_step2 = 0;     // [m^2] largest squared displacement in this step (NaN if any is)
  double damping_work = 0;  // [J] energy the local damping removed in this step
};

namespace detail {
inline double sign(double v) { return (v > 0) - (v < 0); }
}  // namespace detail

template <bool Damped>
IntegrationResult integrate(Particles& p, const std::vector<Vec3>& x_ref, double alpha, double dt) {
  const std::ptrdiff_t np = static_cast<std::ptrdiff_t>(p.size());
  const int threads = omp_get_max_threads();
  // Per-thread partial results, combined in thread order: the same thread count gives the
  // same sums bit for bit.
  std::vector<IntegrationResult> part(threads);
  std::vector<char> finite(threads, 1);
#pragma omp parallel num_threads(threads) if (np > kParallelMinItems)
  {
    IntegrationResult r;
    bool ok = true;
    const int t = omp_get_thread_num();
#pragma omp for schedule(static) nowait
    for (std::ptrdiff_t q = 0; q < np; ++q) {
      Vec3 f = p.f[q], m = p.torque[q];
      Vec3& v = p.v[q];
      Vec3& w = p.w[q];
      Vec3 v_old, w_old, f_damp, m_damp;
      if constexpr (Damped) {
        v_old = v;
        w_old = w;
        for (int a = 0; a < 3; ++a) {
          f_damp[a] = -alpha * std::abs(f[a]) * detail::sign(v[a]);
          m_damp[a] = -alpha * std::abs(m[a]) * detail::sign(w[a]);
        }
        f += f_damp;
        m += m_damp;
      }
      v += f * (p.inv_mass[q] * dt);
      w += m * (p.inv_inertia[q] * dt);
      if constexpr (Damped)  // work of the damping force over the step, at the mid-step velocity
        r.damping_work -= 0.5 * dt * (f_damp.dot(v_old + v) + m_damp.dot(w_old + w));
      const Vec3 dx = v * dt;
      p.x[q] += dx;
      const double step2 = dx.squaredNorm();
      ok = ok && std::isfinite(step2) && std::isfinite(w.squaredNorm());
      r.max_step2 = std::max(r.max_step2, step2);
      r.max_disp2 = std::max(r.max_disp2, (p.x[q] - x_ref[q]).squaredNorm());
    }
    part[t] = r;
    finite[t] = ok;
  }
  IntegrationResult out;
  for (int t = 0; t < threads; ++t) {
    out.max_disp2 = std::max(out.max_disp2, part[t].max_disp2);
    out.max_step2 = std::max(out.max_step2, part[t].max_step2);
    out.damping_work += part[t].damping_work;
    if (!finite[t]) out.max_step2 = std::nan("");
  }
  return out;
}

}  // namespace dem
