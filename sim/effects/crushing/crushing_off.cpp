// CrushingSettings::build in a build without crushing (DEM_WITH_CRUSHING=OFF): a scene naming
// [crushing] is refused.
#include "effects/crushing/crushing_settings.h"

namespace dem {

std::unique_ptr<Effect> CrushingSettings::build(const World&, std::uint64_t, EffectStart) const {
  throw EffectNotBuilt("[crushing]: this dem-sim was built without crushing (DEM_WITH_CRUSHING=OFF); rebuild "
                       "with -DDEM_WITH_CRUSHING=ON");
}

}  // namespace dem
