// Mass scaling ([timestep] mass_scaling, integrate/time_step.h): the critical step is held at
// the initial state's, and a particle that would need a smaller one gets a larger inertial
// mass instead, momentum kept. Closed form: a ball a third the radius of the one that set
// the step (1/27 of its mass) is given the larger ball's mass, so it bounces off a rigid
// wall in pi sqrt(M/k), not pi sqrt(m/k), with its speed unchanged (e = 1, no damping).
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>

#include "sim_fixtures.h"

using namespace dem;
using namespace dem::test;

namespace {

constexpr double kK = 4e6;         // [N/m] both balls' stiffness; the wall is rigid
constexpr double kDensity = 2650;  // [kg/m^3]
constexpr double kBig = 1.5e-3, kSmall = 0.5e-3;  // [m] radii: mass ratio 27

std::unique_ptr<Simulation> big_ball_alone(bool mass_scaling, double safety) {
  World w;
  w.walls.push_back(floor_wall());
  w.particles.add(ball({0.02, 0.02, 0.01}, kBig, Vec3::Zero(), kK, 0, kDensity));
  SolverSettings s;
  s.skin = 1e-4;
  s.dt_safety = safety;
  s.mass_scaling = mass_scaling;
  auto sim = std::make_unique<Simulation>(std::move(w), s);
  sim->initialise();
  return sim;
}

// Appends the small ball 1e-7 m above the floor, falling at v0 (no gravity).
void add_small_ball(Simulation& sim, double v0) {
  sim.world().particles.add(ball({0.005, 0.005, kSmall + 1e-7}, kSmall, Vec3(0, 0, -v0), kK, 0, kDensity));
  sim.particles_changed({});
}

}  // namespace

TEST_CASE("mass scaling holds the step and gives a light newcomer the inertia that step needs", "[mass-scaling]") {
  const double big_mass = kDensity * 4.0 / 3.0 * std::numbers::pi * kBig * kBig * kBig;
  const double small_mass = big_mass / 27;
  auto sim = big_ball_alone(true, 0.05);
  // Free balls: dt_p = sqrt(2) / sqrt(k/m + k R^2/I) = sqrt(2/3.5) sqrt(m/k).
  const double floor = std::sqrt(2.0 / 3.5) * std::sqrt(big_mass / kK);
  REQUIRE(sim->time_step_estimate().critical == Approx(floor).epsilon(1e-12));
  const double dt0 = sim->world().dt;

  const double v0 = 0.1;
  add_small_ball(*sim, v0);
  const Particles& p = sim->world().particles;
  CHECK(sim->world().dt == Approx(dt0).epsilon(1e-9));     // held, not cut by sqrt(27)
  CHECK(1.0 / p.inv_mass[1] == Approx(big_mass).epsilon(1e-9));
  CHECK(p.inv_inertia[1] == Approx(1.0 / (0.4 * big_mass * kSmall * kSmall)).epsilon(1e-9));
  CHECK(p.mass[1] == Approx(small_mass).epsilon(1e-12));  // the true mass stays
  const double v_in = v0 / 27;                             // momentum kept
  CHECK(p.v[1][2] == Approx(-v_in).epsilon(1e-9));
  CHECK(added_inertial_mass(p) == Approx(big_mass - small_mass).epsilon(1e-9));
  CHECK(kinetic_energy(p) == Approx(0.5 * big_mass * v_in * v_in).epsilon(1e-9));
  // The kinetic energy the slowing took is booked: 1/2 m v0^2 (1 - 1/27).
  CHECK(sim->world().mass_scaling_loss == Approx(0.5 * small_mass * v0 * v0 * (1 - 1.0 / 27)).epsilon(1e-9));
  CHECK(energy_budget(sim->world()).balance() == Approx(0.5 * small_mass * v0 * v0).epsilon(1e-9));

  // The bounce: contact time of the scaled mass on the rigid wall, speed kept.
  long in_contact = 0;
  bool touched = false, left = false;
  for (long k = 0; k < 100000 && !left; ++k) {
    sim->step();
    const bool touching = p.x[1][2] < kSmall;
    if (touching) ++in_contact;
    touched = touched || touching;
    left = touched && !touching;
  }
  REQUIRE(left);
  const double contact_time = in_contact * sim->world().dt;
  const double expected = std::numbers::pi * std::sqrt(big_mass / kK);
  INFO("steps in contact " << in_contact);
  CHECK(contact_time == Approx(expected).epsilon(0.01));
  CHECK(p.v[1][2] == Approx(v_in).epsilon(1e-3));
  CHECK(sim->world().dt == Approx(dt0).epsilon(1e-9));
}

TEST_CASE("without mass scaling the light newcomer cuts the step and keeps its own mass", "[mass-scaling]") {
  auto sim = big_ball_alone(false, 0.05);
  const double dt0 = sim->world().dt;
  add_small_ball(*sim, 0.1);
  const Particles& p = sim->world().particles;
  CHECK(sim->world().dt == Approx(dt0 / std::sqrt(27.0)).epsilon(1e-9));
  CHECK(1.0 / p.inv_mass[1] == Approx(p.mass[1]).epsilon(1e-12));
  CHECK(p.v[1][2] == Approx(-0.1).epsilon(1e-12));
  CHECK(added_inertial_mass(p) == Approx(0.0).margin(1e-18));
}
