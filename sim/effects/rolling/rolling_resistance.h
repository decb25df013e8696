// [rolling_resistance]: a resisting moment at every contact (effects/rolling/rolling_law.h), for grains
// that are not perfect spheres (angular sand) or cemented at their contacts. Its per-contact
// history (the moment) is a slot of the contact lists (core/effect.h contact_slots), which the
// neighbour list carries with the shear force. A scene without the section never builds it.
#pragma once
#include <memory>

#include "core/effect.h"
#include "core/effect_settings.h"

namespace dem {

class TomlReader;

struct RollingSettings final : EffectSettings {
  double coefficient = 0;  // mu_r: the moment is at most mu_r R* Fn
  std::string log_name() const override { return "rolling_resistance"; }
  std::unique_ptr<Effect> build(const World& world, std::uint64_t seed, EffectStart start) const override;
};

// Parses the [rolling_resistance] section (effects/registry.cpp).
std::shared_ptr<const EffectSettings> parse_rolling_resistance(TomlReader& section);

class RollingResistance final : public Effect {
 public:
  explicit RollingResistance(double coefficient) : mu_r_(coefficient) {}
  std::string name() const override { return "rolling_resistance"; }
  std::uint32_t contact_slots() const override { return 1; }
  void set_contact_slot(std::uint32_t first) override { slot_ = first; }
  // Stage "forces": every contact's moment from this step's normal force and spins; added to the
  // particles' torques in contact order (the same sum on any thread count).
  void add_forces(World& w) override;
  void add_stiffness(const World& w, std::vector<double>& k_trans, std::vector<double>& k_rot) const override;
  double stored_energy(const World& w) const override;  // [J] in the moment springs
  void describe(std::ostream& out) const override;
  double dissipated() const { return dissipated_; }     // [J] by the cap, over the run

  void save_state(StateWriter& out) const override;
  void load_state(StateReader& in, const World& w) override;

 private:
  double mu_r_;
  std::uint32_t slot_ = 0;
  double dissipated_ = 0;
};

}  // namespace dem
