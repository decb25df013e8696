// What the sweep tests share (test_sweep, test_sweep_emit, test_scene_overrides): the tiny
// scene every study varies, a sweep file over it, scratch paths emptied first, and a log's
// columns read back as text.
#pragma once
#include <sqlite3.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace dem::test {

inline const std::string kSweepTiny = std::string(DEM_SOURCE_DIR) + "/tests/scenes/sweep-tiny.toml";

// A fresh path in this test's scratch directory: a file or folder there before, and a log's
// side files, are gone.
inline std::string scratch(const std::string& name) {
  std::filesystem::create_directories(DEM_TEST_SCRATCH);
  const std::string p = std::string(DEM_TEST_SCRATCH) + "/" + name;
  for (const char* side : {"", "-wal", "-shm"}) std::filesystem::remove_all(p + side);
  return p;
}

inline std::string slurp(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// A sweep file over the tiny scene: its `scene` line, then `body`.
inline std::string write_sweep(const std::string& name, const std::string& body) {
  const std::string p = scratch(name);
  std::ofstream(p) << "scene = \"" << kSweepTiny << "\"\n" << body;
  return p;
}

// One column of every row, in order, as text (NULL as "").
inline std::vector<std::string> column(const std::string& db_path, const std::string& sql) {
  sqlite3* db = nullptr;
  REQUIRE(sqlite3_open_v2(db_path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK);
  sqlite3_stmt* s = nullptr;
  REQUIRE(sqlite3_prepare_v2(db, sql.c_str(), -1, &s, nullptr) == SQLITE_OK);
  std::vector<std::string> out;
  while (sqlite3_step(s) == SQLITE_ROW) {
    const unsigned char* t = sqlite3_column_text(s, 0);
    out.emplace_back(t ? reinterpret_cast<const char*>(t) : "");
  }
  sqlite3_finalize(s);
  sqlite3_close(db);
  return out;
}

// The first row's value; "" when there is none.
inline std::string query1(const std::string& db_path, const std::string& sql) {
  const std::vector<std::string> values = column(db_path, sql);
  return values.empty() ? "" : values.front();
}

inline void exec(const std::string& db_path, const std::string& sql) {
  sqlite3* db = nullptr;
  REQUIRE(sqlite3_open(db_path.c_str(), &db) == SQLITE_OK);
  REQUIRE(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, nullptr) == SQLITE_OK);
  sqlite3_close(db);
}

}  // namespace dem::test
