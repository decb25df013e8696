// SQLite's calls as the log writer makes them (internal to events/): every failure a LogError
// naming the file, with SQLite's result code; a prepared INSERT that finalizes itself.
#pragma once
#include <cstdint>
#include <string>
#include <string_view>

#include "log_error.h"

struct sqlite3;
struct sqlite3_stmt;

namespace dem::events {

// SQLite's message for `rc`: the connection's own when there is one.
std::string sqlite_message(sqlite3* db, int rc);
// Runs `sql`; throws LogError naming `path` when it fails.
void exec_or_throw(sqlite3* db, const std::string& path, const char* sql);
// The first value a PRAGMA answers; "" on an error.
std::string pragma(sqlite3* db, const std::string& sql);

// A prepared INSERT of insert_sql() that finalizes itself; values bind by column position
// (col::event::step, ...), as parameter ?position+1.
class Stmt {
 public:
  Stmt(sqlite3* db, const std::string& path, const std::string& sql);
  ~Stmt();
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;

  Stmt& i(int col, std::int64_t v);
  Stmt& d(int col, double v);
  Stmt& t(int col, const std::string& v);     // empty text is stored as NULL, read back as ""
  Stmt& blob(int col, const std::string& v);  // bound without a copy: v must outlive run()
  Stmt& text(int col, std::string_view v);    // always text, even when empty
  // Inserts the row bound so far and clears the bindings; throws LogError when it fails.
  void run();

 private:
  sqlite3* db_;
  const std::string* path_;
  sqlite3_stmt* s_ = nullptr;
};

}  // namespace dem::events
