// A parameter study as data: SWEEP.toml (a base scene, [set] keys for every point, a [vary]
// table of dotted keys with lists of values, `zip` groups of lists that go together) turned
// into its points, each with its resolved scene text. Every point's scene is validated here,
// so a bad sweep file is refused before anything runs. docs/SWEEPS.md.
#pragma once
#include <string>
#include <vector>

namespace dem {

struct SweepPoint {
  std::string id;                   // "p000", ...: the point's folder under DIR/points/
  std::vector<std::string> values;  // TOML text of its value of each varied key (SweepPlan::keys)
  std::string scene_text;           // the base scene with [set] and these values applied
};

struct SweepPlan {
  std::string path;                 // the sweep file
  std::string base_scene;           // the base scene's path, as the loader opened it
  std::vector<std::string> keys;    // the varied keys, in the order of the product (the last fastest)
  std::vector<SweepPoint> points;   // the full product of the axes (a zip group is one axis)
};

// Throws SceneError naming the sweep file and the key: an unknown key (of the sweep file or of
// the scene, with "did you mean"), an empty list, zip groups of unequal length, a value the
// scene loader refuses.
SweepPlan plan_sweep(const std::string& path);

}  // namespace dem
