// A run log's file through its life (log_file.h): the checks before a log is made, the
// .partial it is built as and the rename that publishes it, the one-writer lock, and the
// switches between WAL (while a run writes) and a rollback journal (once it has ended).
#include "log_file.h"

#include <fcntl.h>
#include <sqlite3.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <string_view>
#include <system_error>
#include <utility>

#include "log_schema.h"
#include "sqlite_calls.h"
#include "sqlite_file.h"

namespace dem::events {

namespace {

// run.schema_version: what makes a file a dem-sim log, and of which version.
const std::string kVersionQuery = "SELECT value FROM run WHERE key = '" + std::string(run_key::schema_version) + "'";

// Removes the database and its WAL side files; used when creation fails half-way.
void remove_db_files(const std::string& path) {
  std::error_code ec;
  for (const char* suffix : {"", "-wal", "-shm", "-journal"})  // (a .partial is passed as path)
    std::filesystem::remove(path + suffix, ec);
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

void LogFile::remove(const std::string& path) { remove_db_files(path); }

void LogFile::check_target(const std::string& path, bool overwrite) {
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
std::unique_ptr<LogFile> LogFile::create(const std::string& path, bool overwrite) {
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
  return std::unique_ptr<LogFile>(new LogFile(db, path, fd, overwrite, false));
}

void LogFile::publish() {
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

std::unique_ptr<LogFile> LogFile::open_existing(const std::string& path) {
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
  return std::unique_ptr<LogFile>(new LogFile(db, path, fd, false, true));
}

LogFile::LogFile(sqlite3* db, std::string path, int lock_fd, bool overwrite, bool published)
    : db_(db), path_(std::move(path)), lock_fd_(lock_fd), overwrite_(overwrite), published_(published) {}

LogFile::~LogFile() {
  sqlite3_close_v2(db_);
  // A log that never had its first commit never appears under its name.
  if (!published_) remove_db_files(path_ + ".partial");
  if (lock_fd_ >= 0) ::close(lock_fd_);
}

bool LogFile::leave_wal() {
  // Leaving WAL checkpoints the WAL into the file and needs the only connection: a busy wait
  // for a reader would stall the end of the run, so one try only.
  sqlite3_busy_timeout(db_, 0);
  const bool ok = switch_journal(db_, "delete") == "delete";
  sqlite3_busy_timeout(db_, 5000);
  return ok;
}

void LogFile::checkpoint_wal() {
  sqlite3_wal_checkpoint_v2(db_, nullptr, SQLITE_CHECKPOINT_TRUNCATE, nullptr, nullptr);
}

void LogFile::limit_pages(std::int64_t pages) {
  max_pages_ = pages;
  exec_or_throw(db_, path_, ("PRAGMA max_page_count = " + std::to_string(pages)).c_str());
}

}  // namespace dem::events
