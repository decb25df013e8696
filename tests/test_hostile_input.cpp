// Hostile input and limits end in one clear line and exit 1 or 2, never a signal or a hang: a
// read-only or missing directory, two starts to one log, a FIFO, ulimits, huge values, --force
// on what is not a log, and dem-analyze / dem-replay on bad options, fabricated events and a
// damaged page.
#include <sys/stat.h>

#include "fault_fixtures.h"
#include "tool_run.h"

namespace fs = std::filesystem;
using namespace dem;
using namespace dem::test;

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
