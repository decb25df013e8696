// The run log: what the writer stores the reader gives back exactly, bad files are refused with
// one clear message, and a log can be read while written, after a kill, and by the sqlite3 CLI.
#include <signal.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string_view>

#include "log_reader.h"
#include "log_schema.h"
#include "log_writer.h"

namespace fs = std::filesystem;
using namespace dem::events;

namespace {

// A fresh, empty file path per test case (ctest may run test cases in parallel processes).
std::string scratch(const std::string& name) {
  fs::path dir = fs::path(DEM_TEST_SCRATCH);
  fs::create_directories(dir);
  fs::path p = dir / name;
  for (const char* s : {"", "-wal", "-shm"}) fs::remove(p.string() + s);
  return p.string();
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const LogError& e) {
    return e.what();
  }
  return "(no error)";
}

void raw_sql(const std::string& path, const char* sql) {
  sqlite3* db = nullptr;
  REQUIRE(sqlite3_open(path.c_str(), &db) == SQLITE_OK);
  REQUIRE(sqlite3_exec(db, sql, nullptr, nullptr, nullptr) == SQLITE_OK);
  sqlite3_close(db);
}

Event sample_event(EventKind k, int i) {
  Event e;
  e.step = 1000 + i;
  e.time = 1.0 / 3.0 + i;
  e.strain = 0.0123456789012345 * (i + 1);
  e.kind = k;
  e.particle = 7 + i;
  e.other = (k == EventKind::crush) ? -1 : 42 + i;
  e.x = 0.0351234567;
  e.y = -1e-300;
  e.z = 0.0172;
  e.radius = 1.2345678901234567e-3;
  e.value = 4.0e7 + i;
  e.force = 160.25;
  e.mass = 1.11e-5;
  e.mode = (k == EventKind::bond_break) ? "shear" : (k == EventKind::crush ? "remove" : "");
  return e;
}

void require_same(const Event& a, const Event& b) {
  CHECK(a.step == b.step);
  CHECK(a.time == b.time);
  CHECK(a.strain == b.strain);
  CHECK(a.kind == b.kind);
  CHECK(a.particle == b.particle);
  CHECK(a.other == b.other);
  CHECK(a.x == b.x);
  CHECK(a.y == b.y);
  CHECK(a.z == b.z);
  CHECK(a.radius == b.radius);
  CHECK(a.value == b.value);
  CHECK(a.force == b.force);
  CHECK(a.mass == b.mass);
  CHECK(a.mode == b.mode);
}

}  // namespace

TEST_CASE("every record type round-trips with exact values", "[log]") {
  const std::string path = scratch("roundtrip.db");
  std::vector<Event> events;
  int i = 0;
  for (EventKind k : kAllEventKinds) events.push_back(sample_event(k, i++));
  MacroRow m{.step = 12, .time = 1.5e-4, .strain = 0.0311, .stress_zz = 8.0e6,
             .stress_zz_bottom = 7.9e6, .stress_xx = 1.2e6, .stress_yy = 1.3e6, .porosity = 0.457,
             .particles = 8943, .contacts = 12000, .bonds = 19742, .coordination = 2.683,
             .kinetic_energy = 2.5e-3, .height = 0.0698, .dt = 1.3e-7};
  SnapshotInfo si{500, 0.01, 0.014, 0.071, 3};
  std::vector<SnapshotParticle> ps = {{1, 0.01, 0.02, 0.03, 1e-3, ParticleStatus::intact, 12.5},
                                      {5, 0.011, 0.021, 0.031, 2e-3, ParticleStatus::fragment, 0},
                                      {9, 0.012, 0.022, 0.032, 1.5e-3, ParticleStatus::softened, 640.0}};
  std::vector<SnapshotContact> cs = {{1, 5, 3.25}, {5, 9, 1e-9}};
  std::vector<SnapshotBond> bs = {{1, 9}};
  {
    auto w = LogWriter::create(path, false);
    w->set_run("seed", "17");
    w->set_run("scene", "[sample]\nn = 10\n");
    w->set_run("seed", "18");  // a later value replaces the earlier one
    w->set_run("sample", "");  // an empty value stays empty text
    w->set_run("box_x", "0.012000000000000001");
    w->set_run("box_y", "0.01 m");  // not wholly a number
    for (const Event& e : events) w->add_event(e);
    w->add_macro(m);
    w->add_snapshot(si, ps, cs, bs);
    w->commit();
  }
  LogReader r(path);
  auto run = r.run();
  CHECK(run.at("schema_version") == std::to_string(kSchemaVersion));
  CHECK(run.at("status") == "running");
  CHECK(run.at("seed") == "18");
  CHECK(run.at("scene") == "[sample]\nn = 10\n");
  CHECK(run.at("sample").empty());
  CHECK(r.run_value("seed") == std::optional<std::string>("18"));
  CHECK_FALSE(r.run_value("nope").has_value());
  CHECK(r.run_number("seed") == 18.0);
  CHECK(r.run_number("box_x") == 0.012000000000000001);
  CHECK_FALSE(r.run_number("box_y").has_value());
  CHECK_FALSE(r.run_number("sample").has_value());
  CHECK_FALSE(r.run_number("nope").has_value());

  auto ev = r.events();
  REQUIRE(ev.size() == events.size());
  for (std::size_t k = 0; k < ev.size(); ++k) require_same(ev[k], events[k]);
  CHECK(r.events(1001).size() == 2);  // up_to_step is inclusive

  auto mr = r.macro();
  REQUIRE(mr.size() == 1);
  CHECK(mr[0].step == m.step);
  CHECK(mr[0].time == m.time);
  CHECK(mr[0].strain == m.strain);
  CHECK(mr[0].stress_zz == m.stress_zz);
  CHECK(mr[0].stress_zz_bottom == m.stress_zz_bottom);
  CHECK(mr[0].stress_xx == m.stress_xx);
  CHECK(mr[0].stress_yy == m.stress_yy);
  CHECK(mr[0].porosity == m.porosity);
  CHECK(mr[0].particles == m.particles);
  CHECK(mr[0].contacts == m.contacts);
  CHECK(mr[0].bonds == m.bonds);
  CHECK(mr[0].coordination == m.coordination);
  CHECK(mr[0].kinetic_energy == m.kinetic_energy);
  CHECK(mr[0].height == m.height);
  CHECK(mr[0].dt == m.dt);

  auto snaps = r.snapshots();
  REQUIRE(snaps.size() == 1);
  CHECK(snaps[0].step == si.step);
  CHECK(snaps[0].time == si.time);
  CHECK(snaps[0].strain == si.strain);
  CHECK(snaps[0].height == si.height);
  CHECK(snaps[0].particles == si.particles);
  auto rp = r.snapshot_particles(500);
  REQUIRE(rp.size() == ps.size());
  for (std::size_t k = 0; k < rp.size(); ++k) {
    CHECK(rp[k].id == ps[k].id);
    CHECK(rp[k].x == ps[k].x);
    CHECK(rp[k].y == ps[k].y);
    CHECK(rp[k].z == ps[k].z);
    CHECK(rp[k].radius == ps[k].radius);
    CHECK(rp[k].status == ps[k].status);
    CHECK(rp[k].fmax == ps[k].fmax);
  }
  auto rc = r.snapshot_contacts(500);
  REQUIRE(rc.size() == 2);
  CHECK((rc[1].a == 5 && rc[1].b == 9 && rc[1].fn == 1e-9));
  auto rb = r.snapshot_bonds(500);
  REQUIRE(rb.size() == 1);
  CHECK((rb[0].a == 1 && rb[0].b == 9));
  CHECK(r.snapshot_particles(501).empty());
}

TEST_CASE("the writer refuses an existing file unless told to overwrite", "[log]") {
  const std::string path = scratch("exists.db");
  { std::ofstream(path) << "precious"; }
  CHECK(error_of([&] { LogWriter::create(path, false); }) ==
        path + " already exists; pass --force to overwrite");
  std::ifstream in(path);
  std::string content;
  in >> content;
  CHECK(content == "precious");  // untouched
  // Nor does overwrite replace it: only a dem-sim log (or an empty file) is replaced.
  CHECK(error_of([&] { LogWriter::create(path, true); }) ==
        path + " is not a dem-sim run log; --force replaces only a dem-sim log (or an empty file)");
  { std::ofstream(path, std::ios::trunc); }
  for (int k = 0; k < 2; ++k) {  // the empty file, then the log written in its place
    auto w = LogWriter::create(path, true);
    w->commit();
  }
  LogReader r(path);
  CHECK(r.events().empty());
}

TEST_CASE("a writer that cannot create its file throws naming it and leaves nothing", "[log]") {
  const std::string path = scratch("no-such-dir") + "/sub/run.db";
  std::string msg = error_of([&] { LogWriter::create(path, false); });
  CHECK(msg.find(path) == 0);
  CHECK_FALSE(fs::exists(path));
}

TEST_CASE("the reader refuses a missing file without creating it", "[log]") {
  const std::string path = scratch("missing.db");
  CHECK(error_of([&] { LogReader r(path); }) == path + ": no such file");
  CHECK_FALSE(fs::exists(path));
}

TEST_CASE("the reader refuses a file that is not SQLite", "[log]") {
  const std::string path = scratch("text.db");
  { std::ofstream(path) << "step,strain\n1,0.1\n"; }
  CHECK(error_of([&] { LogReader r(path); }) == path + ": not an SQLite database");
  const std::string empty = scratch("empty.db");
  { std::ofstream out(empty); }
  CHECK(error_of([&] { LogReader r(empty); }) == empty + ": not an SQLite database");
}

TEST_CASE("the reader refuses an SQLite file that is not a run log", "[log]") {
  const std::string other = scratch("other.db");
  raw_sql(other, "CREATE TABLE t(x); INSERT INTO t VALUES(1);");
  CHECK(error_of([&] { LogReader r(other); }) ==
        other + ": not a dem-sim run log (no run.schema_version)");
  const std::string nokey = scratch("nokey.db");
  raw_sql(nokey, "CREATE TABLE run(key TEXT PRIMARY KEY, value TEXT);");
  CHECK(error_of([&] { LogReader r(nokey); }) ==
        nokey + ": not a dem-sim run log (no run.schema_version)");
}

TEST_CASE("the reader refuses a log of another schema version", "[log]") {
  const std::string path = scratch("v99.db");
  LogWriter::create(path, false)->commit();
  raw_sql(path, "UPDATE run SET value='99' WHERE key='schema_version';");
  CHECK(error_of([&] { LogReader r(path); }) ==
        path + ": schema version 99, this build reads version " + std::to_string(kSchemaVersion));
}

TEST_CASE("a log is incomplete while its status is running", "[log]") {
  const std::string path = scratch("status.db");
  auto w = LogWriter::create(path, false);
  CHECK_FALSE(fs::exists(path));  // a new log appears with its first commit, saying 'running'
  w->commit();
  CHECK(LogReader(path).incomplete());
  w->set_run("status", "completed");
  w->commit();
  CHECK_FALSE(LogReader(path).incomplete());
  w->set_run("status", "stopped: max_steps");
  w->commit();
  CHECK_FALSE(LogReader(path).incomplete());
}

TEST_CASE("a reader sees committed rows of a log still being written, not buffered ones", "[log]") {
  const std::string path = scratch("live.db");
  auto w = LogWriter::create(path, false);
  w->add_event(sample_event(EventKind::crush, 0));
  w->commit();
  w->add_event(sample_event(EventKind::crush, 1));  // buffered only
  LogReader r(path);
  CHECK(r.events().size() == 1);
  w->commit();
  CHECK(r.events().size() == 2);  // the same reader sees later commits
}

TEST_CASE("a log from a killed run keeps every committed row", "[log]") {
  const std::string path = scratch("killed.db");
  pid_t pid = fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    auto w = LogWriter::create(path, false);
    for (int i = 0; i < 3; ++i) w->add_event(sample_event(EventKind::crush, i));
    w->commit();
    w->add_event(sample_event(EventKind::crush, 3));  // never committed
    raise(SIGKILL);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  REQUIRE(WIFSIGNALED(status));
  LogReader r(path);
  CHECK(r.incomplete());
  CHECK(r.events().size() == 3);
}

TEST_CASE("the sqlite3 command-line shell opens a log", "[log]") {
  if (std::system("command -v sqlite3 >/dev/null 2>&1") != 0) {
    WARN("sqlite3 CLI not installed; skipped");
    return;
  }
  const std::string path = scratch("cli.db");
  LogWriter::create(path, false)->commit();
  std::string cmd = "sqlite3 '" + path + "' \"select value from run where key='schema_version'\"";
  FILE* p = popen(cmd.c_str(), "r");
  REQUIRE(p);
  char buf[64] = {};
  std::string out = fgets(buf, sizeof buf, p) ? buf : "";
  CHECK(pclose(p) == 0);
  CHECK(out == std::to_string(kSchemaVersion) + "\n");
}

TEST_CASE("checkpoints round-trip as bytes, and a version-1 log without the table has none", "[log][checkpoint]") {
  const std::string path = scratch("checkpoints.db");
  const std::string state("\0\1binary\xff", 10);
  {
    auto w = LogWriter::create(path, false);
    w->add_checkpoint(5, 0.25, state);
    w->commit();
  }
  {
    LogReader r(path);
    REQUIRE(r.checkpoints().size() == 1);
    CHECK(r.checkpoints()[0] == std::make_pair(std::int64_t{5}, 0.25));
    CHECK(r.checkpoint_state(5) == state);
    CHECK_FALSE(r.checkpoint_state(6));
  }
  raw_sql(path, "DROP TABLE checkpoints");  // as a log written before checkpoints existed
  {
    LogReader r(path);
    CHECK(r.checkpoints().empty());
    CHECK_FALSE(r.checkpoint_state(5));
  }
  { auto w = LogWriter::open_existing(path); }  // reopening adds the table
  sqlite3* db = nullptr;
  REQUIRE(sqlite3_open(path.c_str(), &db) == SQLITE_OK);
  sqlite3_stmt* s = nullptr;
  REQUIRE(sqlite3_prepare_v2(db, "SELECT count(*) FROM checkpoints", -1, &s, nullptr) == SQLITE_OK);
  CHECK(sqlite3_step(s) == SQLITE_ROW);
  sqlite3_finalize(s);
  sqlite3_close(db);
}

TEST_CASE("a resumed log loses every row after the checkpoint, in one transaction", "[log][checkpoint]") {
  const std::string path = scratch("truncate.db");
  {
    auto w = LogWriter::create(path, false);
    for (int step : {10, 20, 30}) {
      Event e = sample_event(EventKind::crush, 0);
      e.step = step;
      w->add_event(e);
      MacroRow m;
      m.step = step;
      w->add_macro(m);
      w->add_snapshot(SnapshotInfo{step, 0, 0, 0, 1}, {{1, 0, 0, 0, 1e-3, ParticleStatus::intact, 0}}, {{1, 2, 1.0}},
                      {{1, 2}});
      w->add_checkpoint(step, 0, "state");
    }
    w->commit();
  }
  {
    auto w = LogWriter::open_existing(path);
    CHECK_THROWS_WITH(LogWriter::open_existing(path), Catch::Matchers::Contains("being written by another dem-sim"));
    w->set_run("status", "running");
    w->commit_truncating_after(20);
  }
  LogReader r(path);
  CHECK(r.events().size() == 2);
  CHECK(r.macro().size() == 2);
  CHECK(r.snapshots().size() == 2);
  CHECK(r.snapshot_particles(30).empty());
  CHECK(r.snapshot_contacts(30).empty());
  CHECK(r.snapshot_bonds(30).empty());
  CHECK(r.checkpoints().size() == 2);
  CHECK(r.checkpoints().back().first == 20);
}

TEST_CASE("a new log appears under its name only with its first commit; --force keeps the old one until then",
          "[log]") {
  const std::string path = scratch("publish.db");
  {  // the old log (--force replaces nothing else)
    auto w = LogWriter::create(path, false);
    w->set_run("seed", "old");
    w->commit();
  }
  {
    auto w = LogWriter::create(path, true);
    CHECK(fs::exists(path + ".partial"));
    CHECK(LogReader(path).run_value("seed") == "old");  // not yet replaced
  }  // gone before its first commit: nothing of it is left, the old log stays
  CHECK_FALSE(fs::exists(path + ".partial"));
  CHECK(LogReader(path).run_value("seed") == "old");
  {
    auto w = LogWriter::create(path, true);
    w->set_run("seed", "4");
    w->commit();
    CHECK_FALSE(fs::exists(path + ".partial"));
    w->set_run("seed", "5");
    w->commit();  // now in WAL mode, at its name
  }
  LogReader r(path);
  CHECK(r.run_value("seed") == "5");
  CHECK(r.incomplete());
}

namespace {

// A VFS over the default one that kills its own process (SIGKILL, as kill -9 does) just before
// its n-th call that opens, writes, truncates, syncs or deletes a file: the moments at which a
// kill leaves something different on disk. Installed only in a forked child.
namespace killer {
sqlite3_vfs* real = nullptr;
long countdown = 0;
std::string delete_suffix;  // or (if not empty) just before it deletes a file whose name ends so
void tick() {
  if (countdown > 0 && --countdown == 0) raise(SIGKILL);
}
struct File {
  sqlite3_file base;
  sqlite3_file* real;
};
sqlite3_file* of(sqlite3_file* f) { return reinterpret_cast<File*>(f)->real; }
const sqlite3_io_methods* m(sqlite3_file* f) { return of(f)->pMethods; }
const sqlite3_io_methods kMethods = {
    3,
    [](sqlite3_file* f) { return m(f)->xClose(of(f)); },
    [](sqlite3_file* f, void* b, int n, sqlite3_int64 o) { return m(f)->xRead(of(f), b, n, o); },
    [](sqlite3_file* f, const void* b, int n, sqlite3_int64 o) { return tick(), m(f)->xWrite(of(f), b, n, o); },
    [](sqlite3_file* f, sqlite3_int64 size) { return tick(), m(f)->xTruncate(of(f), size); },
    [](sqlite3_file* f, int flags) { return tick(), m(f)->xSync(of(f), flags); },
    [](sqlite3_file* f, sqlite3_int64* size) { return m(f)->xFileSize(of(f), size); },
    [](sqlite3_file* f, int lock) { return m(f)->xLock(of(f), lock); },
    [](sqlite3_file* f, int lock) { return m(f)->xUnlock(of(f), lock); },
    [](sqlite3_file* f, int* out) { return m(f)->xCheckReservedLock(of(f), out); },
    [](sqlite3_file* f, int op, void* arg) { return m(f)->xFileControl(of(f), op, arg); },
    [](sqlite3_file* f) { return m(f)->xSectorSize(of(f)); },
    [](sqlite3_file* f) { return m(f)->xDeviceCharacteristics(of(f)); },
    [](sqlite3_file* f, int page, int size, int extend, void volatile** p) {
      return m(f)->xShmMap(of(f), page, size, extend, p);
    },
    [](sqlite3_file* f, int offset, int n, int flags) { return m(f)->xShmLock(of(f), offset, n, flags); },
    [](sqlite3_file* f) { m(f)->xShmBarrier(of(f)); },
    [](sqlite3_file* f, int del) { return m(f)->xShmUnmap(of(f), del); },
    [](sqlite3_file* f, sqlite3_int64 o, int n, void** p) { return m(f)->xFetch(of(f), o, n, p); },
    [](sqlite3_file* f, sqlite3_int64 o, void* p) { return m(f)->xUnfetch(of(f), o, p); },
};
sqlite3_vfs vfs;
void install(long n, const std::string& suffix = "") {
  countdown = n;
  delete_suffix = suffix;
  real = sqlite3_vfs_find(nullptr);
  vfs = *real;
  vfs.zName = "killer";
  vfs.szOsFile = static_cast<int>(sizeof(File)) + real->szOsFile;
  vfs.xOpen = [](sqlite3_vfs*, const char* name, sqlite3_file* f, int flags, int* out) {
    tick();
    auto* file = reinterpret_cast<File*>(f);
    file->real = reinterpret_cast<sqlite3_file*>(file + 1);
    const int rc = real->xOpen(real, name, file->real, flags, out);
    file->base.pMethods = file->real->pMethods ? &kMethods : nullptr;
    return rc;
  };
  vfs.xDelete = [](sqlite3_vfs*, const char* name, int sync) {
    const std::string_view n(name);
    if (!delete_suffix.empty() && n.size() >= delete_suffix.size() &&
        n.substr(n.size() - delete_suffix.size()) == delete_suffix)
      raise(SIGKILL);
    return tick(), real->xDelete(real, name, sync);
  };
  sqlite3_vfs_register(&vfs, 1);
}
}  // namespace killer

// One value from a plain read-only connection (sqlite3 -readonly, Python's mode=ro), or the error.
std::string read_only_value(const std::string& path, const char* sql) {
  sqlite3* db = nullptr;
  std::string out;
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
    out = std::string("(cannot open) ") + sqlite3_errmsg(db);
  } else {
    sqlite3_stmt* s = nullptr;
    if (sqlite3_prepare_v2(db, sql, -1, &s, nullptr) == SQLITE_OK && sqlite3_step(s) == SQLITE_ROW)
      out = sqlite3_column_text(s, 0) ? reinterpret_cast<const char*>(sqlite3_column_text(s, 0)) : "NULL";
    else
      out = std::string("(error) ") + sqlite3_errmsg(db);
    sqlite3_finalize(s);
  }
  sqlite3_close(db);
  return out;
}

}  // namespace

// Commit k of the life below sets run.commit = k; after it the log holds kEvents[k] events and
// says kStatus[k] (commit 0: the old log that --force replaces).
const char* const kStatus[] = {"completed", "running", "running", "stopped: interrupted", "running", "running",
                               "completed"};
const std::size_t kEvents[] = {0, 1, 2, 3, 3, 4, 4};

TEST_CASE("a log killed at any moment of its life opens read-only with the rows of its last commit",
          "[log][crash]") {
  const std::string path = scratch("life.db");
  const std::string old = scratch("life-old.db");
  {
    auto w = LogWriter::create(old, false);
    w->set_run(run_key::steps, "0");  // a declared key, counting the commits
    w->set_run("status", kStatus[0]);
    w->commit();
    REQUIRE(w->finish());
  }
  long n = 1;
  for (;; ++n) {
    INFO("killed at file operation " << n);
    for (const char* s : {"", "-wal", "-shm", "-journal", ".partial", ".partial-journal"}) fs::remove(path + s);
    fs::copy_file(old, path);
    int report[2];
    REQUIRE(pipe(report) == 0);
    const pid_t pid = fork();
    REQUIRE(pid >= 0);
    if (pid == 0) {  // a run over the old log (--force), a Ctrl-C, a resume and its end
      close(report[0]);
      killer::install(n);
      int k = 0;
      auto commit = [&](LogWriter& w) {
        w.set_run(run_key::steps, std::to_string(++k));
        w.set_run("status", kStatus[k]);
        w.commit();
        if (write(report[1], &k, sizeof k) != sizeof k) _exit(3);
      };
      try {
        {
          auto w = LogWriter::create(path, true);
          w->add_event(sample_event(EventKind::crush, 0));
          commit(*w);  // its first: the log moves into place and switches to WAL
          w->add_event(sample_event(EventKind::crush, 1));
          commit(*w);
          w->add_event(sample_event(EventKind::crush, 2));
          commit(*w);  // stopped: back to a rollback journal
          if (!w->finish()) _exit(4);
        }
        {
          auto w = LogWriter::open_existing(path);  // resume: WAL again
          commit(*w);
          w->add_event(sample_event(EventKind::crush, 3));
          commit(*w);
          commit(*w);  // completed
          if (!w->finish()) _exit(4);
        }
      } catch (const LogError&) {
        _exit(5);
      }
      _exit(0);
    }
    close(report[1]);
    int done = 0, k = 0;
    while (read(report[0], &k, sizeof k) == sizeof k) done = k;
    close(report[0]);
    int status = 0;
    waitpid(pid, &status, 0);
    REQUIRE((WIFSIGNALED(status) || (WIFEXITED(status) && WEXITSTATUS(status) == 0)));
    INFO("last commit done " << done);
    REQUIRE(fs::exists(path));  // the old log until the new one replaces it
    CHECK(read_only_value(path, "PRAGMA integrity_check") == "ok");
    const std::string commit = read_only_value(path, "SELECT value FROM run WHERE key = 'steps'");
    // The last commit done is in; the one under way when killed may be.
    REQUIRE((commit == std::to_string(done) || commit == std::to_string(done + 1)));
    const int c = std::stoi(commit);
    CHECK(read_only_value(path, "SELECT value FROM run WHERE key = 'status'") == kStatus[c]);
    LogReader r(path);  // dem-analyze's and dem-replay's reader
    r.check_integrity();
    CHECK(r.events().size() == kEvents[c]);
    if (WIFEXITED(status)) break;  // the life ended before its n-th file operation: every moment seen
    REQUIRE(n < 5000);
  }
  CHECK(n > 20);
}

// Runs `f` in a child process, which is killed (SIGKILL) as `f` would leave it or ends.
void in_child(const std::function<void()>& f) {
  const pid_t pid = fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    try {
      f();
    } catch (...) {
      _exit(5);
    }
    _exit(0);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  REQUIRE(WIFSIGNALED(status));
}

TEST_CASE("a new log takes nothing from side files left at its name by a log deleted without them",
          "[log][crash]") {
  const std::string path = scratch("orphans.db");
  for (const char* s : {"-journal", ".partial", ".partial-journal"}) fs::remove(path + s);
  auto new_log = [&] {
    {
      auto w = LogWriter::create(path, false);
      w->set_run("seed", "new");
      w->add_event(sample_event(EventKind::crush, 0));
      w->commit();
      w->add_event(sample_event(EventKind::crush, 1));
      w->commit();
      CHECK(w->finish());
    }
    LogReader r(path);
    r.check_integrity();
    CHECK(r.run_value("seed") == "new");
    CHECK(r.events().size() == 2);
  };
  SECTION("the -wal and -shm of a killed run's log") {
    in_child([&] {
      auto w = LogWriter::create(path, false);
      w->set_run("seed", "old");
      w->commit();
      for (int i = 0; i < 20; ++i) {
        w->add_event(sample_event(EventKind::bond_break, i));
        w->commit();  // in its -wal
      }
      raise(SIGKILL);
    });
    REQUIRE(fs::exists(path + "-wal"));
    fs::remove(path);  // rm RUN.db
    new_log();
  }
  SECTION("a hot -journal") {
    const std::string donor = scratch("orphans-donor.db");
    fs::remove(donor + "-journal");
    {
      auto w = LogWriter::create(donor, false);
      w->set_run("seed", "old");
      for (int i = 0; i < 20; ++i) w->add_event(sample_event(EventKind::bond_break, i));
      w->commit();
      REQUIRE(w->finish());
    }
    in_child([&] {  // killed as its transaction's rollback journal is about to go
      killer::install(0, "-journal");
      sqlite3* db = nullptr;
      sqlite3_open(donor.c_str(), &db);
      sqlite3_exec(db, "UPDATE run SET value = 'older' WHERE key = 'seed'; DELETE FROM events", nullptr, nullptr,
                   nullptr);
    });
    REQUIRE(fs::exists(donor + "-journal"));
    fs::rename(donor + "-journal", path + "-journal");
    fs::remove(path);
    new_log();
  }
}
