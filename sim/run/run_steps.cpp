// A run from where it stands to its end: the start keys of the run table, the step loop with
// its energy guard, state checks, snapshots, checkpoints, commits, progress lines and signals,
// and the end facts. execute_run() starts a new log for it.
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <ctime>
#include <iostream>
#include <limits>
#include <utility>
#include <vector>

#include "core/number_text.h"
#include "log_writer.h"
#include "program.h"
#include "run/run_parts.h"
#include "run/state_checks.h"
#include "walls/walls.h"

namespace dem {

namespace run_key = events::run_key;

namespace {

volatile std::sig_atomic_t g_interrupted = 0;
void on_interrupt(int) { g_interrupted = 1; }

// A run whose energy balance gains more than this share of all it was given is blowing up.
constexpr double kMadeEnergyLimit = 0.5;
// The books are read at every macro row and at least this often, whatever the output interval:
// a blow-up grows by orders of magnitude within a few hundred steps.
constexpr std::int64_t kEnergyCheckSteps = 100;

}  // namespace

std::string now_utc() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}

double mean_diameter(const Particles& p) {
  double sum = 0;
  for (double r : p.radius) sum += 2 * r;
  return p.size() ? sum / static_cast<double>(p.size()) : 0;
}

namespace {

// The run-table keys written when a run starts; `w` is the whole world (Domain::gather).
void write_start_keys(events::LogWriter& writer, const PreparedRun& run, const World& w) {
  const Scene& sc = run.scene;
  const Simulation& sim = *run.sim;
  writer.set_run(run_key::program_version, program_version());
  writer.set_run(run_key::scene, sc.text);
  writer.set_run(run_key::scene_path, sc.path);
  writer.set_run(run_key::seed, std::to_string(sc.seed));
  // What OpenMP will really use (dem-sim sets it from --threads), not what was asked for.
  writer.set_run(run_key::threads, std::to_string(omp_get_max_threads()));
  if (const Domain* d = sim.domain()) writer.set_run(run_key::ranks, std::to_string(d->processes()));
  writer.set_run(run_key::effects, sc.effect_names());
  writer.set_run(run_key::dt, exact_text(w.dt));
  writer.set_run(run_key::dt_reason, sim.time_step_estimate().explain());
  writer.set_run(run_key::started_at, now_utc());
  writer.set_run(run_key::box_x, exact_text(run.box.lx));
  writer.set_run(run_key::box_y, exact_text(run.box.ly));
  writer.set_run(run_key::H0, exact_text(run.box.h0));
  writer.set_run(run_key::platen_velocity, exact_text(sc.loading ? sc.loading->platen_velocity : 0.0));
  writer.set_run(run_key::bottom_platen_velocity, exact_text(w.walls[BoxWalls::bottom].velocity));
  writer.set_run(run_key::mean_diameter, exact_text(mean_diameter(w.particles)));
  writer.set_run(run_key::particles_initial, std::to_string(w.particles.size()));
  writer.set_run(run_key::materials, sc.material_table());
  std::vector<std::pair<std::int64_t, std::int64_t>> id_material;  // only grains not of material 0
  for (std::size_t q = 0; q < w.particles.size(); ++q)
    if (w.particles.material[q] != 0) id_material.emplace_back(w.particles.id[q], w.particles.material[q]);
  std::sort(id_material.begin(), id_material.end());
  writer.add_particle_materials(id_material);
  writer.set_run(run_key::sample, run.sample_origin);
  writer.set_run(run_key::checkpoint_every_steps, std::to_string(sc.output.checkpoint_every_steps));
  for (const auto& [key, value] : run.facts) writer.set_run(key, value);
}

}  // namespace

// Steps the run from where it stands to its end, writing the log. The log is committed at
// every macro row and every checkpoint; a checkpoint is committed together with every row up
// to its step, so a log cut off anywhere (kill -9) holds a checkpoint and all rows up to it.
// A failed write (disk full, I/O error) stops the run: the log keeps everything up to its
// last commit, and says so in run.status if that much can still be written.
RunOutcome run_steps(PreparedRun& run, events::LogWriter* writer, const RunOptions& opt) {
  const Scene& sc = run.scene;
  Simulation& sim = *run.sim;
  World& w = sim.world();
  const int every_checkpoint = sc.output.checkpoint_every_steps;
  // Split across MPI ranks, the root writes the log (the others only step: writer is null
  // there): macro rows from sums formed in the single process's order, snapshots from the whole
  // world gathered in that order. Every stop the ranks must agree on (the checks, an interrupt)
  // is decided once and shared.
  Domain* const dom = sim.domain();
  const auto agreed = [&](std::string reason) { return dom ? dom->from_root(reason) : reason; };

  events::SnapshotInfo info;
  std::vector<events::SnapshotParticle> sp;
  std::vector<events::SnapshotContact> scon;
  std::vector<events::SnapshotBond> sb;
  auto snapshot = [&] {
    const Simulation::WholeView v = sim.whole();
    if (!writer) return;
    measure_snapshot(v.world, run.box, sim.effects(), sc.output.snapshot_contacts, info, sp, scon, sb);
    writer->add_snapshot(info, sp, scon, sb);
  };
  double shown_stress = 0;  // [Pa] the progress line's: the last macro row's
  auto macro = [&] {
    const MacroSums sums = macro_sums(w, sim.effects(), dom);
    if (!writer) return;
    const events::MacroRow row = measure_macro(w, run.box, sums);
    shown_stress = row.stress_zz;
    writer->add_macro(row);
  };
  auto checkpoint = [&] {
    const std::string state = sim.save_state();  // across ranks: every rank takes part
    if (writer) writer->add_checkpoint(w.step, w.time, state);
  };
  RunOutcome outcome;
  outcome.status = "completed";
  outcome.committed_step = w.step;
  auto commit = [&] {
    if (writer) writer->commit();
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
  const auto stored_in = [&sim](const World& of) {
    double stored = 0;
    for (const Effect* e : sim.effects()) stored += e->stored_energy(of);
    return stored;
  };
  // The budget of every rank's share added up, with the effects' stored energy, and the grains'
  // volume (the state check's).
  struct Shared {
    EnergyBudget budget;
    double stored = 0;
    double volume = 0;
  };
  const auto shared = [&] {
    Shared s{energy_budget(w), stored_in(w), w.particles.volume()};
    if (dom) {
      EnergyBudget& b = s.budget;
      double v[] = {b.kinetic, b.strain, b.friction, b.damping, b.mass_scaling, b.boundary, s.stored, s.volume};
      dom->sum_over_processes(v, 8);
      b.kinetic = v[0], b.strain = v[1], b.friction = v[2], b.damping = v[3], b.mass_scaling = v[4];
      b.boundary = v[5], s.stored = v[6], s.volume = v[7];
    }
    return s;
  };
  const auto books = [](const EnergyBudget& b, double stored) { return b.balance() + stored; };
  const Shared s0 = shared();
  const EnergyBudget& e0 = s0.budget;
  const double books0 = books(e0, s0.stored), held0 = books0 - e0.balance() + e0.kinetic + e0.strain;
  double gravity_scale = 0;  // what body forces (gravity) can supply over the run
  for (const Effect* fx : sim.effects()) gravity_scale += fx->supplied_energy_bound(w, run.box.h0);
  // `share` below 1: a stricter limit, for a budget summed in another order than the log's.
  auto check_energy = [&](const EnergyBudget& b, double stored, double share = 1) {
    const double made = books(b, stored) - books0 - gravity_scale;
    const double supplied = held0 + std::abs(b.boundary) + gravity_scale;
    if (!(made <= share * kMadeEnergyLimit * supplied + 1e-12)) {
      std::ostringstream m;
      m << "unstable: the energy balance gained " << made << " J by step " << w.step << ", more than "
        << kMadeEnergyLimit << " of what the start, the walls and gravity supplied (" << supplied
        << " J); the time step " << w.dt << " s is too large for this scene";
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
  const int first_build = sim.neighbour_builds(), first_update = sim.neighbour_local_updates();
  if (opt.time_phases) sim.time_phases(&outcome.phases);
  // The checks, with one verdict for every rank. Split across ranks, each first checks its own
  // share (its particles and pairs are real ones; the energy and the volume are every rank's
  // added up, the energy limit a hair stricter): only when a rank finds something is the whole
  // world gathered, for the root to decide and word the stop as the single process does.
  auto checks = [&] {
    if (dom) {
      double suspect = 0;
      try {
        const Shared s = shared();
        check_energy(s.budget, s.stored, 1 - 1e-6);
        check_state(w, run.box, end_strain, sim.effects(), s.volume);
      } catch (const InstabilityError&) {
        suspect = 1;
      }
      dom->max_over_processes(&suspect, 1);
      if (suspect == 0) return;
    }
    const Simulation::WholeView whole = sim.whole();
    const World& v = whole.world;
    std::string stop;
    if (writer) try {
        check_energy(energy_budget(v), stored_in(v));
        check_state(v, run.box, end_strain, sim.effects());
      } catch (const InstabilityError& e) {
        stop = e.what();
      }
    if (!(stop = agreed(stop)).empty()) throw InstabilityError(stop);
  };
  const std::size_t whole_count = dom ? dom->total_particles() : 0;
  std::string log_failure;
  try {
    while (w.time < t_end) {
      bool interrupted = g_interrupted;
      if (dom) {  // all ranks stop at the same step: the flags are pooled every few steps
        double flag = interrupted;
        if (w.step % kEnergyCheckSteps == 0) dom->max_over_processes(&flag, 1);
        interrupted = w.step % kEnergyCheckSteps == 0 && flag > 0;
      }
      if (interrupted) {
        outcome.status = "stopped: interrupted";
        break;
      }
      // the count the step works on
      outcome.particle_steps += static_cast<double>(dom ? whole_count : w.particles.size());
      sim.step();
      const double strain = axial_strain(w, run.box);
      for (events::Event& e : sim.take_events()) {
        e.step = w.step;
        e.time = w.time;
        e.strain = strain;
        crushes += e.kind == events::EventKind::crush;
        bond_breaks += e.kind == events::EventKind::bond_break;
        if (writer) writer->add_event(e);
      }
      if (opt.on_step) opt.on_step(sim);
      const bool macro_due = w.step % sc.output.macro_every_steps == 0;
      const bool checkpoint_due = every_checkpoint > 0 && w.step % every_checkpoint == 0;
      if (macro_due || w.step % kEnergyCheckSteps == 0) checks();
      if (macro_due) macro();
      const bool strain_snapshot_due = strain >= next_snapshot_strain;
      if (strain_snapshot_due) next_snapshot_strain = snapshot_strain_after(strain);
      if (strain_snapshot_due ||
          (sc.output.snapshot_every_steps > 0 && w.step % sc.output.snapshot_every_steps == 0))
        snapshot();
      if (checkpoint_due) checkpoint();
      if (macro_due || checkpoint_due) commit();
      const bool live = writer && opt.progress == RunOptions::Progress::live;
      bool progress_due = false;
      if (live && (w.step & 255) == 0) {
        progress_due = std::chrono::steady_clock::now() - last_progress > std::chrono::milliseconds(500);
      } else if (writer && opt.progress == RunOptions::Progress::lines && w.time >= progress_share * t_end &&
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
        const double szz = shown_stress;
        std::fprintf(stderr, "%s%3.0f %%  step %lld  strain %.5f  stress %.3f MPa  crushes %lld  bond breaks %lld  %.0f steps/s  ETA %.0f s%s",
                     live ? "\r" : "dem-sim: ", 100 * w.time / t_end, static_cast<long long>(w.step), strain,
                     szz / 1e6, static_cast<long long>(crushes), static_cast<long long>(bond_breaks), rate, eta,
                     live ? "   " : "\n");
      }
    }
    checks();  // the last steps, wherever the cadence left off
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
  if (writer && opt.progress == RunOptions::Progress::live) std::fprintf(stderr, "\n");
  outcome.steps = w.step - first_step;
  outcome.neighbour_builds = sim.neighbour_builds() - first_build;
  outcome.neighbour_local_updates = sim.neighbour_local_updates() - first_update;
  sim.time_phases(nullptr);
  outcome.final_particles = dom ? dom->total_particles() : w.particles.size();
  outcome.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  // Split across ranks, a stop one rank met alone (its log failed, it ran out of memory) leaves
  // the others waiting in the step: the root records it as usual, then it ends them all.
  const bool alone = dom && (!log_failure.empty() || outcome.status.rfind("stopped: out of memory", 0) == 0);
  auto end_alone = [&] {
    if (alone) dom->abort_all("dem-sim: " + outcome.status);
  };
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
      const World& v = dom && run.scene.timestep.mass_scaling && !alone ? dom->gather(w) : w;  // particles only
      RunFacts totals;
      if (dom && !alone) dom->end_facts(totals);
      if (!writer) {
        end_alone();
        return outcome;
      }
      writer->set_run(run_key::steps, std::to_string(w.step));
      writer->set_run(run_key::neighbour_builds, std::to_string(sim.neighbour_builds()));
      writer->set_run(run_key::neighbour_local_updates, std::to_string(sim.neighbour_local_updates()));
      for (const Effect* fx : sim.effects()) fx->end_facts(totals);
      for (const auto& [key, value] : totals) writer->set_run(key, value);
      if (run.scene.timestep.mass_scaling && !alone) {
        std::int64_t scaled = 0;
        double mass = 0;
        for (std::size_t q = 0; q < v.particles.size(); ++q) {
          scaled += 1.0 / v.particles.inv_mass[q] > v.particles.mass[q];
          mass += v.particles.mass[q];
        }
        writer->set_run(run_key::mass_scaled_particles, std::to_string(scaled));
        writer->set_run(run_key::mass_scaling_added_fraction, exact_text(added_inertial_mass(v.particles) / mass));
      }
      writer->set_run(run_key::wall_seconds, exact_text(outcome.wall_seconds));
      writer->set_run(run_key::ended_at, now_utc());
      writer->set_run(run_key::status, outcome.status);  // last: the log is marked complete only now
      commit();
      end_alone();
      if (!writer->finish())
        std::cerr << "dem-sim: note: a reader had " << writer->path()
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
  writer->discard_pending();
  try {
    writer->set_run(run_key::status, outcome.status);
    writer->commit();
  } catch (const events::LogError&) {
  }
  if (dom) dom->abort_all("dem-sim: " + outcome.status);
  return outcome;
}

namespace {

// The new log with the run's start: its keys, the first snapshot and macro row of the whole world
// `v`, and the first checkpoint.
std::unique_ptr<events::LogWriter> start_log(const PreparedRun& run, const RunOptions& opt, const World& v,
                                             const std::string& first_state) {
  auto writer = events::LogWriter::create(opt.out, opt.overwrite);
  // Until the first commit is in, the log is RUN.db.partial: a failure (or a kill) leaves
  // nothing under the requested name, and an old log replaced with --force is still there.
  try {
    if (opt.log_max_pages > 0) writer->limit_pages(opt.log_max_pages);
    write_start_keys(*writer, run, v);
    events::SnapshotInfo info;
    std::vector<events::SnapshotParticle> sp;
    std::vector<events::SnapshotContact> scon;
    std::vector<events::SnapshotBond> sb;
    measure_snapshot(v, run.box, run.sim->effects(), run.scene.output.snapshot_contacts, info, sp, scon, sb);
    writer->add_snapshot(info, sp, scon, sb);
    writer->add_macro(measure_macro(v, run.box, run.sim->effects()));
    if (!first_state.empty()) writer->add_checkpoint(v.step, v.time, first_state);
    writer->commit();
  } catch (...) {
    writer.reset();  // removes the .partial file
    throw;
  }
  return writer;
}

}  // namespace

RunOutcome execute_run(PreparedRun& run, const RunOptions& opt) {
  Simulation& sim = *run.sim;
  Domain* const dom = sim.domain();
  // Split across MPI ranks, the root writes the log; every rank takes part in the gathers (the
  // checkpoint's first: it reuses the gathered world's room).
  const std::string first_state = run.scene.output.checkpoint_every_steps > 0 ? sim.save_state() : "";
  std::unique_ptr<events::LogWriter> writer;
  {
    const Simulation::WholeView whole = sim.whole();
    if (!dom || dom->root()) writer = start_log(run, opt, whole.world, first_state);
  }
  return run_steps(run, writer.get(), opt);
}

}  // namespace dem
