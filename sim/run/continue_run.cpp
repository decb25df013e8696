#include "run/continue_run.h"

#include <filesystem>

#include "log_manifest.h"
#include "log_reader.h"

namespace dem {

ContinueDecision decide_continue(const std::string& out, const Scene& scene) {
  ContinueDecision d;
  std::error_code ec;
  if (!std::filesystem::exists(out, ec)) return d;
  const auto keys = events::LogReader(out).run();
  auto key = [&](const std::string& k) {
    auto it = keys.find(k);
    return it == keys.end() ? std::string() : it->second;
  };
  if (key(events::run_key::scene) != scene.text || key(events::run_key::seed) != std::to_string(scene.seed))
    throw events::LogError(out + " is the log of another scene or seed than " + scene.path +
                           " (its run.scene or run.seed differ); --force replaces it");
  const std::string status = key(events::run_key::status);
  if (status == "completed") {
    d.action = ContinueAction::done;
  } else if (status.rfind("stopped: unstable", 0) == 0) {
    d.action = ContinueAction::stopped;
    d.reason = status;
  } else if (!events::LogReader(out).checkpoints().empty()) {
    d.action = ContinueAction::resume;  // killed ('running'), interrupted, or a log write that failed
  }
  return d;
}

}  // namespace dem
