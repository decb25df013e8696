// The parallel-bond effect in a simulation and a run: bonds in the time step, a break mid-step
// symmetric in momentum and logged in bond order, installation on a lattice and its end zones,
// released and removed grains, the [bonds] section, the run's log, and 1 and 2 threads alike.
// The bond law itself: test_bonds.cpp.
#include <omp.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <numbers>

#include "effects/bonds/parallel_bonds.h"
#include "core/parallel.h"
#include "core/simulation.h"
#include "integrate/time_step.h"
#include "log_reader.h"
#include "run/runner.h"
#include "sample/packing.h"
#include "scene/scene.h"
#include "scene_text.h"

using namespace dem;
using Catch::Matchers::WithinRel;
using Catch::Matchers::WithinAbs;
#include "bond_fixtures.h"

using namespace dem::bond_test;

TEST_CASE("bonds add their stiffness to the time step", "[bonds]") {
  const double R = 1e-3;
  World w;
  w.particles.add(grain(Vec3(0, 0, 0), R));
  w.particles.add(grain(Vec3(2 * R, 0, 0), R));
  BondSettings s = table_settings();
  s.radius_ratio = 0.4;
  s.normal_stiffness = s.shear_stiffness = 5e12;
  ParallelBonds bonds(s);
  bonds.add_bond(w.particles, 0, 1);
  SolverSettings ss;
  ss.skin = 0.05 * R;
  Simulation sim(w, ss);
  sim.initialise();
  const double dt_plain = sim.time_step_estimate().critical;
  std::vector<Effect*> effects{&bonds};
  const TimeStepEstimate with = estimate_time_step(sim.world(), effects);
  // Closed form: Kt = kc + kappa A, Krot = ks_c R^2 + kappa A R^2 + kappa J (J > I here).
  const BondSection sec = BondSection::of(0.4 * R);
  const double m = w.particles.mass[0], I = 0.4 * m * R * R;
  const double kt = 2e6 + 5e12 * sec.A, kr = 2e6 * R * R + 5e12 * sec.A * R * R + 5e12 * sec.J;
  CHECK_THAT(with.critical, WithinRel(std::sqrt(2.0) / std::sqrt(kt / m + kr / I), 1e-12));
  CHECK(with.critical < dt_plain);
}

TEST_CASE("a break mid-step is symmetric: momentum is conserved and simultaneous breaks log in bond order", "[bonds]") {
  omp_set_num_threads(1);  // three grains: threads would only add barrier waits
  const double R = 1e-3;
  // Three grains in a row; the outer ones fly apart, so both bonds stretch and break.
  auto run = [&](double vy) {
    World w;
    for (int q = 0; q < 3; ++q) w.particles.add(grain(Vec3(2 * R * (q - 1), 0, 0), R));
    w.particles.v[0] = Vec3(-0.5, vy, 0);
    w.particles.v[2] = Vec3(0.5, vy, 0);
    w.particles.v[1] = Vec3(0, -2 * vy, 0);
    BondSettings s = table_settings();
    s.radius_ratio = 0.4;
    s.tensile_strength = s.shear_strength = 2e6;
    auto bonds = std::make_unique<ParallelBonds>(s);
    bonds->add_bond(w.particles, 0, 1);
    bonds->add_bond(w.particles, 1, 2);
    ParallelBonds* b = bonds.get();
    SolverSettings ss;
    ss.skin = 0.05 * R;
    Simulation sim(std::move(w), ss);
    sim.add_effect(std::move(bonds));
    sim.initialise();
    const Particles& p = sim.world().particles;
    const double scale = p.mass[0] * 0.5;
    std::vector<events::Event> events;
    for (int n = 1; n <= 20000 && b->bonds().size() > 0; ++n) {
      sim.step();
      for (auto& e : sim.take_events()) {
        e.step = n;
        events.push_back(e);
      }
      Vec3 P = Vec3::Zero();
      for (std::size_t q = 0; q < p.size(); ++q) P += p.mass[q] * p.v[q];
      REQUIRE(P.norm() < 1e-13 * scale);
    }
    CHECK(b->bonds().size() == 0);
    return events;
  };
  SECTION("mirror-symmetric pull: both break in the same step, logged in bond order") {
    const auto events = run(0.0);
    REQUIRE(events.size() == 2);
    CHECK(events[0].step == events[1].step);
    CHECK(events[0].particle == 0);
    CHECK(events[0].other == 1);
    CHECK(events[1].particle == 1);
    CHECK(events[1].other == 2);
  }
  SECTION("with shear as well: momentum stays zero through both breaks") {
    const auto events = run(0.05);
    REQUIRE(events.size() == 2);
  }
}

namespace {
// A simple cubic lattice of touching 1 mm grains, nx x ny x nz, first layer at z = R.
Particles lattice(int nx, int ny, int nz, double spacing) {
  Particles p;
  const double R = 1e-3;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) p.add(grain(Vec3(R + i * spacing, R + j * spacing, R + k * spacing), R));
  return p;
}
std::size_t lattice_pairs(int nx, int ny, int nz) {
  return std::size_t((nx - 1) * ny * nz + nx * (ny - 1) * nz + nx * ny * (nz - 1));
}
}  // namespace

TEST_CASE("bonds are installed at every contact of a lattice and at none in the unbonded end zones", "[bonds]") {
  BondSettings s = table_settings();
  s.radius_ratio = 0.4;
  SECTION("touching lattice: one bond per touching pair") {
    const Particles p = lattice(4, 4, 6, 2e-3);
    ParallelBonds b(s);
    const BondInstallReport r = b.install(p);
    CHECK(r.bonds == lattice_pairs(4, 4, 6));  // 224
    CHECK(r.bonds == 224);
    CHECK(r.grains == 96);
    CHECK(r.bonded_zone_grains == 96);
    CHECK_THAT(b.bond_radius(p, 0), WithinRel(0.4e-3, 1e-12));
    for (std::size_t k = 1; k < b.bonds().size(); ++k)  // sorted by (a, b)
      CHECK((b.bonds().a[k - 1] < b.bonds().a[k] ||
             (b.bonds().a[k - 1] == b.bonds().a[k] && b.bonds().b[k - 1] < b.bonds().b[k])));
  }
  SECTION("built for a resumed run, the effect installs none: the checkpoint's bonds take their place") {
    World w;
    w.particles = lattice(4, 4, 6, 2e-3);
    w.walls = BoxWalls::make(8e-3, 8e-3, 12e-3, 4e6, 4e6, 0.0, 0.0);
    const auto fresh = s.build(w, 1, EffectStart::fresh), resumed = s.build(w, 1, EffectStart::resumed);
    CHECK(dynamic_cast<const ParallelBonds&>(*fresh).bonds().size() == 224);
    CHECK(dynamic_cast<const ParallelBonds&>(*resumed).bonds().size() == 0);
  }
  SECTION("end zones: grains within 2.5 mm of the platens at z = 0 and 12 mm get none") {
    const Particles p = lattice(4, 4, 6, 2e-3);  // layers at z = 1, 3, ..., 11 mm
    s.unbonded_end_zone = 2.5e-3;
    ParallelBonds b(s);
    const BondInstallReport r = b.install(p, 0.0, 12e-3);
    CHECK(r.bonds == lattice_pairs(4, 4, 4));  // the four middle layers: 144
    CHECK(r.bonded_zone_grains == 64);
    CHECK_THAT(r.per_grain(), WithinRel(144.0 / 96.0, 1e-12));
    CHECK_THAT(r.per_bonded_zone_grain(), WithinRel(144.0 / 64.0, 1e-12));
    for (std::size_t k = 0; k < b.bonds().size(); ++k)
      for (std::uint32_t q : {b.bonds().a[k], b.bonds().b[k]}) {
        CHECK(p.x[q][2] > 2.5e-3);
        CHECK(p.x[q][2] < 9.5e-3);
      }
  }
  SECTION("install gap: pairs 10 um apart are bonded only when the gap allows it") {
    const Particles p = lattice(3, 3, 3, 2e-3 + 1e-5);
    CHECK(ParallelBonds(s).install(p).bonds == 0);
    s.install_gap = 2e-5;
    CHECK(ParallelBonds(s).install(p).bonds == lattice_pairs(3, 3, 3));  // 54
  }
  SECTION("target_bonds: the smallest gap that bonds that many, and the pairs within each gap") {
    // x neighbours touch, y neighbours are 5 um apart, z neighbours 20 um: 18 pairs of each.
    Particles p;
    for (int k = 0; k < 3; ++k)
      for (int j = 0; j < 3; ++j)
        for (int i = 0; i < 3; ++i)
          p.add(grain(Vec3(1e-3 + i * 2e-3, 1e-3 + j * (2e-3 + 5e-6), 1e-3 + k * (2e-3 + 2e-5)), 1e-3));
    s.target_bonds = 36;
    BondInstallReport r = ParallelBonds(s).install(p);
    CHECK(r.bonds == 36);
    CHECK_THAT(r.gap, WithinAbs(5e-6, 1e-12));
    CHECK_THAT(r.mean_radius, WithinRel(1e-3, 1e-12));
    // Gaps of 0, 0.25, 0.5, 1, 2, 5 and 10 % of the mean radius: 0, 2.5, 5, 10, 20, 50, 100 um.
    const std::vector<std::size_t> within{18, 18, 36, 36, 54, 54, 54};
    REQUIRE(r.pairs_within.size() == within.size());
    for (std::size_t k = 0; k < within.size(); ++k) CHECK(r.pairs_within[k].second == within[k]);
    s.target_bonds = 37;  // one more needs the z pairs' gap, which bonds all 18 of them
    r = ParallelBonds(s).install(p);
    CHECK(r.bonds == 54);
    CHECK_THAT(r.gap, WithinAbs(2e-5, 1e-12));
    s.target_bonds = 1000;  // more than the 27 grains have pairs within a grain's radius
    CHECK_THROWS_WITH(ParallelBonds(s).install(p), Catch::Matchers::Contains("bonds.target_bonds"));
  }
}

TEST_CASE("releasing a grain deletes its bonds as soften breaks, removing a grain drops its bonds silently", "[bonds]") {
  World w;
  for (int q = 0; q < 4; ++q) w.particles.add(grain(Vec3(2e-3 * q, 0, 0), 1e-3));
  BondSettings s = table_settings();
  ParallelBonds b(s);
  b.add_bond(w.particles, 0, 1);
  b.add_bond(w.particles, 1, 2);
  b.add_bond(w.particles, 2, 3);
  std::vector<events::Event> ev;
  b.release_particle(w, 1, ev);
  REQUIRE(ev.size() == 2);
  CHECK(ev[0].mode == "soften");
  CHECK(ev[0].kind == events::EventKind::bond_break);
  CHECK(ev[0].particle == 0);
  CHECK(ev[1].particle == 1);
  CHECK(ev[1].other == 2);
  REQUIRE(b.bonds().size() == 1);
  // Grain 2 leaves: 0 -> 0, 1 -> 1, 2 -> gone, 3 -> 2. Its bond vanishes without an event.
  ParallelBonds c(s);
  c.add_bond(w.particles, 0, 1);
  c.add_bond(w.particles, 2, 3);
  c.add_bond(w.particles, 1, 3);
  c.on_particles_changed(w, {0, 1, -1, 2});
  REQUIRE(c.bonds().size() == 2);
  CHECK(c.bonds().a[0] == 0);
  CHECK(c.bonds().b[0] == 1);
  CHECK(c.bonds().a[1] == 1);
  CHECK(c.bonds().b[1] == 2);
  std::vector<events::Event> none;
  c.take_events(none);
  CHECK(none.empty());
}

namespace {
std::string scratch(const std::string& name) {
  namespace fs = std::filesystem;
  fs::path dir = fs::path(DEM_TEST_SCRATCH);
  fs::create_directories(dir);
  fs::path p = dir / name;
  for (const char* s : {"", "-wal", "-shm"}) fs::remove(p.string() + s);
  return p.string();
}

const std::string kBondedScene = dem::test::kPaperMaterialAndWalls + R"(
[sample]
generator = "file"
file = "lattice.txt"
box_x_m = 0.008
box_y_m = 0.008
[bonds]
radius_ratio = 0.4
normal_stiffness_N_m3 = 5e12
shear_stiffness_N_m3 = 5e12
tensile_strength_Pa = 4e8
shear_strength_Pa = 4e8
unbonded_end_zone_m = 0.0025
[damping]
local = 0.7
[loading]
platen_velocity_m_s = 0.1
end_strain = 0.0002
[output]
macro_every_steps = 50
)";
}  // namespace

TEST_CASE("the [bonds] section is validated and switches the effect on", "[bonds][scene]") {
  const Scene sc = parse_scene(kBondedScene, "/tmp/x.toml");
  const BondSettings* bonds = sc.find<BondSettings>();
  REQUIRE(bonds);
  CHECK(bonds->radius_ratio == 0.4);
  CHECK(bonds->unbonded_end_zone == 0.0025);
  CHECK(bonds->install_gap == 0);
  CHECK(!bonds->compressive_strength);
  CHECK(sc.effect_names().find("bonds") != std::string::npos);
  auto error_of = [](const std::string& text) {
    try {
      parse_scene(text, "s.toml");
    } catch (const SceneError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  auto with = [](const std::string& from, const std::string& to) {
    std::string t = kBondedScene;
    t.replace(t.find(from), from.size(), to);
    return t;
  };
  CHECK_THAT(error_of(with("radius_ratio = 0.4", "radius_ratio = 1.5")),
             Catch::Matchers::Contains("bonds.radius_ratio"));
  CHECK_THAT(error_of(with("tensile_strength_Pa = 4e8", "tensile_strength_Pa = -4e8")),
             Catch::Matchers::Contains("bonds.tensile_strength_Pa"));
  CHECK_THAT(error_of(with("unbonded_end_zone_m = 0.0025", "unbonded_end_zone = 0.0025")),
             Catch::Matchers::Contains("bonds.unbonded_end_zone"));
  CHECK_THAT(error_of(with("shear_strength_Pa = 4e8\n", "")),
             Catch::Matchers::Contains("bonds.shear_strength_Pa"));
  CHECK_THAT(error_of(with("[damping]", "compressive_strength_Pa = 0\n[damping]")),
             Catch::Matchers::Contains("bonds.compressive_strength_Pa"));
}

TEST_CASE("a bonded run reports its bonds in check and in the log", "[bonds][run]") {
  const std::string dir = std::filesystem::path(scratch("x")).parent_path().string();
  {
    std::ofstream f(dir + "/lattice.txt");
    const Particles p = lattice(3, 3, 5, 2e-3 - 1e-8);  // slightly overlapping: touching
    f << "# H0 0.010\n# x y z r  (m)\n";
    f.precision(17);
    for (std::size_t q = 0; q < p.size(); ++q)
      f << p.x[q][0] << " " << p.x[q][1] << " " << p.x[q][2] << " " << p.radius[q] << "\n";
  }
  const Scene sc = parse_scene(kBondedScene, dir + "/scene.toml");
  PreparedRun run = prepare_run(sc);
  // Layers at z = 1, 3, 5, 7, 9 mm in a 10 mm box; 2.5 mm zones leave the middle three.
  std::map<std::string, std::string> facts(run.facts.begin(), run.facts.end());
  CHECK(facts["bonds_installed"] == std::to_string(lattice_pairs(3, 3, 3)));
  CHECK(facts["bonded_zone_grains"] == "27");
  std::ostringstream check;
  describe_run(run, check);
  CHECK_THAT(check.str(), Catch::Matchers::Contains("bonds_installed = 54"));
  const std::string log = scratch("bonded.db");
  RunOptions opt;
  opt.out = log;
  const RunOutcome out = execute_run(run, opt);
  INFO(out.status);
  REQUIRE(out.ok());
  events::LogReader r(log);
  CHECK(r.run_value("bonds_installed") == "54");
  CHECK(r.run_value("effects")->find("bonds") != std::string::npos);
  const auto macro = r.macro();
  REQUIRE(!macro.empty());
  CHECK(macro.front().bonds == 54);
  const auto snaps = r.snapshots();
  REQUIRE(!snaps.empty());
  CHECK(r.snapshot_bonds(snaps.front().step).size() == 54);
}

TEST_CASE("a bonded sample gives bit-identical results and break events on 1 and 2 threads", "[bonds]") {
  // 4913 grains, 14,000 bonds: above kParallelMinItems (core/parallel.h), so the bond sweep, the
  // per-grain gather and the contact loops all run on both threads; shaken so that some bonds
  // break.
  auto run = [](int threads) {
    omp_set_num_threads(threads);
    World w;
    w.particles = lattice(17, 17, 17, 2e-3 - 1e-8);
    Random rng(7);
    for (auto& v : w.particles.v) v = Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)) * 0.3;
    BondSettings s = table_settings();
    s.radius_ratio = 0.4;
    s.tensile_strength = s.shear_strength = 4e5;
    auto bonds = std::make_unique<ParallelBonds>(s);
    bonds->install(w.particles);
    REQUIRE(static_cast<std::ptrdiff_t>(w.particles.size()) > kParallelMinItems);
    REQUIRE(static_cast<std::ptrdiff_t>(bonds->bonds().size()) > kParallelMinItems);
    SolverSettings ss;
    ss.skin = 5e-5;
    ss.local_damping = 0.7;
    Simulation sim(std::move(w), ss);
    sim.add_effect(std::move(bonds));
    sim.initialise();
    std::vector<events::Event> ev;
    for (int n = 0; n < 150; ++n) {
      sim.step();
      for (auto& e : sim.take_events()) ev.push_back(e);
    }
    return std::make_pair(sim.world().particles.x, ev);
  };
  const auto one = run(1), two = run(2);
  omp_set_num_threads(1);
  INFO("breaks: " << one.second.size());
  REQUIRE(one.second.size() > 10);
  REQUIRE(one.second.size() < 14000);
  REQUIRE(one.second.size() == two.second.size());
  for (std::size_t k = 0; k < one.second.size(); ++k) {
    CHECK(one.second[k].particle == two.second[k].particle);
    CHECK(one.second[k].other == two.second[k].other);
    CHECK(one.second[k].value == two.second[k].value);
  }
  bool same = true;
  for (std::size_t q = 0; q < one.first.size(); ++q) same = same && one.first[q] == two.first[q];
  CHECK(same);
}

