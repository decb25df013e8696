// [bonds]: the settings of the Potyondy-Cundall parallel bonds (effects/bonds/parallel_bonds.h),
// installed at the contacts of the initial sample. The first five are required (no silent
// default for a material property).
#pragma once
#include <cstddef>
#include <memory>
#include <optional>

#include "core/effect_settings.h"

namespace dem {

class TomlReader;

struct BondSettings final : EffectSettings {
  double radius_ratio = 0;              // lambda: bond radius = lambda * min(R1, R2)
  double normal_stiffness = 0;          // [N/m^3] kn per unit area (paper: kappa)
  double shear_stiffness = 0;           // [N/m^3] ks per unit area
  double tensile_strength = 0;          // [Pa] sigma_c
  double shear_strength = 0;            // [Pa] tau_c
  std::optional<double> compressive_strength;  // [Pa] off (never breaks in compression) unless given
  double install_gap = 0;               // [m] bond pairs whose surfaces are at most this far apart
  // Instead of install_gap: the smallest gap that bonds at least this many pairs (all pairs at
  // that gap: ties can add a few); reported, so that a count taken from a paper shows what gap
  // it needs on this sample.
  std::optional<std::size_t> target_bonds;
  double unbonded_end_zone = 0;         // [m] grains with centres this close to a platen get none

  std::string log_name() const override { return "bonds"; }
  void check_sample(const SampleFacts& sample, const std::string& scene_path) const override;
  // The bonds installed on the world's sample between its "bottom" and "top" walls, on a fresh
  // start (bonds/make_bonds.cpp; in a build without bonds, bonds_off.cpp refuses with
  // EffectNotBuilt).
  std::unique_ptr<Effect> build(const World& world, std::uint64_t seed, EffectStart start) const override;
};

// Parses and validates the [bonds] section (effects/registry.cpp).
std::shared_ptr<const EffectSettings> parse_bonds(TomlReader& section);

}  // namespace dem
