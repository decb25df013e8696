// make_bonds.h in a build without bonds (DEM_WITH_BONDS=OFF): a scene naming [bonds] is refused.
#include "bonds/make_bonds.h"

namespace dem {

std::unique_ptr<Effect> make_parallel_bonds(const BondSettings&, const World&, BondInstallReport&) {
  throw SceneError("[bonds]: this dem-sim was built without bonds (DEM_WITH_BONDS=OFF); rebuild with "
                   "-DDEM_WITH_BONDS=ON");
}

bool built_with_bonds() { return false; }

}  // namespace dem
