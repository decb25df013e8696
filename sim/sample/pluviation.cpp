// Dry pluviation (paper §3.1): the grains are placed at random, without overlap, in a column
// over the box floor (the cloud's solid fraction sets how far they fall), rained under gravity
// with the scene's friction and local damping, and left until the bed is at rest: the mean
// unbalanced force on a grain a small fraction of its weight. The top platen is then put at
// the top of the highest grain: the sample is unstressed, carries no load, and its porosity is
// that of the settled bed and its rough top, as the paper's "45.7 % when completely
// unstressed". Gravity is not carried into the runs that load it.
//
// Why "at rest" is judged by forces, not speeds: under self-weight a contact's overlap is
// ~1e-9 m at the paper's stiffness, so a bed creeping at 1 mm/s is not at rest at all (its
// grains bounce between contacts: half of them touched nothing). A bed at rest is one in
// equilibrium, which is what the force ratio measures, at any stiffness.
//
// Workload: the fall and the slow final creep dominate. settle_stiffness_factor softens grains
// and walls while raining (the step grows as its inverse square root); the geometry of a bed
// settled under gravity does not depend on the stiffness as long as the overlaps stay tiny,
// and the stiffness is brought back before the end (below).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>

#include "core/simulation.h"
#include "effects/gravity.h"
#include "sample/packing.h"
#include "sample/placement.h"
#include "walls/walls.h"

namespace dem {

Packing pluviate_packing(const Scene& scene, PluviationInfo* info,
                         const std::function<void(const PluviationInfo&)>& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  const SampleSettings& s = scene.sample;
  Random rng(scene.seed);
  std::vector<double> r(s.count);
  double solid = 0;
  for (double& rq : r) {
    rq = rng.uniform(s.radius_min, s.radius_max);
    solid += 4.0 / 3.0 * std::numbers::pi * rq * rq * rq;
  }
  const double column = std::max(solid / (s.column_solid_fraction * s.box_x * s.box_y), 2.5 * s.radius_max);
  // Largest first: small grains fill the gaps left between large ones, so a dense cloud is
  // placed quickly even in a narrow box. Grain q keeps its radius r[q] and its index.
  std::vector<std::size_t> order(r.size());
  for (std::size_t q = 0; q < order.size(); ++q) order[q] = q;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return r[a] > r[b]; });
  std::vector<double> r_sorted(r.size());
  for (std::size_t k = 0; k < order.size(); ++k) r_sorted[k] = r[order[k]];
  const std::vector<Vec3> placed =
      place_at_random(r_sorted, s.box_x, s.box_y, column, 2 * s.radius_max, rng, "pluviation");
  std::vector<Vec3> x0(r.size());
  for (std::size_t k = 0; k < order.size(); ++k) x0[order[k]] = placed[k];

  World w;
  // The column's lid is never reached: grains only fall.
  const double soft = s.settle_stiffness_factor;
  w.walls = BoxWalls::make(s.box_x, s.box_y, column, soft * scene.walls.kn, soft * scene.walls.ks,
                           scene.walls.friction, 0.0);
  for (int q = 0; q < s.count; ++q) {
    ParticleSpec spec;
    spec.position = x0[q];
    spec.radius = r[q];
    spec.density = scene.material.density;
    spec.kn = soft * scene.material.kn;
    spec.ks = soft * scene.material.ks;
    spec.friction = scene.material.friction;
    w.particles.add(spec);
  }
  double r_min = r[0];
  for (double rq : r) r_min = std::min(r_min, rq);
  SolverSettings solver;
  // A skin of a tenth of the smallest radius: falling grains cross it in a few hundred steps,
  // and the lists stay short enough not to shrink the time-step estimate much.
  solver.skin = scene.skin ? *scene.skin : 0.1 * r_min;
  solver.local_damping = *scene.local_damping;  // the loader requires [damping] for pluviation
  solver.dt_safety = scene.timestep.safety_factor;
  solver.dt_fixed = scene.timestep.fixed;
  Simulation sim(std::move(w), solver);
  auto gravity_effect = std::make_unique<Gravity>(Vec3(0, 0, -s.pluviation_gravity));
  Gravity& gravity = *gravity_effect;
  sim.add_effect(std::move(gravity_effect));
  sim.initialise();

  // No grain can still be falling once the highest one has had time to fall the whole column
  // at the damped acceleration (1 - alpha) g; only after that does "at rest" mean settled.
  // (A grain in free fall has an unbalanced force of its weight: ratio 1.)
  const double g_eff = (1.0 - solver.local_damping) * s.pluviation_gravity;
  PluviationInfo pi;
  pi.column_height = column;
  pi.min_time = std::sqrt(2.0 * column / g_eff);
  const Particles& p = sim.world().particles;
  double mass = 0;
  for (double m : p.mass) mass += m;
  constexpr int kCheckEvery = 200;
  auto last_report = t0;
  // The state of the bed: rms translational speed (a grain alone on the frictionless floor
  // may keep spinning forever, yet it is at rest) and the mean unbalanced force over the mean
  // weight (p.f holds each grain's unbalanced force of the last step: contacts and gravity).
  const auto measure = [&] {
    const World& wr = sim.world();
    pi.time = wr.time;
    pi.steps = wr.step;
    pi.dt = wr.dt;
    double e = 0, unbalanced = 0;
    for (std::size_t q = 0; q < p.size(); ++q) {
      e += p.mass[q] * p.v[q].squaredNorm();
      unbalanced += p.f[q].norm();
    }
    pi.rms_speed = std::sqrt(e / mass);
    pi.force_ratio = unbalanced / (mass * s.pluviation_gravity);
  };
  const auto report = [&] {
    const auto now = std::chrono::steady_clock::now();
    if (!progress || now - last_report < std::chrono::seconds(2)) return;
    last_report = now;
    pi.wall_seconds = std::chrono::duration<double>(now - t0).count();
    progress(pi);
  };
  for (;;) {
    for (int k = 0; k < kCheckEvery; ++k) sim.step();
    measure();
    if (pi.time >= pi.min_time && pi.force_ratio < s.settle_force_ratio) break;
    if (pi.time > s.settle_max_time)
      throw SceneError(scene.path + ": sample: pluviation not at rest after " + std::to_string(pi.time) +
                       " s (rms speed " + std::to_string(pi.rms_speed) +
                       " m/s, unbalanced force ratio " + std::to_string(pi.force_ratio) +
                       "); raise settle_max_time_s or settle_force_ratio");
    report();
  }

  // Softened contacts hold the self-weight with overlaps 1/soft times the scene's, which at
  // the scene's stiffness would be a pre-stress (~0.4 MPa for the paper's sample at 1e-3). So
  // the soft bed is unloaded: gravity off, the top free, velocities cut by 10 % after every
  // step (kinetic damping: each grain creeps by its overlaps, microns, and stops where its
  // force vanishes; nothing is launched), until the mean contact force at the scene's stiffness is
  // below the one the bed carried under its own weight. The saved sample is then no more
  // stressed than a bed pluviated at the scene's stiffness (overlaps ~1e-9 m for the paper's).
  // Bringing the stiffness back under gravity instead was tried: each step up released
  // stored energy and the bed ended rattling at mm/s, with most contacts open.
  if (soft < 1) {
    World& wr = sim.world();
    const auto mean_contact_force = [&wr] {
      double sum = 0;
      std::size_t loaded = 0;
      for (double fn : wr.contacts.fn)
        if (fn > 0) sum += fn, ++loaded;
      return loaded ? sum / static_cast<double>(loaded) : 0.0;
    };
    pi.weight_contact_force = mean_contact_force();
    gravity.set_acceleration(Vec3::Zero());
    const double start = wr.time;
    for (;;) {
      for (int k = 0; k < kCheckEvery; ++k) {
        sim.step();
        for (Vec3& v : wr.particles.v) v *= 0.9;
        for (Vec3& w : wr.particles.w) w *= 0.9;
      }
      measure();
      pi.unloaded_contact_force = mean_contact_force() / soft;
      pi.unload_time = wr.time - start;
      if (pi.unloaded_contact_force <= pi.weight_contact_force) break;
      if (wr.time > s.settle_max_time)
        throw SceneError(scene.path + ": sample: pluviation not unloaded after " + std::to_string(pi.unload_time) +
                         " s without gravity (mean contact force " + std::to_string(pi.unloaded_contact_force) +
                         " N at the scene's stiffness, under gravity " + std::to_string(pi.weight_contact_force) +
                         " N); raise settle_max_time_s");
      report();
    }
  }

  Packing pk;
  pk.centre = p.x;  // nothing was removed: index q is grain q
  pk.radius = p.radius;
  pk.height = 0;
  for (std::size_t q = 0; q < p.size(); ++q) pk.height = std::max(pk.height, p.x[q][2] + p.radius[q]);
  pi.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (info) *info = pi;
  return pk;
}

}  // namespace dem
