// [viscous_damping]: a normal dashpot at every touching contact (viscous/normal_dashpot.h), so a
// collision loses energy by a coefficient of restitution, as DEM codes other than PFC damp
// (LIGGGHTS, YADE). Beside or instead of PFC's local damping ([damping] local), which acts on
// each particle's out-of-balance force rather than on its contacts.
#pragma once
#include <memory>

#include "core/effect.h"
#include "core/effect_settings.h"

namespace dem {

class TomlReader;

struct ViscousDampingSettings final : EffectSettings {
  double restitution = 1;  // e in (0, 1]
  std::string log_name() const override { return "viscous_damping"; }
  std::unique_ptr<Effect> build(const World& world, std::uint64_t seed, EffectStart start) const override;
};

// Parses the [viscous_damping] section (effects/registry.cpp).
std::shared_ptr<const EffectSettings> parse_viscous_damping(TomlReader& section);

class ViscousDamping final : public Effect {
 public:
  explicit ViscousDamping(double restitution);
  std::string name() const override { return "viscous_damping"; }
  // Stage "forces": each touching contact's dashpot force from this step's relative normal
  // velocity, on both grains (on a wall, the reaction goes into the wall's force), in contact
  // order (the same sum on any thread count).
  void add_forces(World& w) override;
  // The dashpot shortens the stable step by NormalDashpot::step_factor: counted as stiffer springs.
  void add_stiffness(const World& w, std::vector<double>& k_trans, std::vector<double>& k_rot) const override;
  void describe(std::ostream& out) const override;

 private:
  double restitution_, beta_;
};

}  // namespace dem
