// dem-replay --html: the viewer's data agrees with the log (a grain leaves in the frame its crush
// shows, every crush shows by the last frame, the band from its onset), and the tool refuses bad
// logs and a missing page as the other outputs do. The page itself is tested in a browser
// (web/test/viewer.test.mjs).
#include <catch2/catch.hpp>
#include <cstring>
#include <filesystem>
#include <map>
#include <string>

#include "frames.h"
#include "html_viewer.h"
#include "log_reader.h"
#include "synthetic_log.h"
#include "tool_run.h"

namespace fs = std::filesystem;
using namespace dem::replay;

namespace {

fs::path scratch(const std::string& name) {
  fs::path p = fs::path(DEM_TEST_SCRATCH) / name;
  fs::create_directories(p.parent_path());
  fs::remove_all(p);
  return p;
}

template <class T>
std::vector<T> buffer(const ViewerData& d, const std::string& name) {
  for (const auto& [n, bytes] : d.buffers)
    if (n == name) {
      std::vector<T> v(bytes.size() / sizeof(T));
      std::memcpy(v.data(), bytes.data(), v.size() * sizeof(T));
      return v;
    }
  FAIL("no buffer " << name);
  return {};
}

dem::test::ToolRun replay(const std::string& args) {
  return dem::test::run_tool(DEM_REPLAY_EXE, args, scratch("tool-stderr.txt"));
}

}  // namespace

TEST_CASE("the viewer's data: a crushed grain leaves in the frame its crush shows, and every crush shows by the end",
          "[html]") {
  const fs::path db = scratch("planted.db");
  dem::testing::PlantedRun run;  // crushes in remove mode: crush + particle_remove at one step
  const auto crushes = dem::testing::write_planted_log(db.string(), run);
  dem::events::LogReader log(db.string());
  const auto frames = frames_by_count(timeline(log), 60);
  const ViewerData d = viewer_data(log, frames);
  REQUIRE(d.crushes == crushes.size());

  // The frame (0 = the initial state, then `frames`) at which each crush shows.
  const auto ev = buffer<std::uint16_t>(d, "ev_info");
  REQUIRE(ev.size() == 2 * (d.crushes + d.bond_breaks));
  std::map<std::int64_t, int> crush_frame;
  for (std::size_t i = 0, c = 0; i < ev.size() / 2; ++i) {
    if (ev[2 * i + 1] != static_cast<std::uint16_t>(ViewerEventKind::crush)) continue;
    const int f = ev[2 * i];
    REQUIRE(f <= static_cast<int>(frames.size()));  // shown by the last frame
    // the first frame at or past the crush's step, and no earlier one
    CHECK((f == 0 ? run.step(0) : frames[f - 1].step) >= crushes[c].step);
    if (f > 1) CHECK(frames[f - 2].step < crushes[c].step);
    crush_frame[crushes[c++].particle] = f;
  }
  // One base snapshot (the planted log has only step 0): every grain once, live from its first
  // to its last frame; a crushed one up to the frame before its crush shows.
  const auto pos = buffer<float>(d, "kf0_pos");
  const auto life = buffer<std::uint16_t>(d, "kf0_life");
  REQUIRE(d.particle_records == life.size() / 4);
  dem::events::LogReader again(db.string());
  const auto snap = again.snapshot_particles(0);
  REQUIRE(d.particle_records == snap.size());
  std::size_t checked = 0;
  for (std::size_t i = 0; i < snap.size(); ++i) {  // records in the snapshot's id order
    CHECK(pos[4 * i + 2] == static_cast<float>(snap[i].z));
    CHECK(life[4 * i] == 0);
    auto it = crush_frame.find(snap[i].id);
    if (it == crush_frame.end()) {
      CHECK(life[4 * i + 1] == frames.size());
    } else {
      CHECK(life[4 * i + 1] + 1 == it->second);
      ++checked;
    }
  }
  CHECK(checked == crushes.size());
  // dem-analyze's band of the planted layer, from its onset on
  CHECK(d.meta_json.find("\"band\":{\"found\":true") != std::string::npos);
  CHECK(d.meta_json.find("\"onset_found\":true") != std::string::npos);
}

TEST_CASE("dem-replay --html refuses a bad log and writes nothing", "[html]") {
  dem::test::check_rejects_bad_logs(
      "dem-replay",
      [](const std::string& args) {
        std::string a = args;
        a.replace(a.find(" --out "), 7, " --html ");
        return replay(a);
      },
      scratch);
}

TEST_CASE("dem-replay needs --out or --html, and --html says when the page was not built", "[html]") {
  const fs::path db = scratch("small.db");
  dem::testing::write_planted_log(db.string(), dem::testing::PlantedRun{});
  auto r = replay(db.string());
  CHECK(r.status == 2);
  CHECK(r.err == "dem-replay: --out or --html is required (see dem-replay --help)\n");

  const fs::path out = scratch("page");
  dem::events::LogReader log(db.string());
  const ViewerData d = viewer_data(log, frames_by_count(timeline(log), 5));
  REQUIRE_THROWS_WITH(write_html_viewer(d, (out / "no-assets").string(), out.string()),
                      Catch::Contains("the viewer's page is missing (" + (out / "no-assets" / "index.html").string()));
  CHECK_FALSE(fs::exists(out));

  REQUIRE(replay(db.string() + " --html " + out.string()).status == 0);
  for (const char* f : {"index.html", "viewer.js", "data.js"}) CHECK(fs::is_regular_file(out / f));
}
