// The run log's layout never changes within a schema version: the DDL a new log is made with,
// and what SQLite stores of it, equal tests/log/schema-v1.sql byte for byte (the DDL of every
// version-1 log written so far; never edit it, add a schema-v2.sql with a new version).
#include <sqlite3.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "log_schema.h"
#include "log_writer.h"

namespace fs = std::filesystem;
using namespace dem::events;

namespace {

std::string scratch(const std::string& name) {
  fs::path dir = fs::path(DEM_TEST_SCRATCH);
  fs::create_directories(dir);
  fs::path p = dir / name;
  for (const char* s : {"", "-wal", "-shm", ".partial"}) fs::remove(p.string() + s);
  return p.string();
}

std::string stored_ddl() {
  std::ifstream in(fs::path(DEM_SOURCE_DIR) / "tests" / "log" / "schema-v1.sql");
  REQUIRE(in);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The statements of a DDL text, each without its ';' and the line break after it.
std::vector<std::string> statements(const std::string& ddl) {
  std::vector<std::string> out;
  std::size_t from = 0;
  for (std::size_t end; (end = ddl.find(";\n", from)) != std::string::npos; from = end + 2)
    out.push_back(ddl.substr(from, end - from));
  return out;
}

// sqlite_master's sql of every table and index made by a statement (not SQLite's own
// autoindexes), in the order they were made.
std::vector<std::string> stored_sql(const std::string& path) {
  sqlite3* db = nullptr;
  REQUIRE(sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK);
  sqlite3_stmt* s = nullptr;
  REQUIRE(sqlite3_prepare_v2(db, "SELECT sql FROM sqlite_master WHERE sql IS NOT NULL ORDER BY rowid", -1, &s,
                             nullptr) == SQLITE_OK);
  std::vector<std::string> out;
  while (sqlite3_step(s) == SQLITE_ROW) out.emplace_back(reinterpret_cast<const char*>(sqlite3_column_text(s, 0)));
  sqlite3_finalize(s);
  sqlite3_close(db);
  return out;
}

}  // namespace

TEST_CASE("the schema DDL is version 1's, byte for byte", "[log][schema]") {
  CHECK(kSchemaVersion == 1);
  const std::string ddl(kSchemaDDL);
  CHECK(ddl.substr(ddl.find_first_not_of('\n')) == stored_ddl());
  CHECK(statements(stored_ddl()).size() == 9);  // 8 tables and 1 index
}

TEST_CASE("a new log stores version 1's DDL; a reopened old log gets its checkpoints table the same",
          "[log][schema]") {
  const std::string path = scratch("schema.db");
  LogWriter::create(path, false)->commit();
  const std::vector<std::string> v1 = statements(stored_ddl());
  CHECK(stored_sql(path) == v1);

  sqlite3* db = nullptr;
  REQUIRE(sqlite3_open(path.c_str(), &db) == SQLITE_OK);
  REQUIRE(sqlite3_exec(db, "DROP TABLE checkpoints", nullptr, nullptr, nullptr) == SQLITE_OK);
  sqlite3_close(db);
  LogWriter::open_existing(path);  // adds the table, as for a log from before checkpoints
  CHECK(stored_sql(path) == v1);
}
