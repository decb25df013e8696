// [gravity]: a body force m g on every particle; off unless the scene has the section.
#pragma once
#include <memory>

#include "core/effect.h"
#include "core/effect_settings.h"
#include "core/parallel.h"

namespace dem {

class TomlReader;

class Gravity final : public Effect {
 public:
  explicit Gravity(const Vec3& g) : g_(g) {}
  void set_acceleration(const Vec3& g) { g_ = g; }
  std::string name() const override { return "gravity"; }
  void add_forces(World& w) override {
    Particles& p = w.particles;
    const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(p.size());
    parallel_region(n, [&] {
#pragma omp for schedule(static)
      for (std::ptrdiff_t q = 0; q < n; ++q) p.f[q] += p.mass[q] * g_;
    });
  }
  double supplied_energy_bound(const World& w, double height) const override;
  void describe(std::ostream& out) const override;

 private:
  Vec3 g_;  // [m/s^2]
};

struct GravitySettings final : EffectSettings {
  Vec3 acceleration = Vec3::Zero();  // [m/s^2]
  std::string log_name() const override { return "gravity"; }
  std::unique_ptr<Effect> build(const World&, std::uint64_t, EffectStart) const override {
    return std::make_unique<Gravity>(acceleration);
  }
};

// Parses the [gravity] section (effects/registry.cpp).
std::shared_ptr<const EffectSettings> parse_gravity(TomlReader& section);

}  // namespace dem
