// Viscous normal damping by a coefficient of restitution (effects/viscous/): the damping ratio's
// closed form, head-on collisions of two balls and of a ball with a wall rebounding at e times
// their approach speed, the shorter stable step, and the scene section.
#include <omp.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>

#include "effects/viscous/normal_dashpot.h"
#include "effects/viscous/viscous_damping.h"
#include "integrate/time_step.h"
#include "scene/scene.h"
#include "scene_text.h"
#include "sim_fixtures.h"

using namespace dem;

namespace {
const bool kOneThread = (omp_set_num_threads(1), true);

constexpr double kR = 1e-3, kK = 1e6, kRho = 2650;
const double kMass = kRho * 4.0 / 3.0 * std::numbers::pi * kR * kR * kR;

// A simulation of `w` with the dashpot of restitution e, at a fixed step 1/400 of the
// collision's duration pi / omega_d (omega_d the damped frequency of k on the reduced mass).
std::unique_ptr<Simulation> with_dashpot(World w, double e, double k_contact, double m_eff) {
  const double beta = NormalDashpot::damping_ratio(e);
  const double t_contact = std::numbers::pi / (std::sqrt(k_contact / m_eff) * std::sqrt(1 - beta * beta));
  SolverSettings s;
  s.skin = 1e-4;
  s.dt_fixed = t_contact / 400;
  auto sim = std::make_unique<Simulation>(std::move(w), s);
  sim->add_effect(std::make_unique<ViscousDamping>(e));
  sim->initialise();
  return sim;
}

const std::string kSceneHead = dem::test::grown_sample(5, 20, 0.015, 0.40) + dem::test::kPaperMaterialAndWalls + R"(
[loading]
platen_velocity_m_s = 0.5
end_strain = 0.012
)";
}  // namespace

TEST_CASE("the damping ratio for restitution e is -ln e / sqrt(pi^2 + ln^2 e)", "[viscous]") {
  CHECK(NormalDashpot::damping_ratio(1.0) == 0.0);
  CHECK(NormalDashpot::damping_ratio(0.5) == Approx(std::log(2.0) / std::sqrt(9.8696044010893586 + std::log(2.0) * std::log(2.0))).epsilon(1e-14));
  CHECK(NormalDashpot::damping_ratio(0.5) == Approx(0.215454).epsilon(1e-5));
  CHECK(NormalDashpot::coefficient(0.25, 2.0, 8.0) == Approx(2.0).epsilon(1e-15));  // 2 beta sqrt(m k)
  CHECK(NormalDashpot::step_factor(0.0) == 1.0);
}

TEST_CASE("two equal balls colliding head-on part at e times their approach speed", "[viscous]") {
  for (double e : {0.9, 0.5, 0.2}) {
    World w;
    const double v0 = 0.1;
    w.particles.add(test::ball({0, 0, 0}, kR, {v0, 0, 0}, kK, 0, kRho));
    w.particles.add(test::ball({2 * kR + 1e-6, 0, 0}, kR, {-v0, 0, 0}, kK, 0, kRho));
    auto sim = with_dashpot(std::move(w), e, kK / 2, kMass / 2);
    const Particles& p = sim->world().particles;
    bool touched = false;
    for (int n = 0; n < 20000; ++n) {
      sim->step();
      const bool touching = (p.x[1] - p.x[0]).norm() < 2 * kR;
      touched |= touching;
      if (touched && !touching) break;
    }
    REQUIRE(touched);
    INFO("e = " << e);
    CHECK((p.v[1][0] - p.v[0][0]) / (2 * v0) == Approx(e).epsilon(5e-3));
    CHECK(p.v[0][0] + p.v[1][0] == Approx(0).margin(1e-12));  // momentum
  }
}

TEST_CASE("a ball hitting a wall rebounds at e times its speed, and the wall feels the dashpot", "[viscous]") {
  const double e = 0.5, v0 = 0.2;
  World w;
  w.walls.push_back(test::floor_wall(kK, kK, 0));
  w.particles.add(test::ball({0, 0, kR + 1e-6}, kR, {0, 0, -v0}, kK, 0, kRho));
  auto sim = with_dashpot(std::move(w), e, in_series(kK, kK), kMass);
  const World& wd = sim->world();
  bool touched = false;
  double impulse = 0;  // on the wall [N s]
  for (int n = 0; n < 20000; ++n) {
    sim->step();
    impulse += wd.wall_force[0][2] * wd.dt;
    const bool touching = wd.particles.x[0][2] < kR;
    touched |= touching;
    if (touched && !touching) break;
  }
  REQUIRE(touched);
  CHECK(wd.particles.v[0][2] / v0 == Approx(e).epsilon(5e-3));
  // What the ball lost in momentum the wall took: m v0 (1 + e), spring and dashpot together.
  CHECK(-impulse == Approx(kMass * (wd.particles.v[0][2] + v0)).epsilon(1e-9));
}

TEST_CASE("the dashpot counts as a spring stiffer by 1 / (sqrt(1 + beta^2) - beta)^2 in the step", "[viscous]") {
  // A ball on a rigid floor: translational stiffness k, rotational k R^2 (I = 2/5 m R^2), so
  // dt = sqrt(2) / sqrt(k/m + 2.5 k/m); the dashpot makes the first term k / (s^2 m).
  World w;
  w.walls.push_back(test::floor_wall());
  w.particles.add(test::ball({0, 0, kR - 1e-7}, kR, {0, 0, 0}, kK, 0, kRho));
  SolverSettings s;
  s.skin = 1e-4;
  Simulation plain(w, s), damped(w, s);
  damped.add_effect(std::make_unique<ViscousDamping>(0.3));
  plain.initialise();
  damped.initialise();
  const double step = NormalDashpot::step_factor(NormalDashpot::damping_ratio(0.3));
  CHECK(damped.time_step_estimate().critical / plain.time_step_estimate().critical ==
        Approx(std::sqrt(3.5 / (1 / (step * step) + 2.5))).epsilon(1e-9));
}

TEST_CASE("the [viscous_damping] section is validated and switches the effect on", "[viscous]") {
  const Scene sc = parse_scene(kSceneHead + "[viscous_damping]\nrestitution = 0.6\n", "test.toml");
  const auto* vd = sc.find<ViscousDampingSettings>();
  REQUIRE(vd);
  CHECK(vd->restitution == 0.6);
  CHECK(sc.effect_names() == "contacts,loading,viscous_damping");
  CHECK_THROWS_WITH(parse_scene(kSceneHead + "[viscous_damping]\nrestitution = 0\n", "t.toml"),
                    Catch::Matchers::Contains("viscous_damping.restitution"));
  CHECK_THROWS_WITH(parse_scene(kSceneHead + "[viscous_damping]\nrestitution = 1.5\n", "t.toml"),
                    Catch::Matchers::Contains("viscous_damping.restitution"));
}
