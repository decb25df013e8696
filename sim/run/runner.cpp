#include "run/runner.h"

#include <omp.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <ctime>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <limits>
#include <sstream>

#include "core/effect_settings.h"
#include "core/number_text.h"
#include "core/sphere.h"
#include "core/state_io.h"
#include "log_reader.h"
#include "log_writer.h"
#include "run/state_checks.h"
#include "program.h"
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

// [s] when the run ends: the loading's end strain reached, or [run] duration_s.
double end_time(const Scene& sc, const BoxGeometry& box) {
  return sc.loading ? sc.loading->end_strain * box.h0 / sc.loading->platen_velocity : sc.duration.value_or(0);
}

// More steps than this is no run that ends (10 days at a million steps a second); far beyond
// it, time + dt == time and the run would never end at all.
constexpr double kMaxSteps = 1e12;
// `check` warns when the platen moves more than this fraction of the smallest radius a step.
constexpr double kPlatenTravelWarning = 0.01;

// A run whose energy balance gains more than this share of all it was given is blowing up.
constexpr double kMadeEnergyLimit = 0.5;
// The books are read at every macro row and at least this often, whatever the output interval:
// a blow-up grows by orders of magnitude within a few hundred steps.
constexpr std::int64_t kEnergyCheckSteps = 100;

double mean_diameter(const Particles& p) {
  double sum = 0;
  for (double r : p.radius) sum += 2 * r;
  return p.size() ? sum / static_cast<double>(p.size()) : 0;
}

// Settings that only conflict once the sample is known: each effect's, refused with the key and
// the numbers.
void check_against_sample(const Scene& scene, const Packing& pk) {
  SampleFacts facts;
  facts.height = pk.height;
  for (double r : pk.radius) facts.radius_max = std::max(facts.radius_max, r);
  for (const auto& fx : scene.effects) fx->check_sample(facts, scene.path);
}

// An input packing whose grains overlap by more than this fraction of the smaller radius is
// refused: relaxing it would release a spring energy of order k (overlap)^2 per pair in a few
// steps, which either explodes or rearranges the sample into something else than was given.
// (A packing loaded to a few MPa has overlaps of a few % of a radius.)
constexpr double kMaxInputOverlap = 0.25;

void refuse_large_overlaps(const World& w, const Scene& scene) {
  const Particles& p = w.particles;
  const ContactList& c = w.contacts;
  for (std::size_t k = 0; k < c.size(); ++k) {
    const std::uint32_t a = c.i[k], b = c.j[k];
    const double overlap = p.radius[a] + p.radius[b] - (p.x[b] - p.x[a]).norm();
    const double r = std::min(p.radius[a], p.radius[b]);
    if (overlap > kMaxInputOverlap * r) {
      std::ostringstream m;
      m << scene.path << ": sample: grains " << p.id[a] << " and " << p.id[b] << " overlap by " << overlap
        << " m, " << overlap / r << " of the smaller radius (at most " << kMaxInputOverlap
        << " is accepted); relax the packing before loading it";
      throw SceneError(m.str());
    }
  }
}

}  // namespace

// The scene's effects, in the registry's order (effects/registry.h): a checkpoint stores their
// states in this order. Built before initialise(), so that the first time step counts their
// springs (the bonds'); on a resume the checkpoint's state then replaces what building made.
// `fresh`: a new run, whose run table records what building the effects found.
static void add_scene_effects(PreparedRun& run, const Scene& scene, bool fresh) {
  for (const auto& settings : scene.effects) {
    std::unique_ptr<Effect> fx;
    try {
      fx = settings->build(run.sim->world(), scene.seed);
    } catch (const EffectNotBuilt& e) {
      throw EffectNotBuilt(scene.path + ": " + e.what());
    } catch (const SceneError& e) {  // e.g. more target_bonds than the sample has pairs
      throw SceneError(scene.path + ": " + e.what());
    }
    if (fresh) fx->start_facts(run.facts);
    run.sim->add_effect(std::move(fx));
  }
}

PreparedRun prepare_run(const Scene& scene) {
  PreparedRun run;
  run.scene = scene;
  Packing pk;
  if (scene.sample.generator == "file") {
    try {
      pk = read_packing_file(scene.sample.file, scene.sample.box_x, scene.sample.box_y, scene.material.density);
    } catch (const SceneError& e) {
      throw SceneError(scene.path + ": sample.file: " + e.what());
    }
    run.sample_origin = "packing file " + scene.sample.file;
  } else if (scene.sample.generator == "pluviation") {
    PluviationInfo info;
    pk = pluviate_packing(scene, &info);
    run.sample_origin = "pluviation of " + std::to_string(scene.sample.count) + " grains from a " +
                        exact_text(info.column_height) + " m column, at rest after " + exact_text(info.time) +
                        " s (seed " + std::to_string(scene.seed) + ")";
  } else {
    pk = grow_packing(scene);
    double solid = 0;
    for (double r : pk.radius) solid += sphere_volume(r);
    run.sample_origin = "radius growth of " + std::to_string(scene.sample.count) + " grains to porosity " +
                        short_text(scene.sample.porosity) + ", seated below " + short_text(scene.sample.seating_stress) +
                        " Pa at porosity " + short_text(1 - solid / (scene.sample.box_x * scene.sample.box_y * pk.height)) +
                        " (seed " + std::to_string(scene.seed) + ")";
  }
  run.box = {scene.sample.box_x, scene.sample.box_y, pk.height};

  World w;
  const double v_platen = scene.loading ? scene.loading->platen_velocity : 0.0;
  w.walls = BoxWalls::make(run.box.lx, run.box.ly, pk.height, scene.walls.kn, scene.walls.ks,
                           scene.walls.friction, v_platen);
  double r_min = pk.radius[0];
  w.particles.reserve(pk.centre.size());
  for (std::size_t q = 0; q < pk.centre.size(); ++q) {
    ParticleSpec spec;
    spec.position = pk.centre[q];
    if (!pk.velocity.empty()) spec.velocity = pk.velocity[q], spec.spin = pk.spin[q];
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
  solver.mass_scaling = scene.timestep.mass_scaling;
  solver.spatial_sort = scene.spatial_sort;
  check_against_sample(scene, pk);
  run.sim = std::make_unique<Simulation>(std::move(w), solver);
  add_scene_effects(run, scene, true);
  run.sim->initialise();

  refuse_large_overlaps(run.sim->world(), scene);
  const TimeStepEstimate& est = run.sim->time_step_estimate();
  if (scene.timestep.fixed && *scene.timestep.fixed > est.critical)
    throw SceneError(scene.path + ": timestep.fixed_s = " + exact_text(*scene.timestep.fixed) +
                     " s exceeds the stability estimate " + exact_text(est.critical) +
                     " s; lower it, or use safety_factor to scale the estimate");
  const double t_end = end_time(scene, run.box), dt = run.sim->world().dt;
  if (!(t_end / dt <= kMaxSteps)) {  // also a step of 0 (a mass or stiffness at a double's limits)
    std::ostringstream m;
    m << scene.path << ": the run would take about " << t_end / dt << " steps, more than the " << kMaxSteps
      << " any run can take: to t = " << t_end << " s ("
      << (scene.loading ? "loading.end_strain x H0 / loading.platen_velocity_m_s" : "run.duration_s") << ") at dt = "
      << dt << " s ("
      << (scene.timestep.fixed ? std::string("timestep.fixed_s")
                               : "the " + est.explain() + ", from material.density_kg_m3, kn_N_m and ks_N_m")
      << ")";
    throw SceneError(m.str());
  }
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
      << "effects          " << sc.effect_names() << "\n"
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
  for (const Effect* fx : sim.effects()) fx->describe(out);
  for (std::size_t k = 0; k < run.facts.size(); ++k)  // as the run table will record them
    out << (k == 0 ? "run facts        " : "                 ") << run.facts[k].first << " = "
        << run.facts[k].second << "\n";
  if (sc.loading)
    out << "loading          platen " << sc.loading->platen_velocity << " m/s (strain rate "
        << sc.loading->platen_velocity / run.box.h0 << " 1/s) to strain " << sc.loading->end_strain << "\n";
  const TimeStepEstimate& est = sim.time_step_estimate();
  out << "time step        " << w.dt << " s = "
      << (sc.timestep.fixed ? std::string("fixed by timestep.fixed_s")
                            : "safety factor " + exact_text(sc.timestep.safety_factor) + " x critical")
      << "\n                 " << est.explain() << "\n";
  if (sc.timestep.mass_scaling)
    out << "mass scaling     on: the critical step is held at " << est.critical
        << " s; particles that would need less (fragments) get heavier, momentum kept\n";
  if (sc.timestep.safety_factor > 1 && !sc.timestep.fixed)
    out << "warning          safety_factor > 1: the step exceeds the stability estimate\n";
  if (sc.loading && sc.loading->platen_velocity * w.dt > kPlatenTravelWarning * r_lo)
    out << "warning          the platen moves " << sc.loading->platen_velocity * w.dt << " m a step, "
        << sc.loading->platen_velocity * w.dt / r_lo << " of the smallest radius (strain "
        << sc.loading->platen_velocity * w.dt / run.box.h0 << " a step): above " << kPlatenTravelWarning
        << " overlaps grow faster than the grains respond and the run may stop unstable; lower "
           "loading.platen_velocity_m_s or the time step\n";
  const double t_end = end_time(sc, run.box);
  out << "steps            about " << static_cast<long long>(t_end / w.dt) << " to t = " << t_end << " s"
      << " (more if the step shrinks)\n"
      << "contacts         " << m.contacts << " (coordination " << m.coordination << ")\n"
      << "output           macro every " << sc.output.macro_every_steps << " steps";
  if (sc.loading)
    out << " (strain " << sc.output.macro_every_steps * w.dt * sc.loading->platen_velocity / run.box.h0 << ")";
  out << ", snapshot every " << sc.output.snapshot_every_steps << " steps (0: first and last only)";
  if (sc.output.snapshot_every_strain > 0) out << " and every " << sc.output.snapshot_every_strain << " strain";
  out << "\n";
  out << "checkpoints      ";
  if (sc.output.checkpoint_every_steps > 0)
    out << "every " << sc.output.checkpoint_every_steps << " steps, at the start and at the end ("
        << run.sim->save_state().size() << " bytes each now; dem-sim resume continues from the last)\n";
  else
    out << "none (checkpoint_every_steps = 0): the run cannot be resumed\n";
}


namespace {

// The run-table keys written when a run starts.
void write_start_keys(events::LogWriter& writer, const PreparedRun& run) {
  const Scene& sc = run.scene;
  const Simulation& sim = *run.sim;
  const World& w = sim.world();
  writer.set_run("program_version", program_version());
  writer.set_run("scene", sc.text);
  writer.set_run("scene_path", sc.path);
  writer.set_run("seed", std::to_string(sc.seed));
  // What OpenMP will really use (dem-sim sets it from --threads), not what was asked for.
  writer.set_run("threads", std::to_string(omp_get_max_threads()));
  writer.set_run("effects", sc.effect_names());
  writer.set_run("dt", exact_text(w.dt));
  writer.set_run("dt_reason", sim.time_step_estimate().explain());
  writer.set_run("started_at", now_utc());
  writer.set_run("box_x", exact_text(run.box.lx));
  writer.set_run("box_y", exact_text(run.box.ly));
  writer.set_run("H0", exact_text(run.box.h0));
  writer.set_run("platen_velocity", exact_text(sc.loading ? sc.loading->platen_velocity : 0.0));
  writer.set_run("mean_diameter", exact_text(mean_diameter(w.particles)));
  writer.set_run("particles_initial", std::to_string(w.particles.size()));
  writer.set_run("sample", run.sample_origin);
  writer.set_run("checkpoint_every_steps", std::to_string(sc.output.checkpoint_every_steps));
  for (const auto& [key, value] : run.facts) writer.set_run(key, value);
}

// Steps the run from where it stands to its end, writing the log. The log is committed at
// every macro row and every checkpoint; a checkpoint is committed together with every row up
// to its step, so a log cut off anywhere (kill -9) holds a checkpoint and all rows up to it.
// A failed write (disk full, I/O error) stops the run: the log keeps everything up to its
// last commit, and says so in run.status if that much can still be written.
RunOutcome run_steps(PreparedRun& run, events::LogWriter& writer, const RunOptions& opt) {
  const Scene& sc = run.scene;
  Simulation& sim = *run.sim;
  World& w = sim.world();
  const int every_checkpoint = sc.output.checkpoint_every_steps;

  events::SnapshotInfo info;
  std::vector<events::SnapshotParticle> sp;
  std::vector<events::SnapshotContact> scon;
  std::vector<events::SnapshotBond> sb;
  auto snapshot = [&] {
    measure_snapshot(w, run.box, sim.effects(), sc.output.snapshot_contacts, info, sp, scon, sb);
    writer.add_snapshot(info, sp, scon, sb);
  };
  auto macro = [&] { writer.add_macro(measure_macro(w, run.box, sim.effects())); };
  auto checkpoint = [&] { writer.add_checkpoint(w.step, w.time, sim.save_state()); };
  RunOutcome outcome;
  outcome.status = "completed";
  outcome.committed_step = w.step;
  auto commit = [&] {
    writer.commit();
    outcome.committed_step = w.step;
  };

  const double t_end = end_time(sc, run.box);
  const std::optional<double> end_strain =
      sc.loading ? std::optional<double>(sc.loading->end_strain) : std::nullopt;
  // Energy check at each macro row, on the books: held (kinetic, contact springs, the effects'
  // stores such as bonds) plus dissipated (friction, damping, mass scaling) minus supplied (the
  // start, the walls' work, gravity's at most m g H0). No event adds to them (a crush, a bond
  // break or a removal takes energy out; fragments go in with no more overlap than their parent
  // had), so beyond the integration error (~1e-3 of the boundary work) energy the books gain
  // was made by the integrator: a step above the stable limit, which makes a mode oscillate
  // with growing amplitude long before any particle moves far in one step.
  const auto books = [&sim](const EnergyBudget& b) {
    double stored = 0;
    for (const Effect* e : sim.effects()) stored += e->stored_energy(sim.world());
    return b.balance() + stored;
  };
  const EnergyBudget e0 = energy_budget(w);
  const double books0 = books(e0), held0 = books0 - e0.balance() + e0.kinetic + e0.strain;
  double gravity_scale = 0;  // what body forces (gravity) can supply over the run
  for (const Effect* fx : sim.effects()) gravity_scale += fx->supplied_energy_bound(w, run.box.h0);
  auto check_energy = [&](const World& wd) {
    const EnergyBudget b = energy_budget(wd);
    const double made = books(b) - books0 - gravity_scale;
    const double supplied = held0 + std::abs(b.boundary) + gravity_scale;
    if (!(made <= kMadeEnergyLimit * supplied + 1e-12)) {
      std::ostringstream m;
      m << "unstable: the energy balance gained " << made << " J by step " << wd.step << ", more than "
        << kMadeEnergyLimit << " of what the start, the walls and gravity supplied (" << supplied
        << " J); the time step " << wd.dt << " s is too large for this scene";
      throw InstabilityError(m.str());
    }
  };
  // [output] snapshot_every_strain: the next multiple of it still ahead. Strain only grows, so
  // a resumed run finds the same one from its checkpoint's strain.
  const double every_strain = sc.output.snapshot_every_strain;
  auto snapshot_strain_after = [every_strain](double s) {
    return every_strain > 0 ? (std::floor(s / every_strain) + 1) * every_strain
                            : std::numeric_limits<double>::infinity();
  };
  double next_snapshot_strain = snapshot_strain_after(axial_strain(w, run.box));
  g_interrupted = 0;
  auto old_handler = std::signal(SIGINT, on_interrupt);
  std::signal(SIGTERM, on_interrupt);
  const auto t0 = std::chrono::steady_clock::now();
  auto last_progress = t0;
  std::int64_t crushes = 0, bond_breaks = 0;  // since this run or resume started
  // Batch progress lines at every multiple of progress_every of the run's end time: the next
  // multiple ahead of time t, as a share of the end time.
  auto next_share = [&](double t) {
    return opt.progress_every * (std::floor(t / t_end / opt.progress_every + 1e-9) + 1);
  };
  double progress_share = next_share(w.time);
  const std::int64_t first_step = w.step;
  std::string log_failure;
  try {
    while (w.time < t_end) {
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
        bond_breaks += e.kind == events::EventKind::bond_break;
        writer.add_event(e);
      }
      if (opt.on_step) opt.on_step(sim);
      const bool macro_due = w.step % sc.output.macro_every_steps == 0;
      const bool checkpoint_due = every_checkpoint > 0 && w.step % every_checkpoint == 0;
      if (macro_due || w.step % kEnergyCheckSteps == 0) {
        check_energy(w);
        check_state(w, run.box, end_strain);
      }
      if (macro_due) macro();
      const bool strain_snapshot_due = strain >= next_snapshot_strain;
      if (strain_snapshot_due) next_snapshot_strain = snapshot_strain_after(strain);
      if (strain_snapshot_due ||
          (sc.output.snapshot_every_steps > 0 && w.step % sc.output.snapshot_every_steps == 0))
        snapshot();
      if (checkpoint_due) checkpoint();
      if (macro_due || checkpoint_due) commit();
      const bool live = opt.progress == RunOptions::Progress::live;
      bool progress_due = false;
      if (live && (w.step & 255) == 0) {
        progress_due = std::chrono::steady_clock::now() - last_progress > std::chrono::milliseconds(500);
      } else if (opt.progress == RunOptions::Progress::lines && w.time >= progress_share * t_end &&
                 w.time < t_end) {  // the end is the run's own report
        progress_due = true;
        progress_share = next_share(w.time);
      }
      if (progress_due) {
        const auto now = std::chrono::steady_clock::now();
        last_progress = now;
        const double secs = std::chrono::duration<double>(now - t0).count();
        const double rate = static_cast<double>(w.step - first_step) / secs;
        const double eta = (t_end - w.time) / w.dt / rate;
        const double szz = w.wall_force[BoxWalls::top][2] / (run.box.lx * run.box.ly);
        std::fprintf(stderr, "%s%3.0f %%  step %lld  strain %.5f  stress %.3f MPa  crushes %lld  bond breaks %lld  %.0f steps/s  ETA %.0f s%s",
                     live ? "\r" : "dem-sim: ", 100 * w.time / t_end, static_cast<long long>(w.step), strain,
                     szz / 1e6, static_cast<long long>(crushes), static_cast<long long>(bond_breaks), rate, eta,
                     live ? "   " : "\n");
      }
    }
    check_state(w, run.box, end_strain);  // the last steps, wherever the cadence left off
  } catch (const InstabilityError& e) {
    outcome.status = std::string("stopped: ") + e.what();
  } catch (const std::bad_alloc&) {
    // Resumable from the last checkpoint with more memory; the failed step may have left the
    // state half-updated, so nothing more is saved of it.
    outcome.status = "stopped: out of memory at step " + std::to_string(w.step) + " (" +
                     std::to_string(w.particles.size()) + " particles)";
  } catch (const events::LogError& e) {
    log_failure = e.what();
    outcome.log_remedy = e.remedy();
  }
  std::signal(SIGINT, old_handler);
  std::signal(SIGTERM, SIG_DFL);
  if (opt.progress == RunOptions::Progress::live) std::fprintf(stderr, "\n");
  outcome.steps = w.step - first_step;
  outcome.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  if (log_failure.empty()) {
    try {
      // A run that blew up has no finite state worth a snapshot or a checkpoint: keep the log
      // as of the last commit (resume would only blow up again); nor has one out of memory.
      const bool state_unsound = outcome.status.rfind("stopped: unstable", 0) == 0 ||
                                 outcome.status.rfind("stopped: out of memory", 0) == 0;
      if (!state_unsound) {
        macro();
        snapshot();
        if (every_checkpoint > 0) checkpoint();
      }
      writer.set_run("steps", std::to_string(w.step));
      writer.set_run("neighbour_builds", std::to_string(sim.neighbour_builds()));
      RunFacts totals;
      for (const Effect* fx : sim.effects()) fx->end_facts(totals);
      for (const auto& [key, value] : totals) writer.set_run(key, value);
      if (run.scene.timestep.mass_scaling) {
        std::int64_t scaled = 0;
        double mass = 0;
        for (std::size_t q = 0; q < w.particles.size(); ++q) {
          scaled += 1.0 / w.particles.inv_mass[q] > w.particles.mass[q];
          mass += w.particles.mass[q];
        }
        writer.set_run("mass_scaled_particles", std::to_string(scaled));
        writer.set_run("mass_scaling_added_fraction", exact_text(added_inertial_mass(w.particles) / mass));
      }
      writer.set_run("wall_seconds", exact_text(outcome.wall_seconds));
      writer.set_run("ended_at", now_utc());
      writer.set_run("status", outcome.status);  // last: the log is marked complete only now
      commit();
      if (!writer.finish())
        std::cerr << "dem-sim: note: a reader had " << writer.path()
                  << " open at the end, so it stays in WAL mode (a read-only copy of it may not open)\n";
      return outcome;
    } catch (const events::LogError& e) {
      log_failure = e.what();
      outcome.log_remedy = e.remedy();
    }
  }
  // The log could not be written. Record at least why, if a small write still goes through;
  // if not, run.status stays 'running', which readers also report as incomplete.
  outcome.log_failed = true;
  outcome.status = "stopped: the log could not be written: " + log_failure;
  writer.discard_pending();
  try {
    writer.set_run("status", outcome.status);
    writer.commit();
  } catch (const events::LogError&) {
  }
  return outcome;
}

bool resumable(const std::string& status, std::string& why) {
  if (status == "completed") why = "the run completed; there is nothing to resume";
  else if (status.rfind("stopped: unstable", 0) == 0)
    why = "the run stopped as numerically unstable (" + status +
          "); resuming would fail the same way: fix the scene and run it again";
  else return true;
  return false;
}

}  // namespace

RunOutcome execute_run(PreparedRun& run, const RunOptions& opt) {
  auto writer = events::LogWriter::create(opt.out, opt.overwrite);
  // Until the first commit is in, the log is RUN.db.partial: a failure (or a kill) leaves
  // nothing under the requested name, and an old log replaced with --force is still there.
  try {
    if (opt.log_max_pages > 0) writer->limit_pages(opt.log_max_pages);
    write_start_keys(*writer, run);
    Simulation& sim = *run.sim;
    World& w = sim.world();
    events::SnapshotInfo info;
    std::vector<events::SnapshotParticle> sp;
    std::vector<events::SnapshotContact> scon;
    std::vector<events::SnapshotBond> sb;
    measure_snapshot(w, run.box, sim.effects(), run.scene.output.snapshot_contacts, info, sp, scon, sb);
    writer->add_snapshot(info, sp, scon, sb);
    writer->add_macro(measure_macro(w, run.box, sim.effects()));
    if (run.scene.output.checkpoint_every_steps > 0) writer->add_checkpoint(w.step, w.time, sim.save_state());
    writer->commit();
  } catch (...) {
    writer.reset();  // removes the .partial file
    throw;
  }
  return run_steps(run, *writer, opt);
}

RunOutcome resume_run(const std::string& path, const RunOptions& opt_in, ResumeReport* report) {
  // The writer first: it takes the log's lock, so no other dem-sim writes it meanwhile.
  auto writer = events::LogWriter::open_existing(path);
  // Closed before the run goes on (log.reset() below): an open reader would keep the finished
  // log in WAL mode.
  auto log = std::make_unique<const events::LogReader>(path);
  log->check_integrity();  // a damaged page is not continued on
  const auto keys = log->run();
  auto key = [&](const std::string& k) -> std::string {
    auto it = keys.find(k);
    if (it == keys.end()) throw events::LogError(path + ": run." + k + " missing; cannot resume");
    return it->second;
  };
  std::string why;
  if (!resumable(key("status"), why)) throw events::LogError(path + ": " + why);
  const auto checkpoints = log->checkpoints();
  if (checkpoints.empty())
    throw events::LogError(path + ": no checkpoint to resume from (the run stopped before its first one, or ran "
                           "with output.checkpoint_every_steps = 0); run the scene again with --force");
  const auto [from, from_time] = checkpoints.back();
  const std::optional<std::string> state = log->checkpoint_state(from);
  if (!state) throw events::LogError(path + ": checkpoint at step " + std::to_string(from) + " has vanished");
  const std::string at = path + ": the checkpoint at step " + std::to_string(from);

  Scene scene = parse_scene(key("scene"), key("scene_path"));
  try {
    scene.seed = std::stoull(key("seed"));
  } catch (const std::logic_error&) {
    throw events::LogError(path + ": run.seed is not an integer: " + key("seed"));
  }
  const int recorded_threads = std::atoi(key("threads").c_str());
  RunOptions opt = opt_in;
  opt.out = path;
  if (opt.threads <= 0) opt.threads = recorded_threads > 0 ? recorded_threads : 1;
  omp_set_num_threads(opt.threads);

  PreparedRun run;
  run.scene = scene;
  try {
    run.box = {std::stod(key("box_x")), std::stod(key("box_y")), std::stod(key("H0"))};
  } catch (const std::logic_error&) {
    throw events::LogError(path + ": run.box_x, box_y or H0 is not a number");
  }
  run.sample_origin = keys.count("sample") ? keys.at("sample") : "";
  try {
    auto [settings, world] = Simulation::read_state_world(*state);
    // Its own clock and the rows logged with it must agree with where the log files it: a blob
    // copied from another step would log its events a second time.
    if (world.step != from || world.time != from_time)
      throw events::LogError(at + " holds the state of step " + std::to_string(world.step) + " (t = " +
                             exact_text(world.time) + " s); refusing to resume from it");
    for (const events::MacroRow& m : log->macro())
      if (m.step == from && (m.particles != static_cast<std::int64_t>(world.particles.size()) ||
                             m.time != world.time || m.height != platen_height(world)))
        throw events::LogError(at + " disagrees with the macro row of its step (particles " +
                               std::to_string(world.particles.size()) + " against " + std::to_string(m.particles) +
                               "); refusing to resume from it");
    // The checkpoint must be of this scene's solver settings.
    if (settings.local_damping != scene.local_damping.value_or(0.0) ||
        settings.dt_safety != scene.timestep.safety_factor || settings.dt_fixed != scene.timestep.fixed ||
        settings.mass_scaling != scene.timestep.mass_scaling || settings.spatial_sort != scene.spatial_sort ||
        (scene.skin && settings.skin != *scene.skin))
      throw CheckpointError("checkpoint at step " + std::to_string(from) +
                            " was saved with other solver settings than run.scene gives");
    run.sim = std::make_unique<Simulation>(std::move(world), settings);
    add_scene_effects(run, scene, false);
    run.sim->load_state(*state);
  } catch (const CheckpointError& e) {
    throw events::LogError(path + ": " + e.what());
  }
  log.reset();

  const int resumes = keys.count("resumes") ? std::atoi(keys.at("resumes").c_str()) + 1 : 1;
  writer->set_run("status", "running");
  writer->set_run("resumes", std::to_string(resumes));
  writer->set_run("resumed_from_step", std::to_string(from));
  writer->set_run("resumed_at", now_utc());
  if (opt.threads != recorded_threads) writer->set_run("resumed_threads", std::to_string(opt.threads));
  for (const char* k : {"steps", "neighbour_builds", "ended_at", "wall_seconds"}) writer->set_run(k, "");
  // Rows after the checkpoint go, in the same transaction that marks the log running again.
  writer->commit_truncating_after(from);
  if (opt.log_max_pages > 0) writer->limit_pages(opt.log_max_pages);
  if (report) {
    report->from_step = from;
    report->threads = opt.threads;
    report->recorded_threads = recorded_threads;
    report->particles = run.sim->world().particles.size();
  }
  return run_steps(run, *writer, opt);
}

}  // namespace dem
