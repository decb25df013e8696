// A run's log survives faults: dem-sim killed (-9) at random moments leaves a log that opens,
// passes integrity_check, holds a prefix of the uninterrupted run's rows and says 'running';
// `dem-sim resume` then reaches the uninterrupted run's events, macro rows and final state
// bit for bit. Also: determinism row for row, a full disk, a read-only directory, resume
// refusals. The scene (tests/scenes/robust-small.toml) has bonds and crushing, every stateful
// effect there is.
#include <signal.h>
#include <sqlite3.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <random>
#include <thread>

#include "effects/bonds/parallel_bonds.h"
#include "core/simulation.h"
#include "core/state_io.h"
#include "effects/crushing/crushing.h"
#include "log_reader.h"
#include "log_writer.h"
#include "program.h"
#include "run/runner.h"
#include "scene/scene.h"
#include "tool_run.h"

namespace fs = std::filesystem;
using namespace dem;

namespace {

const std::string kScene = std::string(DEM_SOURCE_DIR) + "/tests/scenes/robust-small.toml";

std::string scratch(const std::string& name) {
  fs::create_directories(DEM_TEST_SCRATCH);
  const std::string p = std::string(DEM_TEST_SCRATCH) + "/" + name;
  for (const char* s : {"", "-wal", "-shm"}) fs::remove(p + s);
  return p;
}

// Every row of a table, each value exactly (reals by their bits, blobs whole), in key order.
std::vector<std::string> rows(const std::string& db_path, const std::string& table, const std::string& order) {
  sqlite3* db = nullptr;
  REQUIRE(sqlite3_open_v2(db_path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK);
  sqlite3_stmt* s = nullptr;
  const std::string sql = "SELECT * FROM " + table + " ORDER BY " + order;
  REQUIRE(sqlite3_prepare_v2(db, sql.c_str(), -1, &s, nullptr) == SQLITE_OK);
  std::vector<std::string> out;
  while (sqlite3_step(s) == SQLITE_ROW) {
    std::string row;
    for (int c = 0; c < sqlite3_column_count(s); ++c) {
      switch (sqlite3_column_type(s, c)) {
        case SQLITE_INTEGER: row += std::to_string(sqlite3_column_int64(s, c)); break;
        case SQLITE_FLOAT: {
          const double d = sqlite3_column_double(s, c);
          std::uint64_t bits;
          std::memcpy(&bits, &d, sizeof bits);
          row += 'f';
          row += std::to_string(bits);
          break;
        }
        case SQLITE_NULL: row += "NULL"; break;
        default:
          row += std::string(static_cast<const char*>(sqlite3_column_blob(s, c)),
                             static_cast<std::size_t>(sqlite3_column_bytes(s, c)));
      }
      row += '|';
    }
    out.push_back(std::move(row));
  }
  sqlite3_finalize(s);
  sqlite3_close(db);
  return out;
}

std::string query1(const std::string& db_path, const std::string& sql) {
  sqlite3* db = nullptr;
  REQUIRE(sqlite3_open_v2(db_path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK);
  sqlite3_stmt* s = nullptr;
  std::string out = "(no row)";
  if (sqlite3_prepare_v2(db, sql.c_str(), -1, &s, nullptr) == SQLITE_OK && sqlite3_step(s) == SQLITE_ROW) {
    const unsigned char* t = sqlite3_column_text(s, 0);
    out = t ? reinterpret_cast<const char*>(t) : "NULL";
  } else {
    out = std::string("(error) ") + sqlite3_errmsg(db);
  }
  sqlite3_finalize(s);
  sqlite3_close(db);
  return out;
}

bool is_prefix(const std::vector<std::string>& a, const std::vector<std::string>& b) {
  return a.size() <= b.size() && std::equal(a.begin(), a.end(), b.begin());
}

// The tables a resumed run must reproduce exactly, with their keys.
const std::vector<std::pair<std::string, std::string>> kTables = {
    {"events", "id"},
    {"macro", "step"},
    {"snapshots", "step"},
    {"snapshot_particles", "step, id"},
    {"snapshot_contacts", "step, a, b"},
    {"snapshot_bonds", "step, a, b"},
    {"checkpoints", "step"},  // includes the final state, byte for byte
};

// Starts dem-sim with these arguments (stdout and stderr to `log_file`); returns its pid.
// `limit`: a resource limit for it (setrlimit), e.g. {RLIMIT_FSIZE, bytes}.
pid_t spawn(const std::vector<std::string>& args, const std::string& log_file, uid_t as_user = 0,
            std::optional<std::pair<int, rlim_t>> limit = std::nullopt) {
  const pid_t pid = fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    std::FILE* f = std::fopen(log_file.c_str(), "w");
    if (f) {
      dup2(fileno(f), 1);
      dup2(fileno(f), 2);
    }
    if (as_user != 0 && setuid(as_user) != 0) _exit(99);
    if (limit) {
      const rlimit r{limit->second, limit->second};
      if (setrlimit(limit->first, &r) != 0) _exit(97);
    }
    std::vector<char*> argv;
    std::string exe = DEM_SIM_EXE;
    argv.push_back(exe.data());
    std::vector<std::string> copy = args;
    for (std::string& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(exe.c_str(), argv.data());
    _exit(98);
  }
  return pid;
}

int wait_exit(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

// Runs dem-sim to its end; returns the exit code.
int dem_sim(const std::vector<std::string>& args, const std::string& log_file) {
  return wait_exit(spawn(args, log_file));
}

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// Waits until `file` exists or the process ends; returns false if it ended.
bool wait_for_file(pid_t pid, const std::string& file) {
  int status = 0;
  while (!fs::exists(file)) {
    if (waitpid(pid, &status, WNOHANG) == pid) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return true;
}

// Sends `sig` after `seconds` unless the process ended first; reaps it.
void kill_after(pid_t pid, double seconds, int sig) {
  const auto until = Clock::now() + std::chrono::duration<double>(seconds);
  int status = 0;
  while (Clock::now() < until) {
    if (waitpid(pid, &status, WNOHANG) == pid) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  kill(pid, sig);
  waitpid(pid, &status, 0);
}

// A log cut off at any moment: sound, marked running, and a prefix of the reference. After a
// Ctrl-C (`interrupted`) it says so, and has one macro row of its own, at the step it stopped.
void check_cut_log(const std::string& db, const std::string& ref, bool interrupted) {
  CHECK(query1(db, "PRAGMA integrity_check") == "ok");
  const std::string status = query1(db, "SELECT value FROM run WHERE key = 'status'");
  INFO("status " << status);
  CHECK((status == "running" || status == "completed" || (interrupted && status == "stopped: interrupted")));
  CHECK(is_prefix(rows(db, "events", "id"), rows(ref, "events", "id")));
  if (!interrupted) CHECK(is_prefix(rows(db, "macro", "step"), rows(ref, "macro", "step")));
}

}  // namespace

TEST_CASE("dem-sim killed at random moments leaves a sound log, and resume reaches the uninterrupted run exactly",
          "[robust][crash][resume]") {
  const std::string ref = scratch("ref.db");
  // How long the stepping takes, from the moment the log appears (after the sample is made).
  double t_ref = 0;
  {
    const pid_t pid = spawn({"run", kScene, "--out", ref, "--threads", "1"}, ref + ".out");
    REQUIRE(wait_for_file(pid, ref));
    const auto t0 = Clock::now();
    REQUIRE(wait_exit(pid) == 0);
    t_ref = seconds_since(t0);
  }
  const auto ref_events = rows(ref, "events", "id");
  REQUIRE(ref_events.size() > 100);
  CHECK(std::stoi(query1(ref, "SELECT count(*) FROM events WHERE kind = 'bond_break'")) > 0);
  CHECK(std::stoi(query1(ref, "SELECT count(*) FROM events WHERE kind = 'crush'")) > 0);

  std::random_device rd;
  const unsigned seed = rd();
  std::mt19937 rng(seed);
  INFO("kill-time seed " << seed << ", reference run " << t_ref << " s");
  std::uniform_real_distribution<double> when(0.0, 0.9);
  int resumed = 0;
  for (int trial = 0; trial < 4; ++trial) {
    const std::string db = scratch("killed-" + std::to_string(trial) + ".db");
    const double delay = when(rng) * t_ref;
    // Trial 3 is a Ctrl-C (SIGINT): the run stops cleanly, with a checkpoint at that step.
    const int sig = trial == 3 ? SIGINT : SIGKILL;
    INFO("trial " << trial << ": signal " << sig << " after " << delay << " s");
    const pid_t pid = spawn({"run", kScene, "--out", db, "--threads", "1"}, db + ".out");
    REQUIRE(wait_for_file(pid, db));
    kill_after(pid, delay, sig);
    check_cut_log(db, ref, sig == SIGINT);
    if (query1(db, "SELECT count(*) FROM checkpoints") == "0") continue;

    // Every other trial kills the resume too, then resumes again.
    if (trial % 2 == 1) {
      const pid_t again = spawn({"resume", db}, db + ".resume1.out");
      kill_after(again, 0.05 + when(rng) * t_ref * 0.5, SIGKILL);
      check_cut_log(db, ref, sig == SIGINT);
    }
    if (query1(db, "SELECT value FROM run WHERE key = 'status'") != "completed") {
      const int rc = dem_sim({"resume", db}, db + ".resume.out");
      INFO(slurp(db + ".resume.out"));
      REQUIRE(rc == 0);
      ++resumed;
    }
    CHECK(query1(db, "PRAGMA integrity_check") == "ok");
    CHECK(query1(db, "SELECT value FROM run WHERE key = 'status'") == "completed");
    for (const auto& [table, order] : kTables) {
      INFO(table);
      // A Ctrl-C leaves its own macro row, snapshot and checkpoint at the step it stopped.
      if (sig == SIGINT && table != "events") continue;
      CHECK(rows(db, table, order) == rows(ref, table, order));
    }
    if (sig == SIGINT)  // the final state all the same
      CHECK(query1(db, "SELECT hex(state) FROM checkpoints ORDER BY step DESC LIMIT 1") ==
            query1(ref, "SELECT hex(state) FROM checkpoints ORDER BY step DESC LIMIT 1"));
  }
  CHECK(resumed >= 2);
}

TEST_CASE("readers warn that a killed run's log is incomplete", "[robust][crash][cli]") {
  const std::string db = scratch("cut.db");
  REQUIRE(dem_sim({"run", kScene, "--out", db, "--threads", "1"}, db + ".out") == 0);
  // Cut it back as a kill would leave it: status running, rows up to a commit.
  {
    sqlite3* h = nullptr;
    REQUIRE(sqlite3_open(db.c_str(), &h) == SQLITE_OK);
    REQUIRE(sqlite3_exec(h, "UPDATE run SET value = 'running' WHERE key = 'status';"
                            "DELETE FROM events WHERE step > 6000; DELETE FROM macro WHERE step > 6000;",
                         nullptr, nullptr, nullptr) == SQLITE_OK);
    sqlite3_close(h);
  }
  const std::string out = std::string(DEM_TEST_SCRATCH) + "/cut-analysis";
  std::string cmd = std::string(DEM_ANALYZE_EXE) + " " + db + " --out " + out + " --no-plots -q 2>" + out + ".err";
  std::system(cmd.c_str());
  CHECK_THAT(slurp(out + ".err"), Catch::Matchers::Contains("did not finish"));
  cmd = std::string(DEM_REPLAY_EXE) + " " + db + " --out " + out + "-replay --frames 2 --no-png --no-gif 2>" + out +
        ".replay.err";
  std::system(cmd.c_str());
  CHECK_THAT(slurp(out + ".replay.err"), Catch::Matchers::Contains("did not finish"));
}

TEST_CASE("the same scene, seed and thread count give the same event log, row for row", "[robust][determinism]") {
  const std::string a = scratch("det-a.db"), b = scratch("det-b.db");
  REQUIRE(dem_sim({"run", kScene, "--out", a, "--threads", "2"}, a + ".out") == 0);
  REQUIRE(dem_sim({"run", kScene, "--out", b, "--threads", "2"}, b + ".out") == 0);
  for (const auto& [table, order] : kTables) {
    INFO(table);
    CHECK(rows(a, table, order) == rows(b, table, order));
  }
  CHECK(rows(a, "events", "id").size() > 100);
  events::LogReader log(a);
  CHECK(log.run_value("seed") == "11");
  CHECK(log.run_value("threads") == "2");
  CHECK(log.run_value("program_version") == std::string(program_version()));  // with the commit
  CHECK(std::string(program_version()).rfind(std::string(DEM_VERSION) + " (", 0) == 0);
  CHECK(log.run_value("status") == "completed");
}

TEST_CASE("a full disk stops the run with a sound log up to its last commit, and resume finishes it",
          "[robust][disk-full][resume]") {
  // Also under mass scaling: the resumed run must restore the held step and scaled inertias.
  const std::string scene_file = GENERATE(values<std::string>(
      {kScene, std::string(DEM_SOURCE_DIR) + "/tests/scenes/robust-small-mass-scaling.toml"}));
  INFO(scene_file);
  Scene scene = load_scene(scene_file);
  const std::string ref = scratch("full-ref.db"), db = scratch("full.db");
  {
    PreparedRun run = prepare_run(scene);
    RunOptions opt;
    opt.out = ref;
    REQUIRE(execute_run(run, opt).ok());
  }
  const std::int64_t pages = std::stoll(query1(ref, "PRAGMA page_count"));
  RunOutcome out;
  {
    PreparedRun run = prepare_run(scene);
    RunOptions opt;
    opt.out = db;
    opt.log_max_pages = pages / 2;  // the disk fills half way through
    out = execute_run(run, opt);
  }
  INFO(out.status);
  CHECK(out.log_failed);
  CHECK_THAT(out.status, Catch::Matchers::StartsWith("stopped: the log could not be written: " + db));
  CHECK_THAT(out.status, Catch::Matchers::Contains("full"));
  CHECK(out.log_remedy == "free space on its disk");
  CHECK(out.committed_step > 0);
  CHECK(query1(db, "PRAGMA integrity_check") == "ok");
  CHECK(query1(db, "SELECT value FROM run WHERE key = 'status'") != "completed");
  CHECK(std::stoll(query1(db, "SELECT max(step) FROM macro")) == out.committed_step);
  for (const auto& [table, order] : {kTables[0], kTables[1]}) CHECK(is_prefix(rows(db, table, order), rows(ref, table, order)));

  // Space freed: resume finishes it as if nothing happened.
  RunOptions opt;
  const RunOutcome resumed = resume_run(db, opt);
  REQUIRE(resumed.ok());
  for (const auto& [table, order] : kTables) {
    INFO(table);
    CHECK(rows(db, table, order) == rows(ref, table, order));
  }
}

TEST_CASE("a read-only or missing output directory gets a clear message and no log", "[robust][cli]") {
  const std::string dir = std::string(DEM_TEST_SCRATCH) + "/read-only";
  fs::create_directories(dir);
  fs::permissions(dir, fs::perms::owner_read | fs::perms::owner_exec | fs::perms::group_read |
                           fs::perms::group_exec | fs::perms::others_read | fs::perms::others_exec);
  const std::string db = dir + "/run.db", out = std::string(DEM_TEST_SCRATCH) + "/read-only.out";
  // root writes anywhere: run dem-sim as nobody then (the scene and build must be readable).
  const uid_t as = geteuid() == 0 ? 65534 : 0;
  CHECK(wait_exit(spawn({"run", kScene, "--out", db}, out, as)) == 2);
  INFO(slurp(out));
  CHECK_THAT(slurp(out), Catch::Matchers::Contains("cannot write in the directory " + dir));
  CHECK_FALSE(fs::exists(db));
  fs::permissions(dir, fs::perms::owner_all);

  const std::string missing = std::string(DEM_TEST_SCRATCH) + "/no-such-dir/run.db";
  CHECK(dem_sim({"run", kScene, "--out", missing}, out) == 2);
  CHECK_THAT(slurp(out), Catch::Matchers::Contains("does not exist"));
}

TEST_CASE("resume refuses what it cannot continue, and leaves the log as it was", "[robust][resume][cli]") {
  const std::string done = scratch("done.db");
  Scene scene = load_scene(kScene);
  scene.loading->end_strain = 0.002;
  {
    PreparedRun run = prepare_run(scene);
    RunOptions opt;
    opt.out = done;
    REQUIRE(execute_run(run, opt).ok());
  }
  const std::string out = done + ".out";
  CHECK(dem_sim({"resume", done}, out) == 2);
  CHECK_THAT(slurp(out), Catch::Matchers::Contains("nothing to resume"));

  // Another dem-sim still writing it: neither resume nor run --force touches it.
  {
    auto writer = events::LogWriter::open_existing(done);
    CHECK_THROWS_WITH(resume_run(done, RunOptions{}), Catch::Matchers::Contains("being written by another dem-sim"));
    CHECK(dem_sim({"run", kScene, "--out", done, "--force"}, out) == 2);
    CHECK_THAT(slurp(out), Catch::Matchers::Contains("being written by another dem-sim"));
  }

  // A corrupt checkpoint is refused before anything is deleted.
  {
    sqlite3* h = nullptr;
    REQUIRE(sqlite3_open(done.c_str(), &h) == SQLITE_OK);
    REQUIRE(sqlite3_exec(h, "UPDATE run SET value = 'running' WHERE key = 'status';"
                            "UPDATE checkpoints SET state = substr(state, 1, length(state) - 9)"
                            " WHERE step = (SELECT max(step) FROM checkpoints);",
                         nullptr, nullptr, nullptr) == SQLITE_OK);
    sqlite3_close(h);
  }
  const auto before = rows(done, "events", "id");
  CHECK(dem_sim({"resume", done}, out) == 2);
  CHECK_THAT(slurp(out), Catch::Matchers::Contains("corrupt"));
  CHECK(rows(done, "events", "id") == before);

  // No checkpoints at all.
  const std::string none = scratch("none.db");
  scene.output.checkpoint_every_steps = 0;
  {
    PreparedRun run = prepare_run(scene);
    RunOptions opt;
    opt.out = none;
    REQUIRE(execute_run(run, opt).ok());
  }
  CHECK(query1(none, "SELECT count(*) FROM checkpoints") == "0");
  {
    sqlite3* h = nullptr;
    REQUIRE(sqlite3_open(none.c_str(), &h) == SQLITE_OK);
    REQUIRE(sqlite3_exec(h, "UPDATE run SET value = 'running' WHERE key = 'status'", nullptr, nullptr, nullptr) ==
            SQLITE_OK);
    sqlite3_close(h);
  }
  CHECK(dem_sim({"resume", none}, out) == 2);
  CHECK_THAT(slurp(out), Catch::Matchers::Contains("no checkpoint to resume from"));
  CHECK(dem_sim({"resume", std::string(DEM_TEST_SCRATCH) + "/absent.db"}, out) == 2);
  CHECK_THAT(slurp(out), Catch::Matchers::Contains("no such file"));
}

namespace {

// A small simulation with both stateful effects, from a world of a few grains.
std::unique_ptr<Simulation> small_sim(World w, const SolverSettings& s) {
  auto sim = std::make_unique<Simulation>(std::move(w), s);
  BondSettings b;
  b.radius_ratio = 0.5;
  b.normal_stiffness = b.shear_stiffness = 1e12;
  b.tensile_strength = b.shear_strength = 1e7;
  sim->add_effect(std::make_unique<ParallelBonds>(b));
  CrushingSettings c;
  c.mode = CrushMode::fragments;
  c.strength = 4e7;
  c.weibull_modulus = 3.0;
  c.weibull_reference_diameter = 2e-3;
  c.comminution_radius = 0.25e-3;
  sim->add_effect(std::make_unique<Crushing>(c, 3, sim->world()));
  return sim;
}

std::unique_ptr<Simulation> restored(const std::string& state) {
  auto [settings, world] = Simulation::read_state_world(state);
  auto sim = small_sim(std::move(world), settings);
  sim->load_state(state);
  return sim;
}

}  // namespace

// The fuzzer's first find (scripts/fuzz, fuzz_checkpoint): a state with empty lists passed a
// null pointer to memcpy. Here: empty lists restore, and no cut or damage of a state is taken.
TEST_CASE("a state with empty lists restores exactly and every truncation of a state is refused", "[robust][checkpoint]") {
  World w;
  for (int k = 0; k < 3; ++k) {  // apart: no contacts, no bonds
    ParticleSpec p;
    p.position = Vec3(0.01 * k, 0, 0);
    p.radius = 1e-3;
    p.density = 2650;
    p.kn = p.ks = 4e6;
    p.friction = 0.5;
    w.particles.add(p);
  }
  SolverSettings s;
  s.skin = 1e-4;
  auto sim = small_sim(w, s);
  sim->initialise();
  for (int k = 0; k < 5; ++k) sim->step();
  REQUIRE(sim->world().contacts.size() == 0);
  const std::string state = sim->save_state();
  auto copy = restored(state);
  CHECK(copy->save_state() == state);
  for (int k = 0; k < 5; ++k) sim->step(), copy->step();
  CHECK(copy->save_state() == sim->save_state());

  for (std::size_t n = 0; n < state.size(); ++n) {
    INFO("cut at " << n << " of " << state.size());
    CHECK_THROWS_AS(restored(state.substr(0, n)), CheckpointError);
  }
  CHECK_THROWS_AS(restored(state + "x"), CheckpointError);
  std::string other = state;
  other[3] = 'X';  // the magic
  CHECK_THROWS_WITH(restored(other), Catch::Matchers::Contains("not a dem-sim checkpoint"));
}

// ---- Faults and hostile input, second round: what a probe of the log and the CLI broke. ----

namespace {

// The four-grain packing of tests/bad-scenes/ with the paper's material and `rest` (the end,
// the output): a start that is quick and steps of a few microseconds.
std::string tiny_scene(const std::string& name, const std::string& rest,
                       const std::string& packing = std::string(DEM_SOURCE_DIR) + "/tests/bad-scenes/tiny-packing.data") {
  const std::string path = scratch(name);
  std::ofstream(path) << "[sample]\ngenerator = \"file\"\nfile = \"" << packing
                      << "\"\nbox_x_m = 0.010\nbox_y_m = 0.010\n[material]\ndensity_kg_m3 = 2650.0\nkn_N_m = 4.0e6\n"
                         "ks_N_m = 4.0e6\nfriction = 0.5\n[walls]\nkn_N_m = 4.0e6\nks_N_m = 4.0e6\nfriction = 0.0\n"
                         "[damping]\nlocal = 0.7\n"
                      << rest;
  return path;
}

void exec_sql(const std::string& db_path, const std::string& sql) {
  sqlite3* db = nullptr;
  REQUIRE(sqlite3_open(db_path.c_str(), &db) == SQLITE_OK);
  char* err = nullptr;
  const int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err);
  INFO(sql << ": " << (err ? err : ""));
  sqlite3_free(err);
  sqlite3_close(db);
  REQUIRE(rc == SQLITE_OK);
}

std::string checkpoint_blob(const std::string& db_path, std::int64_t step) {
  const auto state = events::LogReader(db_path).checkpoint_state(step);
  REQUIRE(state);
  return *state;
}

void set_checkpoint_blob(const std::string& db_path, std::int64_t step, const std::string& blob) {
  sqlite3* db = nullptr;
  REQUIRE(sqlite3_open(db_path.c_str(), &db) == SQLITE_OK);
  sqlite3_stmt* s = nullptr;
  REQUIRE(sqlite3_prepare_v2(db, "UPDATE checkpoints SET state = ? WHERE step = ?", -1, &s, nullptr) == SQLITE_OK);
  sqlite3_bind_blob64(s, 1, blob.data(), blob.size(), SQLITE_STATIC);
  sqlite3_bind_int64(s, 2, step);
  const int rc = sqlite3_step(s);
  sqlite3_finalize(s);
  sqlite3_close(db);
  REQUIRE(rc == SQLITE_DONE);
}

// One line on stderr, naming what went wrong: the run's output, without its report lines.
bool one_line(const std::string& text) {
  return !text.empty() && text.size() < 2000 && text.find('\n') == text.size() - 1;
}

}  // namespace

TEST_CASE("two starts to one log: exactly one runs, the other says another dem-sim is writing it", "[robust][cli]") {
  // About 20,000 steps, half a second: the second start comes while the first one runs.
  const std::string scene = tiny_scene("race.toml", "[run]\nduration_s = 0.02\n");
  for (int trial = 0; trial < 3; ++trial) {
    INFO("trial " << trial);
    const std::string db = scratch("race.db");
    fs::remove(db + ".partial");
    const pid_t a = spawn({"run", scene, "--out", db, "--threads", "1"}, db + ".a.out");
    const pid_t b = spawn({"run", scene, "--out", db, "--threads", "1", "--force"}, db + ".b.out");
    const int ra = wait_exit(a), rb = wait_exit(b);
    const std::string lost = slurp(ra == 0 ? db + ".b.out" : db + ".a.out");
    INFO("exits " << ra << " and " << rb << "; the other said: " << lost);
    CHECK(((ra == 0 && rb == 2) || (ra == 2 && rb == 0)));
    CHECK_THAT(lost, Catch::Matchers::Contains(db + " is being written by another dem-sim process"));
    CHECK(query1(db, "PRAGMA integrity_check") == "ok");
    CHECK(query1(db, "SELECT value FROM run WHERE key = 'status'") == "completed");
    CHECK_FALSE(fs::exists(db + ".partial"));
  }
}

TEST_CASE("resume refuses a damaged checkpoint, one from another step, or one its macro row disagrees with",
          "[robust][resume][checkpoint]") {
  const std::string scene = tiny_scene(
      "ckpt.toml", "[loading]\nplaten_velocity_m_s = 0.1\nend_strain = 0.01\n[output]\ncheckpoint_every_steps = 200\n");
  const std::string db = scratch("ckpt.db"), out = db + ".out";
  REQUIRE(dem_sim({"run", scene, "--out", db, "--threads", "1"}, out) == 0);
  exec_sql(db, "UPDATE run SET value = 'running' WHERE key = 'status'");  // as if killed at the end
  const std::int64_t last = std::stoll(query1(db, "SELECT max(step) FROM checkpoints"));
  const std::string good = checkpoint_blob(db, last);
  const auto before = rows(db, "macro", "step");
  // A flipped byte anywhere past the header (the magic and format have messages of their own).
  for (std::size_t at = 40; at < good.size(); at += good.size() / 7) {
    INFO("byte " << at << " of " << good.size());
    std::string bad = good;
    bad[at] = static_cast<char>(bad[at] ^ 0x10);
    set_checkpoint_blob(db, last, bad);
    CHECK(dem_sim({"resume", db}, out) == 2);
    CHECK_THAT(slurp(out), Catch::Matchers::Contains("its checksum does not match its contents"));
  }
  // The step-0 checkpoint copied over the last: sound, but of another step.
  set_checkpoint_blob(db, last, checkpoint_blob(db, 0));
  CHECK(dem_sim({"resume", db}, out) == 2);
  CHECK_THAT(slurp(out), Catch::Matchers::Contains("the checkpoint at step " + std::to_string(last) +
                                                   " holds the state of step 0"));
  CHECK(rows(db, "macro", "step") == before);  // refused before anything was deleted
  // Its own blob, but the macro row logged with it says otherwise.
  set_checkpoint_blob(db, last, good);
  exec_sql(db, "UPDATE macro SET particles = particles + 1 WHERE step = " + std::to_string(last));
  CHECK(dem_sim({"resume", db}, out) == 2);
  CHECK_THAT(slurp(out), Catch::Matchers::Contains("disagrees with the macro row of its step"));
  // Undamaged, it resumes (and, at the end already, completes at once).
  exec_sql(db, "UPDATE macro SET particles = particles - 1 WHERE step = " + std::to_string(last));
  CHECK(rows(db, "macro", "step") == before);
  CHECK(dem_sim({"resume", db}, out) == 0);
  CHECK(query1(db, "SELECT value FROM run WHERE key = 'status'") == "completed");
}

TEST_CASE("hostile input and limits end in one line and exit 1 or 2, never a signal or a hang", "[robust][cli]") {
  const std::string scene = tiny_scene("hostile.toml", "[run]\nduration_s = 0.02\n[output]\nmacro_every_steps = 1\n");
  const std::string out = scratch("hostile.out");

  // A FIFO as the log: refused at once (opening it used to wait for a writer forever).
  const std::string fifo = scratch("fifo.db");
  REQUIRE(mkfifo(fifo.c_str(), 0644) == 0);
  const pid_t pid = spawn({"run", scene, "--out", fifo, "--force"}, out);
  kill_after(pid, 20, SIGKILL);  // reaps it; a hang shows as the missing message
  CHECK_THAT(slurp(out), Catch::Matchers::Contains(fifo + " is not a regular file"));
  fs::remove(fifo);

  // The file size limit: a full disk, not SIGXFSZ. The log is sound and says why it stopped.
  const std::string limited = scratch("fsize.db");
  CHECK(wait_exit(spawn({"run", scene, "--out", limited, "--threads", "1"}, out, 0, {{RLIMIT_FSIZE, 100 << 10}})) == 1);
  CHECK_THAT(slurp(out), Catch::Matchers::Contains("the file size limit (ulimit -f), then: dem-sim resume"));
  CHECK(query1(limited, "PRAGMA integrity_check") == "ok");
  CHECK_THAT(query1(limited, "SELECT value FROM run WHERE key = 'status'"),
             Catch::Matchers::StartsWith("stopped: the log could not be written: " + limited));

  // 30,000 coincident grains under a 2 GB address space: their pairs do not fit; an allocation
  // that failed inside an OpenMP region used to abort.
  const std::string heap = scratch("coincident.data");
  {
    std::ofstream f(heap);
    f << "# H0 0.01\n";
    for (int k = 0; k < 30000; ++k) f << "0.005 0.005 0.005 0.001\n";
  }
  const std::string crowd = tiny_scene("coincident.toml", "[run]\nduration_s = 0.001\n", heap);
  const std::string crowd_db = scratch("coincident.db");
  CHECK(wait_exit(spawn({"run", crowd, "--out", crowd_db, "--threads", "2"}, out, 0, {{RLIMIT_AS, 2'000'000'000}})) == 2);
  CHECK(one_line(slurp(out)));
  CHECK_THAT(slurp(out), Catch::Matchers::StartsWith("dem-sim: out of memory before the run could start"));
  CHECK_FALSE(fs::exists(crowd_db));

  // Names: empty, and one that the '.partial-journal' suffix would push past 255 characters.
  CHECK(dem_sim({"run", scene, "--out", ""}, out) == 2);
  CHECK(slurp(out) == "dem-sim: the run log's file name is empty\n");
  const std::string long_name = std::string(DEM_TEST_SCRATCH) + "/" + std::string(250, 'n') + ".db";
  CHECK(dem_sim({"run", scene, "--out", long_name}, out) == 2);
  CHECK_THAT(slurp(out), Catch::Matchers::Contains("the file name has 253 characters; with the suffix "
                                                   "'.partial-journal' of the files beside it, it must have at most 239"));

  // A 10 MB value: its message is a line of a few hundred characters.
  const std::string huge = scratch("huge.toml");
  std::ofstream(huge) << "[sample]\nbox_x_m = 0.01\nbox_y_m = 0.01\ngenerator = \"" << std::string(10 << 20, 'x') << "\"\n";
  CHECK(dem_sim({"check", huge}, out) == 2);
  CHECK(one_line(slurp(out)));
  CHECK_THAT(slurp(out), Catch::Matchers::Contains("xxx... (cut, 10485816 characters in all)"));
}

TEST_CASE("run with --force replaces only a dem-sim log or an empty file, never the scene, its inputs or a device",
          "[robust][cli]") {
  const std::string packing = scratch("force-packing.data");
  fs::copy_file(std::string(DEM_SOURCE_DIR) + "/tests/bad-scenes/tiny-packing.data", packing);
  const std::string scene = tiny_scene("force.toml", "[loading]\nplaten_velocity_m_s = 0.1\nend_strain = 0.001\n", packing);
  const std::string notes = scratch("notes.txt");
  std::ofstream(notes) << "precious\n";
  const std::string null_link = scratch("null.db");
  fs::create_symlink("/dev/null", null_link);
  const std::string out = scratch("force.out");
  for (const std::string& target : {scene, packing, notes}) {
    INFO(target);
    const std::string before = slurp(target);
    CHECK(dem_sim({"run", scene, "--out", target, "--force"}, out) == 2);
    CHECK(slurp(out) == "dem-sim: " + target +
                            " is not a dem-sim run log; --force replaces only a dem-sim log (or an empty file)\n");
    CHECK(slurp(target) == before);
  }
  CHECK(dem_sim({"run", scene, "--out", null_link, "--force"}, out) == 2);
  CHECK_THAT(slurp(out), Catch::Matchers::Contains(null_link + " is not a regular file"));
  CHECK(fs::is_character_file("/dev/null"));
  // make-sample --force: a packing file only, and not the one the scene reads.
  for (const std::string& target : {scene, notes, null_link}) {
    INFO(target);
    CHECK(dem_sim({"make-sample", scene, "--out", target, "--force"}, out) == 2);
    CHECK(slurp(out) == "dem-sim: " + target +
                            " is not a packing file; --force replaces only a packing file (or an empty file)\n");
  }
  CHECK(dem_sim({"make-sample", scene, "--out", packing, "--force"}, out) == 2);
  CHECK(slurp(out) == "dem-sim: " + packing + " is the packing file the scene reads\n");
  CHECK(fs::is_character_file("/dev/null"));
  // An empty file and an old log are replaced.
  const std::string db = scratch("force.db");
  std::ofstream(db).flush();
  for (int k = 0; k < 2; ++k) {
    CHECK(dem_sim({"run", scene, "--out", db, "--force"}, out) == 0);
    CHECK(query1(db, "SELECT value FROM run WHERE key = 'status'") == "completed");
  }
}

TEST_CASE("dem-analyze and dem-replay refuse options out of range, a damaged log and events the replay rules cannot apply",
          "[robust][cli][replay]") {
  const std::string scene = tiny_scene("tools.toml", "[loading]\nplaten_velocity_m_s = 0.1\nend_strain = 0.005\n");
  const std::string db = scratch("tools.db");
  REQUIRE(dem_sim({"run", scene, "--out", db, "--threads", "1"}, db + ".out") == 0);
  const std::string dir = std::string(DEM_TEST_SCRATCH) + "/tools-out";
  const std::string err = scratch("tools.err");
  auto analyze = [&](const std::string& log, const std::string& args) {
    return test::run_tool(DEM_ANALYZE_EXE, log + " --out " + dir + " --no-plots -q " + args, err);
  };
  auto replay = [&](const std::string& log, const std::string& args) {
    return test::run_tool(DEM_REPLAY_EXE, log + " --out " + dir + "-replay --no-png --no-gif --no-vtk " + args, err);
  };
  REQUIRE(analyze(db, "").status == 0);
  REQUIRE(replay(db, "").status == 0);
  for (const char* bad : {"--rate-bin 1e-300", "--rate-bin -1", "--front-bin nan", "--radius-classes -5"}) {
    INFO(bad);
    const test::ToolRun r = analyze(db, bad);
    CHECK(r.status == 2);
    CHECK_THAT(r.err, Catch::Matchers::Contains("must be in ["));
  }
  test::ToolRun r = replay(db, "--every-strain 1e-300");
  CHECK(r.status == 2);
  CHECK_THAT(r.err, Catch::Matchers::Contains("must be in ["));
  r = replay(db, "--every-strain 1e-9");  // in range, but millions of frames for this log
  CHECK(r.status == 2);
  CHECK_THAT(r.err, Catch::Matchers::Contains("--every-strain 1e-09 gives 5.00"));
  CHECK_THAT(r.err, Catch::Matchers::Contains("e+06 frames up to the strain 0.0050"));

  // Events no dem-sim writes: each copy of the log gets one, and both tools name its id.
  const std::string next_id = query1(db, "SELECT coalesce(max(id), 0) + 1 FROM events");
  for (const char* row : {"'particle_remove', 99, 0, 0, 0, 0.001", "'fragment_insert', 50, 9e999, 0, 0, -1",
                                 "'fragment_insert', 0, 0.005, 0.005, 0.002, 0.001"}) {
    INFO(row);
    const std::string copy = scratch("fabricated.db");
    fs::copy_file(db, copy);
    exec_sql(copy, "INSERT INTO events(id, step, strain, kind, particle, x, y, z, radius) VALUES(" + next_id +
                       ", 10, 1e-4, " + row + ")");
    for (const test::ToolRun& t : {analyze(copy, ""), replay(copy, "")}) {
      CHECK(t.status == 2);
      CHECK_THAT(t.err, Catch::Matchers::Contains(": events id " + next_id + " ("));
    }
  }

  // A damaged page reads back without an error: the run table's index no longer matches it.
  const std::string damaged = scratch("damaged.db");
  fs::copy_file(db, damaged);
  const long page = std::stol(query1(damaged, "PRAGMA page_size"));
  const long root = std::stol(query1(damaged, "SELECT rootpage FROM sqlite_master WHERE name = 'sqlite_autoindex_run_1'"));
  {
    std::fstream f(damaged, std::ios::in | std::ios::out | std::ios::binary);
    std::string bytes(static_cast<std::size_t>(page), '\0');
    f.seekg((root - 1) * page);
    f.read(bytes.data(), page);
    const std::size_t at = bytes.find("started_at");
    REQUIRE(at != std::string::npos);
    f.seekp((root - 1) * page + static_cast<long>(at));
    f.write("XX", 2);  // "XXarted_at": out of order, and matching no row of the table
  }
  CHECK(query1(damaged, "PRAGMA integrity_check") != "ok");
  for (const test::ToolRun& t : {analyze(damaged, ""), replay(damaged, "")}) {
    CHECK(t.status == 2);
    CHECK_THAT(t.err, Catch::Matchers::Contains(damaged + ": damaged: it fails SQLite's integrity check"));
  }
}

TEST_CASE("a log another process holds locked stops the run with that advice, not 'free space'", "[robust][cli]") {
  Scene scene = load_scene(tiny_scene("locked.toml", "[run]\nduration_s = 0.002\n"));
  const std::string db = scratch("locked.db");
  PreparedRun run = prepare_run(scene);
  RunOptions opt;
  opt.out = db;
  sqlite3* other = nullptr;  // from the first step on, a foreign writer holds the log
  opt.on_step = [&](const Simulation&) {
    if (other) return;
    REQUIRE(sqlite3_open(db.c_str(), &other) == SQLITE_OK);
    REQUIRE(sqlite3_exec(other, "BEGIN EXCLUSIVE", nullptr, nullptr, nullptr) == SQLITE_OK);
  };
  const RunOutcome r = execute_run(run, opt);  // each commit waits out the 5 s busy timeout
  sqlite3_exec(other, "ROLLBACK", nullptr, nullptr, nullptr);
  sqlite3_close(other);
  INFO(r.status);
  CHECK(r.log_failed);
  CHECK_THAT(r.status, Catch::Matchers::EndsWith("database is locked"));
  CHECK(r.log_remedy == "end the other process that holds a lock on it");
  CHECK(query1(db, "PRAGMA integrity_check") == "ok");
  CHECK(query1(db, "SELECT value FROM run WHERE key = 'status'") == "running");
}
