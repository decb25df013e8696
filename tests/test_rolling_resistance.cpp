// Rolling resistance (effects/rolling/rolling_law.h, PFC's rrlinear): the law alone against its closed
// form at every step, a ball rolling on a floor decelerating at 5/7 mu_r g until it stops, the
// moment carried through a neighbour rebuild and a checkpoint, and the scene section.
#include <omp.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>

#include "effects/gravity/gravity.h"
#include "effects/rolling/rolling_law.h"
#include "effects/rolling/rolling_resistance.h"
#include "scene/scene.h"
#include "scene_text.h"
#include "sim_fixtures.h"

using namespace dem;

namespace {
const bool kOneThread = (omp_set_num_threads(1), true);

// A parseable scene without effects: [rolling_resistance] is appended to it.
const std::string kSceneHead = dem::test::grown_sample(5, 20, 0.015, 0.40) + dem::test::kPaperMaterialAndWalls + R"(
[damping]
local = 0.7
[loading]
platen_velocity_m_s = 0.5
end_strain = 0.012
)";
}  // namespace

TEST_CASE("the rolling moment grows by k_r w dt a step, then holds at mu_r R* Fn dissipating its work",
          "[rolling]") {
  const Vec3 n(0, 0, 1), w_rel(0, 40.0, 0);  // i rolls about y against j at 40 rad/s
  const double ra = 1e-3, rb = 2e-3, ks = 4e6, fn = 3.0, mu_r = 0.2, dt = 1e-6;
  const double r_eff = ra * rb / (ra + rb);
  const double kr = ks * r_eff * r_eff, cap = mu_r * r_eff * fn;
  REQUIRE(RollingLaw::effective_radius(ra, rb) == Approx(r_eff).epsilon(1e-15));
  Vec3 m = Vec3::Zero();
  for (int step = 1; step <= 400; ++step) {
    const double work = RollingLaw::update(n, 0.0, w_rel, r_eff, ks, fn, mu_r, dt, m);
    const double elastic = kr * w_rel[1] * dt * step;  // the spring, had it no cap
    INFO("step " << step);
    CHECK(m[0] == 0);
    CHECK(m[2] == 0);
    CHECK(-m[1] == Approx(std::min(elastic, cap)).epsilon(1e-12));
    // Once at the cap, each step turns the moment's work over the step's rotation into heat.
    if (elastic - kr * w_rel[1] * dt > cap) CHECK(work == Approx(cap * w_rel[1] * dt).epsilon(1e-9));
    if (elastic <= cap) CHECK(work == 0);
  }
  CHECK(-m[1] == Approx(cap).epsilon(1e-12));  // 400 steps are past the cap (it takes ~42)
  // Spin about the normal (twisting) is not rolling: no moment from it.
  Vec3 m2 = Vec3::Zero();
  RollingLaw::update(n, 0.0, Vec3(0, 0, 500.0), r_eff, ks, fn, mu_r, dt, m2);
  CHECK(m2.norm() == 0);
  // Apart, the history goes.
  RollingLaw::update(n, 0.0, w_rel, r_eff, ks, 0.0, mu_r, dt, m);
  CHECK(m.norm() == 0);
}

TEST_CASE("a ball rolling on a floor decelerates at 5/7 mu_r g and stops at t = 7 v0 / (5 mu_r g)",
          "[rolling]") {
  // A rolling sphere (I = 2/5 m R^2) held by friction at the contact and resisted by a moment
  // M = mu_r R m g: m dv/dt = -f, I dw/dt = f R - M with v = w R give dv/dt = -5/7 M / (m R).
  const double r = 1e-3, k = 4e6, mu_r = 0.1, g = 9.81, v0 = 0.02;
  World w;
  w.walls.push_back(test::floor_wall(k, k, 0.5));  // mu = 0.5 > 5/7 mu_r: it rolls, never slides
  const double mass = 2650 * 4.0 / 3.0 * std::numbers::pi * r * r * r;
  const double overlap = mass * g / in_series(k, k);  // at rest on its normal spring
  ParticleSpec b = test::ball({0.0, 0.0, r - overlap}, r, {v0, 0, 0}, k, 0.5, 2650);
  b.spin = {0, v0 / r, 0};  // rolling without slip along +x
  w.particles.add(b);
  SolverSettings s;
  s.skin = 1e-4;
  auto sim = std::make_unique<Simulation>(std::move(w), s);
  sim->add_effect(std::make_unique<Gravity>(Vec3(0, 0, -g)));
  sim->add_effect(std::make_unique<RollingResistance>(mu_r));
  sim->initialise();
  World& wd = sim->world();
  const double a = 5.0 / 7.0 * mu_r * g, t_stop = v0 / a;
  while (wd.time < 0.95 * t_stop) {
    sim->step();
    INFO("t = " << wd.time);
    // Within 0.5 % of v0 at every step (the moment takes a few steps to reach its cap, and the
    // shear spring a few to carry the friction).
    CHECK(wd.particles.v[0][0] == Approx(v0 - a * wd.time).margin(5e-3 * v0));
    CHECK(wd.particles.w[0][1] * r == Approx(wd.particles.v[0][0]).margin(5e-3 * v0));  // rolling
  }
  while (wd.time < 1.2 * t_stop) sim->step();
  CHECK(std::abs(wd.particles.v[0][0]) < 0.02 * v0);  // stopped (rocking on the moment spring)
  // Distance rolled: v0^2 / (2 a).
  CHECK(wd.particles.x[0][0] == Approx(v0 * v0 / (2 * a)).epsilon(0.01));
}

TEST_CASE("the rolling moment survives a neighbour rebuild and a checkpoint", "[rolling]") {
  World w;
  w.walls.push_back(test::floor_wall(4e6, 4e6, 0.5));
  const double r = 1e-3, weight = 2650 * 4.0 / 3.0 * std::numbers::pi * r * r * r * 9.81;
  const double k = in_series(4e6, 4e6);  // ball-ball and ball-wall alike
  // A ball rolling on the floor under a second one resting on it, each at its static overlap.
  const double z0 = r - 2 * weight / k, z1 = z0 + 2 * r - weight / k;
  ParticleSpec b = test::ball({0.0, 0.0, z0}, r, {0.01, 0, 0}, 4e6, 0.5, 2650);
  b.spin = {0, 10.0, 0};
  w.particles.add(b);
  w.particles.add(test::ball({0.0, 0.0, z1}, r, {0, 0, 0}, 4e6, 0.5, 2650));
  SolverSettings s;
  s.skin = 1e-4;
  auto make = [&](World world) {
    auto sim = std::make_unique<Simulation>(std::move(world), s);
    sim->add_effect(std::make_unique<Gravity>(Vec3(0, 0, -9.81)));
    sim->add_effect(std::make_unique<RollingResistance>(0.3));
    return sim;
  };
  auto sim = make(w);
  sim->initialise();
  for (int k = 0; k < 50; ++k) sim->step();
  const World& wd = sim->world();
  REQUIRE(wd.contacts.size() == 1);
  REQUIRE(wd.contacts.slots_per_pair == 1);
  const Vec3 pair_moment = wd.contacts.slots[0], wall_moment = wd.wall_contacts.slots[0];
  REQUIRE(pair_moment.norm() > 0);
  REQUIRE(wall_moment.norm() > 0);
  sim->particles_changed({});  // a rebuild, as a change of the particle set makes
  CHECK(wd.contacts.slots[0] == pair_moment);
  CHECK(wd.wall_contacts.slots[0] == wall_moment);

  const std::string state = sim->save_state();
  auto restored = make(Simulation::read_state_world(state).second);
  restored->load_state(state);
  for (int k = 0; k < 200; ++k) sim->step(), restored->step();
  CHECK(restored->world().particles.x == sim->world().particles.x);  // bit for bit
  CHECK(restored->world().particles.w == sim->world().particles.w);
}

TEST_CASE("the [rolling_resistance] section is validated and switches the effect on", "[rolling]") {
  const Scene sc = parse_scene(std::string(kSceneHead) + "[rolling_resistance]\ncoefficient = 0.15\n", "test.toml");
  const RollingSettings* rr = sc.find<RollingSettings>();
  REQUIRE(rr);
  CHECK(rr->coefficient == 0.15);
  CHECK(sc.effect_names() == "contacts,damping,loading,rolling_resistance");
  CHECK_THROWS_WITH(parse_scene(std::string(kSceneHead) + "[rolling_resistance]\ncoefficent = 0.15\n", "t.toml"),
                    Catch::Matchers::Contains("rolling_resistance.coefficent"));
  CHECK_THROWS_WITH(parse_scene(std::string(kSceneHead) + "[rolling_resistance]\ncoefficient = -1\n", "t.toml"),
                    Catch::Matchers::Contains("rolling_resistance.coefficient"));
}
