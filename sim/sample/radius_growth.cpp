// Radius growth: random placement at a fraction of full size, then staged growth under the
// solver (damped, with the scene's growth friction) until the grains reach full size.
#include <cmath>
#include <numbers>

#include "core/simulation.h"
#include "sample/packing.h"
#include "sample/placement.h"
#include "walls/walls.h"

namespace dem {

Packing grow_packing(const Scene& scene) {
  const SampleSettings& s = scene.sample;
  Random rng(scene.seed);
  std::vector<double> r_full(s.count);
  double solid = 0;
  for (double& r : r_full) {
    r = rng.uniform(s.radius_min, s.radius_max);
    solid += 4.0 / 3.0 * std::numbers::pi * r * r * r;
  }
  Packing pk;
  pk.height = solid / ((1.0 - s.porosity) * s.box_x * s.box_y);
  if (pk.height < 2 * s.radius_max)
    throw SceneError(scene.path + ": sample: the box would be lower than one grain; raise count or lower box_x_m, box_y_m");

  // Start at a 5 % solid fraction: random placement succeeds at once.
  const double s0 = std::min(1.0, std::cbrt(0.05 / (1.0 - s.porosity)));
  std::vector<double> r0(s.count);
  for (int q = 0; q < s.count; ++q) r0[q] = s0 * r_full[q];
  const std::vector<Vec3> x0 = place_at_random(r0, s.box_x, s.box_y, pk.height, 2 * s0 * s.radius_max, rng,
                                           "radius growth");

  World w;
  w.walls = BoxWalls::make(s.box_x, s.box_y, pk.height, scene.walls.kn, scene.walls.ks,
                           scene.walls.friction, 0.0);
  for (int q = 0; q < s.count; ++q) {
    ParticleSpec spec;
    spec.position = x0[q];
    spec.radius = r_full[q];  // mass and inertia of the full grain throughout
    spec.density = scene.material.density;
    spec.kn = scene.material.kn;
    spec.ks = scene.material.ks;
    spec.friction = s.growth_friction;
    w.particles.add(spec);
    w.particles.radius[q] = r0[q];
  }
  SolverSettings solver;
  solver.skin = 0.1 * s.radius_min;
  solver.local_damping = 0.7;
  Simulation sim(std::move(w), solver);
  sim.initialise();

  // Each stage grows no radius by more than a quarter of the skin, then rebuilds the lists.
  const int stages = static_cast<int>(std::ceil((1.0 - s0) * s.radius_max / (0.25 * solver.skin)));
  constexpr int kStepsPerStage = 200, kRelaxSteps = 4000;
  Particles& p = sim.world().particles;
  for (int stage = 1; stage <= stages; ++stage) {
    const double scale = s0 + (1.0 - s0) * stage / stages;
    for (int q = 0; q < s.count; ++q) p.radius[q] = scale * r_full[q];
    sim.particles_changed({});
    for (int k = 0; k < kStepsPerStage; ++k) sim.step();
  }
  for (int k = 0; k < kRelaxSteps; ++k) sim.step();

  // Ids are in creation order and nothing was removed: index q is grain q.
  pk.centre = p.x;
  pk.radius = r_full;
  return pk;
}

}  // namespace dem
