// Linear contact against closed forms: normal impacts (duration pi sqrt(m*/k), restitution 1),
// Coulomb sliding in an oblique impact (Chung & Ooi 2011 test 4), rolling after sliding.
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>

#include "sim_fixtures.h"

using namespace dem;
using namespace dem::test;
using Catch::Matchers::WithinRel;

namespace {

struct Impact {
  double duration = 0;     // [s] from first to last step with a touching contact
  double restitution = 0;  // separation speed / approach speed
};

// Steps until the contact has closed and reopened; velocity along `axis` of particle `q`.
Impact measure_impact(Simulation& sim, double v_in, bool wall) {
  World& w = sim.world();
  auto touching = [&] {
    return wall ? (!w.wall_contacts.fn.empty() && w.wall_contacts.fn[0] > 0)
                : (!w.contacts.fn.empty() && w.contacts.fn[0] > 0);
  };
  double t_start = -1, t_end = -1;
  for (int k = 0; k < 2'000'000 && t_end < 0; ++k) {
    const double t_before = w.time;
    sim.step();
    const bool on = touching();
    if (on && t_start < 0) t_start = t_before;
    if (!on && t_start >= 0) t_end = t_before;
  }
  REQUIRE(t_end > 0);
  const double v_out = wall ? w.particles.v[0][2] : (w.particles.v[1][2] - w.particles.v[0][2]);
  return {t_end - t_start, std::abs(v_out / v_in)};
}

}  // namespace

TEST_CASE("two equal spheres head-on rebound elastically after pi sqrt(m*/k)", "[contact]") {
  // docs/reference/VERIFICATION.md: glass R = 10 mm, rho 2800, kb = 1e8 N/m, v = 20 m/s (closing speed).
  const double r = 0.01, kb = 1e8, v = 10.0;
  World w;
  w.particles.add(ball({0, 0, 0}, r, {0, 0, v}, kb));
  w.particles.add(ball({0, 0, 2 * r + 1e-4}, r, {0, 0, -v}, kb));
  auto sim = make_sim(std::move(w), 2e-4, 0, 2e-8);
  const double m = sim->world().particles.mass[0];
  const double expected = std::numbers::pi * std::sqrt((m / 2) / (kb / 2));
  REQUIRE_THAT(expected, WithinRel(3.4023e-5, 1e-4));  // the worked example
  const Impact imp = measure_impact(*sim, 2 * v, false);
  CHECK_THAT(imp.duration, WithinRel(expected, 0.01));
  CHECK_THAT(imp.restitution, WithinRel(1.0, 0.01));
}

TEST_CASE("a sphere against a wall rebounds elastically after pi sqrt(m/k)", "[contact]") {
  const double r = 0.01, kb = 1e8, v = 20.0;
  World w;
  w.particles.add(ball({0, 0, r + 1e-4}, r, {0, 0, -v}, kb));
  w.walls.push_back(floor_wall(kb, kb));  // wall as stiff as the ball: k = kb/2 in series
  auto sim = make_sim(std::move(w), 2e-4, 0, 2e-8);
  const double m = sim->world().particles.mass[0];
  const Impact imp = measure_impact(*sim, v, true);
  CHECK_THAT(imp.duration, WithinRel(std::numbers::pi * std::sqrt(m / (kb / 2)), 0.01));
  CHECK_THAT(imp.restitution, WithinRel(1.0, 0.01));
}

TEST_CASE("oblique impact in the sliding regime changes tangential velocity and spin as Coulomb says",
          "[contact][friction]") {
  // Chung & Ooi test 4: R = 2.5 mm, |v| = 3.9 m/s, mu = 0.092; undamped, so e = 1 here.
  // Impulse theory: dv_t = mu (1+e) v_n, spin = 5 mu (1+e) v_n / (2R), for theta > 32.5 deg.
  const double r = 2.5e-3, speed = 3.9, mu = 0.092, e = 1.0;
  for (double theta_deg : {45.0, 60.0}) {
    const double th = theta_deg * std::numbers::pi / 180;
    const double vn = speed * std::cos(th), vt = speed * std::sin(th);
    World w;
    w.particles.add(ball({0, 0, r + 1e-5}, r, {vt, 0, -vn}, 1e6, mu, 2500));
    w.walls.push_back(floor_wall(1e30, 1e30, mu));
    auto sim = make_sim(std::move(w), 2e-5, 0, 2e-8);
    measure_impact(*sim, vn, true);
    const Particles& p = sim->world().particles;
    INFO("theta = " << theta_deg);
    CHECK_THAT(vt - p.v[0][0], WithinRel(mu * (1 + e) * vn, 0.02));
    // Friction on the underside pushes back along -x: the spin is about -y... its size:
    CHECK_THAT(std::abs(p.w[0][1]), WithinRel(5 * mu * (1 + e) * vn / (2 * r), 0.02));
    CHECK(p.w[0][1] > 0);  // moving +x over a floor, the ball starts rolling forward: +y spin
  }
}

TEST_CASE("a ball sliding on a rough floor ends rolling at 5/7 of its speed", "[contact][friction]") {
  // Under gravity, sliding friction mu m g slows the ball and spins it up until v = w R:
  // v_end = 5/7 v0, after t = 2 v0 / (7 mu g), having lost m v0^2 / 7 to friction.
  const double r = 1e-3, v0 = 0.2, mu = 0.3, g = 9.81, k = 1e6;
  World w;
  w.particles.add(ball({0, 0, r}, r, {v0, 0, 0}, k, mu, 2650));
  w.walls.push_back(floor_wall(k, k, mu));
  const Vec3 gravity(0, 0, -g);
  SolverSettings s;
  s.skin = 1e-4;
  s.dt_fixed = 1e-6;
  Simulation sim(std::move(w), s);
  struct Weight final : Effect {
    Vec3 g;
    std::string name() const override { return "gravity"; }
    void add_forces(World& w) override { w.particles.f[0] += w.particles.mass[0] * g; }
  };
  auto weight = std::make_unique<Weight>();
  weight->g = gravity;
  sim.add_effect(std::move(weight));
  sim.initialise();
  // Let the ball settle onto the floor vertically (its sliding starts at once).
  const Particles& p = sim.world().particles;
  const double m = p.mass[0];
  const double t_roll = 2 * v0 / (7 * mu * g);
  double t_rolling = -1;
  while (sim.world().time < 2 * t_roll) {
    sim.step();
    if (t_rolling < 0 && std::abs(p.v[0][0] - p.w[0][1] * r) < 1e-3 * v0) t_rolling = sim.world().time;
  }
  CHECK_THAT(p.v[0][0], WithinRel(5.0 / 7.0 * v0, 0.01));
  CHECK_THAT(t_rolling, WithinRel(t_roll, 0.03));
  CHECK_THAT(energy_budget(sim.world()).friction, WithinRel(m * v0 * v0 / 7, 0.02));
}
