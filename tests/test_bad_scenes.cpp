// Every scene in tests/bad-scenes/ is refused with the message its first line expects
// ("# expect: ..."), naming the file and the key or line; and the CLI exits 2 and writes nothing.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>

#include "run/runner.h"
#include "scene/scene.h"

namespace fs = std::filesystem;

TEST_CASE("every bad scene is refused with its expected message", "[scene][bad-input]") {
  const fs::path dir = fs::path(DEM_SOURCE_DIR) / "tests" / "bad-scenes";
  int checked = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() != ".toml") continue;
    std::ifstream in(entry.path());
    std::string first;
    std::getline(in, first);
    const std::string tag = "# expect: ";
    REQUIRE(first.rfind(tag, 0) == 0);
    const std::string expected = first.substr(tag.size());
    std::string message = "(accepted)";
    try {
      dem::Scene scene = dem::load_scene(entry.path().string());
      dem::prepare_run(scene);
    } catch (const dem::SceneError& e) {
      message = e.what();
    }
    INFO(entry.path().filename().string() << ": " << message);
    CHECK(message.find(expected) != std::string::npos);
    // It names the scene file, or the data file it points to.
    CHECK((message.find(entry.path().filename().string()) != std::string::npos ||
           message.find(".data") != std::string::npos || message.find(".txt") != std::string::npos));
    ++checked;
  }
  CHECK(checked >= 12);
}

TEST_CASE("dem-sim exits 2 on a bad scene and writes no log", "[scene][bad-input][cli]") {
  const fs::path scene = fs::path(DEM_SOURCE_DIR) / "tests" / "bad-scenes" / "negative-radius.toml";
  fs::create_directories(DEM_TEST_SCRATCH);
  const fs::path out = fs::path(DEM_TEST_SCRATCH) / "bad.db";
  fs::remove(out);
  const std::string cmd = std::string(DEM_SIM_EXE) + " run " + scene.string() + " --out " + out.string() + " 2>/dev/null";
  const int status = std::system(cmd.c_str());
  CHECK(WEXITSTATUS(status) == 2);
  CHECK_FALSE(fs::exists(out));
}

TEST_CASE("dem-sim refuses to overwrite an existing log without --force", "[cli]") {
  fs::create_directories(DEM_TEST_SCRATCH);
  const fs::path out = fs::path(DEM_TEST_SCRATCH) / "existing.db";
  { std::ofstream(out) << "precious"; }
  const std::string cmd = std::string(DEM_SIM_EXE) + " run " + (fs::path(DEM_SOURCE_DIR) / "scenes" / "demo.toml").string() +
                          " --out " + out.string() + " 2>/dev/null";
  CHECK(WEXITSTATUS(std::system(cmd.c_str())) == 2);
  std::ifstream in(out);
  std::string content;
  in >> content;
  CHECK(content == "precious");
}
