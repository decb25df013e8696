// Each wall its own stiffness and friction ([walls.<name>] over [walls]): the scene section, the
// walls a run is built with, and the physics that follows (a ball's rest overlap on the softer
// bottom; sliding on the rougher bottom until it rolls, at the time 2 v0 / (7 mu g)).
#include <omp.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>

#include "effects/gravity/gravity.h"
#include "run/runner.h"
#include "scene/scene.h"
#include "scene_text.h"
#include "sim_fixtures.h"
#include "walls/walls.h"

using namespace dem;

namespace {
const bool kOneThread = (omp_set_num_threads(1), true);

const std::string kHead = dem::test::grown_sample(5, 200, 0.015, 0.40) + R"(
[material]
density_kg_m3 = 2650.0
kn_N_m = 4.0e6
ks_N_m = 4.0e6
friction = 0.5
[loading]
platen_velocity_m_s = 0.5
end_strain = 0.012
[walls]
kn_N_m = 4.0e6
ks_N_m = 4.0e6
friction = 0.0
)";

// A ball of radius r on the bottom of a 10 mm box whose walls are `m`, under gravity g.
std::unique_ptr<Simulation> ball_on_bottom(const std::array<WallMaterial, 6>& m, double r, double z,
                                           const Vec3& v, double g) {
  World w;
  w.walls = BoxWalls::make(0.01, 0.01, 0.01, m, 0.0);
  w.particles.add(test::ball({0.005, 0.005, z}, r, v, 4e6, 0.5, 2650));
  SolverSettings s;
  s.skin = 1e-4;
  auto sim = std::make_unique<Simulation>(std::move(w), s);
  sim->add_effect(std::make_unique<Gravity>(Vec3(0, 0, -g)));
  sim->initialise();
  return sim;
}
}  // namespace

TEST_CASE("[walls.<name>] gives one wall its own stiffness and friction", "[walls][scene]") {
  const Scene sc = parse_scene(kHead + "[walls.bottom]\nkn_N_m = 1.0e7\nfriction = 0.3\n[walls.top]\nfriction = 0.2\n",
                               "test.toml");
  const auto m = sc.wall_materials();
  CHECK(m[BoxWalls::bottom].kn == 1e7);
  CHECK(m[BoxWalls::bottom].ks == 4e6);  // not given: [walls]'
  CHECK(m[BoxWalls::bottom].friction == 0.3);
  CHECK(m[BoxWalls::top].friction == 0.2);
  CHECK(m[BoxWalls::x_low].kn == 4e6);
  CHECK(m[BoxWalls::x_low].friction == 0.0);
  // The run's walls are those.
  const PreparedRun run = prepare_run(sc);
  const auto& walls = run.sim->world().walls;
  CHECK(walls[BoxWalls::bottom].kn == 1e7);
  CHECK(walls[BoxWalls::bottom].friction == 0.3);
  CHECK(walls[BoxWalls::top].friction == 0.2);
  CHECK(walls[BoxWalls::y_high].friction == 0.0);

  CHECK_THROWS_WITH(parse_scene(kHead + "[walls.top]\nfrictoin = 0.2\n", "t.toml"),
                    Catch::Matchers::Contains("walls.top.frictoin"));
  CHECK_THROWS_WITH(parse_scene(kHead + "[walls.roof]\nfriction = 0.2\n", "t.toml"),
                    Catch::Matchers::Contains("walls.roof"));
  CHECK_THROWS_WITH(parse_scene(kHead + "[walls.bottom]\nkn_N_m = -1\n", "t.toml"),
                    Catch::Matchers::Contains("walls.bottom.kn_N_m"));
}

TEST_CASE("a ball rests on a softer bottom at m g over the bottom's series stiffness", "[walls]") {
  std::array<WallMaterial, 6> m;
  m.fill({4e6, 4e6, 0.0});
  m[BoxWalls::bottom] = {1e6, 1e6, 0.0};
  const double r = 1e-3, g = 9.81, mass = 2650 * 4.0 / 3.0 * std::numbers::pi * r * r * r;
  const double k = in_series(4e6, 1e6);  // the ball's and the bottom's
  const double rest = mass * g / k;
  auto sim = ball_on_bottom(m, r, r - rest, Vec3::Zero(), g);
  for (int n = 0; n < 2000; ++n) sim->step();
  const double overlap = r - sim->world().particles.x[0][2];
  CHECK(overlap == Approx(rest).epsilon(1e-6));  // at its rest overlap (undamped: it never left it)
  CHECK(sim->world().wall_force[BoxWalls::bottom][2] == Approx(-mass * g).epsilon(1e-6));
}

TEST_CASE("a ball sliding on a rough bottom rolls from t = 2 v0 / (7 mu g), whatever the other walls", "[walls]") {
  std::array<WallMaterial, 6> m;
  m.fill({4e6, 4e6, 0.0});
  const double mu = 0.3;
  m[BoxWalls::bottom] = {4e6, 4e6, mu};
  const double r = 1e-3, g = 9.81, v0 = 0.05, mass = 2650 * 4.0 / 3.0 * std::numbers::pi * r * r * r;
  const double rest = mass * g / in_series(4e6, 4e6);
  auto sim = ball_on_bottom(m, r, r - rest, {v0, 0, 0}, g);
  const World& w = sim->world();
  const double t_roll = 2 * v0 / (7 * mu * g);
  // Sliding: friction mu m g slows it, v = v0 - mu g t, until v = 5/7 v0.
  while (w.time < 0.5 * t_roll) sim->step();
  CHECK(w.particles.v[0][0] == Approx(v0 - mu * g * w.time).epsilon(0.01));
  while (w.time < 1.5 * t_roll) sim->step();
  CHECK(w.particles.v[0][0] == Approx(5.0 / 7.0 * v0).epsilon(0.01));
  CHECK(w.particles.w[0][1] * r == Approx(w.particles.v[0][0]).epsilon(0.01));  // rolling
}
