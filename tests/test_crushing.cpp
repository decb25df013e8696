// Grain crushing (paper §3.2, docs/CRUSHING.md): the criterion F_max / D^2 >= sigma_crush, the
// strengths (uniform, Weibull), the comminution limit, the end zones, and the [crushing] scene
// section with its log end to end. The post-breakage modes: test_crushing_modes.cpp; dense
// samples under load: test_crushing_load.cpp. Expected numbers come from closed forms, never
// from the code's own output.
#include <omp.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <numbers>
#include <set>

#include "core/simulation.h"
#include "effects/crushing/crushing.h"
#include "effects/crushing/fragments.h"
#include "effects/crushing/strength.h"
#include "log_reader.h"
#include "measure/measurements.h"
#include "run/runner.h"
#include "sample/packing.h"
#include "scene/scene.h"
#include "scene_text.h"
#include "walls/walls.h"
#include "crushing_fixtures.h"

using namespace dem;
using namespace dem::crush_test;

namespace {
// These systems have 1 to a few hundred particles: OpenMP's fork/join would cost more than the
// physics (20x on a busy 2-core machine). Results do not depend on the thread count.
const bool kOneThread = (omp_set_num_threads(1), true);
}  // namespace

// ---------------------------------------------------------------------------------------------
// The criterion

TEST_CASE("the contact stage keeps each grain's largest normal force, of its pairs and its wall pairs", "[crushing]") {
  // Three grains of R = 1 mm at rest: A on the bottom platen overlapping it by dw, B on A
  // overlapping it by d1, C beside B overlapping it by d2. A linear contact carries k delta with
  // k the two springs in series (ball-ball 2e6 N/m, ball-wall 2e6 N/m), so the largest forces
  // are A: max(k dw, k d1), B: max(k d1, k d2), C: k d2. Crushing reads them (Eq. 1).
  const double r = 1e-3, k = in_series(kBall, kBall), kw = in_series(kBall, kWall);
  const double d1 = 5e-6, d2 = 1e-6;
  for (const double dw : {8e-6, 2e-6}) {  // the wall's the largest on A, then the pair's
    DYNAMIC_SECTION("wall overlap " << dw) {
      World w = box(0.01, 0.01, 0.01, 0.0);
      const Vec3 a(0.005, 0.005, r - dw), b = a + Vec3(0, 0, 2 * r - d1), c = b + Vec3(2 * r - d2, 0, 0);
      for (const Vec3& x : {a, b, c}) w.particles.add(grain(x, r));
      Rig rig = make_rig(std::move(w), crushing(CrushMode::remove, 1e12));  // never crushes
      rig.sim->step();
      const Particles& p = rig.sim->world().particles;
      const std::vector<double>& largest = rig.sim->world().contacts.largest_fn;
      REQUIRE(largest.size() == 3);
      CHECK(largest[slot_of(p, 0)] == Approx(std::max(kw * dw, k * d1)).epsilon(1e-9));
      CHECK(largest[slot_of(p, 1)] == Approx(k * d1).epsilon(1e-9));
      CHECK(largest[slot_of(p, 2)] == Approx(k * d2).epsilon(1e-9));
    }
  }
}

TEST_CASE("one grain between two platens crushes when F reaches sigma D^2, within one step", "[crushing]") {
  // R = 1 mm between platens 2R apart; the top one moves down at v. Quasi-statically both wall
  // contacts (each kb kw / (kb + kw) = 2e6 N/m) carry the same force F = k_eff v t with
  // k_eff = 1e6 N/m, so F = sigma D^2 is reached at t* = sigma D^2 / (k_eff v).
  const double r = 1e-3, d = 2 * r, v = 0.05;
  const double k_wall_contact = in_series(kBall, kWall), k_eff = 0.5 * k_wall_contact;
  for (const bool weibull : {false, true}) {
    DYNAMIC_SECTION((weibull ? "Weibull strength" : "uniform 40 MPa")) {
      World w = box(0.01, 0.01, 2 * r, v);
      w.particles.add(grain({0.005, 0.005, r}, r));
      CrushingSettings c = crushing(CrushMode::remove, 40e6);
      if (weibull) {
        c.weibull_modulus = 3;
        c.weibull_reference_diameter = 3e-3;
      }
      Rig rig = make_rig(std::move(w), c);
      const double sigma = rig.crush->strength(0);
      if (!weibull) REQUIRE(sigma == 40e6);
      const double f_crush = sigma * d * d;  // 160 N for 40 MPa
      Simulation& sim = *rig.sim;
      double f_prev = 0;
      std::vector<Event> ev;
      for (int n = 0; n < 200000 && ev.empty(); ++n) {
        sim.step();
        ev = sim.take_events();
        if (ev.empty()) {
          const double f = max_normal_force(sim.world())[0];
          REQUIRE(f < f_crush);  // never late: below sigma D^2 at every step without a crush
          f_prev = f;
        }
      }
      REQUIRE(ev.size() == 2);
      const Event& e = ev[0];
      CHECK(e.kind == EventKind::crush);
      CHECK(e.mode == "remove");
      CHECK(e.particle == 0);
      CHECK(e.force >= f_crush);
      // Within one step: the force at the crush step exceeds sigma D^2 by less than one step's
      // increase, k v dt, and the step before was below it.
      CHECK(f_prev < f_crush);
      CHECK(e.force - f_crush <= k_wall_contact * v * sim.world().dt);
      CHECK(e.value == Approx(e.force / (d * d)).epsilon(1e-12));
      CHECK(e.radius == r);
      CHECK(e.mass == Approx(sphere_mass(r)).epsilon(1e-12));
      CHECK(sim.world().time == Approx(f_crush / (k_eff * v)).epsilon(0.01));
      CHECK(ev[1].kind == EventKind::particle_remove);
      CHECK(ev[1].particle == 0);
      CHECK(sim.world().particles.size() == 0);
      CHECK(rig.crush->totals().dust_mass == Approx(sphere_mass(r)).epsilon(1e-12));
    }
  }
}

TEST_CASE("Weibull strengths follow the survival law exp(-(D/D0)^3 (s/sigma0)^m), reproducibly", "[crushing]") {
  const double sigma0 = 40e6, m = 3, d0 = 3e-3;
  const StrengthLaw law{sigma0, m, d0};
  constexpr int kN = 20000;
  for (const double d : {d0, 2 * d0, 0.5 * d0}) {
    Random rng(5);
    const double scale = sigma0 * std::pow(d / d0, -3.0 / m);  // 37 % survival stress at size d
    int below = 0;
    double mean = 0;
    for (int k = 0; k < kN; ++k) {
      const double s = law.draw(d, rng);
      below += s < scale;
      mean += s / kN;
    }
    const double p = 1 - std::exp(-1.0);  // P(strength < scale)
    CHECK(std::abs(below / double(kN) - p) < 4 * std::sqrt(p * (1 - p) / kN));
    // Mean scale * Gamma(1 + 1/m); the coefficient of variation of Weibull(3) is 0.363.
    CHECK(mean == Approx(scale * std::tgamma(1 + 1 / m)).epsilon(4 * 0.363 / std::sqrt(double(kN))));
  }
  // Per-grain strengths are drawn from the seed: the same seed gives the same sample's strengths.
  World w = box(0.02, 0.02, 0.02, 0);
  for (int k = 0; k < 20; ++k) w.particles.add(grain({0.002 + 0.0008 * k, 0.01, 0.01}, 0.3e-3 + 1e-5 * k));
  CrushingSettings c = crushing(CrushMode::remove, sigma0);
  c.weibull_modulus = m;
  c.weibull_reference_diameter = d0;
  const Crushing a(c, 3, w), b(c, 3, w), other(c, 4, w);
  int differ = 0;
  for (std::size_t q = 0; q < 20; ++q) {
    CHECK(a.strength(q) == b.strength(q));
    differ += a.strength(q) != other.strength(q);
  }
  CHECK(differ == 20);
}

TEST_CASE("no particle below the comminution limit is ever broken", "[crushing]") {
  // A confined grain of R = 0.3 mm (above the 0.25 mm limit) in a cube of its own size crushes
  // into fragments of 0.15 and 0.1 mm, all below the limit; the platen then squeezes them to
  // many times their own sigma D^2 and none breaks. A lone 0.2 mm grain never breaks either.
  const double r = 0.3e-3, sigma = 40e6;
  World w = box(2 * r, 2 * r, 2 * r, 0.5);
  w.particles.add(grain({r, r, r}, r));
  Rig rig = make_rig(std::move(w), crushing(CrushMode::fragments, sigma));
  Simulation& sim = *rig.sim;
  std::vector<Event> all;
  double worst_ratio = 0;  // largest sigma_ch / sigma over the fragments
  for (int n = 0; n < 400000 && worst_ratio < 5; ++n) {
    sim.step();
    for (const Event& e : sim.take_events()) all.push_back(e);
    if (all.empty() || n % 50) continue;
    const Particles& p = sim.world().particles;
    const std::vector<double> f = max_normal_force(sim.world());
    for (std::size_t q = 0; q < p.size(); ++q)
      worst_ratio = std::max(worst_ratio, f[q] / (4 * p.radius[q] * p.radius[q]) / sigma);
  }
  const auto crushes = of_kind(all, EventKind::crush);
  REQUIRE(crushes.size() == 1);
  CHECK(crushes[0].radius == r);
  CHECK(worst_ratio >= 5);  // fragments loaded far beyond their strength, unbroken
  CHECK(sim.world().particles.size() == kFragments);

  World w2 = box(0.4e-3, 0.4e-3, 0.4e-3, 0.5);
  w2.particles.add(grain({0.2e-3, 0.2e-3, 0.2e-3}, 0.2e-3));
  Rig rig2 = make_rig(std::move(w2), crushing(CrushMode::fragments, sigma));
  double ratio = 0;
  for (int n = 0; n < 200000 && ratio < 20; ++n) {
    rig2.sim->step();
    REQUIRE(rig2.sim->take_events().empty());
    ratio = max_normal_force(rig2.sim->world())[0] / (4 * 0.2e-3 * 0.2e-3) / sigma;
  }
  CHECK(ratio >= 20);
}

// ---------------------------------------------------------------------------------------------
// End zones

TEST_CASE("grains starting in the no-crush end zones never crush, however high the load", "[crushing]") {
  // A column of three grains between the platens, 1.5 mm end zones: the bottom grain (centre
  // 1 mm above the bottom platen) and the top one (1 mm below the top) are in them, the middle
  // one (3 mm from each) is not. All three carry the same force; soften keeps them loaded.
  // Strength 1 MPa (sigma D^2 = 4 N) and a load 100 times that.
  const double r = 1e-3, sigma = 1e6;
  World w = box(0.01, 0.01, 6 * r, 0.2);
  for (int k = 0; k < 3; ++k) w.particles.add(grain({0.005, 0.005, (1 + 2 * k) * r}, r));
  CrushingSettings c = crushing(CrushMode::soften, sigma);
  c.no_crush_end_zone = 1.5e-3;
  Rig rig = make_rig(std::move(w), c);
  CHECK(rig.crush->totals().end_zone_grains == 2);
  Simulation& sim = *rig.sim;
  std::vector<Event> all;
  double f_ends = 0;
  for (int n = 0; n < 400000 && f_ends < 100 * sigma * 4 * r * r; ++n) {
    sim.step();
    for (const Event& e : sim.take_events()) all.push_back(e);
    const std::vector<double> f = max_normal_force(sim.world());
    f_ends = std::min(f[0], f[2]);
  }
  CHECK(f_ends >= 400);
  const auto crushes = of_kind(all, EventKind::crush);
  REQUIRE(crushes.size() == 1);
  CHECK(crushes[0].particle == 1);

  // The paper's 9 mm zones cover the whole 6 mm column: nothing crushes at all.
  World w2 = box(0.01, 0.01, 6 * r, 0.2);
  for (int k = 0; k < 3; ++k) w2.particles.add(grain({0.005, 0.005, (1 + 2 * k) * r}, r));
  c.no_crush_end_zone = 9e-3;
  c.mode = CrushMode::remove;
  Rig rig2 = make_rig(std::move(w2), c);
  double f_min = 0;
  for (int n = 0; n < 400000 && f_min < 400; ++n) {
    rig2.sim->step();
    REQUIRE(rig2.sim->take_events().empty());
    const std::vector<double> f = max_normal_force(rig2.sim->world());
    f_min = std::min({f[0], f[1], f[2]});
  }
  CHECK(f_min >= 400);
}

// ---------------------------------------------------------------------------------------------
// The scene section and the log, end to end

namespace {

// Left at its growth pressure (seating_stress_Pa far above it): grains crush within the short run.
const std::string kSceneHead = dem::test::grown_sample(5, 200, 0.015, 0.40) + "seating_stress_Pa = 1e9\n" +
                               dem::test::kPaperMaterialAndWalls + R"(
[damping]
local = 0.7
[loading]
platen_velocity_m_s = 0.5
end_strain = 0.012
[output]
macro_every_steps = 500
snapshot_every_steps = 1500
)";

std::string scene_error(const std::string& crushing_section) {
  try {
    parse_scene(std::string(kSceneHead) + crushing_section, "test.toml");
  } catch (const SceneError& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST_CASE("the [crushing] section is validated, unknown keys are errors", "[crushing]") {
  const Scene sc = parse_scene(std::string(kSceneHead) + R"(
[crushing]
mode = "soften"
strength_Pa = 4e7
weibull_modulus = 3.0
weibull_reference_diameter_m = 3e-3
soften_factor = 2.0
soften_divides = "contact"
soften_bonds = "keep"
no_crush_end_zone_m = 0.009
)", "test.toml");
  const CrushingSettings* crushing = sc.find<CrushingSettings>();
  REQUIRE(crushing);
  CHECK(crushing->mode == CrushMode::soften);
  CHECK(crushing->strength == 4e7);
  CHECK(*crushing->weibull_modulus == 3.0);
  CHECK(crushing->weibull_reference_diameter == 3e-3);
  CHECK(crushing->soften_factor == 2.0);
  CHECK(crushing->soften_divides == SoftenDivides::contact);
  CHECK(crushing->soften_keeps_bonds);
  CHECK(crushing->soften_ball_divisor() == 3.0);
  CHECK(crushing->comminution_radius == 0);
  CHECK(crushing->no_crush_end_zone == 0.009);
  CHECK(sc.effect_names() == "contacts,damping,loading,crushing(soften)");
  CHECK(!parse_scene(kSceneHead, "test.toml").find<CrushingSettings>());  // absent: off

  using Catch::Matchers::Contains;
  CHECK_THAT(scene_error("[crushing]\nmode = \"remove\"\nstrength_Pa = 4e7\nstrenght = 1\n"),
             Contains("test.toml") && Contains("crushing.strenght") && Contains("unknown key"));
  CHECK_THAT(scene_error("[crushing]\nmode = \"dust\"\nstrength_Pa = 4e7\n"), Contains("crushing.mode"));
  CHECK_THAT(scene_error("[crushing]\nmode = \"remove\"\nstrength_Pa = -1\n"), Contains("crushing.strength_Pa"));
  CHECK_THAT(scene_error("[crushing]\nmode = \"remove\"\n"), Contains("crushing.strength_Pa"));
  CHECK_THAT(scene_error("[crushing]\nmode = \"soften\"\nstrength_Pa = 4e7\n"), Contains("crushing.soften_factor"));
  CHECK_THAT(scene_error("[crushing]\nmode = \"soften\"\nstrength_Pa = 4e7\nsoften_factor = 0.5\n"),
             Contains("crushing.soften_factor"));
  CHECK_THAT(scene_error("[crushing]\nmode = \"remove\"\nstrength_Pa = 4e7\nsoften_factor = 2\n"),
             Contains("crushing.soften_factor"));
  const std::string soften = "[crushing]\nmode = \"soften\"\nstrength_Pa = 4e7\nsoften_factor = 2\n";
  CHECK_THAT(scene_error(soften + "soften_divides = \"grain\"\n"), Contains("crushing.soften_divides"));
  CHECK_THAT(scene_error(soften + "soften_bonds = \"kept\"\n"), Contains("crushing.soften_bonds"));
  CHECK_THAT(scene_error("[crushing]\nmode = \"remove\"\nstrength_Pa = 4e7\nsoften_bonds = \"keep\"\n"),
             Contains("crushing.soften_bonds"));
  CHECK_THAT(scene_error("[crushing]\nmode = \"fragments\"\nstrength_Pa = 4e7\n"),
             Contains("crushing.comminution_radius_m"));
  CHECK_THAT(scene_error("[crushing]\nmode = \"remove\"\nstrength_Pa = 4e7\nweibull_modulus = 3\n"),
             Contains("crushing.weibull_reference_diameter_m"));
  CHECK_THAT(scene_error("[crushing]\nmode = \"remove\"\nstrength_Pa = 4e7\nweibull_reference_diameter_m = 3e-3\n"),
             Contains("crushing.weibull_reference_diameter_m"));
  CHECK_THAT(scene_error("[crushing]\nmode = \"remove\"\nstrength_Pa = 4e7\nno_crush_end_zone_m = -1\n"),
             Contains("crushing.no_crush_end_zone_m"));
}

TEST_CASE("a crushing run's log: its snapshots are rebuilt from the first one plus the events", "[crushing]") {
  // With the list built at every crush, and updated around the crushed grains instead.
  const bool local = GENERATE(false, true);
  const Scene sc = parse_scene(std::string(kSceneHead) + R"(
[crushing]
mode = "fragments"
strength_Pa = 4e7
weibull_modulus = 3.0
weibull_reference_diameter_m = 3e-3
comminution_radius_m = 0.25e-3
no_crush_end_zone_m = 0.003
)" + (local ? "[neighbour]\nlocal_updates = true\n" : ""), "test.toml");
  const std::filesystem::path dir(DEM_TEST_SCRATCH);
  std::filesystem::create_directories(dir);
  const std::string db = (dir / "crushing_run.db").string();
  PreparedRun run = prepare_run(sc);
  RunOptions opt;
  opt.out = db;
  opt.overwrite = true;
  const RunOutcome out = execute_run(run, opt);
  REQUIRE(out.ok());

  const events::LogReader log(db);
  CHECK(log.run_value("crushing_mode") == "fragments");
  CHECK(log.run_value("crushing_strength_law") == "weibull");
  CHECK(log.run_value("effects") == "contacts,damping,loading,crushing(fragments)");
  const std::vector<Event> ev = log.events();
  double removed = 0, inserted = 0;
  int crushes = 0;
  for (const Event& e : ev) {
    removed += e.kind == EventKind::particle_remove ? e.mass : 0;
    inserted += e.kind == EventKind::fragment_insert ? e.mass : 0;
    crushes += e.kind == EventKind::crush;
  }
  REQUIRE(crushes >= 3);
  CHECK(log.run_value("crushing_crushes") == std::to_string(crushes));
  // Every fragment lies inside its parent: with local updates every crush step is one.
  std::set<std::int64_t> crush_steps;
  for (const Event& e : ev)
    if (e.kind == EventKind::crush) crush_steps.insert(e.step);
  CHECK(log.run_value("neighbour_local_updates") == std::to_string(local ? crush_steps.size() : 0));
  // Dust: what left minus what came back, 19/36 of each crushed grain.
  CHECK(std::stod(*log.run_value("crushing_dust_mass_kg")) == Approx(removed - inserted).epsilon(1e-9));
  CHECK(removed - inserted == Approx(19.0 / 36.0 * removed).epsilon(1e-9));

  const auto snaps = log.snapshots();
  REQUIRE(snaps.size() >= 3);
  std::map<std::int64_t, std::pair<ParticleStatus, double>> live;
  for (const auto& p : log.snapshot_particles(snaps.front().step)) live[p.id] = {p.status, p.radius};
  std::size_t next = 0;
  for (const auto& s : snaps) {
    for (; next < ev.size() && ev[next].step <= s.step; ++next) {
      const Event& e = ev[next];
      if (e.kind == EventKind::particle_remove) REQUIRE(live.erase(e.particle) == 1);
      if (e.kind == EventKind::fragment_insert) live[e.particle] = {ParticleStatus::fragment, e.radius};
    }
    std::map<std::int64_t, std::pair<ParticleStatus, double>> solver;
    for (const auto& p : log.snapshot_particles(s.step)) solver[p.id] = {p.status, p.radius};
    INFO("snapshot at step " << s.step);
    CHECK(live == solver);
  }
}

