// BondSettings::build in a build without bonds (DEM_WITH_BONDS=OFF): a scene naming [bonds] is
// refused (STYLE: a feature compiled out is a stub, never #ifdefs at the call sites).
#include "effects/bonds/bond_settings.h"

namespace dem {

std::unique_ptr<Effect> BondSettings::build(const World&, std::uint64_t, EffectStart) const {
  throw EffectNotBuilt("[bonds]: this dem-sim was built without bonds (DEM_WITH_BONDS=OFF); rebuild with "
                       "-DDEM_WITH_BONDS=ON");
}

}  // namespace dem
