// The batched SQLite writer of the run log. Rows wait in memory until commit(), which writes
// them in one transaction through prepared statements; WAL mode keeps readers (replay, analysis,
// a researcher's sqlite3 shell) working while a run is still writing, and leaves every committed
// row intact if the run is killed.
#include "log_writer.h"

#include <fcntl.h>
#include <sqlite3.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <system_error>

#include "log_schema.h"
#include "sqlite_file.h"

namespace dem::events {

std::string LogError::remedy() const {
  switch (sqlite_code_) {
    case SQLITE_FULL: return "free space on its disk";
    case SQLITE_IOERR:
      return "check its disk, its free space and the file size limit (ulimit -f)";
    case SQLITE_BUSY:
    case SQLITE_LOCKED: return "end the other process that holds a lock on it";
    case SQLITE_NOMEM: return "free memory (or raise ulimit -v)";
    case SQLITE_READONLY:
    case SQLITE_PERM:
    case SQLITE_CANTOPEN: return "make it and its directory writable";
    default: return "fix what the message says";
  }
}

namespace {

// run.schema_version: what makes a file a dem-sim log, and of which version.
const std::string kVersionQuery = "SELECT value FROM run WHERE key = '" + std::string(run_key::schema_version) + "'";

// Removes the database and its WAL side files; used when creation fails half-way.
void remove_db_files(const std::string& path) {
  std::error_code ec;
  for (const char* suffix : {"", "-wal", "-shm", "-journal"})  // (a .partial is passed as path)
    std::filesystem::remove(path + suffix, ec);
}

std::string sqlite_message(sqlite3* db, int rc) {
  if (db) return sqlite3_errmsg(db);
  return sqlite3_errstr(rc);
}

void exec_or_throw(sqlite3* db, const std::string& path, const char* sql) {
  char* err = nullptr;
  int rc = sqlite3_exec(db, sql, nullptr, nullptr, &err);
  if (rc != SQLITE_OK) {
    std::string msg = err ? err : sqlite3_errstr(rc);
    sqlite3_free(err);
    throw LogError(path + ": " + msg, rc & 0xff);
  }
}

// Switches a log between WAL and a rollback journal (`mode`: "wal" or "delete"); returns the mode
// in force afterwards (the old one if it could not change, "" on an error). SQLite keeps the mode
// in the file's header and rewrites it when the mode changes, in a transaction journalled like
// any other, in RUN.db-journal: a kill in that moment would leave a hot journal, which only a
// writer may roll back, so the log would open read-only nowhere ("attempt to write a readonly
// database"). Through journal_mode=OFF the header is rewritten in place instead: one write of
// page 1, whose changed bytes all lie in its first 100, done wholly or not at all. (Leaving WAL
// first checkpoints the WAL into the file and deletes it, as always; with a reader in it, the
// log stays in WAL.)
std::string pragma(sqlite3* db, const std::string& sql) {  // its answer's first value, "" on an error
  std::string answer;
  sqlite3_exec(db, sql.c_str(),
               [](void* out, int, char** values, char**) {
                 *static_cast<std::string*>(out) = values[0] ? values[0] : "";
                 return 0;
               },
               &answer, nullptr);
  return answer;
}
std::string switch_journal(sqlite3* db, const std::string& mode) {
  const std::string now = pragma(db, "PRAGMA journal_mode");
  if (now.empty() || now == mode) return now;
  if (const std::string off = pragma(db, "PRAGMA journal_mode=OFF"); off != "off") return off;
  return pragma(db, "PRAGMA journal_mode=" + mode);
}

// Puts a log into WAL (see switch_journal) and synchronous=NORMAL.
void enter_wal(sqlite3* db, const std::string& path) {
  if (switch_journal(db, "wal").empty()) {
    const int rc = sqlite3_errcode(db);
    throw LogError(path + ": cannot switch to WAL: " + sqlite3_errmsg(db), rc & 0xff);
  }
  exec_or_throw(db, path, "PRAGMA synchronous=NORMAL;");
}

// A prepared INSERT of insert_sql() that finalizes itself; values bind by column position
// (col::event::step, ...), as parameter ?position+1.
class Stmt {
 public:
  Stmt(sqlite3* db, const std::string& path, const std::string& sql) : db_(db), path_(&path) {
    if (const int rc = sqlite3_prepare_v2(db, sql.c_str(), -1, &s_, nullptr); rc != SQLITE_OK)
      throw LogError(path + ": " + sqlite3_errmsg(db), rc & 0xff);
  }
  ~Stmt() { sqlite3_finalize(s_); }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;

  Stmt& i(int col, std::int64_t v) { sqlite3_bind_int64(s_, col + 1, v); return *this; }
  Stmt& d(int col, double v) { sqlite3_bind_double(s_, col + 1, v); return *this; }
  Stmt& t(int col, const std::string& v) {
    if (v.empty()) sqlite3_bind_null(s_, col + 1);  // empty text is stored as NULL, read back as ""
    else sqlite3_bind_text(s_, col + 1, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
    return *this;
  }
  Stmt& blob(int col, const std::string& v) {
    sqlite3_bind_blob64(s_, col + 1, v.data(), v.size(), SQLITE_STATIC);
    return *this;
  }
  Stmt& text(int col, std::string_view v) {  // always text, even when empty
    sqlite3_bind_text(s_, col + 1, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
    return *this;
  }
  void run() {
    int rc = sqlite3_step(s_);
    sqlite3_reset(s_);
    sqlite3_clear_bindings(s_);
    if (rc != SQLITE_DONE) throw LogError(*path_ + ": " + sqlite_message(db_, rc), rc & 0xff);
  }

 private:
  sqlite3* db_;
  const std::string* path_;
  sqlite3_stmt* s_ = nullptr;
};

struct Snapshot {
  SnapshotInfo info;
  std::vector<SnapshotParticle> particles;
  std::vector<SnapshotContact> contacts;
  std::vector<SnapshotBond> bonds;
};

}  // namespace

struct LogWriter::Buffer {
  std::map<std::string, std::string> run;  // later set_run for a key replaces the earlier one
  std::vector<Event> events;
  std::vector<MacroRow> macro;
  std::vector<Snapshot> snapshots;
  struct Checkpoint {
    std::int64_t step;
    double time;
    std::string state;
  };
  std::vector<Checkpoint> checkpoints;
  bool empty() const {
    return run.empty() && events.empty() && macro.empty() && snapshots.empty() && checkpoints.empty();
  }
};

namespace {

// Takes the one-writer lock on an existing file; returns the descriptor holding it. flock() is
// separate from SQLite's own (fcntl) locks, and the kernel drops it when a writer dies, even by
// kill -9, so a stale lock never blocks a resume.
// `shown` is the name the message gives (a .partial is reported as the log it will become).
// O_NONBLOCK: opening a FIFO must not wait for a writer.
int lock_log(const std::string& path, const std::string& shown, int flags = O_RDONLY) {
  const int fd = ::open(path.c_str(), flags | O_CLOEXEC | O_NONBLOCK, 0644);
  if (fd < 0) throw LogError(path + ": cannot open: " + std::strerror(errno));
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    ::close(fd);
    if (err == EWOULDBLOCK)
      throw LogError(shown + " is being written by another dem-sim process (is that run still going?)");
    throw LogError(path + ": cannot lock: " + std::strerror(err));
  }
  return fd;
}
int lock_log(const std::string& path) { return lock_log(path, path); }

// Creates a new log's .partial file, or opens one left by a killed start, holding its lock
// before anything is written, so that of two starts to one log exactly one goes on. The file
// is checked to still be the one under that name after the lock is taken: the previous
// holder may have removed it in between.
int lock_new_partial(const std::string& partial, const std::string& path) {
  for (;;) {
    const int fd = lock_log(partial, path, O_RDWR | O_CREAT | O_NOFOLLOW);
    struct stat held {}, named {};
    if (::fstat(fd, &held) == 0 && ::stat(partial.c_str(), &named) == 0 && held.st_ino == named.st_ino &&
        held.st_dev == named.st_dev)
      return fd;
    ::close(fd);
  }
}

// Whether `path` holds a dem-sim log (a run table with schema_version): the only kind of
// non-empty file --force replaces.
bool is_dem_log(const std::string& path) {
  if (!has_sqlite_header(path)) return false;
  sqlite3* db = nullptr;
  bool yes = false;
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK) {
    sqlite3_stmt* s = nullptr;
    yes = sqlite3_prepare_v2(db, kVersionQuery.c_str(), -1, &s, nullptr) == SQLITE_OK &&
          sqlite3_step(s) == SQLITE_ROW;
    sqlite3_finalize(s);
  }
  sqlite3_close_v2(db);
  return yes;
}

// Where a new log goes must be an existing, writable directory: say so plainly rather than
// with SQLite's "unable to open database file".
// Its name, with the longest suffix the log's files get, must fit the file system's limit.
void check_directory(const std::string& path) {
  std::filesystem::path dir = std::filesystem::path(path).parent_path();
  if (dir.empty()) dir = ".";
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec))
    throw LogError(path + ": the directory " + dir.string() + " does not exist");
  if (::access(dir.c_str(), W_OK | X_OK) != 0)
    throw LogError(path + ": cannot write in the directory " + dir.string() + ": " + std::strerror(errno));
  constexpr std::string_view kLongestSuffix = ".partial-journal";
  const long name_max = ::pathconf(dir.c_str(), _PC_NAME_MAX);
  const std::size_t name = std::filesystem::path(path).filename().string().size();
  if (name_max > 0 && name + kLongestSuffix.size() > static_cast<std::size_t>(name_max))
    throw LogError(path + ": the file name has " + std::to_string(name) + " characters; with the suffix '" +
                   std::string(kLongestSuffix) + "' of the files beside it, it must have at most " +
                   std::to_string(name_max - static_cast<long>(kLongestSuffix.size())));
}

}  // namespace

void LogWriter::remove(const std::string& path) { remove_db_files(path); }

namespace {
// The part of check_target() about a file already at `path`; publish() repeats it, since
// another start may have published its log there meanwhile.
void check_existing(const std::string& path, bool overwrite) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return;
  const auto st = std::filesystem::status(path, ec);
  if (std::filesystem::is_directory(st)) throw LogError(path + " is a directory");
  if (!std::filesystem::is_regular_file(st))
    throw LogError(path + " is not a regular file (a device, FIFO or socket); --force replaces only a dem-sim log");
  ::close(lock_log(path));  // never replace a log another dem-sim is still writing
  if (!overwrite) throw LogError(path + " already exists; pass --force to overwrite");
  if (std::filesystem::file_size(path, ec) > 0 && !is_dem_log(path))
    throw LogError(path + " is not a dem-sim run log; --force replaces only a dem-sim log (or an empty file)");
}
}  // namespace

void LogWriter::check_target(const std::string& path, bool overwrite) {
  if (path.empty()) throw LogError("the run log's file name is empty");
  check_existing(path, overwrite);
  check_directory(path);
  std::error_code ec;
  const std::string partial = path + ".partial";
  if (std::filesystem::exists(partial, ec)) {  // another start in progress, or one that was killed
    if (!std::filesystem::is_regular_file(partial, ec)) throw LogError(partial + " is not a regular file");
    ::close(lock_log(partial, path));
  }
}

// A new log is built as RUN.db.partial (rollback journal, so it is one self-contained file) and
// renamed to RUN.db only once its first commit is in: a run killed while it starts, or one that
// fails to, never leaves a half-made log under the requested name, and --force replaces the
// old log only then. After the rename the log switches to WAL.
std::unique_ptr<LogWriter> LogWriter::create(const std::string& path, bool overwrite) {
  check_target(path, overwrite);
  const std::string partial = path + ".partial";
  const int fd = lock_new_partial(partial, path);
  // Ours now: whatever a killed start left in it goes.
  std::error_code ec;
  std::filesystem::remove(partial + "-journal", ec);
  if (::ftruncate(fd, 0) != 0) {
    const int err = errno;
    ::close(fd);
    throw LogError(path + ": cannot create the run log: " + std::strerror(err));
  }
  sqlite3* db = nullptr;
  int rc = sqlite3_open_v2(partial.c_str(), &db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr);
  if (rc != SQLITE_OK) {
    std::string msg = sqlite_message(db, rc);
    sqlite3_close_v2(db);
    remove_db_files(partial);
    ::close(fd);
    throw LogError(path + ": cannot create the run log: " + msg, rc & 0xff);
  }
  try {
    sqlite3_busy_timeout(db, 5000);
    exec_or_throw(db, path, "PRAGMA synchronous=NORMAL;");
    exec_or_throw(db, path, "BEGIN");
    exec_or_throw(db, path, schema_ddl().c_str());
    {
      Stmt s(db, path, insert_sql(kRunTable, "INSERT"));
      s.text(col::run::key, run_key::schema_version).text(col::run::value, std::to_string(kSchemaVersion)).run();
      s.text(col::run::key, run_key::status).text(col::run::value, "running").run();
    }
    exec_or_throw(db, path, "COMMIT");
  } catch (const LogError&) {
    sqlite3_close_v2(db);
    remove_db_files(partial);
    ::close(fd);
    throw;
  }
  auto w = std::unique_ptr<LogWriter>(new LogWriter(db, path, fd, overwrite));
  w->published_ = false;
  return w;
}

void LogWriter::publish() {
  const std::string partial = path_ + ".partial";
  sqlite3_close_v2(db_);
  db_ = nullptr;
  std::error_code ec;
  if (std::filesystem::exists(path_, ec)) check_existing(path_, overwrite_);
  // Side files at the name go first, with or without the log they belonged to (a killed run's
  // log deleted without its -wal, a hot -journal): SQLite would replay them into the new log.
  // The old log itself stays until rename() replaces it in one step.
  for (const char* suffix : {"-wal", "-shm", "-journal"}) std::filesystem::remove(path_ + suffix, ec);
  if (::rename(partial.c_str(), path_.c_str()) != 0)
    throw LogError(path_ + ": cannot move " + partial + " into place: " + std::strerror(errno));
  std::filesystem::remove(partial + "-journal", ec);
  published_ = true;
  const int rc = sqlite3_open_v2(path_.c_str(), &db_, SQLITE_OPEN_READWRITE, nullptr);
  if (rc != SQLITE_OK) throw LogError(path_ + ": cannot reopen the run log: " + sqlite_message(db_, rc), rc & 0xff);
  sqlite3_busy_timeout(db_, 5000);
  enter_wal(db_, path_);
  if (max_pages_ > 0) limit_pages(max_pages_);
  // The lock moves with the file (it is the same inode): lock_fd_ keeps holding it.
}

std::unique_ptr<LogWriter> LogWriter::open_existing(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw LogError(path + ": no such file");
  if (!std::filesystem::is_regular_file(path, ec) || !has_sqlite_header(path))
    throw LogError(path + ": not an SQLite database");
  const int fd = lock_log(path);
  sqlite3* db = nullptr;
  // No SQLITE_OPEN_CREATE: a path that vanished in between is not silently recreated.
  int rc = sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READWRITE, nullptr);
  try {
    if (rc != SQLITE_OK) throw LogError(path + ": cannot open for writing: " + sqlite_message(db, rc), rc & 0xff);
    sqlite3_busy_timeout(db, 5000);
    enter_wal(db, path);
    std::string version;
    {
      sqlite3_stmt* s = nullptr;
      if (sqlite3_prepare_v2(db, kVersionQuery.c_str(), -1, &s, nullptr) ==
              SQLITE_OK &&
          sqlite3_step(s) == SQLITE_ROW && sqlite3_column_text(s, 0))
        version = reinterpret_cast<const char*>(sqlite3_column_text(s, 0));
      sqlite3_finalize(s);
    }
    if (version.empty()) throw LogError(path + ": not a dem-sim run log (no run.schema_version)");
    if (version != std::to_string(kSchemaVersion))
      throw LogError(path + ": schema version " + version + ", this build writes version " +
                     std::to_string(kSchemaVersion));
    exec_or_throw(db, path, schema_additions_ddl().c_str());
  } catch (const LogError&) {
    sqlite3_close_v2(db);
    ::close(fd);
    throw;
  }
  return std::unique_ptr<LogWriter>(new LogWriter(db, path, fd, false));
}

LogWriter::LogWriter(sqlite3* db, std::string path, int lock_fd, bool overwrite)
    : db_(db), path_(std::move(path)), lock_fd_(lock_fd), overwrite_(overwrite), buffer_(std::make_unique<Buffer>()) {}

LogWriter::~LogWriter() {  // never throws; unsaved rows are dropped
  sqlite3_close_v2(db_);
  // A log that never had its first commit never appears under its name.
  if (!published_) remove_db_files(path_ + ".partial");
  if (lock_fd_ >= 0) ::close(lock_fd_);
}

void LogWriter::add_checkpoint(std::int64_t step, double time, std::string state) {
  buffer_->checkpoints.push_back({step, time, std::move(state)});
}

bool LogWriter::finish() {
  // Leaving WAL checkpoints the WAL into the file and needs the only connection: a busy wait
  // for a reader would stall the end of the run, so one try only.
  sqlite3_busy_timeout(db_, 0);
  const bool ok = switch_journal(db_, "delete") == "delete";
  sqlite3_busy_timeout(db_, 5000);
  return ok;
}

void LogWriter::discard_pending() {
  *buffer_ = Buffer{};
  // Moves the WAL into the database and empties it: a WAL that hit the file size limit (or
  // filled the disk) then has room again for the small write of the status. Best effort.
  sqlite3_wal_checkpoint_v2(db_, nullptr, SQLITE_CHECKPOINT_TRUNCATE, nullptr, nullptr);
}

void LogWriter::limit_pages(std::int64_t pages) {
  max_pages_ = pages;
  exec_or_throw(db_, path_, ("PRAGMA max_page_count = " + std::to_string(pages)).c_str());
}

void LogWriter::commit() {
  write_buffer(std::nullopt);
  if (!published_) publish();
}
void LogWriter::commit_truncating_after(std::int64_t step) { write_buffer(step); }

void LogWriter::set_run(const std::string& key, const std::string& value) {
  // A key the manifest lacks would be undocumented and unknown to every reader.
  if (!is_run_key(key)) throw std::logic_error("run key '" + key + "' is not declared in events/log_manifest.h");
  buffer_->run[key] = value;
}
void LogWriter::add_event(const Event& e) { buffer_->events.push_back(e); }
void LogWriter::add_macro(const MacroRow& m) { buffer_->macro.push_back(m); }
void LogWriter::add_snapshot(const SnapshotInfo& info, const std::vector<SnapshotParticle>& particles,
                             const std::vector<SnapshotContact>& contacts,
                             const std::vector<SnapshotBond>& bonds) {
  buffer_->snapshots.push_back(Snapshot{info, particles, contacts, bonds});
}

void LogWriter::write_buffer(std::optional<std::int64_t> truncate_after) {
  Buffer& b = *buffer_;
  if (b.empty() && !truncate_after) return;
  exec_or_throw(db_, path_, "BEGIN IMMEDIATE");
  try {
    if (truncate_after) {  // every table with a step column
      for (const Table* t : kTables)
        if (std::any_of(t->columns.begin(), t->columns.end(), [](const Column& c) { return c.name == "step"; }))
          exec_or_throw(db_, path_, ("DELETE FROM " + std::string(t->name) + " WHERE step > " +
                                     std::to_string(*truncate_after)).c_str());
    }
    if (!b.run.empty()) {
      Stmt s(db_, path_, insert_sql(kRunTable));
      for (const auto& [k, v] : b.run) s.text(col::run::key, k).text(col::run::value, v).run();
    }
    if (!b.events.empty()) {
      namespace c = col::event;
      Stmt s(db_, path_, insert_sql(kEventsTable, "INSERT"));  // c::id unbound: SQLite numbers the rows
      for (const Event& e : b.events)
        s.i(c::step, e.step).d(c::time, e.time).d(c::strain, e.strain).text(c::kind, kind_name(e.kind))
            .i(c::particle, e.particle).i(c::other, e.other).d(c::x, e.x).d(c::y, e.y).d(c::z, e.z)
            .d(c::radius, e.radius).d(c::value, e.value).d(c::force, e.force).d(c::mass, e.mass)
            .t(c::mode, e.mode).run();
    }
    if (!b.macro.empty()) {
      namespace c = col::macro;
      Stmt s(db_, path_, insert_sql(kMacroTable));
      for (const MacroRow& m : b.macro)
        s.i(c::step, m.step).d(c::time, m.time).d(c::strain, m.strain).d(c::stress_zz, m.stress_zz)
            .d(c::stress_xx, m.stress_xx).d(c::stress_yy, m.stress_yy).d(c::porosity, m.porosity)
            .i(c::particles, m.particles).i(c::contacts, m.contacts).i(c::bonds, m.bonds)
            .d(c::kinetic_energy, m.kinetic_energy).d(c::stress_zz_bottom, m.stress_zz_bottom)
            .d(c::coordination, m.coordination).d(c::height, m.height).d(c::dt, m.dt).run();
    }
    if (!b.snapshots.empty()) {
      namespace ci = col::snapshot;
      namespace cp = col::snapshot_particle;
      namespace cc = col::snapshot_contact;
      namespace cb = col::snapshot_bond;
      Stmt si(db_, path_, insert_sql(kSnapshotsTable));
      Stmt sp(db_, path_, insert_sql(kSnapshotParticlesTable));
      Stmt sc(db_, path_, insert_sql(kSnapshotContactsTable));
      Stmt sb(db_, path_, insert_sql(kSnapshotBondsTable));
      for (const Snapshot& snap : b.snapshots) {
        const std::int64_t step = snap.info.step;
        si.i(ci::step, step).d(ci::time, snap.info.time).d(ci::strain, snap.info.strain)
            .d(ci::height, snap.info.height).i(ci::particles, snap.info.particles).run();
        for (const SnapshotParticle& p : snap.particles)
          sp.i(cp::step, step).i(cp::id, p.id).d(cp::x, p.x).d(cp::y, p.y).d(cp::z, p.z).d(cp::radius, p.radius)
              .i(cp::status, static_cast<std::int64_t>(p.status)).d(cp::fmax, p.fmax).run();
        for (const SnapshotContact& c : snap.contacts)
          sc.i(cc::step, step).i(cc::a, c.a).i(cc::b, c.b).d(cc::fn, c.fn).run();
        for (const SnapshotBond& bd : snap.bonds) sb.i(cb::step, step).i(cb::a, bd.a).i(cb::b, bd.b).run();
      }
    }
    if (!b.checkpoints.empty()) {
      namespace c = col::checkpoint;
      Stmt s(db_, path_, insert_sql(kCheckpointsTable));
      for (const Buffer::Checkpoint& cp : b.checkpoints)
        s.i(c::step, cp.step).d(c::time, cp.time).blob(c::state, cp.state).run();
    }
    exec_or_throw(db_, path_, "COMMIT");
  } catch (const LogError&) {
    sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
    throw;  // the buffer is kept, so the caller may retry after freeing space
  }
  b = Buffer{};
}

}  // namespace dem::events
