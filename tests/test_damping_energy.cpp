// Local damping and the energy budget against closed forms; a time step beyond the stable
// limit is detected, never silent.
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>

#include "sample/packing.h"
#include "sim_fixtures.h"

using namespace dem;
using namespace dem::test;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

TEST_CASE("local damping: a ball rebounds from a wall with e = sqrt((1-a)/(1+a))", "[damping]") {
  // Loading at k(1+a), unloading at k(1-a) (docs/reference/VERIFICATION.md): e = 0.9045, 0.5774, 0.4201.
  for (double alpha : {0.1, 0.5, 0.7}) {
    const double r = 1e-3, k = 1e6, v = 0.5;
    World w;
    w.particles.add(ball({0, 0, r + 1e-6}, r, {0, 0, -v}, k, 0, 2650));
    w.walls.push_back(floor_wall());
    auto sim = make_sim(std::move(w), 1e-4, alpha, 1e-8);
    const double m = sim->world().particles.mass[0];
    bool touched = false;
    double t_in = 0, t_out = 0;
    for (int s = 0; s < 1'000'000; ++s) {
      const double t = sim->world().time;
      sim->step();
      const bool on = sim->world().wall_contacts.fn[0] > 0;
      if (on && !touched) touched = true, t_in = t;
      if (!on && touched) {
        t_out = t;
        break;
      }
    }
    INFO("alpha = " << alpha);
    const double e = sim->world().particles.v[0][2] / v;
    CHECK_THAT(e, WithinRel(std::sqrt((1 - alpha) / (1 + alpha)), 0.01));
    const double tc = 0.5 * std::numbers::pi * (std::sqrt(m / (k * (1 + alpha))) + std::sqrt(m / (k * (1 - alpha))));
    CHECK_THAT(t_out - t_in, WithinRel(tc, 0.01));
  }
}

namespace {

// A gas of polydisperse grains in a closed box with random velocities, touching at times.
World grain_gas(int n, double friction, std::uint64_t seed) {
  World w;
  const double L = 0.02;
  w.walls = BoxWalls::make(L, L, L, 1e6, 1e6, friction, 0.0);
  Random rng(seed);
  while (static_cast<int>(w.particles.size()) < n) {
    const double r = rng.uniform(0.5e-3, 1.0e-3);
    const Vec3 x(rng.uniform(r, L - r), rng.uniform(r, L - r), rng.uniform(r, L - r));
    bool free = true;
    for (std::size_t q = 0; q < w.particles.size() && free; ++q)
      free = (w.particles.x[q] - x).norm() > w.particles.radius[q] + r;
    if (!free) continue;
    const Vec3 v(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    w.particles.add(ball(x, r, 0.3 * v, 1e6, friction, 2650));
  }
  return w;
}

}  // namespace

TEST_CASE("an undamped frictionless packing between fixed walls conserves energy", "[energy]") {
  auto sim = make_sim(grain_gas(150, 0.0, 7), 5e-5, 0, std::nullopt, 0.15);
  const double e0 = energy_budget(sim->world()).balance();
  double worst = 0;
  int collisions_seen = 0;
  for (int s = 1; s <= 100'000; ++s) {
    sim->step();
    if (s % 100 == 0) {
      const EnergyBudget e = energy_budget(sim->world());
      worst = std::max(worst, std::abs(e.balance() - e0) / e0);
      collisions_seen += e.strain > 0;
    }
  }
  CHECK(collisions_seen > 50);  // the test means something only if grains did collide
  CHECK(worst < 1e-3);
}

TEST_CASE("with friction, kinetic + spring energy + frictional work stay constant", "[energy][friction]") {
  auto sim = make_sim(grain_gas(150, 0.5, 11), 5e-5, 0, std::nullopt, 0.15);
  const double e0 = energy_budget(sim->world()).balance();
  double worst = 0;
  for (int s = 1; s <= 100'000; ++s) {
    sim->step();
    if (s % 500 == 0) worst = std::max(worst, std::abs(energy_budget(sim->world()).balance() - e0) / e0);
  }
  const EnergyBudget e = energy_budget(sim->world());
  CHECK(e.friction > 0.05 * e0);  // friction did real work
  CHECK(worst < 1e-3);
}

TEST_CASE("local damping's dissipation closes the energy budget", "[energy][damping]") {
  auto sim = make_sim(grain_gas(150, 0.3, 5), 5e-5, 0.3, std::nullopt, 0.15);
  const double e0 = energy_budget(sim->world()).balance();
  for (int s = 0; s < 50'000; ++s) sim->step();
  const EnergyBudget e = energy_budget(sim->world());
  CHECK(e.damping > 0.01 * e0);
  CHECK_THAT(e.balance(), WithinRel(e0, 2e-3));
}

namespace {
// A ball squeezed between a floor and a ceiling: one mass on a spring of 2 k (frictionless).
std::unique_ptr<Simulation> squeezed_ball(double dt_over_limit, double& limit) {
  const double r = 1e-3, k = 1e6;
  World w;
  w.particles.add(ball({0, 0, r - 1e-6}, r, {0, 0, 0.01}, k, 0, 2650));
  w.walls.push_back(floor_wall());
  Wall ceiling = floor_wall();
  ceiling.side = -1;
  ceiling.position = 2 * r - 2e-6;
  w.walls.push_back(ceiling);
  const double m = w.particles.mass[0];
  limit = 2 * std::sqrt(m / (2 * k));  // stable for dt < 2/omega
  return make_sim(std::move(w), 1e-4, 0, dt_over_limit * limit);
}
}  // namespace

TEST_CASE("below the single-oscillator limit the energy stays bounded", "[timestep]") {
  double limit = 0;
  auto sim = squeezed_ball(0.95, limit);
  sim->step();  // the springs' energy counts from the first force evaluation
  const double e0 = energy_budget(sim->world()).balance();
  double worst = 0;
  for (int s = 0; s < 10'000; ++s) {
    sim->step();
    worst = std::max(worst, energy_budget(sim->world()).balance() / e0);
  }
  // At omega dt = 1.9 the leapfrog's measured energy swings by 1/(1 - 0.95^2) = 10x, no more.
  CHECK(worst < 12);
  // The step the solver picks by itself stays below the true limit.
  CHECK(sim->time_step_estimate().critical < limit);
}

TEST_CASE("a step far beyond the stable limit is detected and stops the run", "[timestep]") {
  double limit = 0;
  auto sim = squeezed_ball(3.0, limit);
  std::string reason;
  for (int s = 0; s < 10'000 && reason.empty(); ++s) {
    try {
      sim->step();
    } catch (const InstabilityError& e) {
      reason = e.what();
    }
  }
  CHECK_THAT(reason, Catch::Matchers::StartsWith("unstable"));
}
