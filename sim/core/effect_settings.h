// The settings of one effect: plain data parsed from the scene's section of the same name
// (effects/registry.h lists the sections), validated once, then turned into the runtime Effect.
// The scene loader and the runner reach an effect only through this interface, so adding an
// effect touches its own folder and one registry line.
#pragma once
#include <cstdint>
#include <memory>
#include <string>

#include "core/effect.h"
#include "core/world.h"
#include "scene/scene.h"

namespace dem {

// What an effect's settings are checked against once the sample exists.
struct SampleFacts {
  double height = 0;      // [m] the sample's initial height (platen gap)
  double radius_max = 0;  // [m] its largest grain radius
};

// What an effect is built for: a new run, on whose world it sets itself up (the bonds
// installed), or a resumed one, whose checkpoint then replaces that state (Effect::load_state):
// setting up is skipped there (on a late checkpoint of scene 2, the bonds' search over 98,000
// particles listed 8 million candidate pairs, about 1 GB, to be thrown away).
enum class EffectStart { fresh, resumed };

class EffectSettings {
 public:
  virtual ~EffectSettings() = default;
  // Its entry in run.effects, e.g. "bonds" or "crushing(remove)".
  virtual std::string log_name() const = 0;
  // Throws SceneError (prefixed with `scene_path`, naming the key) for settings that only
  // conflict once the sample is known.
  virtual void check_sample(const SampleFacts&, const std::string& /*scene_path*/) const {}
  // The runtime effect on this world (installing what it installs, e.g. the bonds, when
  // `start` is fresh); `seed` is the scene's, for effects that draw random numbers.
  virtual std::unique_ptr<Effect> build(const World& world, std::uint64_t seed, EffectStart start) const = 0;
};

// A scene names an effect this dem-sim was built without (DEM_WITH_...=OFF): the scene is
// refused, and tools that try several scenes (dem-bench) skip it.
class EffectNotBuilt : public SceneError {
 public:
  using SceneError::SceneError;
};

}  // namespace dem
