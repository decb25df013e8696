// BondSettings::build in a build with bonds (DEM_WITH_BONDS=ON).
#include "effects/bonds/bond_settings.h"
#include "effects/bonds/parallel_bonds.h"
#include "walls/walls.h"

namespace dem {

std::unique_ptr<Effect> BondSettings::build(const World& w, std::uint64_t, EffectStart start) const {
  auto bonds = std::make_unique<ParallelBonds>(*this);
  if (start == EffectStart::fresh)
    bonds->install(w.particles, w.walls[BoxWalls::bottom].position, w.walls[BoxWalls::top].position);
  return bonds;
}

}  // namespace dem
