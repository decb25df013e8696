// [crushing]: grain crushing by the paper's Eq. 1 (F_max / D^2 >= sigma_crush) and what becomes
// of a broken grain (effects/crushing/crushing.h). See docs/CRUSHING.md and scenes/crushing-small.toml.
#pragma once
#include <memory>
#include <optional>

#include "core/effect_settings.h"

namespace dem {

class TomlReader;

enum class CrushMode { remove, fragments, soften };
const char* crush_mode_name(CrushMode m);

// Two readings of the paper's "reducing the contact stiffness of a grain by a factor of 2"
// (docs/CRUSHING.md): `ball` divides the grain's own kn, ks (PFC's ball property; a contact with
// an intact grain of the same stiffness goes from k/2 to k/3), `contact` divides every contact
// of the grain with an intact body of its stiffness by the factor (k/2 to k/4): its ball
// stiffness is divided by 2 f - 1.
enum class SoftenDivides { ball, contact };
const char* soften_divides_name(SoftenDivides d);

struct CrushingSettings final : EffectSettings {
  CrushMode mode = CrushMode::remove;
  double strength = 0;                     // [Pa] sigma_crush (uniform), or the Weibull scale sigma0
  std::optional<double> weibull_modulus;   // m > 0; absent: every grain has `strength`
  double weibull_reference_diameter = 0;   // [m] D0 of the Weibull size effect (with the modulus)
  double soften_factor = 2;                // soften: the stiffness is divided by this (> 1)
  SoftenDivides soften_divides = SoftenDivides::ball;
  bool soften_keeps_bonds = false;         // soften: the paper deletes the grain's bonds
  double comminution_radius = 0;           // [m] particles with a smaller radius never break
  double no_crush_end_zone = 0;            // [m] grains starting this close to a platen never break

  // What a softened grain's own kn and ks are divided by.
  double soften_ball_divisor() const;

  std::string log_name() const override { return std::string("crushing(") + crush_mode_name(mode) + ")"; }
  void check_sample(const SampleFacts& sample, const std::string& scene_path) const override;
  // The effect, its grains' strengths drawn from `seed` (effects/crushing/make_crushing.cpp; in a
  // build without crushing, crushing_off.cpp refuses with EffectNotBuilt).
  std::unique_ptr<Effect> build(const World& world, std::uint64_t seed, EffectStart start) const override;
};

// Parses and validates the [crushing] section (effects/registry.cpp).
std::shared_ptr<const EffectSettings> parse_crushing(TomlReader& section);

}  // namespace dem
