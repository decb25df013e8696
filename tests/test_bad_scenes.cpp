// Every scene in tests/bad-scenes/ is refused with the message its first line expects
// ("# expect: ..."), naming the file and the key or line; and the CLI exits 2 and writes nothing.
// Two more kinds of first line: "# expect warning: ..." a scene `dem-sim check` accepts with
// that warning, "# expect stop: ..." one whose run stops with that status (impossible physics
// the run finds in its own state; each such scene runs a few steps).
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "log_writer.h"
#include "run/runner.h"
#include "scene/scene.h"

namespace fs = std::filesystem;

namespace {

// What the scene gives for its kind of expectation: the error, the output of check, or the
// run's status.
std::string outcome(const fs::path& scene_file, const std::string& kind) {
  try {
    dem::Scene scene = dem::load_scene(scene_file.string());
    dem::PreparedRun run = dem::prepare_run(scene);
    if (kind == "warning") {
      std::ostringstream check;
      dem::describe_run(run, check);
      return check.str();
    }
    if (kind == "stop") {
      fs::create_directories(DEM_TEST_SCRATCH);
      dem::RunOptions opt;
      opt.out = (fs::path(DEM_TEST_SCRATCH) / (scene_file.stem().string() + ".db")).string();
      dem::events::LogWriter::remove(opt.out);
      return dem::execute_run(run, opt).status;
    }
    return "(accepted)";
  } catch (const dem::SceneError& e) {
    return e.what();
  }
}

}  // namespace

TEST_CASE("every bad scene is refused with its expected message", "[scene][bad-input]") {
  const fs::path dir = fs::path(DEM_SOURCE_DIR) / "tests" / "bad-scenes";
  int checked = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() != ".toml") continue;
    std::ifstream in(entry.path());
    std::string first;
    std::getline(in, first);
    std::string kind;
    for (const char* k : {"warning", "stop"})
      if (first.rfind(std::string("# expect ") + k + ": ", 0) == 0) kind = k;
    const std::string tag = kind.empty() ? "# expect: " : "# expect " + kind + ": ";
    REQUIRE(first.rfind(tag, 0) == 0);
    const std::string expected = first.substr(tag.size());
    const std::string message = outcome(entry.path(), kind);
    INFO(entry.path().filename().string() << ": " << message);
    CHECK(message.find(expected) != std::string::npos);
    // An error names the scene file, or the data file it points to.
    if (kind.empty())
      CHECK((message.find(entry.path().filename().string()) != std::string::npos ||
             message.find(".data") != std::string::npos || message.find(".txt") != std::string::npos));
    ++checked;
  }
  CHECK(checked >= 40);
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

TEST_CASE("a start that fails after the scene is read leaves no log, and --force keeps the old one",
          "[scene][bad-input][cli]") {
  fs::create_directories(DEM_TEST_SCRATCH);
  const fs::path bad = fs::path(DEM_SOURCE_DIR) / "tests" / "bad-scenes";
  // The sample file is missing; the bond end zones cover the whole sample: both are found only
  // once the sample is being built.
  for (const char* name : {"missing-sample-file.toml", "bonds-end-zone-covers-sample.toml"}) {
    INFO(name);
    const fs::path out = fs::path(DEM_TEST_SCRATCH) / "late-failure.db";
    fs::remove(out);
    const std::string cmd = std::string(DEM_SIM_EXE) + " run " + (bad / name).string() + " --out " + out.string() + " 2>/dev/null";
    CHECK(WEXITSTATUS(std::system(cmd.c_str())) == 2);
    CHECK_FALSE(fs::exists(out));
    CHECK_FALSE(fs::exists(out.string() + "-wal"));

    const fs::path old = fs::path(DEM_TEST_SCRATCH) / "old.db";
    { std::ofstream(old) << "precious"; }
    const std::string force = std::string(DEM_SIM_EXE) + " run " + (bad / name).string() + " --out " + old.string() +
                              " --force 2>/dev/null";
    CHECK(WEXITSTATUS(std::system(force.c_str())) == 2);
    std::ifstream in(old);
    std::string content;
    in >> content;
    CHECK(content == "precious");
  }
}
