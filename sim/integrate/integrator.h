// PFC's explicit scheme: velocities live at half steps, positions at whole steps,
//   v(t+dt/2) = v(t-dt/2) + (F + F_damp) dt / m,   x(t+dt) = x(t) + v(t+dt/2) dt,
// and the same for spin with the moment and I, with local damping (integrate/local_damping.h)
// on each component when it is on.
#pragma once
#include <omp.h>

#include <cmath>
#include <vector>

#include "core/parallel.h"
#include "core/particles.h"
#include "integrate/local_damping.h"

namespace dem {

struct IntegrationResult {
  double max_disp2 = 0;     // [m^2] largest squared displacement from the reference positions
  double max_step2 = 0;     // [m^2] largest squared displacement in this step (NaN if any is)
  double damping_work = 0;  // [J] energy the local damping removed in this step
};

// One thread's contiguous range [begin, end): the partial results, and the sum that catches a
// non-finite state in `finite_sum`. The loop runs on plain scalars with selects only, so the
// compiler runs several particles at once in SIMD lanes. A non-finite position or spin is
// caught through one sum (NaN and inf survive addition) instead of a test per particle. A
// function of its own, its arrays local restrict pointers: written inside parallel_region's
// lambda, the loop took 1.3x the time (perf shares on the bonded bench, bench/README.md).
template <bool Damped>
IntegrationResult integrate_range(Particles& p, const std::vector<Vec3>& x_ref, double alpha, double dt,
                                  std::ptrdiff_t begin, std::ptrdiff_t end, double& finite_sum) {
  double* __restrict X = flat(p.x);
  double* __restrict V = flat(p.v);
  double* __restrict W = flat(p.w);
  const double* __restrict F = flat(p.f);
  const double* __restrict T = flat(p.torque);
  const double* __restrict XR = flat(x_ref);
  const double* __restrict IM = p.inv_mass.data();
  const double* __restrict II = p.inv_inertia.data();
  double disp2 = 0, step2_max = 0, work = 0, sum = 0;
#pragma omp simd reduction(max : disp2, step2_max) reduction(+ : work, sum)
  for (std::ptrdiff_t q = begin; q < end; ++q) {
    const double mdt = IM[q] * dt, idt = II[q] * dt;
    double step2 = 0, d2 = 0, w2 = 0, dw = 0;
    for (int c = 0; c < 3; ++c) {
      const std::size_t k = 3 * static_cast<std::size_t>(q) + c;
      double f = F[k], m = T[k];
      const double v0 = V[k], w0 = W[k];
      double fd = 0, md = 0;
      if constexpr (Damped) {
        fd = LocalDamping::force(alpha, f, v0);
        md = LocalDamping::force(alpha, m, w0);
        f += fd;
        m += md;
      }
      const double v1 = v0 + f * mdt, w1 = w0 + m * idt;
      // work of the damping force over the step, at the mid-step velocity
      if constexpr (Damped) dw += fd * (v0 + v1) + md * (w0 + w1);
      V[k] = v1;
      W[k] = w1;
      const double dx = v1 * dt;
      const double x1 = X[k] + dx;
      X[k] = x1;
      step2 += dx * dx;
      d2 += (x1 - XR[k]) * (x1 - XR[k]);
      w2 += w1 * w1;
    }
    work += dw;
    sum += step2 + w2;
    step2_max = std::max(step2_max, step2);
    disp2 = std::max(disp2, d2);
  }
  finite_sum = sum;
  IntegrationResult r;
  r.max_disp2 = disp2;
  r.max_step2 = step2_max;
  r.damping_work = -0.5 * dt * work;
  return r;
}

template <bool Damped>
IntegrationResult integrate(Particles& p, const std::vector<Vec3>& x_ref, double alpha, double dt) {
  const std::ptrdiff_t np = static_cast<std::ptrdiff_t>(p.owned());  // ghosts move with their owners
  const int threads = omp_get_max_threads();
  // Per-thread partial results, combined in thread order: the same thread count gives the
  // same sums bit for bit.
  std::vector<IntegrationResult> part(threads);
  std::vector<double> check(threads, 0.0);
  parallel_region(np, [&] {
    // Each thread takes one contiguous range (chunked by the team actually running).
    const int t = omp_get_thread_num(), team = omp_get_num_threads();
    part[t] = integrate_range<Damped>(p, x_ref, alpha, dt, np * t / team, np * (t + 1) / team, check[t]);
  });
  IntegrationResult out;
  for (int t = 0; t < threads; ++t) {
    out.max_disp2 = std::max(out.max_disp2, part[t].max_disp2);
    out.max_step2 = std::max(out.max_step2, part[t].max_step2);
    out.damping_work += part[t].damping_work;
    if (!std::isfinite(check[t])) out.max_step2 = std::nan("");
  }
  return out;
}

}  // namespace dem
