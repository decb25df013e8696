// Packing files: this project's text format with optional velocity and spin columns, and LAMMPS
// data files (atom style sphere) read as packings; a grain given a velocity and a spin moves as
// a free body does.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <string>

#include "run/runner.h"
#include "sample/packing.h"
#include "scene/scene.h"
#include "scene_text.h"

using namespace dem;
namespace fs = std::filesystem;

namespace {

std::string scratch(const std::string& name) {
  fs::create_directories(DEM_TEST_SCRATCH);
  return std::string(DEM_TEST_SCRATCH) + "/" + name;
}

void write(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

std::string error_of(const std::string& path, double density = 2650) {
  try {
    read_packing_file(path, 0.01, 0.01, density);
  } catch (const SceneError& e) {
    return e.what();
  }
  return "(accepted)";
}

}  // namespace

TEST_CASE("a LAMMPS data file of atom style sphere reads as the same packing as its text twin", "[packing]") {
  const std::string text = scratch("twin.txt"), data = scratch("twin.data");
  write(text,
        "# H0 0.0045\n"
        "0.002 0.002 0.001 0.001\n"
        "0.005 0.002 0.0015 0.0015 0.1 -0.2 0.3 10 20 30\n"
        "0.008 0.003 0.0025 0.002\n");
  // Rows out of id order, a Velocities section for the second atom only, image flags on one row.
  write(data,
        "LAMMPS data file, as written by write_data\n\n3 atoms\n1 atom types\n\n"
        "-0.001 0.011 xlo xhi\n-0.001 0.011 ylo yhi\n-0.001 0.0055 zlo zhi\n\n"
        "Atoms # sphere\n\n"
        "3 1 0.004 2650 0.008 0.003 0.0025\n"
        "1 1 0.002 2650 0.002 0.002 0.001 0 0 0\n"
        "2 1 0.003 2650 0.005 0.002 0.0015\n\n"
        "Velocities\n\n2 0.1 -0.2 0.3 10 20 30\n");
  const Packing a = read_packing_file(text, 0.01, 0.01, 2650), b = read_packing_file(data, 0.01, 0.01, 2650);
  REQUIRE(b.centre.size() == 3);
  CHECK(b.centre == a.centre);
  CHECK(b.radius == a.radius);
  CHECK(b.velocity == a.velocity);
  CHECK(b.spin == a.spin);
  CHECK(b.velocity[1] == Vec3(0.1, -0.2, 0.3));
  CHECK(b.spin[1] == Vec3(10, 20, 30));
  CHECK(b.velocity[0] == Vec3::Zero());
  CHECK(b.height == Approx(0.0045).epsilon(1e-15));  // the top of the highest grain
  CHECK(a.height == 0.0045);

  // Written back, the text file keeps the velocities and spins to the last bit.
  const std::string again = scratch("again.txt");
  write_packing_file(again, a);
  const Packing c = read_packing_file(again, 0.01, 0.01);
  CHECK(c.centre == a.centre);
  CHECK(c.velocity == a.velocity);
  CHECK(c.spin == a.spin);
}

TEST_CASE("a LAMMPS data file the packing reader cannot take is refused with the line", "[packing][bad-input]") {
  const std::string head = "title\n\n1 atoms\n\n";
  const std::string p = scratch("bad.data");
  write(p, head + "Atoms # atomic\n\n1 1 0.005 0.005 0.005\n");
  CHECK_THAT(error_of(p), Catch::Matchers::Contains("bad.data:5: Atoms # atomic: only atom style sphere"));
  write(p, head + "Atoms # sphere\n\n1 1 0.002 2500 0.005 0.005 0.005\n");
  CHECK_THAT(error_of(p), Catch::Matchers::Contains("bad.data:7: density 2500.000000 differs from the scene's material.density_kg_m3"));
  write(p, "title\n\n2 atoms\n\nAtoms # sphere\n\n1 1 0.002 2650 0.005 0.005 0.005\n");
  CHECK_THAT(error_of(p), Catch::Matchers::Contains("the header declares 2 atoms, the Atoms section has 1"));
  write(p, head + "Atoms # sphere\n\n1 1 0.002 2650 0.005 0.005 0.005\n\nVelocities\n\n7 0 0 0 0 0 0\n");
  CHECK_THAT(error_of(p), Catch::Matchers::Contains("Velocities names atom 7"));
  write(p, head + "Atoms # sphere\n\n1 1 0.002 2650 0.005 0.005 0.005\n\nBonds\n\n1 1 1 2\n");
  CHECK_THAT(error_of(p), Catch::Matchers::Contains("section Bonds: only Atoms, Velocities"));
  const std::string t = scratch("bad.txt");
  write(t, "# H0 0.01\n0.005 0.005 0.005 0.001 1 2\n");
  CHECK_THAT(error_of(t), Catch::Matchers::Contains("bad.txt:2: expected 'x y z r' (metres), then optionally"));
}

TEST_CASE("grains given a velocity and a spin in the packing file move as free bodies", "[packing][run]") {
  // Two grains far from each other and from the walls, no damping, no gravity: x = x0 + v t and
  // w = w0 at every step (central differences are exact without force, to rounding).
  const std::string file = scratch("moving.txt");
  const Vec3 x0(0.01, 0.01, 0.01), v0(0.1, -0.05, 0.02), w0(0, 0, 30);
  write(file, "# H0 0.02\n0.01 0.01 0.01 0.001 0.1 -0.05 0.02 0 0 30\n0.004 0.004 0.004 0.001\n");
  const std::string scene = "[sample]\ngenerator = \"file\"\nfile = \"" + file + "\"\nbox_x_m = 0.02\nbox_y_m = 0.02\n" +
                            dem::test::kPaperMaterialAndWalls + "[run]\nduration_s = 1e-3\n";
  PreparedRun run = prepare_run(parse_scene(scene, "moving.toml"));
  Simulation& sim = *run.sim;
  const Particles& p = sim.world().particles;
  const std::size_t q = p.x[0] == x0 ? 0 : 1;  // (the spatial sort may have swapped them)
  REQUIRE(p.x[q] == x0);
  for (int n = 1; n <= 2000; ++n) {
    sim.step();
    const double t = sim.world().time;
    INFO("step " << n);
    REQUIRE((p.x[q] - (x0 + v0 * t)).norm() <= 1e-13);  // rounding of x += v dt over 2000 steps
    REQUIRE(p.v[q] == v0);
    REQUIRE(p.w[q] == w0);
    REQUIRE(p.v[1 - q] == Vec3::Zero());
  }
}
