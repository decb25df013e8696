// `dem-sim sweep SWEEP.toml --out DIR`: a parameter study's points (sweep_plan.h) written as
// DIR/points/<id>/scene.toml, then run here as child dem-sim processes (sweep_local.cpp) or
// handed to GNU parallel or Slurm as job lists (sweep_emit.cpp). Every mode runs the same
// command line per point, `dem-sim run <point>/scene.toml --out <point>/run.db --continue`, so
// any of them can pick up what another left. DIR/manifest.csv: id, the values, status, reason.
#pragma once
#include <map>
#include <string>
#include <vector>

#include "sweep/sweep_plan.h"

namespace dem {

struct SweepOptions {
  std::string out;          // DIR
  int jobs = 1;             // points at once
  int threads_per_run = 1;  // dem-sim --threads of each point
  bool retry_failed = false;
  std::string dem_sim;      // the dem-sim binary the points run (this one)
};

struct PointState {
  std::string status = "pending";  // pending, running, completed, failed, interrupted
  std::string reason;              // failed / interrupted: why
};

// Writes DIR/sweep.toml (the sweep file as given) and every point's scene.toml. Throws
// SceneError if DIR holds another study's points (a scene that differs, a point too many).
void write_points(const SweepPlan& plan, const std::string& dir);
std::string point_dir(const std::string& dir, const SweepPoint& p);
// The point's command line (arguments after the binary), shared by every mode.
std::vector<std::string> point_command(const SweepOptions& o, const SweepPoint& p, bool force);
std::map<std::string, PointState> read_manifest(const std::string& dir);
void write_manifest(const SweepPlan& plan, const std::string& dir, const std::map<std::string, PointState>& states);

// Runs the points not yet completed, `jobs` at once; exit status: 0 every point completed, 1
// some failed or were interrupted (the same command again continues them).
int run_sweep_local(const SweepPlan& plan, const SweepOptions& o);
// Writes DIR/jobs.txt (GNU parallel) or DIR/sweep.sbatch (Slurm) and prints how to run it.
void emit_parallel(const SweepPlan& plan, const SweepOptions& o);
void emit_slurm(const SweepPlan& plan, const SweepOptions& o);

}  // namespace dem
