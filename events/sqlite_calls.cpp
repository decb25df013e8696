// SQLite's calls as the log writer makes them (sqlite_calls.h), and what each SQLite failure
// asks of the user (LogError::remedy).
#include "sqlite_calls.h"

#include <sqlite3.h>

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

std::string pragma(sqlite3* db, const std::string& sql) {
  std::string answer;
  sqlite3_exec(db, sql.c_str(),
               [](void* out, int, char** values, char**) {
                 *static_cast<std::string*>(out) = values[0] ? values[0] : "";
                 return 0;
               },
               &answer, nullptr);
  return answer;
}

Stmt::Stmt(sqlite3* db, const std::string& path, const std::string& sql) : db_(db), path_(&path) {
  if (const int rc = sqlite3_prepare_v2(db, sql.c_str(), -1, &s_, nullptr); rc != SQLITE_OK)
    throw LogError(path + ": " + sqlite3_errmsg(db), rc & 0xff);
}
Stmt::~Stmt() { sqlite3_finalize(s_); }

Stmt& Stmt::i(int col, std::int64_t v) {
  sqlite3_bind_int64(s_, col + 1, v);
  return *this;
}
Stmt& Stmt::d(int col, double v) {
  sqlite3_bind_double(s_, col + 1, v);
  return *this;
}
Stmt& Stmt::t(int col, const std::string& v) {
  if (v.empty()) sqlite3_bind_null(s_, col + 1);
  else sqlite3_bind_text(s_, col + 1, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
  return *this;
}
Stmt& Stmt::blob(int col, const std::string& v) {
  sqlite3_bind_blob64(s_, col + 1, v.data(), v.size(), SQLITE_STATIC);
  return *this;
}
Stmt& Stmt::text(int col, std::string_view v) {
  sqlite3_bind_text(s_, col + 1, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
  return *this;
}

void Stmt::run() {
  int rc = sqlite3_step(s_);
  sqlite3_reset(s_);
  sqlite3_clear_bindings(s_);
  if (rc != SQLITE_DONE) throw LogError(*path_ + ": " + sqlite_message(db_, rc), rc & 0xff);
}

}  // namespace dem::events
