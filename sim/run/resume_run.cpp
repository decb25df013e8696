// `dem-sim resume`: a logged run continued from its last checkpoint, after checking that the
// checkpoint, the log and the scene it records agree.
#include <omp.h>

#include <map>
#include <memory>
#include <optional>
#include <tuple>

#include "core/number_text.h"
#include "core/state_io.h"
#include "log_reader.h"
#include "log_writer.h"
#include "run/run_parts.h"
#include "walls/walls.h"

namespace dem {

namespace run_key = events::run_key;

namespace {

bool resumable(const std::string& status, std::string& why) {
  if (status == "completed") why = "the run completed; there is nothing to resume";
  else if (status.rfind("stopped: unstable", 0) == 0)
    why = "the run stopped as numerically unstable (" + status +
          "); resuming would fail the same way: fix the scene and run it again";
  else return true;
  return false;
}

}  // namespace

RunOutcome resume_run(const std::string& path, const RunOptions& opt_in, ResumeReport* report,
                      std::unique_ptr<Domain> domain) {
  // Across MPI ranks the root reads and checks the log, and hands the others what they need to
  // build the same simulation: the run table's keys and the checkpoint.
  const bool root = !domain || domain->root();
  std::unique_ptr<events::LogWriter> writer;
  std::unique_ptr<const events::LogReader> log;
  std::map<std::string, std::string> keys;
  std::int64_t from = 0;
  double from_time = 0;
  std::optional<std::string> state;
  if (root) {
    // The writer first: it takes the log's lock, so no other dem-sim writes it meanwhile.
    writer = events::LogWriter::open_existing(path);
    // Closed before the run goes on (log.reset() below): an open reader would keep the finished
    // log in WAL mode.
    log = std::make_unique<const events::LogReader>(path);
    log->check_integrity();  // a damaged page is not continued on
    for (const auto& [k, v] : log->run()) keys[k] = v;
  }
  if (domain) {
    std::string all;
    for (const auto& [k, v] : keys) all += k + '\n' + std::to_string(v.size()) + '\n' + v;
    all = domain->from_root(all);
    keys.clear();
    for (std::size_t at = 0; at < all.size();) {
      const std::size_t a = all.find('\n', at), b = all.find('\n', a + 1);
      const std::size_t n = std::stoull(all.substr(a + 1, b - a - 1));
      keys[all.substr(at, a - at)] = all.substr(b + 1, n);
      at = b + 1 + n;
    }
  }
  auto key = [&](const std::string& k) -> std::string {
    auto it = keys.find(k);
    if (it == keys.end()) throw events::LogError(path + ": run." + k + " missing; cannot resume");
    return it->second;
  };
  std::string why;
  if (!resumable(key(run_key::status), why)) throw events::LogError(path + ": " + why);
  if (root) {
    const auto checkpoints = log->checkpoints();
    if (checkpoints.empty())
      throw events::LogError(path + ": no checkpoint to resume from (the run stopped before its first one, or ran "
                             "with output.checkpoint_every_steps = 0); run the scene again with --force");
    std::tie(from, from_time) = checkpoints.back();
    state = log->checkpoint_state(from);
    if (!state) throw events::LogError(path + ": checkpoint at step " + std::to_string(from) + " has vanished");
  }
  if (domain) {
    state = domain->from_root(root ? *state : std::string());
    from = std::stoll(domain->from_root(std::to_string(from)));
    from_time = std::stod(domain->from_root(exact_text(from_time)));
  }
  const std::string at = path + ": the checkpoint at step " + std::to_string(from);

  Scene scene = parse_scene(key(run_key::scene), key(run_key::scene_path));
  try {
    scene.seed = std::stoull(key(run_key::seed));
  } catch (const std::logic_error&) {
    throw events::LogError(path + ": run.seed is not an integer: " + key(run_key::seed));
  }
  const int recorded_threads = std::atoi(key(run_key::threads).c_str());
  RunOptions opt = opt_in;
  opt.out = path;
  if (opt.threads <= 0) opt.threads = recorded_threads > 0 ? recorded_threads : 1;
  omp_set_num_threads(opt.threads);

  PreparedRun run;
  run.scene = scene;
  try {
    run.box = {std::stod(key(run_key::box_x)), std::stod(key(run_key::box_y)), std::stod(key(run_key::H0))};
  } catch (const std::logic_error&) {
    throw events::LogError(path + ": run.box_x, box_y or H0 is not a number");
  }
  run.sample_origin = keys.count(run_key::sample) ? keys.at(run_key::sample) : "";
  try {
    auto [settings, world] = Simulation::read_state_world(*state);
    // Its own clock and the rows logged with it must agree with where the log files it: a blob
    // copied from another step would log its events a second time.
    if (world.step != from || world.time != from_time)
      throw events::LogError(at + " holds the state of step " + std::to_string(world.step) + " (t = " +
                             exact_text(world.time) + " s); refusing to resume from it");
    if (log)
      for (const events::MacroRow& m : log->macro())
        if (m.step == from && (m.particles != static_cast<std::int64_t>(world.particles.size()) ||
                               m.time != world.time || m.height != platen_height(world)))
          throw events::LogError(at + " disagrees with the macro row of its step (particles " +
                                 std::to_string(world.particles.size()) + " against " + std::to_string(m.particles) +
                                 "); refusing to resume from it");
    // The checkpoint must be of this scene's solver settings.
    if (const std::string other = differing_setting(settings, solver_settings(scene, settings.skin)); !other.empty())
      throw CheckpointError("checkpoint at step " + std::to_string(from) + " was saved with other solver settings than "
                            "run.scene gives: " + other);
    run.sim = std::make_unique<Simulation>(std::move(world), settings);
    add_scene_effects(run, scene, EffectStart::resumed);
    run.sim->load_state(*state);
  } catch (const CheckpointError& e) {
    throw events::LogError(path + ": " + e.what());
  }
  log.reset();
  if (domain) {
    if (const std::string why = effects_not_split(*run.sim); !why.empty())
      throw events::LogError(path + ": " + why + ": resume it in one process");
    run.sim->split_loaded(std::move(domain));
  }
  if (!root) return run_steps(run, nullptr, opt);

  const int resumes = keys.count(run_key::resumes) ? std::atoi(keys.at(run_key::resumes).c_str()) + 1 : 1;
  writer->set_run(run_key::status, "running");
  writer->set_run(run_key::resumes, std::to_string(resumes));
  writer->set_run(run_key::resumed_from_step, std::to_string(from));
  writer->set_run(run_key::resumed_at, now_utc());
  if (opt.threads != recorded_threads) writer->set_run(run_key::resumed_threads, std::to_string(opt.threads));
  const std::string ranks = run.sim->domain() ? std::to_string(run.sim->domain()->processes()) : "1";
  if (ranks != (keys.count(run_key::ranks) ? keys.at(run_key::ranks) : "1")) writer->set_run(run_key::resumed_ranks, ranks);
  for (const char* k : {run_key::steps, run_key::neighbour_builds, run_key::neighbour_local_updates, run_key::ended_at,
                        run_key::wall_seconds})
    writer->set_run(k, "");
  // Rows after the checkpoint go, in the same transaction that marks the log running again.
  writer->commit_truncating_after(from);
  if (opt.log_max_pages > 0) writer->limit_pages(opt.log_max_pages);
  if (report) {
    report->from_step = from;
    report->threads = opt.threads;
    report->recorded_threads = recorded_threads;
  }
  return run_steps(run, writer.get(), opt);
}

}  // namespace dem
