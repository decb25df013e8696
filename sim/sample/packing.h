// Initial samples: a packing is the grains' centres and radii plus the platen height.
//  - radius growth: grains placed at random at a fraction of their size in the final box, then
//    grown in stages while the solver relaxes them, until they reach their full size (and so
//    the scene's porosity); quick, and needs no input files.
//  - dry pluviation (pluviation.cpp): rained from a random cloud under gravity and settled;
//    the top platen at the highest grain. The paper's preparation; minutes for its sample.
//  - a packing file in the text format of samples/peers-start.txt: "# H0 <m>", then
//    "x y z r" per line, metres (optional columns: velocity, spin, material id).
#pragma once
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "core/random.h"
#include "core/vec.h"
#include "scene/scene.h"

namespace dem {

struct Packing {
  std::vector<Vec3> centre;    // [m]
  std::vector<double> radius;  // [m]
  double height = 0;           // [m] top platen position (bottom at z = 0)
  // Initial velocity [m/s] and spin [rad/s] per grain; empty: every grain at rest.
  std::vector<Vec3> velocity, spin;
  // Material id per grain (Scene::find_material); empty: every grain of material 0 ([material]).
  // A packing file's column, or a generated sample's [[materials]] fractions.
  std::vector<MaterialId> material;
};

// The materials a packing file may name, by id, with their densities [kg/m^3] (a LAMMPS data
// file's density is checked against its type's); empty: any id, and no density check.
using PackingMaterials = std::map<MaterialId, double>;
PackingMaterials packing_materials(const Scene& scene);

// A packing file, either this project's text format ("# H0 <m>", then "x y z r" per line, with
// optional velocity "vx vy vz" [m/s] and then spin "wx wy wz" [rad/s] columns, and after them
// an optional material id: 4, 5, 7, 8, 10 or 11 numbers) or a LAMMPS data file of atom style
// sphere (recognised by its "Atoms" section: "id type diameter density x y z", type t being
// material t - 1; an optional "Velocities" section "id vx vy vz wx wy wz"; grains in id order;
// H0 is the top of the highest grain; a density other than its material's is refused). A
// material not in `materials` (when given) is refused. Throws SceneError naming the file and line.
Packing read_packing_file(const std::string& path, double box_x, double box_y, const PackingMaterials& materials);
// The same with one material of this density (0: any material, no density check).
Packing read_packing_file(const std::string& path, double box_x, double box_y, double density = 0);
// Writes the text format, 17 significant digits (a read gives back the same doubles), with the
// material column when the packing has materials. `notes`,
// if given, are comment lines after the H0 line (each gets its "# "); `ids`, if given (one per
// grain), end each row as a comment "# id N", which the reader skips. Throws SceneError when the
// file cannot be opened or written to the end (a full disk).
void write_packing_file(const std::string& path, const Packing& packing, const std::vector<std::string>& notes = {},
                        const std::vector<std::int64_t>& ids = {});

// Grows scene.sample.count grains to the scene's porosity in its box (seeded by scene.seed).
Packing grow_packing(const Scene& scene);

// Rains scene.sample.count grains into the box and lets them settle (seeded by scene.seed;
// the same seed and thread count give the same packing bit for bit). `progress`, if given,
// is called every few seconds of wall time while it runs. Throws SceneError.
struct PluviationInfo {
  double column_height = 0;  // [m] top of the cloud the grains were rained from
  double min_time = 0;       // [s] fall time of the highest grain under damped gravity
  double time = 0;           // [s] simulated time so far
  std::int64_t steps = 0;
  double dt = 0;             // [s] the step in force
  double rms_speed = 0;      // [m/s] mass-weighted rms grain speed
  double force_ratio = 0;    // mean unbalanced force on a grain / mean grain weight
  double settle_time = 0;    // [s] simulated when the rained bed was first at rest
  // The settling load (seating_stress_Pa > 0): the stress the lid held at rest, where it stood,
  // and how long it took.
  double seating_stress = 0;  // [Pa]
  double seated_height = 0;   // [m]
  double seating_time = 0;    // [s] simulated
  // Unloading a softened bed (settle_stiffness_factor < 1): gravity off until the mean contact
  // force at the scene's stiffness is below the one under the bed's own weight.
  double weight_contact_force = 0;    // [N] mean contact normal force at rest under gravity
  double unloaded_contact_force = 0;  // [N] the same at the end, scaled to the scene's stiffness
  double unload_time = 0;             // [s] simulated
  double wall_seconds = 0;
};
Packing pluviate_packing(const Scene& scene, PluviationInfo* info = nullptr,
                         const std::function<void(const PluviationInfo&)>& progress = {});

// The sample a scene asks for ([sample] generator): its packing file read, rained or grown,
// with one line on how it was made (the run table's `sample`). Runs and `dem-sim make-sample`
// both make it here. Throws SceneError naming the scene and the key.
struct MadeSample {
  Packing packing;
  std::string origin;
  PluviationInfo pluviation;  // generator = "pluviation" only
  // A generated sample's [[materials]] fractions as grain counts ("material 0 130 grains,
  // material 1 50 grains"); "" when every grain is of material 0 or a packing file says.
  std::string materials;
};
MadeSample make_scene_sample(const Scene& scene, const std::function<void(const PluviationInfo&)>& progress = {});

// What a packing is: porosity in its box, its contacts and how they are shared among the
// grains. A contact is an overlapping pair, as the solver counts it; an unloaded sample's
// contacts have opened by their former overlaps (microns), so pairs whose surfaces are within
// a touching tolerance (1 % of the mean radius) are counted too, as the paper's "contacts" of
// the unstressed sample at which bonds were installed.
struct Coordination {
  std::size_t contacts = 0;               // grain-grain pairs
  std::vector<std::size_t> grains_with;   // [n] grains with n grain-grain contacts
  double vertical_share = 0;              // share of contact normals within 30 deg of z (isotropic 0.134)
  double mean(std::size_t grains) const {
    return grains ? 2.0 * static_cast<double>(contacts) / static_cast<double>(grains) : 0;
  }
  // Share of grains with lo..hi contacts.
  double share(std::size_t lo, std::size_t hi) const;
};
struct PackingStats {
  std::size_t grains = 0;
  double height = 0;              // [m] H0
  double porosity = 0;            // 1 - solid volume / (box_x box_y H0)
  Coordination overlapping;       // pairs with overlap > 0
  double touching_tolerance = 0;  // [m] 1 % of the mean radius
  Coordination touching;          // pairs with gap <= touching_tolerance
  std::size_t wall_contacts = 0;  // grains touching one of the six box faces (counted per face)
  // Grains whose top lies within a tenth of the mean diameter of H0 (0.3 mm, a strain of 0.004
  // for the paper's sample): how much of the top the platen meets at once; a rough top has few.
  std::size_t top_grains = 0;
  double max_overlap_ratio = 0;   // largest overlap / smaller radius of the pair
  double mean_overlap_ratio = 0;  // over the contacts
  std::size_t outside = 0;        // grains not wholly inside the box
};
PackingStats packing_stats(const Packing& packing, double box_x, double box_y);
std::string describe(const PackingStats& stats);

}  // namespace dem
