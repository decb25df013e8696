// Dry pluviation (paper §3.1): the grains are placed at random, without overlap, in a column
// over the box floor (the cloud's solid fraction sets how far they fall), rained under gravity
// with the scene's friction and local damping, and left until the bed is at rest: the mean
// unbalanced force on a grain a small fraction of its weight. A light settling load
// (seating_stress_Pa) may then flatten the rained bed's rough top: a lid pressed on it until
// the bed is at rest again. The bed is unloaded (the lid following it up), and the top platen
// put at the top of the highest grain: the sample is unstressed, carries no load, and its
// porosity is that of the settled bed, as the paper's "45.7 % when completely unstressed".
// Gravity is not carried into the runs that load it.
//
// Why "at rest" is judged by forces, not speeds: under self-weight a contact's overlap is
// ~1e-9 m at the paper's stiffness, so a bed creeping at 1 mm/s is not at rest at all (its
// grains bounce between contacts: half of them touched nothing). A bed at rest is one in
// equilibrium, which is what the force ratio measures, at any stiffness.
//
// Workload: the fall and the slow final creep dominate. settle_stiffness_factor softens grains
// and walls while raining (the step grows as its inverse square root); the geometry of a bed
// settled under gravity does not depend on the stiffness as long as the overlaps stay tiny,
// and the bed is unloaded before the end (below). The particles are kept in Morton order.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>

#include "core/simulation.h"
#include "core/sphere.h"
#include "effects/gravity/gravity.h"
#include "sample/packing.h"
#include "sample/placement.h"
#include "walls/walls.h"

namespace dem {

namespace {

double top_of_bed(const Particles& p) {  // [m] the top of the highest grain
  double top = 0;
  for (std::size_t q = 0; q < p.size(); ++q) top = std::max(top, p.x[q][2] + p.radius[q]);
  return top;
}

}  // namespace

Packing pluviate_packing(const Scene& scene, PluviationInfo* info,
                         const std::function<void(const PluviationInfo&)>& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  const SampleSettings& s = scene.sample;
  Random rng(scene.seed);
  std::vector<double> r(s.count);
  double solid = 0;
  for (double& rq : r) {
    rq = rng.uniform(s.radius_min, s.radius_max);
    solid += sphere_volume(rq);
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
  std::array<WallMaterial, 6> walls = scene.wall_materials();
  for (WallMaterial& m : walls) m.kn *= soft, m.ks *= soft;
  w.walls = BoxWalls::make(s.box_x, s.box_y, column, walls, 0.0);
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
  solver.spatial_sort = true;  // neighbours close in memory (the packing is written by id)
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
  // A bed that will be seated need only be near rest before the lid comes down (the creep to
  // full rest would be redone under the lid): the seated bed must pass settle_force_ratio.
  const double settled_ratio = s.seating_stress > 0 ? 10 * s.settle_force_ratio : s.settle_force_ratio;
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
    if (pi.time >= pi.min_time && pi.force_ratio < settled_ratio) break;
    if (pi.time > s.settle_max_time)
      throw SceneError(scene.path + ": sample: pluviation not at rest after " + std::to_string(pi.time) +
                       " s (rms speed " + std::to_string(pi.rms_speed) +
                       " m/s, unbalanced force ratio " + std::to_string(pi.force_ratio) +
                       "); raise settle_max_time_s or settle_force_ratio");
    report();
  }
  pi.settle_time = pi.time;
  const auto mean_contact_force = [&sim] {
    double sum = 0;
    std::size_t loaded = 0;
    for (double fn : sim.world().contacts.fn)
      if (fn > 0) sum += fn, ++loaded;
    return loaded ? sum / static_cast<double>(loaded) : 0.0;
  };
  pi.weight_contact_force = mean_contact_force();  // at rest under the bed's own weight

  // The settling load: the column's lid, brought down to just above the highest grain, is
  // servo-controlled to the seating stress while gravity stays on, until the bed is at rest
  // under it and the stress within 5 % of the target. The lid stays on while the bed is
  // unloaded (below).
  World& wr = sim.world();
  Wall& lid = wr.walls[BoxWalls::top];
  const double area = s.box_x * s.box_y;
  // The lid's top speed: slow against the grains' fall (10 cm/s after 5 mm at 0.3 g).
  constexpr double kLidSpeed = 0.02;  // [m/s]
  const auto lid_force = [&wr] { return wr.wall_force[BoxWalls::top][2]; };
  // PFC's wall servo: a step closes half the force error at the stiffness of the lid's loaded
  // contacts (so the lid never hammers a grain, however small the target), and the lid
  // approaches at kLidSpeed while it touches nothing.
  const auto lid_velocity = [&](double target) {
    const WallContactList& wc = wr.wall_contacts;
    double k = 0;  // [N/m]
    for (std::size_t c = 0; c < wc.size(); ++c)
      if (wc.wall[c] == BoxWalls::top && wc.fn[c] > 0) k += wc.kn[c];
    const double v = k > 0 ? 0.5 * (target - lid_force()) / (k * wr.dt) : kLidSpeed;
    return -std::clamp(v, -kLidSpeed, kLidSpeed);
  };
  // One check interval: the lid (if on) servo-controlled to `lid_target` [N]; each step's
  // velocities multiplied by `keep` (1: none of the unloading's kinetic damping).
  const auto advance = [&](std::optional<double> lid_target, double keep) {
    for (int k = 0; k < kCheckEvery; ++k) {
      if (lid_target) lid.velocity = lid_velocity(*lid_target);
      sim.step();
      if (keep == 1) continue;
      for (Vec3& v : wr.particles.v) v *= keep;
      for (Vec3& w : wr.particles.w) w *= keep;
    }
  };
  const bool seated = s.seating_stress > 0;
  if (seated) {
    lid.position = top_of_bed(p) + 0.1 * r_min;
    sim.particles_changed({});  // the wall pairs of the lid's new place
    for (;;) {
      advance(s.seating_stress * area, 1);
      measure();
      pi.seating_stress = lid_force() / area;
      pi.seated_height = lid.position;
      pi.seating_time = pi.time - pi.settle_time;
      if (pi.force_ratio < s.settle_force_ratio && std::abs(pi.seating_stress / s.seating_stress - 1) < 0.05) break;
      if (pi.time > s.settle_max_time)
        throw SceneError(scene.path + ": sample: not at rest under the seating stress after " +
                         std::to_string(pi.seating_time) + " s (stress " + std::to_string(pi.seating_stress) +
                         " Pa, unbalanced force ratio " + std::to_string(pi.force_ratio) +
                         "); raise settle_max_time_s or lower seating_stress_Pa");
      report();
    }
  }

  // Softened contacts hold the self-weight with overlaps 1/soft times the scene's, which at
  // the scene's stiffness would be a pre-stress (~0.4 MPa for the paper's sample at 1e-3). So
  // the soft bed is unloaded: gravity off, velocities cut by 2 % after every step (kinetic
  // damping: each grain creeps by its overlaps, microns, and stops where its force vanishes;
  // nothing is launched; near critical for the bed's slowest modes, where 10 % a step was 5x
  // slower), until the mean contact force at the scene's stiffness is below the one the bed
  // carried under its own weight. The saved sample is then no more stressed than a bed
  // pluviated at the scene's stiffness (overlaps ~1e-9 m for the paper's). A seated bed keeps
  // its lid on a servo at one contact's force under the bed's weight (so the whole lid carries
  // no more than one contact does at the end): the soft bed springs back
  // by about 1 % of its height (0.8 mm for the paper's sample), and the lid, following it up,
  // keeps the top flat; taken away at once, the top grains sprang back unevenly and the first
  // 0.006 of strain was seating again. What unloading a soft bed cannot avoid: its contacts
  // open by their soft overlaps (up to ~1e-5 m), and a run's first ~0.005 of strain closes them
  // (0.8 MPa at strain 0.005 on the paper's sample, below its elastic line). Bringing the
  // stiffness back under gravity before unloading would keep them closed; tried twice: in steps
  // without the lid, each step released stored energy and the bed ended rattling at mm/s with
  // most contacts open; doubled every 1000 steps under the lid's servo and kinetic damping, the
  // 1200-grain bed was not at rest at the scene's stiffness after 9 CPU-minutes.
  if (soft < 1) {
    constexpr double kUnloadKeep = 0.98;
    gravity.set_acceleration(Vec3::Zero());
    const double start = wr.time;
    for (;;) {
      advance(seated ? std::optional(soft * pi.weight_contact_force) : std::nullopt, kUnloadKeep);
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
  if (seated) {  // taken away: out of reach again
    lid.velocity = 0;
    lid.position = column;
    sim.particles_changed({});
  }

  Packing pk;
  // The particles were kept in Morton order for speed; grain q is the one with id q.
  pk.centre.resize(p.size());
  pk.radius.resize(p.size());
  for (std::size_t q = 0; q < p.size(); ++q) {
    pk.centre[static_cast<std::size_t>(p.id[q])] = p.x[q];
    pk.radius[static_cast<std::size_t>(p.id[q])] = p.radius[q];
  }
  pk.height = top_of_bed(p);
  pi.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (info) *info = pi;
  return pk;
}

}  // namespace dem
