// Scene settings as plain data: parsed and validated once from TOML (scene_loader.cpp), stored
// verbatim in the log, and turned into runtime objects by the runner. SI units; every key is
// in docs/SCENES.md. A section's presence switches its effect on: the effects' own settings
// (bonds, crushing, gravity, ...) live in their folders and are listed by effects/registry.h.
#pragma once
#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/vec.h"
#include "walls/walls.h"

namespace dem {

class EffectSettings;
struct SceneOverride;

// A bad scene: the message names the file, the key and what was expected.
class SceneError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct SampleSettings {
  std::string generator = "radius_growth";  // "radius_growth" | "pluviation" | "file"
  std::string file;                         // generator = "file": packing in the text format
  int count = 0;                            // grains (radius_growth, pluviation)
  double radius_min = 0, radius_max = 0;    // [m], radii uniform in [min, max]
  double box_x = 0, box_y = 0;              // [m] base of the box
  double porosity = 0;                      // radius_growth: porosity the grains grow to
  double growth_friction = 0;               // friction while growing (0 gives the densest)
  // [Pa] The stress a lid holds while the sample is made (seating_stress_Pa).
  //  - radius_growth (default 1e4): once grown, the lid rises until no wall carries more, so a
  //    run starts unstressed (the porosity ends a little above `porosity` when it had to rise).
  //  - pluviation (default 0, off): a light settling load. Once the bed is near rest, a lid
  //    presses on its top at this stress (gravity still on) until the bed is at rest again, and
  //    follows it up while it is unloaded. It pushes the rough top's perched grains into the
  //    hollows, so that the loading platen meets the top over the whole area from strain 0.
  //    Applied at the settling stiffness.
  double seating_stress = 1e4;
  // Pluviation (sample/pluviation.cpp): rained from a random cloud, settled under gravity.
  double column_solid_fraction = 0.30;      // solid fraction of the cloud; sets the fall height
  double pluviation_gravity = 9.81;         // [m/s^2] along -z, while raining only
  // At rest when the mean unbalanced force on a grain is below this fraction of its weight
  // (PFC's "unbalanced force ratio", scaled by gravity rather than by the contact forces).
  double settle_force_ratio = 1e-3;
  // Grains and walls this much softer while raining (1 = the scene's stiffness): the step
  // grows as 1/sqrt of it, and the overlaps under self-weight stay a tiny fraction of a radius.
  double settle_stiffness_factor = 1.0;
  double settle_max_time = 3.0;             // [s] simulated; not at rest by then is an error
  // [[materials]] `fraction`: the share of a generated sample's grains (radius_growth,
  // pluviation) of each material, by id; material 0 has the rest. Empty: every grain is of 0.
  std::map<std::uint16_t, double> material_fraction;
};

// One material: what a grain of it is made of. A ball-ball contact's stiffness is its two balls'
// in series and its friction the smaller of the two (neighbour/verlet_builder.cpp), so a pair
// of two materials needs no table of its own.
struct MaterialSettings {
  double density = 0;       // [kg/m^3]
  double kn = 0, ks = 0;    // [N/m] ball normal and shear stiffness (PFC)
  double friction = 0;
  std::string name;         // [[materials]] name (optional, for messages and the log); "" for [material]
};
using MaterialId = std::uint16_t;  // Particles::material; 0 is [material]

// [walls] gives every wall's stiffness and friction; [walls.<name>] (x_low, x_high, y_low,
// y_high, bottom, top) any of them for one wall.
using WallSettings = WallMaterial;

struct LoadingSettings {    // uniaxial strain control: the top platen moves down
  double platen_velocity = 0;  // [m/s] of the top platen relative to the bottom one
  double end_strain = 0;
  // Both platens move, each at half platen_velocity towards the other (a symmetric test: no
  // end of the sample is the loaded one); otherwise the bottom is fixed.
  bool both_platens = false;
};

struct TimeStepSettings {
  static constexpr double kDefaultSafety = 0.8;  // the one place this default is written
  double safety_factor = kDefaultSafety;  // dt = safety * estimated critical step
  std::optional<double> fixed;     // [s] forces dt; refused if above the estimate
  bool mass_scaling = false;       // hold the initial critical step; lighter particles get heavier
};

struct OutputSettings {
  int macro_every_steps = 200;
  int snapshot_every_steps = 0;    // 0: only the first and the last state
  // Also a snapshot at the first step past every multiple of this axial strain (0: none), so that
  // replay frames at those strains show the positions of their own strain.
  double snapshot_every_strain = 0;
  bool snapshot_contacts = true;
  // A checkpoint (the complete solver state, for `dem-sim resume`) every this many steps, one
  // at step 0 and one at the end; 0: none at all (the run cannot be resumed).
  int checkpoint_every_steps = 20000;
};

struct Scene {
  std::string path;   // where it was read from (for messages)
  std::string text;   // the TOML as given, stored in the log
  std::uint64_t seed = 1;
  SampleSettings sample;
  MaterialSettings material;  // [material]: material 0, every grain's unless its packing file says otherwise
  // [[materials]]: the scene's other materials by id (1 .. 65535); a packing file's material
  // column names them. Empty: the scene has one material.
  std::map<MaterialId, MaterialSettings> materials;
  WallSettings walls;  // [walls]: every wall's
  // [walls.<name>]: one wall's own, in BoxWalls order (absent: it has `walls`).
  std::array<std::optional<WallSettings>, 6> wall_override;
  std::optional<LoadingSettings> loading;
  std::optional<double> local_damping;  // [damping] alpha, 0 < alpha < 1
  // The effects the scene names, in the registry's order (effects/registry.h), which is the
  // order they act in each stage and are saved in a checkpoint.
  std::vector<std::shared_ptr<const EffectSettings>> effects;
  std::optional<double> duration;       // [run] duration_s: end time when there is no loading
  std::optional<double> skin;           // [m] Verlet skin; default 0.05 * the smallest initial radius
  bool spatial_sort = true;             // [neighbour] keep particles in Morton order (speed only)
  bool local_updates = false;           // [neighbour] update the list around a crushed grain (speed only)
  TimeStepSettings timestep;
  OutputSettings output;

  // Each wall's stiffness and friction, in BoxWalls order.
  std::array<WallSettings, 6> wall_materials() const {
    std::array<WallSettings, 6> m;
    for (std::size_t k = 0; k < m.size(); ++k) m[k] = wall_override[k].value_or(walls);
    return m;
  }
  // Material `id` (0: [material]), or null when the scene defines none of that id.
  const MaterialSettings* find_material(std::int64_t id) const {
    if (id == 0) return &material;
    if (id < 0 || id > 65535) return nullptr;
    const auto m = materials.find(static_cast<MaterialId>(id));
    return m == materials.end() ? nullptr : &m->second;
  }
  std::string material_ids() const;  // "0, 1, 2": the ids the scene defines, for messages
  // The material table as one line per material ("0: density 2650 kg/m^3, kn 1e8 N/m, ks 1e8
  // N/m, friction 0.5"; a named one "1 (quartz): ..."), as `dem-sim check` prints it and the
  // run table keeps it (run.materials).
  std::string material_table() const;
  std::string effect_names() const;  // comma list of the active effects, as logged (run.effects)
  // The settings of the effect of type S, or null when the scene does not name it.
  template <class S>
  const S* find() const {
    for (const auto& e : effects)
      if (const auto* s = dynamic_cast<const S*>(e.get())) return s;
    return nullptr;
  }
};

// Reads and validates a scene file, with `overrides` (--set) applied to it first (then
// Scene::text is the resolved document, scene_overrides.h). Throws SceneError.
Scene load_scene(const std::string& path);
Scene load_scene(const std::string& path, const std::vector<SceneOverride>& overrides);
// The same from TOML text (path used in messages only). `keys_asked`, if given, collects every
// dotted key the loader asked for while reading this scene (tests/test_scene_docs.cpp).
Scene parse_scene(const std::string& text, const std::string& path, std::set<std::string>* keys_asked = nullptr);
Scene parse_scene(const std::string& text, const std::string& path, const std::vector<SceneOverride>& overrides);

}  // namespace dem
