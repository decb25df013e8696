// Hard cases stay numerically stable (issue #7): each runs a small scene for a few thousand
// steps and asserts bounds at every step: positions and velocities finite, every particle inside
// the box, kinetic energy bounded by what the start, the walls and the springs could give it.
// The last cases pin what happens when the input or the time step is wrong: refused, or stopped
// with "stopped: unstable" and a clear message.
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>

#include "effects/bonds/bond_settings.h"
#include "effects/crushing/crushing.h"
#include "effects/crushing/crushing_settings.h"
#include "measure/measurements.h"
#include "run/runner.h"
#include "run/state_checks.h"
#include "sim_fixtures.h"
#include "walls/walls.h"

using namespace dem;

namespace {

// A grown sample of `n` grains, radius 1-2 mm, paper material, platen at v, damping alpha.
Scene small_scene(int n, double v_platen, double alpha, double end_strain = 0.02) {
  Scene s;
  s.path = "(test_stability)";
  s.seed = 5;
  s.sample.count = n;
  s.sample.radius_min = 1e-3;
  s.sample.radius_max = 2e-3;
  s.sample.porosity = 0.40;
  s.sample.box_x = s.sample.box_y = 0.06 * std::cbrt(n / 8943.0);
  s.material = {2650.0, 4e6, 4e6, 0.5, ""};
  s.walls = {4e6, 4e6, 0.0};
  if (alpha > 0) s.local_damping = alpha;
  s.loading = LoadingSettings{v_platen, end_strain};
  s.output.macro_every_steps = 100;
  return s;
}

// The scene run by the runner into a log in the test's scratch folder.
RunOutcome run_logged(const Scene& s, const std::string& log) {
  PreparedRun run = prepare_run(s);
  const std::string dir = DEM_TEST_SCRATCH;
  std::filesystem::create_directories(dir);
  RunOptions opt;
  opt.out = dir + "/" + log;
  opt.overwrite = true;
  return execute_run(run, opt);
}

struct Watch {
  double ke_max = 0;
  double worst_outside = 0;  // [m] farthest a centre got outside its walls
  bool finite = true;
};

// Steps `steps` times (or until the run's end time), checking the bounds after every step.
Watch step_and_watch(PreparedRun& run, long steps) {
  Simulation& sim = *run.sim;
  World& w = sim.world();
  Watch out;
  for (long k = 0; k < steps; ++k) {
    sim.step();
    (void)sim.take_events();
    const Particles& p = w.particles;
    for (std::size_t q = 0; q < p.size(); ++q) {
      out.finite = out.finite && std::isfinite(p.x[q].squaredNorm() + p.v[q].squaredNorm() + p.w[q].squaredNorm());
      for (const Wall& wall : w.walls) out.worst_outside = std::max(out.worst_outside, -wall.distance(p.x[q]));
    }
    out.ke_max = std::max(out.ke_max, kinetic_energy(p));
  }
  return out;
}

// The bound the kinetic energy must stay below: all the energy the run was given (kinetic and
// springs at the start plus the walls' work so far), with a factor 2 for the bonds' and
// crushing's stored energy released.
double energy_given(const World& w, const EnergyBudget& e0) {
  return 2 * (e0.kinetic + e0.strain + std::abs(energy_budget(w).boundary)) + 1e-9;
}

}  // namespace

TEST_CASE("no damping at all for 1e5 steps: energy balance holds to 1 %", "[stability]") {
  // 40 grains at rest between fixed walls, loaded by their initial overlaps, undamped: the
  // energy budget (kinetic + springs + friction) must stay at its start value.
  Scene s = small_scene(40, 0.0, 0.0);
  s.loading.reset();
  s.duration = 1.0;
  s.sample.porosity = 0.38;     // grown dense and left unseated: the grains start loaded
  s.sample.seating_stress = 1e9;
  PreparedRun run = prepare_run(s);
  const EnergyBudget e0 = energy_budget(run.sim->world());
  REQUIRE(e0.strain > 0);
  const Watch wt = step_and_watch(run, 100000);
  const EnergyBudget e1 = energy_budget(run.sim->world());
  CHECK(wt.finite);
  CHECK(wt.worst_outside < 1e-3);
  CHECK(wt.ke_max <= e0.kinetic + e0.strain);
  CHECK(std::abs(e1.balance() - e0.balance()) <= 0.01 * (e0.kinetic + e0.strain));
}

TEST_CASE("the platen at 10x the paper's speed (1 m/s) stays bounded", "[stability]") {
  PreparedRun run = prepare_run(small_scene(150, 1.0, 0.7));
  const EnergyBudget e0 = energy_budget(run.sim->world());
  const Watch wt = step_and_watch(run, 6000);
  CHECK(wt.finite);
  CHECK(wt.worst_outside < 0.5e-3);  // no grain passes through a wall (half its smallest radius)
  CHECK(wt.ke_max <= energy_given(run.sim->world(), e0));
  CHECK(axial_strain(run.sim->world(), run.box) > 0.01);
}

TEST_CASE("bond stiffness 100x the contact stiffness: the time step follows and the run is bounded",
          "[stability]") {
  Scene s = small_scene(150, 0.1, 0.7);
  BondSettings b;
  b.radius_ratio = 0.4;
  // kappa A = 100 x the ball-ball contact stiffness (2e6 N/m) for a 1 mm grain: A = pi (0.4 mm)^2.
  b.normal_stiffness = b.shear_stiffness = 100 * 2e6 / (3.14159265 * 0.4e-3 * 0.4e-3);
  b.tensile_strength = b.shear_strength = 400e6;
  b.install_gap = 1e-5;
  s.effects.push_back(std::make_shared<BondSettings>(b));
  PreparedRun run = prepare_run(s);
  const double dt = run.sim->world().dt;
  INFO("dt " << dt);
  CHECK(dt < 1e-7);  // the bonds entered the estimate (contacts alone: about 1e-6 s)
  const EnergyBudget e0 = energy_budget(run.sim->world());
  const Watch wt = step_and_watch(run, 4000);
  CHECK(wt.finite);
  CHECK(wt.worst_outside < 0.5e-3);
  CHECK(wt.ke_max <= energy_given(run.sim->world(), e0));
}

TEST_CASE("a soften factor of 10 with many crushes stays bounded", "[stability]") {
  Scene s = small_scene(150, 0.5, 0.7, 0.05);
  CrushingSettings c;
  c.mode = CrushMode::soften;
  c.strength = 2e6;  // weak: most grains break within the run
  c.soften_factor = 10;
  c.comminution_radius = 0.25e-3;
  s.effects.push_back(std::make_shared<CrushingSettings>(c));
  PreparedRun run = prepare_run(s);
  const EnergyBudget e0 = energy_budget(run.sim->world());
  const Watch wt = step_and_watch(run, 6000);
  CHECK(wt.finite);
  CHECK(wt.worst_outside < 0.5e-3);
  CHECK(wt.ke_max <= energy_given(run.sim->world(), e0));
}

TEST_CASE("crushing down to the comminution limit (radius ratio 24) stays bounded", "[stability]") {
  // Weak grains in fragments mode, crushed by a fast platen: fragments of fragments, down to
  // R/3 of a grain just above the limit, 1/24 of the largest grain's radius.
  Scene s = small_scene(60, 1.0, 0.7, 0.3);
  CrushingSettings c;
  c.mode = CrushMode::fragments;
  c.strength = 1e6;
  c.comminution_radius = 2e-3 / 8;  // R/3 of a 0.25 mm particle: 2 mm / 24
  s.effects.push_back(std::make_shared<CrushingSettings>(c));
  PreparedRun run = prepare_run(s);
  const EnergyBudget e0 = energy_budget(run.sim->world());
  Simulation& sim = *run.sim;
  World& w = sim.world();
  double r_min = 1, ke_max = 0, outside = 0;
  bool finite = true;
  const double end_time = 0.3 * run.box.h0 / 1.0;
  long steps = 0;
  while (w.time < end_time && steps < 60000) {
    sim.step();
    (void)sim.take_events();
    ++steps;
    for (std::size_t q = 0; q < w.particles.size(); ++q) {
      finite = finite && std::isfinite(w.particles.x[q].squaredNorm() + w.particles.v[q].squaredNorm());
      r_min = std::min(r_min, w.particles.radius[q]);
      for (const Wall& wall : w.walls) outside = std::max(outside, -wall.distance(w.particles.x[q]));
    }
    ke_max = std::max(ke_max, kinetic_energy(w.particles));
  }
  INFO("steps " << steps << ", particles " << w.particles.size() << ", smallest radius " << r_min);
  CHECK(finite);
  CHECK(outside < 0.1e-3);
  CHECK(ke_max <= energy_given(w, e0));
  CHECK(r_min < 2e-3 / 12);  // fragments reached at least half the way to the 1/24 limit
}

TEST_CASE("fragments under mass scaling: the step is held at its start and the run stays bounded",
          "[stability][mass-scaling]") {
  // The comminution case above with [timestep] mass_scaling: fragments of fragments appear,
  // and none of them may shrink the step; the energy bound is the same.
  Scene s = small_scene(60, 1.0, 0.7, 0.3);
  CrushingSettings c;
  c.mode = CrushMode::fragments;
  c.strength = 1e6;
  c.comminution_radius = 2e-3 / 8;
  s.effects.push_back(std::make_shared<CrushingSettings>(c));
  s.timestep.mass_scaling = true;
  PreparedRun run = prepare_run(s);
  const EnergyBudget e0 = energy_budget(run.sim->world());
  Simulation& sim = *run.sim;
  World& w = sim.world();
  const double dt0 = w.dt;
  const double end_time = 0.3 * run.box.h0 / 1.0;
  double dt_min = dt0, r_min = 1;
  long steps = 0;
  Watch watch;
  while (w.time < end_time && steps < 60000) {
    const Watch one = step_and_watch(run, 1);
    watch.finite = watch.finite && one.finite;
    watch.worst_outside = std::max(watch.worst_outside, one.worst_outside);
    watch.ke_max = std::max(watch.ke_max, one.ke_max);
    dt_min = std::min(dt_min, w.dt);
    for (double r : w.particles.radius) r_min = std::min(r_min, r);
    ++steps;
  }
  INFO("steps " << steps << ", particles " << w.particles.size() << ", smallest radius " << r_min);
  CHECK(w.time >= end_time);                // it got there: the step never collapsed
  CHECK(dt_min >= dt0 * (1 - 1e-9));
  CHECK(r_min < 2e-3 / 12);                 // fragments of fragments, 1/27 of the mass and less
  CHECK(added_inertial_mass(w.particles) > 0);
  CHECK(watch.finite);
  CHECK(watch.worst_outside < 0.1e-3);
  CHECK(watch.ke_max <= energy_given(w, e0));
}

TEST_CASE("an input packing with large overlaps is refused with a clear message", "[stability]") {
  const std::string dir = DEM_TEST_SCRATCH;
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/overlapping.txt";
  {
    std::ofstream f(path);
    f << "# H0 0.02\n0.005 0.005 0.005 0.002\n0.0075 0.005 0.005 0.002\n0.015 0.015 0.015 0.002\n";
  }
  Scene s = small_scene(3, 0.1, 0.7);
  s.path = "overlap.toml";
  s.sample.generator = "file";
  s.sample.file = path;
  s.sample.box_x = s.sample.box_y = 0.02;
  try {
    prepare_run(s);
    FAIL("a packing with a 1.5 mm overlap of 2 mm grains was accepted");
  } catch (const SceneError& e) {
    const std::string m = e.what();
    INFO(m);
    CHECK(m.find("overlap.toml") != std::string::npos);
    CHECK(m.find("overlap by") != std::string::npos);
    CHECK(m.find("relax the packing") != std::string::npos);
  }
}

TEST_CASE("a time step forced above the stable one stops the run with stopped: unstable, whatever the "
          "macro interval", "[stability]") {
  // A time step above the stable one (safety factor 3 of the estimate; the estimate keeps a
  // margin): the run must stop with 'stopped: unstable' and say why, not run on with a blown-up
  // state. The growing oscillation never moves a particle half its radius in one step (left
  // alone, the sample ends as a fast gas), so the energy balance stops it, and it is read at
  // least every 100 steps, also when macro rows come only every 1e5 steps.
  for (const int every : {100, 100000}) {
    Scene s = small_scene(60, 0.1, 0.0);
    s.timestep.safety_factor = 3.0;
    s.output.macro_every_steps = every;
    const RunOutcome out = run_logged(s, "unstable-" + std::to_string(every) + ".db");
    INFO("macro every " << every << " steps: " << out.status);
    CHECK(out.status.rfind("stopped: unstable: the energy balance gained", 0) == 0);
    CHECK(out.status.find("by step 100,") != std::string::npos);
    CHECK(out.status.find("time step") != std::string::npos);
  }
}

TEST_CASE("a blow-up is stopped by the energy balance before the per-step guard sees it", "[stability]") {
  // A too-large step (10 x the estimate, which a 1 cm skin lowers: it counts every spring that
  // may act before the next rebuild) with local damping. The integrator makes energy that
  // damping and friction spend at once; the books (held + dissipated - supplied), read at every
  // macro row (here every 10 steps), show it before any particle moves half the smallest radius
  // in one step (the per-step guard; that came at step 48 with the books read every 100 steps).
  Scene s = small_scene(60, 0.1, 0.7);
  s.timestep.safety_factor = 10.0;
  s.skin = 1e-2;
  s.output.macro_every_steps = 10;
  const RunOutcome out = run_logged(s, "unstable-energy.db");
  INFO(out.status);
  CHECK(out.status.rfind("stopped: unstable: the energy balance gained", 0) == 0);
  CHECK(out.status.find("time step") != std::string::npos);
}

TEST_CASE("the overlap check: half the smaller radius for grains a crush law caps; a crushed or unbreakable body "
          "until it has no normal",
          "[stability]") {
  // A grain of 1 mm and a neighbour of 0.1 mm pressed into it, in a 10 mm box. Intact, the
  // neighbour may take 0.5 of its radius. Crushed, a fragment or a softened grain (neither breaks
  // again, so nothing caps its force), it may go deep into the grain, until its centre is within
  // 1 % of its radius of the grain's (an overlap of 11 radii less 0.01); against a wall until it
  // is wholly outside (2 radii). A softened big grain makes the pair crushed as well.
  const double big = 1e-3, small = 1e-4, mid = 0.005;
  // `crushing`: a crush law beside it, whose end zones or comminution limit may spare the grains.
  auto verdict = [&](double overlap_in_radii, ParticleStatus status, bool at_wall = false,
                     ParticleStatus big_status = ParticleStatus::intact,
                     std::optional<CrushingSettings> crushing = std::nullopt) -> std::string {
    World w;
    w.walls = BoxWalls::make(0.01, 0.01, 0.01, 4e6, 4e6, 0.0, 0.0);
    if (!at_wall) {
      ParticleSpec b = test::ball(Vec3(mid, mid, mid), big, Vec3::Zero(), 4e6);
      b.status = big_status;
      w.particles.add(b);
    }
    const Vec3 x = at_wall ? Vec3(mid, mid, small - overlap_in_radii * small)
                           : Vec3(mid + big + small - overlap_in_radii * small, mid, mid);
    ParticleSpec s = test::ball(x, small, Vec3::Zero(), 4e6);
    s.status = status;
    w.particles.add(s);
    auto sim = test::make_sim(std::move(w), 1e-4);
    if (crushing) sim->add_effect(std::make_unique<Crushing>(*crushing, 1, sim->world()));
    REQUIRE(sim->world().contacts.size() == (at_wall ? 0u : 1u));
    try {
      check_state(sim->world(), BoxGeometry{0.01, 0.01, 0.01}, std::nullopt, sim->effects());
      return "ok";
    } catch (const InstabilityError& e) {
      return e.what();
    }
  };
  CHECK(verdict(0.45, ParticleStatus::intact) == "ok");
  const std::string grain = verdict(0.6, ParticleStatus::intact);
  CHECK(grain.find("overlap by 0.6") != std::string::npos);
  CHECK(grain.find("more than 0.5") != std::string::npos);
  CHECK(verdict(0.6, ParticleStatus::intact, true).find("overlaps the bottom wall by 0.6") != std::string::npos);
  // An intact grain the crush law never breaks is uncapped too: one in a no-crush end zone (its
  // centre within 1 mm of the bottom platen), or one below the comminution limit. A crush law
  // that can break it keeps it to half its radius.
  CrushingSettings breaks;
  breaks.strength = 4e7;
  CrushingSettings end_zone = breaks;
  end_zone.no_crush_end_zone = 1e-3;
  CrushingSettings comminuted = breaks;
  comminuted.comminution_radius = 2 * small;
  CHECK(verdict(0.6, ParticleStatus::intact, true, ParticleStatus::intact, breaks).find("more than 0.5") !=
        std::string::npos);
  CHECK(verdict(1.9, ParticleStatus::intact, true, ParticleStatus::intact, end_zone) == "ok");
  CHECK(verdict(2.1, ParticleStatus::intact, true, ParticleStatus::intact, end_zone).find("more than 2") !=
        std::string::npos);
  CHECK(verdict(0.6, ParticleStatus::intact, false, ParticleStatus::intact, breaks).find("more than 0.5") !=
        std::string::npos);
  CHECK(verdict(3.0, ParticleStatus::intact, false, ParticleStatus::intact, comminuted) == "ok");
  CHECK(verdict(10.995, ParticleStatus::intact, false, ParticleStatus::intact, comminuted)
            .find("more than 10.99 (a crushed or unbreakable body") != std::string::npos);
  const ParticleStatus crushed = GENERATE(ParticleStatus::fragment, ParticleStatus::softened);
  INFO("crushed status " << int(crushed));
  CHECK(verdict(3.0, crushed) == "ok");
  CHECK(verdict(10.98, crushed) == "ok");
  const std::string deep = verdict(10.995, crushed);
  CHECK(deep.find("more than 10.99 (a crushed or unbreakable body, its centre has reached the other's)") !=
        std::string::npos);
  CHECK(verdict(3.0, ParticleStatus::intact, false, crushed) == "ok");
  CHECK(verdict(10.995, ParticleStatus::intact, false, crushed).find("more than 10.99") != std::string::npos);
  CHECK(verdict(1.9, crushed, true) == "ok");
  CHECK(verdict(2.1, crushed, true).find("more than 2") != std::string::npos);
}
