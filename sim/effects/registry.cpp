// The registry of effects (effects/registry.h).
#include "effects/registry.h"

#include "effects/bonds/bond_settings.h"
#include "effects/crushing/crushing_settings.h"
#include "effects/gravity/gravity.h"
#include "effects/rolling/rolling_resistance.h"
#include "effects/viscous/viscous_damping.h"

namespace dem {

std::span<const EffectType> effect_types() {
  static const EffectType types[] = {
      {"gravity", parse_gravity},
      {"bonds", parse_bonds},
      {"crushing", parse_crushing},
      {"rolling_resistance", parse_rolling_resistance},
      {"viscous_damping", parse_viscous_damping},
  };
  return types;
}

}  // namespace dem
