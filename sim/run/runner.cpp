#include "run/runner.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <ctime>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <numbers>
#include <sstream>

#include "effects/gravity.h"
#include "log_writer.h"
#include "sample/packing.h"
#include "walls/walls.h"

namespace dem {

namespace {

volatile std::sig_atomic_t g_interrupted = 0;
void on_interrupt(int) { g_interrupted = 1; }

std::string now_utc() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}

std::string num(double v) {
  std::ostringstream s;
  s << std::setprecision(17) << v;
  return s.str();
}

double mean_diameter(const Particles& p) {
  double sum = 0;
  for (double r : p.radius) sum += 2 * r;
  return p.size() ? sum / static_cast<double>(p.size()) : 0;
}

}  // namespace

PreparedRun prepare_run(const Scene& scene) {
  PreparedRun run;
  run.scene = scene;
  Packing pk;
  if (scene.sample.generator == "file") {
    pk = read_packing_file(scene.sample.file, scene.sample.box_x, scene.sample.box_y);
    run.sample_origin = "packing file " + scene.sample.file;
  } else if (scene.sample.generator == "pluviation") {
    PluviationInfo info;
    pk = pluviate_packing(scene, &info);
    run.sample_origin = "pluviation of " + std::to_string(scene.sample.count) + " grains from a " +
                        num(info.column_height) + " m column, at rest after " + num(info.time) +
                        " s (seed " + std::to_string(scene.seed) + ")";
  } else {
    pk = grow_packing(scene);
    run.sample_origin = "radius growth of " + std::to_string(scene.sample.count) + " grains to porosity " +
                        num(scene.sample.porosity) + " (seed " + std::to_string(scene.seed) + ")";
  }
  run.box = {scene.sample.box_x, scene.sample.box_y, pk.height};

  World w;
  const double v_platen = scene.loading ? scene.loading->platen_velocity : 0.0;
  w.walls = BoxWalls::make(run.box.lx, run.box.ly, pk.height, scene.walls.kn, scene.walls.ks,
                           scene.walls.friction, v_platen);
  double r_min = pk.radius[0];
  for (std::size_t q = 0; q < pk.centre.size(); ++q) {
    ParticleSpec spec;
    spec.position = pk.centre[q];
    spec.radius = pk.radius[q];
    spec.density = scene.material.density;
    spec.kn = scene.material.kn;
    spec.ks = scene.material.ks;
    spec.friction = scene.material.friction;
    w.particles.add(spec);
    r_min = std::min(r_min, pk.radius[q]);
  }
  SolverSettings solver;
  solver.skin = scene.skin ? *scene.skin : 0.05 * r_min;
  solver.local_damping = scene.local_damping.value_or(0.0);
  solver.dt_safety = scene.timestep.safety_factor;
  solver.dt_fixed = scene.timestep.fixed;
  run.sim = std::make_unique<Simulation>(std::move(w), solver);
  if (scene.gravity) run.sim->add_effect(std::make_unique<Gravity>(*scene.gravity));
  run.sim->initialise();

  const TimeStepEstimate& est = run.sim->time_step_estimate();
  if (scene.timestep.fixed && *scene.timestep.fixed > est.critical)
    throw SceneError(scene.path + ": timestep.fixed_s = " + num(*scene.timestep.fixed) +
                     " s exceeds the stability estimate " + num(est.critical) +
                     " s; lower it, or use safety_factor to scale the estimate");
  return run;
}

void describe_run(const PreparedRun& run, std::ostream& out) {
  const Scene& sc = run.scene;
  const World& w = run.sim->world();
  const Simulation& sim = *run.sim;
  const Particles& p = w.particles;
  double r_lo = p.radius[0], r_hi = p.radius[0];
  for (double r : p.radius) r_lo = std::min(r_lo, r), r_hi = std::max(r_hi, r);
  const events::MacroRow m = measure_macro(w, run.box, sim.effects());
  out << "scene            " << sc.path << "\n"
      << "effects          " << sc.effects() << "\n"
      << "seed             " << sc.seed << "\n"
      << "sample           " << run.sample_origin << "\n"
      << "particles        " << p.size() << ", radius " << r_lo << " .. " << r_hi << " m\n"
      << "box              " << run.box.lx << " x " << run.box.ly << " x " << run.box.h0 << " m\n"
      << "porosity         " << m.porosity << "\n"
      << "material         density " << sc.material.density << " kg/m^3, kn " << sc.material.kn
      << " N/m, ks " << sc.material.ks << " N/m, friction " << sc.material.friction << "\n"
      << "walls            kn " << sc.walls.kn << " N/m, ks " << sc.walls.ks << " N/m, friction "
      << sc.walls.friction << "\n"
      << "damping          local alpha " << sim.settings().local_damping << "\n"
      << "verlet skin      " << sim.settings().skin << " m\n";
  if (sc.loading)
    out << "loading          platen " << sc.loading->platen_velocity << " m/s (strain rate "
        << sc.loading->platen_velocity / run.box.h0 << " 1/s) to strain " << sc.loading->end_strain << "\n";
  const TimeStepEstimate& est = sim.time_step_estimate();
  out << "time step        " << w.dt << " s = "
      << (sc.timestep.fixed ? std::string("fixed by timestep.fixed_s")
                            : "safety factor " + num(sc.timestep.safety_factor) + " x critical")
      << "\n                 " << est.explain() << "\n";
  if (sc.timestep.safety_factor > 1 && !sc.timestep.fixed)
    out << "warning          safety_factor > 1: the step exceeds the stability estimate\n";
  double end_time = sc.duration.value_or(0);
  if (sc.loading) end_time = sc.loading->end_strain * run.box.h0 / sc.loading->platen_velocity;
  out << "steps            about " << static_cast<long long>(end_time / w.dt) << " to t = " << end_time << " s"
      << " (more if the step shrinks)\n"
      << "contacts         " << m.contacts << " (coordination " << m.coordination << ")\n"
      << "output           macro every " << sc.output.macro_every_steps << " steps";
  if (sc.loading)
    out << " (strain " << sc.output.macro_every_steps * w.dt * sc.loading->platen_velocity / run.box.h0 << ")";
  out << ", snapshot every " << sc.output.snapshot_every_steps << " steps (0: first and last only)\n";
}

RunOutcome execute_run(PreparedRun& run, const RunOptions& opt) {
  const Scene& sc = run.scene;
  Simulation& sim = *run.sim;
  World& w = sim.world();
  auto writer = events::LogWriter::create(opt.out, opt.overwrite);

  writer->set_run("program_version", DEM_VERSION);
  writer->set_run("scene", sc.text);
  writer->set_run("scene_path", sc.path);
  writer->set_run("seed", std::to_string(sc.seed));
  writer->set_run("threads", std::to_string(opt.threads));
  writer->set_run("effects", sc.effects());
  writer->set_run("dt", num(w.dt));
  writer->set_run("dt_reason", sim.time_step_estimate().explain());
  writer->set_run("started_at", now_utc());
  writer->set_run("box_x", num(run.box.lx));
  writer->set_run("box_y", num(run.box.ly));
  writer->set_run("H0", num(run.box.h0));
  writer->set_run("platen_velocity", num(sc.loading ? sc.loading->platen_velocity : 0.0));
  writer->set_run("mean_diameter", num(mean_diameter(w.particles)));
  writer->set_run("particles_initial", std::to_string(w.particles.size()));
  writer->set_run("sample", run.sample_origin);

  events::SnapshotInfo info;
  std::vector<events::SnapshotParticle> sp;
  std::vector<events::SnapshotContact> scon;
  std::vector<events::SnapshotBond> sb;
  auto snapshot = [&] {
    measure_snapshot(w, run.box, sim.effects(), sc.output.snapshot_contacts, info, sp, scon, sb);
    writer->add_snapshot(info, sp, scon, sb);
  };
  auto macro = [&] { writer->add_macro(measure_macro(w, run.box, sim.effects())); };
  snapshot();
  macro();
  writer->commit();

  const double end_time = sc.loading ? sc.loading->end_strain * run.box.h0 / sc.loading->platen_velocity
                                     : *sc.duration;
  g_interrupted = 0;
  auto old_handler = std::signal(SIGINT, on_interrupt);
  std::signal(SIGTERM, on_interrupt);
  const auto t0 = std::chrono::steady_clock::now();
  auto last_progress = t0;
  RunOutcome outcome;
  outcome.status = "completed";
  std::int64_t crushes = 0;
  const std::int64_t first_step = w.step;
  try {
    while (w.time < end_time) {
      if (g_interrupted) {
        outcome.status = "stopped: interrupted";
        break;
      }
      sim.step();
      const double strain = axial_strain(w, run.box);
      for (events::Event& e : sim.take_events()) {
        e.step = w.step;
        e.time = w.time;
        e.strain = strain;
        crushes += e.kind == events::EventKind::crush;
        writer->add_event(e);
      }
      if (w.step % sc.output.macro_every_steps == 0) {
        macro();
        writer->commit();
      }
      if (sc.output.snapshot_every_steps > 0 && w.step % sc.output.snapshot_every_steps == 0) snapshot();
      if (opt.progress && (w.step & 255) == 0) {
        const auto now = std::chrono::steady_clock::now();
        if (now - last_progress > std::chrono::milliseconds(500)) {
          last_progress = now;
          const double secs = std::chrono::duration<double>(now - t0).count();
          const double rate = static_cast<double>(w.step - first_step) / secs;
          const double eta = (end_time - w.time) / w.dt / rate;
          const double szz = w.wall_force[BoxWalls::top][2] / (run.box.lx * run.box.ly);
          std::fprintf(stderr, "\rstrain %.5f  stress %.3f MPa  crushes %lld  %.0f steps/s  ETA %.0f s   ",
                       strain, szz / 1e6, static_cast<long long>(crushes), rate, eta);
        }
      }
    }
  } catch (const InstabilityError& e) {
    outcome.status = std::string("stopped: ") + e.what();
  }
  std::signal(SIGINT, old_handler);
  std::signal(SIGTERM, SIG_DFL);
  if (opt.progress) std::fprintf(stderr, "\n");
  // A run that blew up has no finite state worth a snapshot: keep the log as of the last commit.
  if (outcome.status.rfind("stopped: unstable", 0) != 0) {
    macro();
    snapshot();
  }
  outcome.steps = w.step - first_step;
  outcome.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  writer->set_run("steps", std::to_string(w.step));
  writer->set_run("wall_seconds", num(outcome.wall_seconds));
  writer->set_run("ended_at", now_utc());
  writer->set_run("status", outcome.status);
  writer->commit();
  return outcome;
}

}  // namespace dem
