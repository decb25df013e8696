// Writes a run log. Rows are buffered in memory and written by commit() in one transaction
// (WAL mode), so a run killed at any moment leaves every row up to its last commit.
#pragma once
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "log_records.h"

struct sqlite3;

namespace dem::events {

// Any failure of the log (cannot create, disk full, read-only...): the message names the file.
class LogError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class LogWriter {
 public:
  // Creates a new log at `path` with the schema and run.schema_version.
  // Refuses an existing file unless `overwrite`; on failure leaves no file behind.
  static std::unique_ptr<LogWriter> create(const std::string& path, bool overwrite);
  ~LogWriter();
  LogWriter(const LogWriter&) = delete;
  LogWriter& operator=(const LogWriter&) = delete;

  // run(key, value): written at the next commit; a later value for the same key replaces it.
  void set_run(const std::string& key, const std::string& value);
  void add_event(const Event& e);
  void add_macro(const MacroRow& m);
  void add_snapshot(const SnapshotInfo& info, const std::vector<SnapshotParticle>& particles,
                    const std::vector<SnapshotContact>& contacts,
                    const std::vector<SnapshotBond>& bonds);
  // Writes everything buffered in one transaction.
  void commit();
  const std::string& path() const { return path_; }

 private:
  LogWriter(sqlite3* db, std::string path);
  sqlite3* db_;
  std::string path_;
  struct Buffer;
  std::unique_ptr<Buffer> buffer_;
};

}  // namespace dem::events
