// The registry of effects (effects/registry.h).
#include "effects/registry.h"

#include "bonds/bond_settings.h"
#include "crushing/crushing_settings.h"
#include "effects/gravity.h"
#include "rolling/rolling_resistance.h"

namespace dem {

std::span<const EffectType> effect_types() {
  static const EffectType types[] = {
      {"gravity", parse_gravity},
      {"bonds", parse_bonds},
      {"crushing", parse_crushing},
      {"rolling_resistance", parse_rolling_resistance},
  };
  return types;
}

}  // namespace dem
