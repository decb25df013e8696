// Radius growth: random placement at a fraction of full size, then staged growth under the
// solver (damped, with the scene's growth friction) until the grains reach full size, then
// seating: the lid rises until no wall carries more than the seating stress.
#include <cmath>
#include <sstream>

#include "core/simulation.h"
#include "core/sphere.h"
#include "sample/packing.h"
#include "sample/placement.h"
#include "walls/walls.h"

namespace dem {

namespace {

// The largest of the six wall stresses [Pa] (each wall's normal force over its face).
double largest_wall_stress(const World& w, double lx, double ly) {
  const double h = w.walls[BoxWalls::top].position;
  const double area[6] = {ly * h, ly * h, lx * h, lx * h, lx * ly, lx * ly};
  double s = 0;
  for (int k = 0; k < 6; ++k) s = std::max(s, std::abs(w.wall_force[k][w.walls[k].axis]) / area[k]);
  return s;
}

// Grains grown to a porosity in a small box are often held there under pressure: the loose
// layers along the walls leave the core denser than a random packing can be unstressed
// (scenes/crushing-small.toml grew to 2.5 MPa, overlaps 4.5 % of a radius, and three grains
// crushed at step 1). The lid rises, at a speed in proportion to the largest wall stress above
// the seating stress (capped at kLidSpeed, slow beside the grains' sound speed of ~700 m/s),
// until every wall has carried less than it for kSettledSteps steps in a row. Frictionless
// growth lets the lateral stress relax with the vertical one. Returns the lid's height.
double seat(Simulation& sim, const Scene& scene) {
  const SampleSettings& s = scene.sample;
  constexpr double kLidSpeed = 0.5;       // [m/s]
  constexpr double kStressScale = 1e5;    // [Pa] above the seating stress the lid moves at full speed
  constexpr int kSettledSteps = 200, kMaxSteps = 200000;
  World& w = sim.world();
  Wall& lid = w.walls[BoxWalls::top];
  int settled = 0;
  for (int k = 0; k < kMaxSteps && settled < kSettledSteps; ++k) {
    const double excess = largest_wall_stress(w, s.box_x, s.box_y) - s.seating_stress;
    settled = excess < 0 ? settled + 1 : 0;
    lid.velocity = excess > 0 ? kLidSpeed * std::min(1.0, excess / kStressScale) : 0.0;
    sim.step();
  }
  if (settled < kSettledSteps) {
    std::ostringstream m;
    m << scene.path << ": sample: the grown sample still carries " << largest_wall_stress(w, s.box_x, s.box_y)
      << " Pa on a wall after " << kMaxSteps << " seating steps (sample.seating_stress_Pa = "
      << s.seating_stress << "); raise seating_stress_Pa or porosity";
    throw SceneError(m.str());
  }
  lid.velocity = 0;
  return lid.position;
}

}  // namespace

Packing grow_packing(const Scene& scene) {
  const SampleSettings& s = scene.sample;
  Random rng(scene.seed);
  std::vector<double> r_full(s.count);
  double solid = 0;
  for (double& r : r_full) {
    r = rng.uniform(s.radius_min, s.radius_max);
    solid += sphere_volume(r);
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
  w.walls = BoxWalls::make(s.box_x, s.box_y, pk.height, scene.wall_materials(), 0.0);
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
  pk.height = seat(sim, scene);

  // Ids are in creation order and nothing was removed: index q is grain q.
  pk.centre = p.x;
  pk.radius = r_full;
  return pk;
}

}  // namespace dem
