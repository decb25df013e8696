// dem-sim: run a scene into an SQLite log, or check a scene and print what it resolves to.
//   dem-sim run SCENE.toml --out RUN.db [--set KEY=VALUE ...] [--threads N] [--seed S] [--force] [--progress PCT | --quiet] [--phases]
//   dem-sim resume RUN.db [--threads N] [--progress PCT | --quiet] [--phases]
//   dem-sim check SCENE.toml [--set KEY=VALUE ...]
//   dem-sim make-sample SCENE.toml [--out PACKING.txt] [--set KEY=VALUE ...] [--threads N] [--seed S] [--force]
//   dem-sim export RUN.db --format packing|lammps-dump|vtp --out FILE [--step S|last | --strain E] [--force]
//   dem-sim sweep SWEEP.toml --out DIR [--jobs N] [--threads-per-run T] [--retry-failed] [--emit parallel|slurm]
//   mpirun -np N dem-sim run ... (built with -DDEM_WITH_MPI=ON): one run split across N ranks
// Exit status: 0 completed, 1 the run stopped early (unstable, interrupted, the log could not
// be written), 2 bad input (scene, log, a log that cannot be resumed, a usage error).
#include <omp.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>

#include "log_export.h"
#include "log_writer.h"
#include "cli_checks.h"
#include "program.h"
#include "run/continue_run.h"
#include "run/runner.h"
#include "sample/packing.h"
#include "scene/scene_overrides.h"
#include "sweep/sweep.h"
#ifdef DEM_WITH_MPI
#include <mpi.h>

#include "distributed/slab_domain.h"
#endif

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();  // an option with no upper bound

// `dem-sim make-sample`: the sample alone, as every later run will load it.
int make_sample(const dem::Scene& scene, const std::string& out, bool force) {
  const dem::SampleSettings& s = scene.sample;
  if (!out.empty() && !force && std::filesystem::exists(out))
    throw dem::SceneError(out + " already exists; pass --force to overwrite");
  // --force replaces a packing file (or an empty file), nothing else: not the scene, not a device.
  if (!out.empty() && std::filesystem::exists(out)) {
    bool packing = std::filesystem::is_regular_file(out);  // opening a FIFO would wait
    if (packing) {
      std::ifstream in(out);
      std::string head;
      packing = !std::getline(in, head) || head.rfind("# H0", 0) == 0;
    }
    if (!packing) throw dem::SceneError(out + " is not a packing file; --force replaces only a packing file (or an empty file)");
    std::error_code ec;
    if (s.generator == "file" && std::filesystem::equivalent(out, s.file, ec))
      throw dem::SceneError(out + " is the packing file the scene reads");
  }
  const auto t0 = std::chrono::steady_clock::now();
  const bool tty = isatty(STDERR_FILENO);
  double last_line = 0;  // a log file gets a line every 30 s, a terminal one updated line
  const dem::MadeSample made = dem::make_scene_sample(scene, [&](const dem::PluviationInfo& p) {
    if (!tty && p.wall_seconds < last_line + 30) return;
    last_line = p.wall_seconds;
    std::fprintf(stderr, "%spluviation: t %.4f s (falls end by %.4f s)  force ratio %.2e  rms speed %.2e m/s  dt %.2e s  %.0f s   %s",
                 tty ? "\r" : "", p.time, p.min_time, p.force_ratio, p.rms_speed, p.dt, p.wall_seconds, tty ? "" : "\n");
  });
  const dem::Packing& pk = made.packing;
  if (s.generator == "pluviation") {
    const dem::PluviationInfo& info = made.pluviation;
    if (tty) std::fprintf(stderr, "\n");
    std::cout << "generator        pluviation, seed " << scene.seed << ", column " << info.column_height
              << " m, at rest after " << info.time << " s simulated, " << info.steps << " steps (last dt "
              << info.dt << " s), unbalanced force " << info.force_ratio << " of the weight, rms speed "
              << info.rms_speed << " m/s\n";
    if (s.seating_stress > 0)
      std::cout << "seated           under " << info.seating_stress << " Pa on a platen at " << info.seated_height
                << " m, at rest after " << info.seating_time << " s more; it followed the bed up while it was unloaded\n";
    if (info.unload_time > 0)
      std::cout << "unloaded         gravity off for " << info.unload_time << " s: mean contact force "
                << info.unloaded_contact_force << " N at the scene's stiffness (under gravity "
                << info.weight_contact_force << " N)\n";
    if (!made.materials.empty()) std::cout << "materials        " << made.materials << " ([[materials]] fraction)\n";
  } else {
    std::cout << "generator        " << made.origin << "\n";  // with the materials' counts, if any
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cout << "wall time        " << wall << " s\n"
            << "box              " << s.box_x << " x " << s.box_y << " m\n"
            << dem::describe(dem::packing_stats(pk, s.box_x, s.box_y));
  if (!out.empty()) {
    dem::write_packing_file(out, pk);
    std::cout << "written          " << out << "\n";
  }
  return 0;
}

}  // namespace

namespace {

// --phases: the stages of the step (core/step_phases.h; "changes" holds the rebuilds a change of
// the particle set makes, "rebuild" those the displacements call for) and the rest of the wall
// time: the log, the checks, the progress lines.
void print_phases(const dem::RunOutcome& r) {
  const double step_time = r.phases.total();
  std::printf("phases (wall s, share):");
  for (int k = 0; k < static_cast<int>(dem::StepPhase::count); ++k)
    std::printf(" %s %.3g (%.0f %%)", dem::kStepPhaseNames[k], r.phases.seconds[k],
                100 * r.phases.seconds[k] / r.wall_seconds);
  std::printf(", outside the step %.3g (%.0f %%)\n", r.wall_seconds - step_time,
              100 * (r.wall_seconds - step_time) / r.wall_seconds);
  std::printf("neighbour builds: %d, one every %.1f steps; local updates after crushes: %d\n", r.neighbour_builds,
              static_cast<double>(r.steps) / std::max(r.neighbour_builds, 1), r.neighbour_local_updates);
}

// The MPI ranks this dem-sim runs on (1 without mpirun, or in a build without MPI).
struct Ranks {
#ifdef DEM_WITH_MPI
  Ranks(int& argc, char**& argv) {
    MPI_Init(&argc, &argv);
    MPI_Comm_size(MPI_COMM_WORLD, &size);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  }
  ~Ranks() { MPI_Finalize(); }
  std::unique_ptr<dem::Domain> domain() const {
    return size > 1 ? std::make_unique<dem::SlabDomain>(MPI_COMM_WORLD) : nullptr;
  }
  // A rank that stops with an error alone would leave the others waiting for it: all end.
  int failed(int status) const {
    if (size > 1) MPI_Abort(MPI_COMM_WORLD, status);
    return status;
  }
#else
  int failed(int status) const { return status; }
  Ranks(int&, char**&) {}
  std::unique_ptr<dem::Domain> domain() const { return nullptr; }
#endif
  int size = 1, rank = 0;
};

}  // namespace

int main(int argc, char** argv) {
  const Ranks ranks(argc, argv);
  CLI::App app{"dem-sim: discrete element simulation of grain crushing and compaction bands", "dem-sim"};
  app.require_subcommand(1);
  std::string scene_path, out;
  int threads = omp_get_num_procs();
  std::int64_t seed = -1;
  bool force = false;
  // --set section.key=value, repeatable: applied to the scene's TOML before it is validated.
  std::vector<std::string> sets;
  auto set_option = [&](CLI::App* cmd) {
    cmd->add_option("--set", sets,
                    "set a scene key, e.g. --set crushing.strength_Pa=3e7 (a TOML value; repeatable); the log "
                    "keeps the resolved scene")
        ->allow_extra_args(false);
  };

  CLI::App* run = app.add_subcommand("run", "run a scene and write its event log");
  run->add_option("scene", scene_path, "scene file (TOML)")->required();
  run->add_option("--out", out, "the run log to write (SQLite)")->required();
  run->add_option("--threads", threads, "OpenMP threads (default: all cores)")->check(dem::events::within(1, kInf));
  run->add_option("--seed", seed, "overrides the scene's seed")->check(dem::events::within(0, kInf));
  run->add_flag("--force", force, "overwrite an existing log");
  bool keep_going = false;
  run->add_flag("--continue", keep_going,
                "if --out is already this scene's log: completed, nothing to do; interrupted, resume it (for "
                "batch jobs that may run twice: sweeps, requeued Slurm tasks)")
      ->excludes("--force");
  set_option(run);
  // Progress on stderr: a redrawn line on a terminal, else (a batch log) a plain line every 10 %.
  double progress_pct = 0;
  bool quiet = false;
  auto progress_options = [&](CLI::App* cmd) {
    auto* p = cmd->add_option("--progress", progress_pct,
                              "a plain progress line every PCT % of the run, terminal or not (default: a redrawn "
                              "line on a terminal, a line every 10 % otherwise)")
                  ->check(dem::events::within(0.1, 100));
    cmd->add_flag("--quiet", quiet, "no progress lines")->excludes(p);
  };
  bool phases = false;
  auto phases_option = [&](CLI::App* cmd) {
    cmd->add_flag("--phases", phases,
                  "at the end, the wall time of each stage of the step (summed over the steps) and the neighbour "
                  "builds: where a scene's time goes");
  };
  progress_options(run);
  phases_option(run);

  std::string resume_path;
  int resume_threads = 0;
  CLI::App* resume = app.add_subcommand("resume", "continue a run from the last checkpoint in its log");
  resume->add_option("log", resume_path, "the run log (SQLite) of a run that did not finish")->required();
  resume->add_option("--threads", resume_threads,
                     "OpenMP threads (default: the run's own; any count gives the same motion and events)")
      ->check(dem::events::within(1, kInf));
  progress_options(resume);
  phases_option(resume);

  CLI::App* check = app.add_subcommand("check", "validate a scene and print the resolved parameters");
  check->add_option("scene", scene_path, "scene file (TOML)")->required();
  check->add_option("--threads", threads, "OpenMP threads")->check(dem::events::within(1, kInf));
  check->add_option("--seed", seed, "overrides the scene's seed")->check(dem::events::within(0, kInf));
  set_option(check);

  std::string sample_out;
  CLI::App* make = app.add_subcommand(
      "make-sample", "build the scene's [sample] once, print its statistics, and save it as a packing file");
  make->add_option("scene", scene_path, "scene file (TOML)")->required();
  make->add_option("--out", sample_out, "packing file to write ('# H0' + 'x y z r', metres, 17 digits)");
  make->add_option("--threads", threads, "OpenMP threads (default: all cores)")->check(dem::events::within(1, kInf));
  make->add_option("--seed", seed, "overrides the scene's seed")->check(dem::events::within(0, kInf));
  make->add_flag("--force", force, "overwrite an existing packing file");
  set_option(make);

  // `dem-sim export`: the state at a step, rebuilt from a log, for another scene, LAMMPS or ParaView.
  dem::log_export::ExportOptions export_options;
  CLI::App* export_cmd = dem::log_export::add_export_command(app, export_options);
  std::string sweep_path, emit;
  dem::SweepOptions sweep_opt;
  CLI::App* sweep = app.add_subcommand("sweep", "run a parameter study: a base scene and [vary] lists (docs/SWEEPS.md)");
  sweep->add_option("sweep", sweep_path, "sweep file (TOML)")->required();
  sweep->add_option("--out", sweep_opt.out, "the study's folder: points/<id>/scene.toml and run.db, manifest.csv")->required();
  sweep->add_option("--jobs", sweep_opt.jobs, "points run at once (default 1)")->check(dem::events::within(1, kInf));
  sweep->add_option("--threads-per-run", sweep_opt.threads_per_run, "dem-sim --threads of each point (default 1)")
      ->check(dem::events::within(1, kInf));
  sweep->add_flag("--retry-failed", sweep_opt.retry_failed, "run failed points again from the start");
  sweep->add_option("--emit", emit, "write a job list instead of running: parallel (GNU parallel) or slurm (sbatch array)")
      ->check(CLI::IsMember({"parallel", "slurm"}));

  if (const int status = dem::cli::parse(app, argc, argv); status >= 0) return status;
  if (export_cmd->parsed()) return dem::log_export::run_export_command(export_options);
  if (ranks.size > 1 && !run->parsed() && !resume->parsed()) {
    if (ranks.rank == 0)
      std::cerr << "dem-sim: only `dem-sim run` and `dem-sim resume` run across MPI ranks; run the others in one process\n";
    return 2;
  }
  omp_set_num_threads(threads);
  // Past the file size limit (ulimit -f) a write then fails like one on a full disk, and the
  // run stops with its log consistent and a message, instead of dying of SIGXFSZ.
  std::signal(SIGXFSZ, SIG_IGN);
  auto set_progress = [&](dem::RunOptions& o) {
    using P = dem::RunOptions::Progress;
    o.progress = quiet ? P::none : progress_pct > 0 ? P::lines : isatty(STDERR_FILENO) ? P::live : P::lines;
    if (progress_pct > 0) o.progress_every = progress_pct / 100;
    o.time_phases = phases;
  };
  // The rate counts each step's live particles (a fragments run grows 8x), not the final count
  // times the steps.
  auto report = [&ranks, &phases](const std::string& log, const dem::RunOutcome& r) {
    if (ranks.rank > 0) return r.ok() ? 0 : 1;  // the root reports for all
    std::cout << "log: " << log << "\nstatus: " << r.status << "\nsteps: " << r.steps
              << "  wall: " << r.wall_seconds << " s  (" << r.particle_steps / r.wall_seconds
              << " particle-steps/s, each step's live particles; " << r.final_particles << " particles at the end)\n";
    if (phases) print_phases(r);
    if (r.ok()) return 0;
    std::cerr << "dem-sim: " << r.status << "\n";
    if (r.log_failed)
      std::cerr << "dem-sim: " << log << " holds every row up to step " << r.committed_step
                << " (its last commit); " << r.log_remedy << ", then: dem-sim resume " << log << "\n";
    return 1;
  };
  try {
    if (sweep->parsed()) {
      const dem::SweepPlan plan = dem::plan_sweep(sweep_path);  // every point validated first
      sweep_opt.dem_sim = std::filesystem::read_symlink("/proc/self/exe").string();
      std::filesystem::create_directories(sweep_opt.out);
      if (emit == "parallel") return dem::emit_parallel(plan, sweep_opt), 0;
      if (emit == "slurm") return dem::emit_slurm(plan, sweep_opt), 0;
      return dem::run_sweep_local(plan, sweep_opt);
    }
    auto resume_log = [&]() {
      dem::RunOptions options;
      options.threads = resume_threads;
      set_progress(options);
      dem::ResumeReport rep;
      const dem::RunOutcome r = dem::resume_run(resume_path, options, &rep, ranks.domain());
      if (ranks.rank > 0) return report(resume_path, r);
      std::cerr << "dem-sim: resumed from the checkpoint at step " << rep.from_step << " on " << rep.threads
                << " thread(s)";
      if (ranks.size > 1) std::cerr << " a rank, " << ranks.size << " ranks";
      if (rep.threads != rep.recorded_threads)
        std::cerr << " (the run used " << rep.recorded_threads
                  << ": the same motion and events; only the summed damping work, an energy-check figure, "
                     "differs at rounding level)";
      std::cerr << "\n";
      return report(resume_path, r);
    };
    if (resume->parsed()) return resume_log();
    std::vector<dem::SceneOverride> overrides;
    for (const std::string& s : sets) overrides.push_back(dem::parse_set_option(s, scene_path));
    dem::Scene scene = dem::load_scene(scene_path, overrides);
    if (seed >= 0) scene.seed = static_cast<std::uint64_t>(seed);
    if (make->parsed()) return make_sample(scene, sample_out, force);
    if (run->parsed() && keep_going) {
      const dem::ContinueDecision d = dem::decide_continue(out, scene);
      if (d.action == dem::ContinueAction::done) {
        std::cout << "log: " << out << "\nstatus: completed (already; nothing to do)\n";
        return 0;
      }
      if (d.action == dem::ContinueAction::stopped) {
        std::cerr << "dem-sim: " << out << ": " << d.reason << " (not run again; --force runs it from the start)\n";
        return 1;
      }
      if (d.action == dem::ContinueAction::resume) {
        resume_path = out;  // on the run's own thread count: it ends as if never interrupted
        return resume_log();
      }
      force = true;  // no log, or one with no checkpoint to continue from
    }
    // Before the sample is built; across MPI ranks by the root only, which writes the log (another
    // rank would find the root's log being written).
    if (run->parsed() && ranks.rank == 0) dem::events::LogWriter::check_target(out, force);
    dem::PreparedRun prepared = dem::prepare_run(scene, ranks.domain());
    if (check->parsed()) {
      dem::describe_run(prepared, std::cout);
      return 0;
    }
    dem::RunOptions options;
    options.out = out;
    options.overwrite = force;
    options.threads = threads;
    set_progress(options);
    const dem::RunOutcome r = dem::execute_run(prepared, options);
    return report(out, r);
  } catch (const dem::SceneError& e) {
    std::cerr << "dem-sim: " << e.what() << "\n";
    return ranks.failed(2);
  } catch (const dem::events::LogError& e) {
    std::cerr << "dem-sim: " << e.what() << "\n";
    return ranks.failed(2);
  } catch (const std::bad_alloc&) {
    std::cerr << "dem-sim: out of memory before the run could start (the scene needs more than this machine or "
                 "ulimit -v allows)\n";
    return ranks.failed(2);
  } catch (const std::exception& e) {  // never a bare abort: say what went wrong
    std::cerr << "dem-sim: error: " << e.what() << "\n";
    return ranks.failed(2);
  }
}
