// make_crushing.h in a build with crushing (DEM_WITH_CRUSHING=ON).
#include "crushing/make_crushing.h"

namespace dem {

std::unique_ptr<Effect> make_crushing(const CrushingSettings& settings, std::uint64_t seed,
                                      const World& world, const Crushing*& handle) {
  auto c = std::make_unique<Crushing>(settings, seed, world);
  handle = c.get();
  return c;
}

bool built_with_crushing() { return true; }

}  // namespace dem
