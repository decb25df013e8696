// Turns a scene into a run: builds the sample and the simulation with the scene's effects
// (prepare_run), steps it to the end while writing the log (execute_run), continues a log
// from its last checkpoint (resume_run), or describes what it would do (describe_run, for
// `dem-sim check`).
#pragma once
#include <functional>
#include <iosfwd>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "core/simulation.h"
#include "measure/measurements.h"
#include "scene/scene.h"

namespace dem {

struct PreparedRun {
  Scene scene;
  BoxGeometry box;
  std::string sample_origin;       // how the sample was made
  std::unique_ptr<Simulation> sim;
  // Facts the effects found while the run was prepared (e.g. bonds_installed), as run-table
  // key/value pairs: `dem-sim check` prints them and the log's run table records them.
  RunFacts facts;
};

// Throws SceneError for a bad sample (file, packing). With a domain, the run is split across
// MPI ranks (core/domain.h): every rank prepares the whole sample, then keeps its share.
PreparedRun prepare_run(const Scene& scene, std::unique_ptr<Domain> domain = nullptr);

struct RunOptions {
  std::string out;         // the log to write
  bool overwrite = false;  // --force
  int threads = 0;         // resume: 0 = the run's own count (a run records what OpenMP uses)
  // Progress on stderr: none; one line redrawn twice a second (a terminal); or a plain line each
  // time another `progress_every` of the run is done (a batch log).
  enum class Progress { none, live, lines };
  Progress progress = Progress::none;
  double progress_every = 0.1;
  // Called after every step once its events are logged: lets tests compare the solver's own
  // state with what the log says.
  std::function<void(const Simulation&)> on_step;
  std::int64_t log_max_pages = 0;  // > 0: cap the log at this many pages, a full disk (tests)
  bool time_phases = false;        // --phases: sum each stage's wall time (RunOutcome::phases)
};

struct RunOutcome {
  std::string status;      // "completed" or "stopped: <reason>"
  std::int64_t steps = 0;
  double particle_steps = 0;      // the live particle count of each step run, summed (crushing changes it)
  std::size_t final_particles = 0;
  double wall_seconds = 0;
  std::int64_t committed_step = 0;  // the log holds every row up to this step
  bool log_failed = false;          // stopped because the log could not be written
  std::string log_remedy;           // then: what to fix before resuming (LogError::remedy)
  // With RunOptions::time_phases: the step's stages (this process's), and the neighbour builds
  // of these steps.
  PhaseTimes phases;
  int neighbour_builds = 0;
  int neighbour_local_updates = 0;
  bool ok() const { return status == "completed"; }
};

// Creates the log (refusing an existing one unless options.overwrite) and runs. Throws LogError
// if the log cannot be created or its first commit fails; then no file is left behind.
RunOutcome execute_run(PreparedRun& run, const RunOptions& options);

struct ResumeReport {
  std::int64_t from_step = 0;   // the checkpoint it continued from
  int threads = 0, recorded_threads = 0;
};
// Continues the run logged at `path` from its last checkpoint: the scene and seed come from
// the run table, the threads too unless options.threads > 0 (the same count gives the same
// results as a run never interrupted). Rows after the checkpoint are deleted first, in one
// transaction. Throws LogError (not resumable: completed, unstable, no checkpoint, a corrupt
// checkpoint, another dem-sim writing it) or SceneError (run.scene no longer valid).
// With a domain (MPI ranks), every rank calls it: the root reads the log, and each rank keeps
// its share of the checkpoint (any rank count resumes any checkpoint, one process's too).
RunOutcome resume_run(const std::string& path, const RunOptions& options, ResumeReport* report = nullptr,
                      std::unique_ptr<Domain> domain = nullptr);
void describe_run(const PreparedRun& run, std::ostream& out);

}  // namespace dem
