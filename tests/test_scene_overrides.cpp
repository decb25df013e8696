// `--set section.key=value` (sim/scene/scene_overrides.h): an override is read as the file's own
// key would be, a wrong one is named with the file and --set, and the log keeps the resolved
// scene, so that a resume (and anyone reading run.scene) runs what was run.
#include <sqlite3.h>
#include <sys/wait.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <string>

#include "effects/crushing/crushing_settings.h"
#include "scene/scene.h"
#include "scene/scene_overrides.h"
#include "sweep_fixtures.h"
#include "tool_run.h"

namespace fs = std::filesystem;
using namespace dem;
using namespace dem::test;

namespace {

std::vector<SceneOverride> sets(const std::vector<std::string>& texts) {
  std::vector<SceneOverride> o;
  for (const auto& t : texts) o.push_back(parse_set_option(t, "tiny.toml"));
  return o;
}

}  // namespace

TEST_CASE("dem-sim --set values are read as the file's own keys: numbers, strings, booleans, arrays, new sections", "[scene][set]") {
  const std::string text = slurp(kSweepTiny);
  const Scene sc = parse_scene(text, "tiny.toml",
                               sets({"crushing.strength_Pa=3e7", "seed=9", "sample.count = 30", "crushing.mode=\"soften\"",
                                     "crushing.soften_factor=2", "neighbour.spatial_sort=false",
                                     "gravity.acceleration_m_s2=[0, 0, -9.81]"}));
  const auto* c = sc.find<CrushingSettings>();
  REQUIRE(c);
  CHECK(c->strength == 3e7);
  CHECK(c->mode == CrushMode::soften);
  CHECK(sc.seed == 9);
  CHECK(sc.sample.count == 30);
  CHECK_FALSE(sc.spatial_sort);
  CHECK(sc.effect_names().find("gravity") != std::string::npos);
  // A bare word that is no TOML value is a string.
  CHECK(parse_scene(text, "tiny.toml", sets({"crushing.mode=remove"})).find<CrushingSettings>()->mode == CrushMode::remove);

  // The resolved text reads back as the same scene, every number exact.
  const Scene again = parse_scene(sc.text, "tiny.toml");
  CHECK(again.find<CrushingSettings>()->strength == 3e7);
  CHECK(again.seed == 9);
  CHECK(again.sample.count == 30);
  CHECK(again.sample.radius_min == 1.0e-3);
  CHECK(again.material.friction == 0.5);
  CHECK_THAT(sc.text, Catch::Matchers::StartsWith("# tiny.toml resolved by dem-sim with crushing.strength_Pa=3e7 seed=9"));
  // Without --set the file's own text is kept, comments and all.
  CHECK(parse_scene(text, "tiny.toml", std::vector<SceneOverride>{}).text == text);
}

TEST_CASE("a wrong --set key or value is refused naming the file, --set and the key", "[scene][set]") {
  const std::string text = slurp(kSweepTiny);
  auto message = [&](const std::vector<std::string>& s) {
    try {
      parse_scene(text, "tiny.toml", sets(s));
    } catch (const SceneError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  CHECK(message({"crushing.strengh_Pa=3e7"}) ==
        "tiny.toml --set crushing.strengh_Pa=3e7: crushing.strengh_Pa: unknown key; did you mean crushing.strength_Pa?");
  CHECK(message({"crushng.strength_Pa=3e7"}) ==
        "tiny.toml --set crushng.strength_Pa=3e7: crushng: unknown section; did you mean crushing?");
  CHECK(message({"crushing.strength_Pa=high"}) == "tiny.toml --set crushing.strength_Pa=high: crushing.strength_Pa: expected a number");
  CHECK(message({"crushing.strength_Pa=-1"}) ==
        "tiny.toml --set crushing.strength_Pa=-1: crushing.strength_Pa: must be > 0, got -1");
  CHECK(message({"sample.count=1.5"}) == "tiny.toml --set sample.count=1.5: sample.count: expected an integer");
  CHECK(message({"seed.x=1"}) == "tiny.toml --set seed.x=1: seed is a value, not a section");
  CHECK(message({"crushing.strength_Pa"}) ==
        "tiny.toml --set crushing.strength_Pa: expected key=value, e.g. crushing.strength_Pa=3e7");
  CHECK(message({"crushing..x=1"}) == "tiny.toml --set crushing..x=1: 'crushing..x' is not a dotted key (an empty part)");
  // A check between two keys names the override it fails on.
  CHECK(message({"timestep.fixed_s=1e-7", "timestep.safety_factor=0.5"}) ==
        "tiny.toml --set timestep.fixed_s=1e-7: timestep.fixed_s: conflicts with safety_factor (a fixed step ignores the estimate); give one of them");
}

TEST_CASE("dem-sim check and run refuse a misspelt --set key with exit 2 before anything runs", "[scene][set][cli]") {
  const std::string err = scratch("err.txt"), db = scratch("never.db");
  for (const std::string& cmd : {"check " + kSweepTiny, "run " + kSweepTiny + " --out " + db}) {
    const auto r = run_tool(DEM_SIM_EXE, cmd + " --set crushing.strength_Pa=3e7 --set crushing.no_crush_end_zone_mm=0.002", err);
    CHECK(r.status == 2);
    CHECK(r.err == "dem-sim: " + kSweepTiny + " --set crushing.no_crush_end_zone_mm=0.002: crushing.no_crush_end_zone_mm: unknown key; did you mean crushing.no_crush_end_zone_m?\n");
  }
  CHECK_FALSE(fs::exists(db));
}

TEST_CASE("dem-sim make-sample takes --set like run and check: the sample it makes, and a misspelt key refused",
          "[scene][set][cli]") {
  const std::string err = scratch("make-err.txt"), packing = scratch("made-25.txt");
  fs::remove(packing);
  auto r = run_tool(DEM_SIM_EXE, "make-sample " + kSweepTiny + " --set sample.count=25 --out " + packing, err);
  REQUIRE(r.status == 0);
  std::ifstream in(packing);
  int grains = 0;
  for (std::string line; std::getline(in, line);) grains += !line.empty() && line[0] != '#';
  CHECK(grains == 25);  // the scene's own count is 40
  const std::string never = scratch("made-never.txt");
  fs::remove(never);
  r = run_tool(DEM_SIM_EXE, "make-sample " + kSweepTiny + " --set sample.cont=25 --out " + never, err);
  CHECK(r.status == 2);
  CHECK(r.err == "dem-sim: " + kSweepTiny + " --set sample.cont=25: sample.cont: unknown key; did you mean sample.count?\n");
  CHECK_FALSE(fs::exists(never));
}

TEST_CASE("a run with --set logs the resolved scene, and resume runs it: the events of the same scene written out",
          "[scene][set][cli][resume]") {
  const std::string err = scratch("run.txt");
  // The override, and the same value written in a copy of the file.
  const std::string set_db = scratch("set.db"), file_db = scratch("file.db"), edited = scratch("edited.toml");
  {
    std::string text = slurp(kSweepTiny);
    const auto at = text.find("strength_Pa = 6e7");
    REQUIRE(at != std::string::npos);
    text.replace(at, 17, "strength_Pa = 3e7");
    std::ofstream(edited) << text;
  }
  REQUIRE(run_tool(DEM_SIM_EXE, "run " + kSweepTiny + " --out " + set_db + " --threads 1 --quiet --set crushing.strength_Pa=3e7", err).status == 0);
  REQUIRE(run_tool(DEM_SIM_EXE, "run " + edited + " --out " + file_db + " --threads 1 --quiet", err).status == 0);
  const std::string events = "SELECT step || ' ' || kind || ' ' || particle FROM events ORDER BY id";
  const auto want = column(file_db, events);
  REQUIRE(column(file_db, "SELECT count(*) FROM events WHERE kind = 'crush'")[0] != "0");
  CHECK(column(set_db, events) == want);
  const std::string logged = column(set_db, "SELECT value FROM run WHERE key = 'scene'")[0];
  CHECK(parse_scene(logged, kSweepTiny).find<CrushingSettings>()->strength == 3e7);
  CHECK(column(set_db, "SELECT value FROM run WHERE key = 'scene_path'")[0] == kSweepTiny);

  // Cut back to its first checkpoint, as a killed run would be: resume reads the logged scene.
  exec(set_db, "DELETE FROM checkpoints WHERE step > (SELECT min(step) FROM checkpoints WHERE step > 0);"
               "UPDATE run SET value = 'running' WHERE key = 'status'");
  REQUIRE(run_tool(DEM_SIM_EXE, "resume " + set_db + " --quiet", err).status == 0);
  CHECK(column(set_db, events) == want);
  CHECK(column(set_db, "SELECT value FROM run WHERE key = 'status'")[0] == "completed");
}
