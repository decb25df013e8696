// [bonds]: parsing and the checks against the sample. Built in every configuration, so that a
// dem-sim without bonds still validates a scene's keys before refusing to build the effect.
#include "effects/bonds/bond_settings.h"

#include "core/number_text.h"
#include "scene/toml_reader.h"

namespace dem {

std::shared_ptr<const EffectSettings> parse_bonds(TomlReader& bs) {
  auto b = std::make_shared<BondSettings>();
  b->radius_ratio = bs.required_number("radius_ratio");
  if (!(b->radius_ratio > 0 && b->radius_ratio <= 1)) bs.fail("radius_ratio", "must be in (0, 1]");
  b->normal_stiffness = bs.positive("normal_stiffness_N_m3", bs.required_number("normal_stiffness_N_m3"));
  b->shear_stiffness = bs.positive("shear_stiffness_N_m3", bs.required_number("shear_stiffness_N_m3"));
  b->tensile_strength = bs.positive("tensile_strength_Pa", bs.required_number("tensile_strength_Pa"));
  b->shear_strength = bs.positive("shear_strength_Pa", bs.required_number("shear_strength_Pa"));
  if (auto c = bs.number("compressive_strength_Pa"))
    b->compressive_strength = bs.positive("compressive_strength_Pa", *c);
  b->install_gap = bs.non_negative("install_gap_m", bs.number("install_gap_m", 0.0));
  if (auto target = bs.integer("target_bonds")) {
    if (bs.number("install_gap_m")) bs.fail("target_bonds", "conflicts with install_gap_m; give one of them");
    if (*target < 1) bs.fail("target_bonds", "must be at least 1");
    b->target_bonds = static_cast<std::size_t>(*target);
  }
  b->unbonded_end_zone = bs.non_negative("unbonded_end_zone_m", bs.number("unbonded_end_zone_m", 0.0));
  bs.reject_unknown();
  return b;
}

void BondSettings::check_sample(const SampleFacts& sample, const std::string& scene_path) const {
  if (2 * unbonded_end_zone >= sample.height)
    throw SceneError(scene_path + ": bonds.unbonded_end_zone_m: " + short_text(unbonded_end_zone) +
                     " m at both platens covers the whole sample (height " + short_text(sample.height) +
                     " m), so no grain could be bonded; it must be below half the height");
}

}  // namespace dem
