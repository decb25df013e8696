// Turns a scene into a run: builds the sample and the simulation with the scene's effects
// (prepare_run), steps it to the end while writing the log (execute_run), or describes what
// it would do (describe_run, for `dem-sim check`).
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

class Crushing;

struct PreparedRun {
  Scene scene;
  BoxGeometry box;
  std::string sample_origin;       // how the sample was made
  std::unique_ptr<Simulation> sim;
  // Facts the effects found while the run was prepared (e.g. bonds_installed), as run-table
  // key/value pairs: `dem-sim check` prints them and the log's run table records them.
  std::vector<std::pair<std::string, std::string>> facts;
  const Crushing* crushing = nullptr;  // the crushing effect (owned by sim) when on: run facts
};

// Throws SceneError for a bad sample (file, packing).
PreparedRun prepare_run(const Scene& scene);

struct RunOptions {
  std::string out;         // the log to write
  bool overwrite = false;  // --force
  int threads = 1;
  bool progress = false;   // a progress line on stderr
  // Called after every step once its events are logged: lets tests compare the solver's own
  // state with what the log says.
  std::function<void(const Simulation&)> on_step;
};

struct RunOutcome {
  std::string status;      // "completed" or "stopped: <reason>"
  std::int64_t steps = 0;
  double wall_seconds = 0;
  bool ok() const { return status == "completed"; }
};

RunOutcome execute_run(PreparedRun& run, const RunOptions& options);
void describe_run(const PreparedRun& run, std::ostream& out);

}  // namespace dem
