// Running dem-analyze or dem-replay from a test, and the bad-log cases both must refuse in the
// same way: one line "<tool>: <message>" on stderr, exit 2, and no --out directory made.
#pragma once
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

#include "log_writer.h"

namespace dem::test {

struct ToolRun {
  int status = -1;   // exit status
  std::string err;   // what it wrote on stderr
};

inline ToolRun run_tool(const std::string& exe, const std::string& args, const std::filesystem::path& stderr_file) {
  const std::string cmd = exe + " " + args + " >/dev/null 2>" + stderr_file.string();
  const int rc = std::system(cmd.c_str());
  ToolRun r;
  r.status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  std::ifstream in(stderr_file);
  r.err.assign(std::istreambuf_iterator<char>(in), {});
  return r;
}

// A missing file, a file that is not SQLite, a log of another schema version.
inline void check_rejects_bad_logs(const std::string& tool,
                                   const std::function<ToolRun(const std::string&)>& run,
                                   const std::function<std::filesystem::path(const std::string&)>& scratch) {
  namespace fs = std::filesystem;
  const fs::path out = scratch("bad-out");
  const fs::path missing = scratch("missing.db");
  ToolRun r = run(missing.string() + " --out " + out.string());
  CHECK(r.status == 2);
  CHECK(r.err == tool + ": " + missing.string() + ": no such file\n");
  CHECK_FALSE(fs::exists(out));

  const fs::path text = scratch("text.db");
  { std::ofstream(text) << "SQLite format 2, honest\n"; }
  r = run(text.string() + " --out " + out.string());
  CHECK(r.status == 2);
  CHECK(r.err == tool + ": " + text.string() + ": not an SQLite database\n");
  CHECK_FALSE(fs::exists(out));

  const fs::path v9 = scratch("v9.db");
  events::LogWriter::create(v9.string(), false)->commit();
  sqlite3* db = nullptr;
  REQUIRE(sqlite3_open(v9.string().c_str(), &db) == SQLITE_OK);
  sqlite3_exec(db, "UPDATE run SET value='9' WHERE key='schema_version'", nullptr, nullptr, nullptr);
  sqlite3_close(db);
  r = run(v9.string() + " --out " + out.string());
  CHECK(r.status == 2);
  CHECK(r.err == tool + ": " + v9.string() + ": schema version 9, this build reads version 1\n");
  CHECK_FALSE(fs::exists(out));
}

}  // namespace dem::test
