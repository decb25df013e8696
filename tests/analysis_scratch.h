// What the analysis tests that write logs share: a scratch path of their own, emptied.
#pragma once
#include <filesystem>
#include <string>

namespace dem::test {

inline std::filesystem::path analysis_scratch(const std::string& name) {
  namespace fs = std::filesystem;
  fs::path p = fs::path(DEM_TEST_SCRATCH) / name;
  fs::create_directories(p.parent_path());
  fs::remove_all(p);
  for (const char* s : {"-wal", "-shm"}) fs::remove(p.string() + s);
  return p;
}

}  // namespace dem::test
