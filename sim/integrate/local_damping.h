// PFC's local damping (Cundall), a law on a page: a force on each component of a particle's
// motion, -alpha |F| sign(v), so it removes energy only where the particle accelerates and
// leaves a steady motion alone. The integrator applies it (integrate/integrator.h).
#pragma once
#include <cmath>

namespace dem {

struct LocalDamping {
  // The damping force (or moment) on one component: F the out-of-balance force, v the velocity
  // (or spin) at the last half step; zero for a component at rest. Selects only (SIMD lanes).
  static double force(double alpha, double f, double v) {
    return -alpha * std::abs(f) * (v > 0 ? 1.0 : (v < 0 ? -1.0 : 0.0));
  }
};

}  // namespace dem
