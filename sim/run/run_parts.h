// What the runner's rooms share: prepare_run.cpp (scene -> simulation), describe_run.cpp
// (`dem-sim check`), run_steps.cpp (the step loop and the log) and resume_run.cpp. Internal to
// sim/run/; the public face is run/runner.h.
#pragma once
#include <string>

#include "core/effect_settings.h"
#include "run/runner.h"

namespace dem {

namespace events {
class LogWriter;
}

// Wall-clock now, ISO 8601 UTC, for the run table.
std::string now_utc();
// [s] when the run ends: the loading's end strain reached, or [run] duration_s.
double end_time(const Scene& sc, const BoxGeometry& box);
double mean_diameter(const Particles& p);  // [m] over all particles
// The solver settings a scene gives; `sample_skin` [m] is the skin when the scene leaves it to
// the sample (prepare_run: 5 % of the smallest radius; resume: the checkpoint's own).
SolverSettings solver_settings(const Scene& scene, double sample_skin);
// The scene's effects, built and added to run.sim in the registry's order (prepare_run.cpp).
void add_scene_effects(PreparedRun& run, const Scene& scene, EffectStart start);
// Why a run across MPI ranks cannot take this simulation's effects yet (all but the bonds and
// crushing), naming them; "" when it can take them all.
std::string effects_not_split(const Simulation& sim);
// Steps the run from where it stands to its end, writing the log (run_steps.cpp); writer is
// null on the MPI ranks that do not write it.
RunOutcome run_steps(PreparedRun& run, events::LogWriter* writer, const RunOptions& opt);

}  // namespace dem
