// dem-sim: run a scene into an SQLite log, or check a scene and print what it resolves to.
//   dem-sim run SCENE.toml --out RUN.db [--threads N] [--seed S] [--force]
//   dem-sim resume RUN.db [--threads N]
//   dem-sim check SCENE.toml
// Exit status: 0 completed, 1 the run stopped early (unstable, interrupted, the log could not
// be written), 2 bad input (scene, log, or a log that cannot be resumed).
#include <omp.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <filesystem>
#include <iostream>

#include "log_writer.h"
#include "run/runner.h"

int main(int argc, char** argv) {
  CLI::App app{"dem-sim: discrete element simulation of grain crushing and compaction bands"};
  app.require_subcommand(1);
  std::string scene_path, out;
  int threads = omp_get_num_procs();
  std::int64_t seed = -1;
  bool force = false;

  CLI::App* run = app.add_subcommand("run", "run a scene and write its event log");
  run->add_option("scene", scene_path, "scene file (TOML)")->required();
  run->add_option("--out", out, "the run log to write (SQLite)")->required();
  run->add_option("--threads", threads, "OpenMP threads (default: all cores)")->check(CLI::PositiveNumber);
  run->add_option("--seed", seed, "overrides the scene's seed")->check(CLI::NonNegativeNumber);
  run->add_flag("--force", force, "overwrite an existing log");

  std::string resume_path;
  int resume_threads = 0;
  CLI::App* resume = app.add_subcommand("resume", "continue a run from the last checkpoint in its log");
  resume->add_option("log", resume_path, "the run log (SQLite) of a run that did not finish")->required();
  resume->add_option("--threads", resume_threads,
                     "OpenMP threads (default: the run's own; another count gives other results)")
      ->check(CLI::PositiveNumber);

  CLI::App* check = app.add_subcommand("check", "validate a scene and print the resolved parameters");
  check->add_option("scene", scene_path, "scene file (TOML)")->required();
  check->add_option("--threads", threads, "OpenMP threads")->check(CLI::PositiveNumber);
  check->add_option("--seed", seed, "overrides the scene's seed")->check(CLI::NonNegativeNumber);

  CLI11_PARSE(app, argc, argv);
  omp_set_num_threads(threads);
  auto report = [](const std::string& log, const dem::RunOutcome& r, std::size_t particles) {
    std::cout << "log: " << log << "\nstatus: " << r.status << "\nsteps: " << r.steps
              << "  wall: " << r.wall_seconds << " s  ("
              << static_cast<double>(r.steps) * static_cast<double>(particles) / r.wall_seconds
              << " particle-steps/s)\n";
    if (r.ok()) return 0;
    std::cerr << "dem-sim: " << r.status << "\n";
    if (r.log_failed)
      std::cerr << "dem-sim: " << log << " holds every row up to step " << r.committed_step
                << " (its last commit); free space or fix the directory, then: dem-sim resume " << log << "\n";
    return 1;
  };
  try {
    if (resume->parsed()) {
      dem::RunOptions options;
      options.threads = resume_threads;
      options.progress = isatty(STDERR_FILENO);
      dem::ResumeReport rep;
      const dem::RunOutcome r = dem::resume_run(resume_path, options, &rep);
      std::cerr << "dem-sim: resumed from the checkpoint at step " << rep.from_step << " on " << rep.threads
                << " thread(s)";
      if (rep.threads != rep.recorded_threads)
        std::cerr << " (the run used " << rep.recorded_threads << ": results differ from an uninterrupted run)";
      std::cerr << "\n";
      return report(resume_path, r, rep.particles);
    }
    dem::Scene scene = dem::load_scene(scene_path);
    if (seed >= 0) scene.seed = static_cast<std::uint64_t>(seed);
    if (run->parsed() && !force && std::filesystem::exists(out))
      throw dem::events::LogError(out + " already exists; pass --force to overwrite");
    dem::PreparedRun prepared = dem::prepare_run(scene);
    if (check->parsed()) {
      dem::describe_run(prepared, std::cout);
      return 0;
    }
    dem::RunOptions options;
    options.out = out;
    options.overwrite = force;
    options.threads = threads;
    options.progress = isatty(STDERR_FILENO);
    const dem::RunOutcome r = dem::execute_run(prepared, options);
    return report(out, r, prepared.sim->world().particles.size());
  } catch (const dem::SceneError& e) {
    std::cerr << "dem-sim: " << e.what() << "\n";
    return 2;
  } catch (const dem::events::LogError& e) {
    std::cerr << "dem-sim: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {  // never a bare abort: say what went wrong
    std::cerr << "dem-sim: error: " << e.what() << "\n";
    return 2;
  }
}
