// A run log's file through its life (internal to events/; LogWriter is the public face): made
// as RUN.db.partial under a lock, published under its name with its first commit, written in
// WAL while the run goes on, left in a rollback journal when it ends. One writer at a time:
// the file is held by flock() while this object lives.
#pragma once
#include <cstdint>
#include <memory>
#include <string>

#include "log_error.h"

struct sqlite3;

namespace dem::events {

class LogFile {
 public:
  // See LogWriter::check_target.
  static void check_target(const std::string& path, bool overwrite);
  // A new log at `path`.partial, holding the schema and run.schema_version; published() is false
  // until publish().
  static std::unique_ptr<LogFile> create(const std::string& path, bool overwrite);
  // An existing log of this schema version, in WAL, with the tables a later schema revision
  // added.
  static std::unique_ptr<LogFile> open_existing(const std::string& path);
  // Removes the log and its side files.
  static void remove(const std::string& path);
  ~LogFile();  // never throws; an unpublished log goes
  LogFile(const LogFile&) = delete;
  LogFile& operator=(const LogFile&) = delete;

  sqlite3* db() const { return db_; }
  const std::string& path() const { return path_; }
  bool published() const { return published_; }
  // Moves a new log from .partial to its name and into WAL (call after its first commit).
  void publish();
  // WAL -> rollback journal (see LogWriter::finish); false, still in WAL, if a reader holds it.
  bool leave_wal();
  // Empties the WAL into the database, best effort (room for a last small write).
  void checkpoint_wal();
  // Caps the database at this many pages (kept across publish()).
  void limit_pages(std::int64_t pages);

 private:
  LogFile(sqlite3* db, std::string path, int lock_fd, bool overwrite, bool published);
  sqlite3* db_;
  std::string path_;
  int lock_fd_;                 // holds flock(LOCK_EX) on the log while this object lives
  bool overwrite_;              // create(..., overwrite): publish() may replace an existing log
  bool published_;              // false until a new log's first commit has moved it into place
  std::int64_t max_pages_ = 0;  // limit_pages(), kept across the reopening at publish()
};

}  // namespace dem::events
