// The command-line conventions every tool keeps: --version names the build, every usage error
// exits 2 with a message a user can read, batch runs print plain progress lines, and a
// benchmark that cannot run says why instead of skipping.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "program.h"
#include "scene_text.h"
#include "tool_run.h"

namespace fs = std::filesystem;
using dem::test::run_tool;

namespace {

fs::path scratch(const std::string& name) {
  fs::create_directories(DEM_TEST_SCRATCH);
  return fs::path(DEM_TEST_SCRATCH) / name;
}

const std::vector<std::pair<std::string, std::string>> kTools = {
    {"dem-sim", DEM_SIM_EXE}, {"dem-analyze", DEM_ANALYZE_EXE}, {"dem-replay", DEM_REPLAY_EXE}, {"dem-bench", DEM_BENCH_EXE}};

// What the tool printed on stdout.
std::string stdout_of(const std::string& cmd) {
  const fs::path out = scratch("stdout.txt");
  REQUIRE(std::system((cmd + " >" + out.string() + " 2>/dev/null").c_str()) == 0);
  std::ifstream in(out);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

}  // namespace

TEST_CASE("every tool prints its version and commit with --version, the one the log records", "[cli]") {
  for (const auto& [name, exe] : kTools) {
    INFO(name);
    CHECK(stdout_of(exe + " --version") == name + " " + dem::program_version() + "\n");
  }
}

TEST_CASE("every usage error exits 2 with a readable message", "[cli]") {
  const fs::path err = scratch("err.txt");
  const std::string scene = std::string(DEM_SOURCE_DIR) + "/scenes/demo.toml";
  struct Case {
    std::string exe, args, message;
  };
  const std::vector<Case> cases = {
      {DEM_SIM_EXE, "run " + scene, "dem-sim: --out is required"},
      {DEM_SIM_EXE, "check " + scene + " --bogus", "dem-sim: The following argument was not expected: --bogus"},
      {DEM_SIM_EXE, "run " + scene + " --out x.db --threads 0", "dem-sim: --threads: must be at least 1, got 0"},
      {DEM_SIM_EXE, "run " + scene + " --out x.db --progress 0", "dem-sim: --progress: must be in [0.1, 100], got 0"},
      {DEM_SIM_EXE, "", "dem-sim: A subcommand is required"},
      {DEM_ANALYZE_EXE, "x.db --out d --radius-bin 0", "dem-analyze: --radius-bin: must be in [1e-09, 1], got 0"},
      {DEM_REPLAY_EXE, "x.db --out d --frames 0", "dem-replay: --frames: must be in [1, "},
      {DEM_REPLAY_EXE, "x.db --out d --every-strain -1", "dem-replay: --every-strain: must be in [1e-12, 1], got -1"},
      {DEM_BENCH_EXE, "throughput --steps 0", "dem-bench: --steps: must be at least 1, got 0"},
  };
  for (const Case& c : cases) {
    INFO(c.exe << " " << c.args);
    const dem::test::ToolRun r = run_tool(c.exe, c.args, err);
    CHECK(r.status == 2);
    CHECK_THAT(r.err, Catch::Matchers::StartsWith(c.message));
  }
  CHECK_FALSE(fs::exists("x.db"));
}

TEST_CASE("a run whose stderr is a file prints a plain progress line every tenth, --quiet none", "[cli][progress]") {
  const fs::path scene = scratch("progress.toml");
  {
    std::ofstream(scene) << dem::test::grown_sample(3, 150, 0.015, 0.42) << dem::test::kPaperMaterialAndWalls
                         << "[loading]\nplaten_velocity_m_s = 0.1\nend_strain = 0.002\n[output]\nmacro_every_steps = 100\n";
  }
  const fs::path db = scratch("progress.db"), err = scratch("progress.txt");
  auto lines_with = [&](const std::string& args) {
    const dem::test::ToolRun r = run_tool(DEM_SIM_EXE, "run " + scene.string() + " --out " + db.string() + " --force " + args, err);
    REQUIRE(r.status == 0);
    std::vector<std::string> lines;
    std::istringstream in(r.err);
    for (std::string l; std::getline(in, l);)
      if (l.find(" %  step ") != std::string::npos) lines.push_back(l);
    return lines;
  };
  const auto tenths = lines_with("");
  REQUIRE(tenths.size() == 9);  // 10 % .. 90 %; the end is the run's own report
  CHECK_THAT(tenths[0], Catch::Matchers::StartsWith("dem-sim:  10 %  step "));
  CHECK_THAT(tenths[8], Catch::Matchers::StartsWith("dem-sim:  90 %  step "));
  CHECK(lines_with("--progress 25").size() == 3);
  CHECK(lines_with("--quiet").empty());
}

TEST_CASE("dem-bench throughput on a sample it cannot grow is an error that names the option", "[cli][bench]") {
  const dem::test::ToolRun r = run_tool(DEM_BENCH_EXE, "throughput --grains 300 --steps 200 --variant unbonded", scratch("bench.txt"));
  CHECK(r.status == 2);
  CHECK_THAT(r.err, Catch::Matchers::StartsWith("dem-bench: throughput --variant unbonded with --grains 300 grown in the paper's 60 x 60 mm base: "));
  CHECK_THAT(r.err, Catch::Matchers::Contains("lower than one grain"));
}

TEST_CASE("dem-bench cores times each kind of work on one thread and on two at once", "[cli][bench]") {
  const std::string out = stdout_of(std::string(DEM_BENCH_EXE) + " cores --json");
  INFO(out);
  for (const char* loop : {"simd", "loads", "memory"}) {
    INFO(loop);
    std::smatch m;
    REQUIRE(std::regex_search(out, m, std::regex(std::string(R"(\{"bench":"cores","loop":")") + loop +
                                                 R"(","one_thread_s":([0-9.e+-]+),"two_threads_s":([0-9.e+-]+),"gain":([0-9.e+-]+)\})")));
    const double one = std::stod(m[1]), two = std::stod(m[2]), gain = std::stod(m[3]);
    CHECK(one > 0);
    CHECK(two > 0);
    CHECK(gain == Approx(2 * one / two).epsilon(0.01));  // printed to 3 and 4 digits
  }
}

TEST_CASE("a run with --phases ends with each stage's wall time and the neighbour builds", "[cli][phases]") {
  const fs::path scene = scratch("phases.toml");
  {
    std::ofstream(scene) << dem::test::grown_sample(3, 150, 0.015, 0.42) << dem::test::kPaperMaterialAndWalls
                         << "[loading]\nplaten_velocity_m_s = 0.1\nend_strain = 0.002\n[output]\nmacro_every_steps = 100\n";
  }
  const fs::path db = scratch("phases.db");
  const std::string out =
      stdout_of(std::string(DEM_SIM_EXE) + " run " + scene.string() + " --out " + db.string() + " --force --quiet --phases");
  INFO(out);
  std::smatch m;
  REQUIRE(std::regex_search(out, m, std::regex(R"(steps: (\d+)  wall: ([0-9.e+-]+) s)")));
  const long steps = std::stol(m[1]);
  const double wall = std::stod(m[2]);
  double staged = 0;
  for (const char* stage : {"contacts", "forces", "integrate", "checks", "changes", "rebuild"}) {
    INFO(stage);
    REQUIRE(std::regex_search(out, m, std::regex(std::string(" ") + stage + R"( ([0-9.e+-]+) \()")));
    staged += std::stod(m[1]);
  }
  CHECK(staged > 0);
  CHECK(staged <= 1.01 * wall);  // each printed to 3 digits
  REQUIRE(std::regex_search(out, m, std::regex(R"(neighbour builds: (\d+), one every ([0-9.]+) steps)")));
  const long builds = std::stol(m[1]);
  CHECK(builds >= 1);  // the grown sample settles under the moving platen: the list is rebuilt (3 times here)
  CHECK(std::stod(m[2]) == Approx(static_cast<double>(steps) / builds).epsilon(0.01));
}
