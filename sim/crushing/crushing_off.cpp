// make_crushing.h in a build without crushing (DEM_WITH_CRUSHING=OFF): [crushing] is refused.
#include "crushing/make_crushing.h"

namespace dem {

std::unique_ptr<Effect> make_crushing(const CrushingSettings&, std::uint64_t, const World&, const Crushing*&) {
  throw SceneError("[crushing]: this dem-sim was built without crushing (DEM_WITH_CRUSHING=OFF); rebuild "
                   "with -DDEM_WITH_CRUSHING=ON");
}

bool built_with_crushing() { return false; }

}  // namespace dem
