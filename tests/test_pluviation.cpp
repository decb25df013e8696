// Dry pluviation (sample/pluviation.cpp): a small rain into a narrow box settles inside the
// box, at rest, without noticeable overlaps, at a loose porosity, and the same seed gives the
// same packing file byte for byte. The grains are ten times softer and gravity ten times
// stronger than the paper's, so that the fall and the settling take about 1e5 steps.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/simulation.h"
#include "effects/gravity/gravity.h"
#include "sample/packing.h"
#include "scene/scene.h"
#include "walls/walls.h"

using namespace dem;
namespace fs = std::filesystem;

namespace {

const char* kRainScene = R"(
seed = 5
[sample]
generator = "pluviation"
count = 120
radius_min_m = 1.0e-3
radius_max_m = 2.0e-3
box_x_m = 0.014
box_y_m = 0.014
column_solid_fraction = 0.3
gravity_m_s2 = 98.1
settle_force_ratio = 1e-2
settle_max_time_s = 1.0
[material]
density_kg_m3 = 2650.0
kn_N_m = 4.0e5
ks_N_m = 4.0e5
friction = 0.5
[walls]
kn_N_m = 4.0e5
ks_N_m = 4.0e5
friction = 0.0
[damping]
local = 0.7
[run]
duration_s = 1e-5
)";

std::string scratch(const std::string& name) {
  fs::create_directories(DEM_TEST_SCRATCH);
  const std::string p = std::string(DEM_TEST_SCRATCH) + "/" + name;
  fs::remove(p);
  return p;
}

std::string file_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

TEST_CASE("pluviated grains settle inside the box, at rest, loose, with negligible overlaps", "[sample][pluviation]") {
  const Scene scene = parse_scene(kRainScene, "rain.toml");
  PluviationInfo info;
  const Packing pk = pluviate_packing(scene, &info);
  REQUIRE(pk.centre.size() == 120);
  CHECK(info.force_ratio < 1e-2);
  CHECK(info.time >= info.min_time);

  const PackingStats st = packing_stats(pk, 0.014, 0.014);
  CHECK(st.outside == 0);
  for (std::size_t q = 0; q < pk.centre.size(); ++q) {
    const double r = pk.radius[q];
    CHECK(pk.radius[q] >= 1e-3);
    CHECK(pk.radius[q] <= 2e-3);
    // Inside the box up to a contact's overlap (a hundredth of the radius).
    CHECK(pk.centre[q][0] >= 0.99 * r);
    CHECK(pk.centre[q][0] <= 0.014 - 0.99 * r);
    CHECK(pk.centre[q][1] >= 0.99 * r);
    CHECK(pk.centre[q][1] <= 0.014 - 0.99 * r);
    CHECK(pk.centre[q][2] >= 0.99 * r);
    CHECK(pk.centre[q][2] + r <= pk.height);  // the platen is at the highest grain's top
  }
  CHECK(st.max_overlap_ratio < 0.01);
  CHECK(st.overlapping.contacts > 120);  // a bed, not a cloud: about 3 contacts per grain
  // A narrow box (3.5 to 7 diameters across) is looser than the paper's: 0.4 to 0.6.
  CHECK(st.porosity > 0.40);
  CHECK(st.porosity < 0.62);

  // At rest: stepped on under the same gravity for 1000 steps (2 ms), no grain moves a
  // hundredth of its radius (a loose bed still creeps, slower than 5 mm/s).
  World w;
  w.walls = BoxWalls::make(0.014, 0.014, pk.height, 4e5, 4e5, 0.0, 0.0);
  for (std::size_t q = 0; q < pk.centre.size(); ++q) {
    ParticleSpec s;
    s.position = pk.centre[q];
    s.radius = pk.radius[q];
    s.density = 2650;
    s.kn = s.ks = 4e5;
    s.friction = 0.5;
    w.particles.add(s);
  }
  SolverSettings settings;
  settings.skin = 1e-4;
  settings.local_damping = 0.7;
  Simulation sim(std::move(w), settings);
  sim.add_effect(std::make_unique<Gravity>(Vec3(0, 0, -98.1)));
  sim.initialise();
  for (int k = 0; k < 1000; ++k) sim.step();
  double moved = 0;
  for (std::size_t q = 0; q < pk.centre.size(); ++q)
    moved = std::max(moved, (sim.world().particles.x[q] - pk.centre[q]).norm() / pk.radius[q]);
  CHECK(moved < 0.01);
}

TEST_CASE("a rain on softened grains is unloaded to the stress of its own weight at the scene's stiffness",
          "[sample][pluviation]") {
  // settle_stiffness_factor 0.01: the bed settles on contacts 100x softer, so its overlaps are
  // 100x those of the scene's stiffness; unloaded, the saved bed carries no more than the mean
  // contact force it carried under its own weight (0.7 N here would be 100x too much).
  Scene scene = parse_scene(kRainScene, "rain.toml");
  scene.sample.settle_stiffness_factor = 0.01;
  PluviationInfo info;
  const Packing pk = pluviate_packing(scene, &info);
  REQUIRE(info.weight_contact_force > 0);
  CHECK(info.unload_time > 0);
  CHECK(info.unloaded_contact_force <= info.weight_contact_force);
  const PackingStats st = packing_stats(pk, 0.014, 0.014);
  CHECK(st.outside == 0);
  CHECK(st.overlapping.contacts > 60);  // unloaded contacts stay closed (overlap -> 0+), most of them
  // Mean overlap at the scene's stiffness (2e5 N/m per contact): the mean force under gravity.
  const double r_mean = 1.5e-3;
  CHECK(st.mean_overlap_ratio * r_mean < 3 * info.weight_contact_force / 2e5);
  CHECK(st.porosity > 0.40);
  CHECK(st.porosity < 0.62);
}

TEST_CASE("a seating load flattens the rained bed's rough top and is taken away again", "[sample][pluviation]") {
  // The same rain with and without a platen pressed on the settled bed at 3 kPa, about the
  // bed's own weight stress at its base here (2650 x 0.55 x 98.1 x 0.02 m). Seated, the perched
  // grains of the rough top are pushed into the hollows: the bed is lower and many more grains
  // reach the top plane; the saved sample is as unloaded as an unseated one.
  Scene scene = parse_scene(kRainScene, "rain.toml");
  scene.sample.settle_stiffness_factor = 0.1;  // so that there is an unloading stage
  const Packing rough = pluviate_packing(scene);
  scene.sample.seating_stress = 3000;
  PluviationInfo info;
  const Packing seated = pluviate_packing(scene, &info);
  CHECK(info.seating_stress == Approx(3000).epsilon(0.05));  // held within 5 % at rest
  CHECK(info.seated_height < rough.height);
  CHECK(info.unloaded_contact_force <= info.weight_contact_force);
  const PackingStats a = packing_stats(rough, 0.014, 0.014), b = packing_stats(seated, 0.014, 0.014);
  CHECK(b.outside == 0);
  CHECK(b.height < a.height);
  // A full layer under a 14 x 14 mm platen holds about (14 / 3)^2 ~ 20 grains of 3 mm.
  CHECK(b.top_grains >= 2 * std::max<std::size_t>(a.top_grains, 3));
  CHECK(b.max_overlap_ratio < 0.01);
}

TEST_CASE("the same pluviation seed gives the same packing file, bit for bit", "[sample][pluviation][determinism]") {
  // Settled less fully than above, for speed: determinism does not depend on it.
  Scene scene = parse_scene(kRainScene, "rain.toml");
  scene.sample.settle_force_ratio = 3e-2;
  const std::string a = scratch("rain-a.txt"), b = scratch("rain-b.txt");
  write_packing_file(a, pluviate_packing(scene));
  write_packing_file(b, pluviate_packing(scene));
  const std::string ta = file_text(a);
  CHECK(ta.size() > 120 * 4 * 17);
  CHECK(ta == file_text(b));
  // The file reads back exactly (17 digits).
  const Packing back = read_packing_file(a, 0.014, 0.014);
  const std::string c = scratch("rain-c.txt");
  write_packing_file(c, back);
  CHECK(file_text(c) == ta);

  Scene other = scene;
  other.seed = 6;
  const std::string d = scratch("rain-d.txt");
  write_packing_file(d, pluviate_packing(other));
  CHECK(file_text(d) != ta);
}

TEST_CASE("pluviation scene errors name the key", "[scene][pluviation]") {
  std::string s = kRainScene;
  std::string no_damping = s;
  no_damping.replace(no_damping.find("[damping]\nlocal = 0.7\n"), 22, "");
  CHECK_THROWS_WITH(parse_scene(no_damping, "rain.toml"), Catch::Matchers::Contains("needs [damping] local"));
  std::string dense = s;
  dense.replace(dense.find("column_solid_fraction = 0.3"), 27, "column_solid_fraction = 0.5");
  CHECK_THROWS_WITH(parse_scene(dense, "rain.toml"), Catch::Matchers::Contains("sample.column_solid_fraction"));
  std::string typo = s;
  typo.replace(typo.find("settle_force_ratio"), 18, "settle_forse_ratio");
  CHECK_THROWS_WITH(parse_scene(typo, "rain.toml"), Catch::Matchers::Contains("sample.settle_forse_ratio"));
}
