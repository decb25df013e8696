// The one door through which a run builds the crushing effect. With DEM_WITH_CRUSHING=OFF the
// solver is built without sim/crushing/*.cpp and this door is a stub (crushing_off.cpp) that
// refuses a scene naming [crushing]; no call site knows which build it is in.
#pragma once
#include <memory>

#include "crushing/crushing.h"

namespace dem {

// Builds the effect; `handle` is set to it (owned by the returned pointer). Throws SceneError
// "built without crushing" when compiled out.
std::unique_ptr<Effect> make_crushing(const CrushingSettings& settings, std::uint64_t seed,
                                      const World& world, const Crushing*& handle);
bool built_with_crushing();

}  // namespace dem
