// `dem-sim sweep --emit parallel | slurm` (sim/sweep/sweep_emit.cpp): the GNU parallel job list
// run for real by Debian's parallel (--joblog, --resume; a point cut back as a killed run is
// resumed by its --continue line), and the Slurm array's task run by hand, without a
// controller, to kill and resume a point at will (tests/slurm_array.sh submits the whole array to
// a real one-node Slurm).
#include <sqlite3.h>
#include <sys/wait.h>

#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "sweep_fixtures.h"
#include "tool_run.h"

namespace fs = std::filesystem;
using namespace dem::test;

namespace {

int shell(const std::string& cmd) {
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

std::string study(const std::string& name) {
  return write_sweep(name, "[vary]\ncrushing.strength_Pa = [3e7, 6e7, 9e7]\n");
}

std::size_t lines(const std::string& text) {
  std::size_t n = 0;
  for (char c : text) n += c == '\n';
  return n;
}

}  // namespace

TEST_CASE("sweep --emit parallel: GNU parallel runs the job list, skips what its joblog holds, and a killed point resumes",
          "[sweep][cli][parallel]") {
  REQUIRE(shell("command -v parallel >/dev/null") == 0);  // scripts/install-deps installs it
  const std::string file = study("par.toml"), dir = scratch("par");
  const auto r = run_tool(DEM_SIM_EXE, "sweep " + file + " --out " + dir + " --emit parallel --jobs 2", scratch("par.txt"));
  REQUIRE(r.status == 0);
  const std::string jobs = slurp(dir + "/jobs.txt");
  REQUIRE(lines(jobs) == 3);
  // The manifest dem-analyze --sweep reads the points by: a header and a line a point.
  CHECK(lines(slurp(dir + "/manifest.csv")) == 4);
  CHECK_THAT(jobs, Catch::Matchers::Contains(" run " + dir + "/points/p001/scene.toml --out " + dir +
                                             "/points/p001/run.db --continue --threads 1"));
  const std::string parallel = "OMP_WAIT_POLICY=passive parallel --jobs 2 --joblog " + dir + "/parallel.joblog --resume < " +
                               dir + "/jobs.txt";
  REQUIRE(shell(parallel) == 0);
  for (const std::string id : {"p000", "p001", "p002"})
    CHECK(query1(dir + "/points/" + id + "/run.db", "SELECT value FROM run WHERE key = 'status'") == "completed");
  CHECK(lines(slurp(dir + "/parallel.joblog")) == 4);  // a header and one line a job

  // p001 as a killed run leaves it (cut back to a checkpoint, 'running'), and not in the joblog:
  // the same parallel command runs only its line, which resumes it.
  const std::string p1 = dir + "/points/p001/run.db";
  const std::string events = query1(p1, "SELECT group_concat(x) FROM (SELECT step || kind || particle AS x FROM events ORDER BY id)");
  exec(p1, "DELETE FROM checkpoints WHERE step > 500; UPDATE run SET value = 'running' WHERE key = 'status'");
  {
    std::string log = slurp(dir + "/parallel.joblog"), kept;
    std::istringstream in(log);
    for (std::string l; std::getline(in, l);)
      if (l.find("/points/p001/") == std::string::npos) kept += l + "\n";
    std::ofstream(dir + "/parallel.joblog") << kept;
  }
  REQUIRE(shell(parallel) == 0);
  CHECK(query1(p1, "SELECT value FROM run WHERE key = 'status'") == "completed");
  CHECK(query1(p1, "SELECT group_concat(x) FROM (SELECT step || kind || particle AS x FROM events ORDER BY id)") == events);
  CHECK_THAT(slurp(dir + "/points/p001/dem-sim.txt"), Catch::Matchers::Contains("resumed from the checkpoint at step 500"));
  CHECK_THAT(slurp(dir + "/points/p000/dem-sim.txt"), !Catch::Matchers::Contains("resumed"));

  // The local mode picks up where parallel left: nothing to run.
  const auto local = run_tool(DEM_SIM_EXE, "sweep " + file + " --out " + dir, scratch("par-local.txt"));
  CHECK(local.status == 0);
  CHECK_THAT(local.err, Catch::Matchers::Contains("3 completed, 0 failed") && Catch::Matchers::Contains("0 to run"));
}

TEST_CASE("sweep --emit slurm: the array script's task runs its point in node-local scratch and copies the log back",
          "[sweep][cli][slurm]") {
  const std::string file = study("slurm.toml"), dir = scratch("slurm"), node = scratch("node-tmp");
  fs::create_directories(node);
  const auto r = run_tool(DEM_SIM_EXE, "sweep " + file + " --out " + dir + " --emit slurm --jobs 2 --threads-per-run 1",
                          scratch("slurm.txt"));
  REQUIRE(r.status == 0);
  CHECK(lines(slurp(dir + "/manifest.csv")) == 4);
  const std::string script = dir + "/sweep.sbatch";
  const std::string text = slurp(script);
  CHECK_THAT(text, Catch::Matchers::StartsWith("#!/bin/bash\n"));
  CHECK_THAT(text, Catch::Matchers::Contains("\n#SBATCH --array=0-2%2\n"));
  CHECK_THAT(text, Catch::Matchers::Contains("\n#SBATCH --cpus-per-task=1\n"));
  CHECK_THAT(text, Catch::Matchers::Contains("--continue"));
  CHECK(shell("bash -n " + script) == 0);
  CHECK((fs::status(script).permissions() & fs::perms::owner_exec) != fs::perms::none);
  // Not an array task: refused, nothing run.
  CHECK(shell("env -u SLURM_ARRAY_TASK_ID bash " + script + " 2>/dev/null") != 0);

  // Task 1 as Slurm would start it (on a node whose scratch is `node`).
  const std::string task = "SLURM_ARRAY_TASK_ID=1 DEM_SCRATCH=" + node + " bash " + script;
  REQUIRE(shell(task) == 0);
  const std::string db = dir + "/points/p001/run.db";
  CHECK(query1(db, "SELECT value FROM run WHERE key = 'status'") == "completed");
  CHECK_FALSE(fs::exists(db + "-wal"));
  CHECK(fs::is_empty(node));  // the scratch copy is gone
  CHECK_FALSE(fs::exists(dir + "/points/p000/run.db"));
  // Requeued, it finds its point completed and returns at once.
  REQUIRE(shell(task) == 0);
  CHECK_THAT(slurp(dir + "/points/p001/dem-sim.txt"), Catch::Matchers::Contains("already; nothing to do"));
  // A task whose point was killed mid-run resumes it from the log copied back.
  exec(db, "DELETE FROM checkpoints WHERE step > 500; UPDATE run SET value = 'running' WHERE key = 'status'");
  REQUIRE(shell(task) == 0);
  CHECK(query1(db, "SELECT value FROM run WHERE key = 'status'") == "completed");
  CHECK_THAT(slurp(dir + "/points/p001/dem-sim.txt"), Catch::Matchers::Contains("resumed from the checkpoint at step 500"));
}
