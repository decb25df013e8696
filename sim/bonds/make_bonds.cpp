// make_bonds.h in a build with bonds (DEM_WITH_BONDS=ON).
#include "bonds/make_bonds.h"

#include "walls/walls.h"

namespace dem {

std::unique_ptr<Effect> make_parallel_bonds(const BondSettings& settings, const World& w,
                                            BondInstallReport& report) {
  auto bonds = std::make_unique<ParallelBonds>(settings);
  report = bonds->install(w.particles, w.walls[BoxWalls::bottom].position, w.walls[BoxWalls::top].position);
  return bonds;
}

bool built_with_bonds() { return true; }

}  // namespace dem
