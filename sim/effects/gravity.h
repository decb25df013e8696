// Gravity as an effect: a body force m g on every particle; off unless the scene has [gravity].
#pragma once
#include "core/effect.h"
#include "core/parallel.h"

namespace dem {

class Gravity final : public Effect {
 public:
  explicit Gravity(const Vec3& g) : g_(g) {}
  void set_acceleration(const Vec3& g) { g_ = g; }
  std::string name() const override { return "gravity"; }
  void add_forces(World& w) override {
    Particles& p = w.particles;
    const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(p.size());
#pragma omp parallel for schedule(static) if (n > kParallelMinItems)
    for (std::ptrdiff_t q = 0; q < n; ++q) p.f[q] += p.mass[q] * g_;
  }

 private:
  Vec3 g_;  // [m/s^2]
};

}  // namespace dem
