// The one door through which a run builds the bonds effect. With DEM_WITH_BONDS=OFF the solver
// is built without sim/bonds/parallel_bonds.cpp and this door is a stub (bonds_off.cpp) that
// refuses a scene naming [bonds]; no call site knows which build it is in (STYLE: a feature
// compiled out turns into a stub, never #ifdefs at the call sites).
#pragma once
#include <memory>

#include "bonds/parallel_bonds.h"

namespace dem {

// Builds the effect and installs its bonds in the world's sample (see ParallelBonds::install).
// Throws SceneError "built without bonds" when compiled out.
std::unique_ptr<Effect> make_parallel_bonds(const BondSettings& settings, const World& world,
                                            BondInstallReport& report);
// True in a build that has the bonds.
bool built_with_bonds();

}  // namespace dem
