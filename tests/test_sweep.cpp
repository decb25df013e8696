// `dem-sim sweep` (sim/sweep/): a 3 x 2 study of the tiny scene on 2 jobs, a kill -9 of the
// sweep mid-way and the same command again (every point ends as in the uninterrupted sweep,
// none run twice from the start), bad sweep files refused before anything runs, and
// dem-analyze --sweep's summary and headline figures of the 3 x 2 study.
#include <signal.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>

#include "effects/crushing/crushing_settings.h"
#include "scene/scene.h"
#include "sweep_fixtures.h"
#include "tool_run.h"

namespace fs = std::filesystem;
using namespace dem;
using namespace dem::test;

namespace {

// Checkpoints in a log another process is writing; 0 while it cannot be read (busy, not yet WAL).
int checkpoints_in(const std::string& db_path) {
  sqlite3* db = nullptr;
  int n = 0;
  if (sqlite3_open_v2(db_path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK) {
    sqlite3_stmt* s = nullptr;
    if (sqlite3_prepare_v2(db, "SELECT count(*) FROM checkpoints", -1, &s, nullptr) == SQLITE_OK &&
        sqlite3_step(s) == SQLITE_ROW)
      n = sqlite3_column_int(s, 0);
    sqlite3_finalize(s);
  }
  sqlite3_close(db);
  return n;
}

// manifest.csv as rows of fields (no quoting in these tests' values).
std::vector<std::vector<std::string>> manifest(const std::string& dir) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(slurp(dir + "/manifest.csv"));
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> f;
    std::istringstream l(line);
    for (std::string x; std::getline(l, x, ',');) f.push_back(x);
    if (!line.empty() && line.back() == ',') f.emplace_back();
    rows.push_back(f);
  }
  return rows;
}

std::string sweep_args(const std::string& file, const std::string& dir, const std::string& more = "") {
  return "sweep " + file + " --out " + dir + " " + more;
}

// What a point's log holds that the run's physics decides: events, macro rows, the final state.
std::vector<std::string> outcome(const std::string& db) {
  std::vector<std::string> o = column(db, "SELECT step || ' ' || kind || ' ' || particle || ' ' || quote(value) FROM events ORDER BY id");
  for (const auto& m : column(db, "SELECT step || ' ' || quote(stress_zz) || ' ' || quote(porosity) FROM macro ORDER BY step")) o.push_back(m);
  o.push_back(column(db, "SELECT hex(state) FROM checkpoints ORDER BY step DESC LIMIT 1")[0]);
  o.push_back(column(db, "SELECT value FROM run WHERE key = 'status'")[0]);
  return o;
}

const char* kStudy = "[vary]\ncrushing.strength_Pa = [3e7, 6e7, 9e7]\nseed = [5, 6]\n";

}  // namespace

TEST_CASE("a 3 x 2 sweep on 2 jobs runs every point once with the values its manifest row and its own log give",
          "[sweep][cli]") {
  const std::string file = write_sweep("study.toml", kStudy), dir = scratch("study");
  const auto r = run_tool(DEM_SIM_EXE, sweep_args(file, dir, "--jobs 2"), scratch("study.txt"));
  INFO(r.err);
  REQUIRE(r.status == 0);
  const auto rows = manifest(dir);
  REQUIRE(rows.size() == 7);
  CHECK(rows[0] == std::vector<std::string>{"id", "crushing.strength_Pa", "seed", "status", "reason"});
  const std::vector<std::pair<double, int>> want = {{3e7, 5}, {3e7, 6}, {6e7, 5}, {6e7, 6}, {9e7, 5}, {9e7, 6}};
  for (std::size_t i = 0; i < 6; ++i) {
    const auto& row = rows[i + 1];
    INFO(row[0]);
    CHECK(row[0] == "p00" + std::to_string(i));
    CHECK(std::stod(row[1]) == want[i].first);
    CHECK(std::stoi(row[2]) == want[i].second);
    CHECK(row[3] == "completed");
    const std::string db = dir + "/points/" + row[0] + "/run.db";
    const Scene logged = parse_scene(column(db, "SELECT value FROM run WHERE key = 'scene'")[0], "logged.toml");
    CHECK(logged.find<CrushingSettings>()->strength == want[i].first);
    CHECK(column(db, "SELECT value FROM run WHERE key = 'seed'")[0] == std::to_string(want[i].second));
    CHECK(column(db, "SELECT value FROM run WHERE key = 'status'")[0] == "completed");
    CHECK(slurp(dir + "/points/" + row[0] + "/scene.toml") == logged.text);
  }
  // dem-analyze --sweep: one row a point, its values and the scalars of its summary.json.
  const std::string out = scratch("study-summary");
  const auto a = run_tool(DEM_ANALYZE_EXE, "--sweep " + dir + " --out " + out, scratch("summary.txt"));
  INFO(a.err);
  REQUIRE(a.status == 0);
  const std::string sdb = out + "/summary.db";
  CHECK(column(sdb, "SELECT count(*) FROM points")[0] == "6");
  for (std::size_t i = 0; i < 6; ++i) {
    const std::string id = "p00" + std::to_string(i), db = dir + "/points/" + id + "/run.db";
    INFO(id);
    const std::string where = " FROM points WHERE id = '" + id + "'";
    CHECK(std::stod(column(sdb, "SELECT \"crushing.strength_Pa\"" + where)[0]) == want[i].first);
    CHECK(column(sdb, "SELECT seed" + where)[0] == std::to_string(want[i].second) + ".0");
    CHECK(column(sdb, "SELECT status" + where)[0] == "completed");
    CHECK(column(sdb, "SELECT CAST(\"counts.crushes\" AS INTEGER)" + where)[0] ==
          column(db, "SELECT count(*) FROM events WHERE kind = 'crush'")[0]);
    CHECK(std::stod(column(sdb, "SELECT \"run.H0_m\"" + where)[0]) ==
          Approx(std::stod(column(db, "SELECT value FROM run WHERE key = 'H0'")[0])).epsilon(1e-6));  // summary.json's digits
  }
  CHECK(column(sdb, "SELECT count(*) FROM (SELECT DISTINCT \"counts.crushes\" FROM points)")[0] != "1");  // the strength shows
  const std::string csv = slurp(out + "/summary.csv");
  CHECK_THAT(csv, Catch::Matchers::StartsWith("id,crushing.strength_Pa,seed,status,"));
  CHECK(std::count(csv.begin(), csv.end(), '\n') == 7);
  CHECK(fs::exists(out + "/stress_strain_overlay.png"));
  // Each headline against the strength, the seeds grouped: a group's min, median and max are its
  // two points' own summary values (to the 10 digits summary.json and the CSV write).
  for (const std::string key : {"first_crush.stress_zz_Pa", "peak.stress_zz_Pa", "counts.crushes", "band.width_mean_diameters"}) {
    INFO(key);
    CHECK(fs::exists(out + "/headlines/" + key + ".png"));
    CHECK(fs::exists(out + "/headlines/" + key + ".svg"));
    std::istringstream in(slurp(out + "/headlines/" + key + ".csv"));
    std::string line;
    std::getline(in, line);
    CHECK(line == "series,crushing.strength_Pa,points,n," + key + ".min," + key + ".median," + key + ".max,ids");
    int groups = 0;
    while (std::getline(in, line)) {
      std::vector<std::string> f;
      std::istringstream l(line);
      for (std::string x; std::getline(l, x, ',');) f.push_back(x);
      REQUIRE(f.size() == 8);
      INFO(line);
      CHECK(std::stod(f[1]) == want[2 * groups].first);  // ascending strength, as the points are
      CHECK(f[2] == "2");
      const std::vector<std::string> v =
          column(sdb, "SELECT \"" + key + "\" FROM points WHERE \"crushing.strength_Pa\" = " + f[1] +
                          " AND \"run.status\" = 'completed' AND \"" + key + "\" IS NOT NULL ORDER BY 1");
      REQUIRE(std::to_string(v.size()) == f[3]);
      if (!v.empty()) {  // of one or two values the median is the mean of the least and the greatest
        CHECK(std::stod(f[4]) == Approx(std::stod(v.front())).epsilon(1e-9));
        CHECK(std::stod(f[5]) == Approx((std::stod(v.front()) + std::stod(v.back())) / 2).epsilon(1e-9));
        CHECK(std::stod(f[6]) == Approx(std::stod(v.back())).epsilon(1e-9));
      }
      ++groups;
    }
    CHECK(groups == 3);
  }

  // The same command again has nothing to do and says so.
  const auto again = run_tool(DEM_SIM_EXE, sweep_args(file, dir, "--jobs 2"), scratch("again.txt"));
  CHECK(again.status == 0);
  CHECK_THAT(again.err, Catch::Matchers::Contains("6 completed, 0 failed") && Catch::Matchers::Contains("0 to run"));
}

TEST_CASE("a sweep killed with -9 mid-way, run again, ends as the uninterrupted sweep, no point run twice from the start",
          "[sweep][cli][resume]") {
  // A slower platen than the tiny scene's: 20000 steps, a checkpoint every 500, so the kill lands mid-run.
  const std::string file = write_sweep("kill.toml", "[set]\nloading.platen_velocity_m_s = 0.006\n"
                                                    "[vary]\ncrushing.strength_Pa = [3e7, 6e7, 9e7]\n");
  const std::string ref = scratch("kill-ref"), dir = scratch("kill");
  REQUIRE(run_tool(DEM_SIM_EXE, sweep_args(file, ref, "--jobs 2"), scratch("kill-ref.txt")).status == 0);

  const pid_t pid = fork();
  if (pid == 0) {
    const std::string out = scratch("kill-1.txt");
    freopen(out.c_str(), "w", stderr);
    freopen("/dev/null", "w", stdout);
    execl(DEM_SIM_EXE, DEM_SIM_EXE, "sweep", file.c_str(), "--out", dir.c_str(), "--jobs", "2", nullptr);
    _exit(127);
  }
  // Mid-way: a point completed, and every running one has a checkpoint in its log (one killed
  // before its first has nothing to resume, and runs again from the start).
  bool mid = false;
  for (int i = 0; i < 3000 && !mid; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    if (!fs::exists(dir + "/manifest.csv")) continue;
    // Read from the logs themselves: the manifest says "running" until the sweep reaps a child,
    // which on a loaded machine can be after its log completed.
    int completed = 0, cut_able = 0;
    for (const std::string id : {"p000", "p001", "p002"}) {
      const std::string db = dir + "/points/" + id + "/run.db";
      if (!fs::exists(db) || checkpoints_in(db) == 0) continue;
      const bool done = column(db, "SELECT value FROM run WHERE key = 'status'")[0] == "completed";
      completed += done;
      cut_able += !done;
    }
    mid = completed >= 1 && cut_able >= 1;
  }
  kill(pid, SIGKILL);
  int ws = 0;
  waitpid(pid, &ws, 0);
  REQUIRE(mid);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // its runs die with it (PR_SET_PDEATHSIG)
  // A point the sweep started between the last look and the kill has a log but no checkpoint
  // yet: it runs again from the start (two starts, no resume). On a loaded machine that happens.
  std::map<std::string, int> starts_expected;
  for (const std::string id : {"p000", "p001", "p002"}) {
    const std::string point = dir + "/points/" + id, db = point + "/run.db";
    const bool started = fs::exists(point + "/dem-sim.txt") &&
                         slurp(point + "/dem-sim.txt").find("== dem-sim run") != std::string::npos;
    const bool has_log = fs::exists(db);
    const bool completed = has_log && column(db, "SELECT value FROM run WHERE key = 'status'")[0] == "completed";
    const bool cut_before_checkpoint = started && !completed && (!has_log || checkpoints_in(db) == 0);
    starts_expected[id] = cut_before_checkpoint ? 2 : 1;
  }

  const auto r = run_tool(DEM_SIM_EXE, sweep_args(file, dir, "--jobs 2"), scratch("kill-2.txt"));
  INFO(r.err);
  REQUIRE(r.status == 0);
  int resumed = 0;
  for (const std::string id : {"p000", "p001", "p002"}) {
    INFO(id);
    const std::string txt = slurp(dir + "/points/" + id + "/dem-sim.txt");
    auto count = [&](const std::string& s) {
      int n = 0;
      for (auto at = txt.find(s); at != std::string::npos; at = txt.find(s, at + 1)) ++n;
      return n;
    };
    const int starts = count("== dem-sim run"), resumes = count("resumed from the checkpoint at step");
    CHECK(starts - resumes == starts_expected.at(id));
    resumed += resumes;
    CHECK(outcome(dir + "/points/" + id + "/run.db") == outcome(ref + "/points/" + id + "/run.db"));
  }
  CHECK(resumed >= 1);
  CHECK(manifest(dir) == manifest(ref));
}

TEST_CASE("a bad sweep file is refused before anything runs, naming the key", "[sweep][cli]") {
  struct Case {
    std::string body, message;
  };
  const std::vector<Case> cases = {
      {"[vary]\ncrushing.strengh_Pa = [3e7, 6e7]\n",
       "[vary] crushing.strengh_Pa = 30000000.0: crushing.strengh_Pa: unknown key; did you mean crushing.strength_Pa?"},
      {"[vary]\ncrushing.strength_Pa = []\n", ": vary.crushing.strength_Pa: an empty list (give at least one value)"},
      {"[vary]\ncrushing.strength_Pa = [3e7, \"high\"]\n",
       "[vary] crushing.strength_Pa = 'high': crushing.strength_Pa: expected a number"},
      {"[vary]\ncrushing.strength_Pa = 3e7\n", ": vary.crushing.strength_Pa: expected a list of values, e.g. [3e7, 6e7]"},
      {"[vary]\nsample.count = [30, 40.5]\n", "[vary] sample.count = 40.5: sample.count: expected an integer"},
      {"jobs = 2\n[vary]\nseed = [1, 2]\n", ": jobs: unknown key"},
      {"[vary]\nseed = [1, 2]\n[sett]\nseed = 3\n", ": sett: unknown section; did you mean set?"},
      {"zip = [[\"seed\", \"crushing.strength_Pa\"]]\n[vary]\nseed = [1, 2]\ncrushing.strength_Pa = [3e7]\n",
       ": zip: \"crushing.strength_Pa\" has 1 values and \"seed\" 2: a zip group's lists go together, value by value"},
  };
  for (const Case& c : cases) {
    INFO(c.body);
    const std::string file = write_sweep("bad.toml", c.body), dir = scratch("bad");
    const auto r = run_tool(DEM_SIM_EXE, sweep_args(file, dir), scratch("bad.txt"));
    CHECK(r.status == 2);
    CHECK_THAT(r.err, Catch::Matchers::StartsWith("dem-sim: " + file) && Catch::Matchers::Contains(c.message));
    CHECK_FALSE(fs::exists(dir));
  }
}
