// `dem-sim run SCENE --out RUN.db --continue`: the one command line a batch job (a sweep's
// point, a requeued Slurm task, a GNU parallel job) can run again and again. What it does
// depends on the log already at RUN.db, which must be this scene's.
#pragma once
#include <string>

#include "scene/scene.h"

namespace dem {

enum class ContinueAction {
  run,      // no log yet (or one with no checkpoint): run from the start, replacing it
  resume,   // a log this scene's run left unfinished, with a checkpoint: dem-sim resume
  done,     // completed: nothing to do
  stopped,  // stopped for good (unstable): not run again, `reason` says why
};

struct ContinueDecision {
  ContinueAction action = ContinueAction::run;
  std::string reason;  // stopped: the run's status
};

// Throws events::LogError for a file that is not a log, or the log of another scene or seed.
ContinueDecision decide_continue(const std::string& out, const Scene& scene);

}  // namespace dem
