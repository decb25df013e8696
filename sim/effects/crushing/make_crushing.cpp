// CrushingSettings::build in a build with crushing (DEM_WITH_CRUSHING=ON).
#include "effects/crushing/crushing.h"

namespace dem {

std::unique_ptr<Effect> CrushingSettings::build(const World& world, std::uint64_t seed, EffectStart) const {
  return std::make_unique<Crushing>(*this, seed, world);
}

}  // namespace dem
