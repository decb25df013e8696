// dem-replay: the state rebuilt from snapshots + events equals the state that produced the log
// (hand-built and randomised synthetic runs), frames are chosen by strain, and the tool writes
// frames, a GIF and a ParaView series, and refuses bad logs writing nothing.
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <random>

#include "frames.h"
#include "gnuplot.h"
#include "log_reader.h"
#include "log_writer.h"
#include "tool_run.h"
#include "replay_state.h"
#include "replay_writer.h"
#include "synthetic_log.h"

namespace fs = std::filesystem;
using namespace dem::replay;
using dem::events::Event;
using dem::events::EventKind;
using dem::events::ParticleStatus;

namespace {

fs::path scratch(const std::string& name) {
  fs::path p = fs::path(DEM_TEST_SCRATCH) / name;
  fs::create_directories(p.parent_path());
  fs::remove_all(p);
  for (const char* s : {"-wal", "-shm"}) fs::remove(p.string() + s);
  return p;
}

Event ev(std::int64_t step, EventKind k, std::int64_t particle, std::int64_t other = -1) {
  Event e;
  e.step = step;
  e.strain = step * 1e-5;
  e.kind = k;
  e.particle = particle;
  e.other = other;
  e.x = 0.001 * particle, e.y = 0.002, e.z = 0.003 * step * 1e-2;
  e.radius = 0.0005;
  return e;
}

// The truth a solver would hold: live particles and bonds, as snapshots record them.
struct Truth {
  ReplayState s;
  void snapshot(dem::events::LogWriter& w, std::int64_t step) const {
    std::vector<dem::events::SnapshotParticle> ps;
    for (const auto& [id, p] : s.particles) {
      dem::events::SnapshotParticle q;
      q.id = id, q.x = p.x, q.y = p.y, q.z = p.z, q.radius = p.radius, q.status = p.status;
      ps.push_back(q);
    }
    std::vector<dem::events::SnapshotBond> bs;
    for (const auto& b : s.bonds) bs.push_back({b.first, b.second});
    w.add_snapshot({step, step * 1e-6, step * 1e-5, 0.07, static_cast<std::int64_t>(ps.size())}, ps, {}, bs);
  }
};

using Run = dem::test::ToolRun;
Run run_tool(const std::string& args) {
  return dem::test::run_tool(DEM_REPLAY_EXE, args, scratch("tool-stderr-" + std::to_string(::getpid()) + ".txt"));
}

bool same_state(const ReplayState& a, const ReplayState& b) {
  if (a.particles.size() != b.particles.size() || a.bonds != b.bonds) return false;
  for (const auto& [id, p] : a.particles) {
    auto it = b.particles.find(id);
    if (it == b.particles.end() || it->second.status != p.status || it->second.crushed != p.crushed ||
        it->second.x != p.x || it->second.radius != p.radius)
      return false;
  }
  return true;
}

}  // namespace

TEST_CASE("replay applies crush, remove, fragment, soften and bond-break events", "[replay]") {
  const fs::path log = scratch("hand.db");
  {
    auto w = dem::events::LogWriter::create(log.string(), false);
    Truth t;
    for (int id = 1; id <= 4; ++id)
      t.s.particles[id] = ParticleState{id, 0.01 * id, 0.02, 0.03, 0.001, ParticleStatus::intact, false};
    t.s.bonds = {{1, 2}, {2, 3}, {3, 4}, {1, 4}};
    t.snapshot(*w, 0);
    w->add_event(ev(10, EventKind::crush, 2));
    w->add_event(ev(10, EventKind::particle_remove, 2));  // takes bonds 1-2 and 2-3 with it
    w->add_event(ev(20, EventKind::crush, 3));
    w->add_event(ev(20, EventKind::particle_remove, 3));
    for (int f = 0; f < 8; ++f) w->add_event(ev(20, EventKind::fragment_insert, 10 + f, 3));
    w->add_event(ev(30, EventKind::crush, 4));
    w->add_event(ev(30, EventKind::stiffness_reduce, 4));
    w->add_event(ev(30, EventKind::bond_break, 4, 1));  // either order of the pair
    w->commit();
  }
  dem::events::LogReader r(log.string());
  ReplayState s0 = state_at(r, 0), s9 = state_at(r, 9), s10 = state_at(r, 10), s25 = state_at(r, 25),
              s30 = state_at(r, 30);
  CHECK(s0.particles.size() == 4);
  CHECK(s0.bonds.size() == 4);
  CHECK(same_state(s0, s9));
  CHECK(s10.particles.count(2) == 0);
  CHECK(s10.bonds == std::set<BondKey>{{3, 4}, {1, 4}});
  CHECK(s25.particles.size() == 2 + 8);
  CHECK(s25.particles.at(12).status == ParticleStatus::fragment);
  CHECK(s25.particles.at(12).radius == 0.0005);
  CHECK(s25.bonds == std::set<BondKey>{{1, 4}});
  CHECK(s30.particles.at(4).status == ParticleStatus::softened);
  CHECK(s30.particles.at(4).crushed);
  CHECK(s30.bonds.empty());
  CHECK(s30.crushed_ids == std::set<std::int64_t>{2, 3, 4});
}

TEST_CASE("replayed state equals the generating state at random steps of a random run", "[replay]") {
  const unsigned seed = GENERATE(1u, 2u, 3u);
  std::mt19937 rng(seed);
  const fs::path log = scratch("random" + std::to_string(seed) + ".db");
  const std::int64_t steps = 3000, snap_every = 400;
  std::set<std::int64_t> queries = {0, 1, snap_every, snap_every + 1, steps};
  while (queries.size() < 30) queries.insert(std::uniform_int_distribution<std::int64_t>(0, steps)(rng));
  std::map<std::int64_t, ReplayState> truth_at;
  {
    auto w = dem::events::LogWriter::create(log.string(), false);
    Truth t;
    std::int64_t next_id = 0;
    for (; next_id < 300; ++next_id)
      t.s.particles[next_id] = ParticleState{next_id, 1e-4 * next_id, 0.01, 0.02, 0.001, ParticleStatus::intact, false};
    for (std::int64_t a = 0; a + 1 < 300; ++a) {
      t.s.bonds.insert({a, a + 1});
      if (a + 7 < 300) t.s.bonds.insert({a, a + 7});
    }
    std::uniform_real_distribution<double> u(0, 1);
    for (std::int64_t step = 0; step <= steps; ++step) {
      if (step > 0 && !t.s.particles.empty()) {
        auto pick = [&] {
          auto it = t.s.particles.begin();
          std::advance(it, std::uniform_int_distribution<std::size_t>(0, t.s.particles.size() - 1)(rng));
          return it->first;
        };
        if (u(rng) < 0.08) {  // a crush, in one of the three modes
          std::int64_t id = pick();
          ParticleState& p = t.s.particles.at(id);
          double m = u(rng);
          if (m < 0.33 || (m >= 0.66 && p.crushed)) {
            Event e = ev(step, EventKind::crush, id);
            apply_event(t.s, e), w->add_event(e);
            e.kind = EventKind::particle_remove;
            apply_event(t.s, e), w->add_event(e);
          } else if (m < 0.66) {
            Event e = ev(step, EventKind::crush, id);
            apply_event(t.s, e), w->add_event(e);
            e.kind = EventKind::particle_remove;
            apply_event(t.s, e), w->add_event(e);
            for (int f = 0; f < 8; ++f) {
              Event fi = ev(step, EventKind::fragment_insert, next_id++, id);
              apply_event(t.s, fi), w->add_event(fi);
            }
          } else {
            Event e = ev(step, EventKind::crush, id);
            apply_event(t.s, e), w->add_event(e);
            e.kind = EventKind::stiffness_reduce;
            apply_event(t.s, e), w->add_event(e);
            std::vector<BondKey> mine;
            for (const auto& b : t.s.bonds)
              if (b.first == id || b.second == id) mine.push_back(b);
            for (const auto& b : mine) {
              Event bb = ev(step, EventKind::bond_break, b.first, b.second);
              apply_event(t.s, bb), w->add_event(bb);
            }
          }
        }
        if (u(rng) < 0.15 && !t.s.bonds.empty()) {
          auto it = t.s.bonds.begin();
          std::advance(it, std::uniform_int_distribution<std::size_t>(0, t.s.bonds.size() - 1)(rng));
          Event bb = ev(step, EventKind::bond_break, it->second, it->first);
          apply_event(t.s, bb), w->add_event(bb);
        }
      }
      t.s.step = step;
      if (step % snap_every == 0) t.snapshot(*w, step);
      if (queries.count(step)) truth_at[step] = t.s;
      if (step % 500 == 0) w->commit();
    }
    w->commit();
  }
  dem::events::LogReader r(log.string());
  for (const auto& [step, truth] : truth_at) {
    INFO("step " << step);
    ReplayState s = state_at(r, step);
    CHECK(same_state(s, truth));
    CHECK(s.crushed_ids == truth.crushed_ids);
  }
  Replayer rep(r);
  for (const auto& [step, truth] : truth_at) {  // forward, frame by frame
    INFO("replayer step " << step);
    CHECK(same_state(rep.advance_to(step), truth));
  }
  CHECK(same_state(rep.advance_to(1), truth_at.at(1)));  // and back
}

TEST_CASE("frames are at equal strain steps and take the last step at or below each", "[replay]") {
  std::vector<TimePoint> t = {{0, 0}, {10, 0.01}, {20, 0.02}, {30, 0.03}, {40, 0.04}};
  auto f = frames_by_count(t, 4);
  REQUIRE(f.size() == 4);
  CHECK(f[0].step == 10);
  CHECK(f[3].step == 40);
  CHECK(f[3].strain == Approx(0.04));
  auto g = frames_every_strain(t, 0.015);
  REQUIRE(g.size() == 3);  // 0.015, 0.03, and the end at 0.04
  CHECK(g[0].step == 10);
  CHECK(g[1].step == 30);
  CHECK(g[2].step == 40);
}

TEST_CASE("a frame is the snapshot written just past its strain, not the step before it", "[replay]") {
  // [output] snapshot_every_strain = 0.01: snapshots at the first steps past 0.01 and 0.02; a
  // macro row at step 20 lies before the second.
  std::vector<TimePoint> t = {{0, 0, true}, {9, 0.0099}, {10, 0.0101, true}, {20, 0.0199}, {21, 0.0201, true}, {30, 0.03}};
  auto f = frames_every_strain(t, 0.01);
  REQUIRE(f.size() == 3);
  CHECK(f[0].step == 10);
  CHECK(f[1].step == 21);
  CHECK(f[2].step == 30);
  t[2].snapshot = false;  // a macro row there instead: the last step at or below the strain
  CHECK(frames_every_strain(t, 0.01)[0].step == 9);
}

TEST_CASE("a VTP file of the particles counts points and bond lines", "[replay]") {
  ReplayState s;
  s.particles[1] = ParticleState{1, 0, 0, 0, 0.001, ParticleStatus::intact, false};
  s.particles[5] = ParticleState{5, 0, 0, 0.002, 0.001, ParticleStatus::fragment, false};
  s.bonds = {{1, 5}, {1, 99}};  // a bond to a particle not live is not drawn
  std::string v = particles_vtp(s);
  CHECK(v.find("NumberOfPoints=\"2\"") != std::string::npos);
  CHECK(v.find("NumberOfLines=\"1\"") != std::string::npos);
  CHECK(v.find("Name=\"radius\"") != std::string::npos);
  CHECK(v.find("Name=\"status\"") != std::string::npos);
  CHECK(v.find("Name=\"id\"") != std::string::npos);
}

TEST_CASE("dem-replay writes PNG frames, a GIF and a ParaView series", "[replay][tool]") {
  dem::testing::PlantedRun p;
  const fs::path log = scratch("tool.db");
  dem::testing::write_planted_log(log.string(), p);
  const fs::path out = scratch("tool-out");
  Run r = run_tool(log.string() + " --out " + out.string() + " --frames 6");
  INFO(r.err);
  REQUIRE(r.status == 0);
  CHECK(fs::file_size(out / "particles.pvd") > 0);
  CHECK(fs::file_size(out / "crushes.pvd") > 0);
  for (int k = 1; k <= 6; ++k) {
    char b[64];
    std::snprintf(b, sizeof b, "vtk/particles_%04d.vtp", k);
    CHECK(fs::file_size(out / b) > 0);
    std::snprintf(b, sizeof b, "vtk/crushes_%04d.vtp", k);
    CHECK(fs::file_size(out / b) > 0);
    if (dem::plot::gnuplot_available()) {
      std::snprintf(b, sizeof b, "frames/frame_%04d.png", k);
      CHECK(fs::file_size(out / b) > 1000);
    }
  }
  if (dem::plot::gnuplot_available()) CHECK(fs::file_size(out / "band_growth.gif") > 1000);
  std::ifstream fr(out / "frames.csv");
  std::string header;
  std::getline(fr, header);
  CHECK(header.find("strain") != std::string::npos);
  std::size_t rows = 0;
  for (std::string l; std::getline(fr, l);) ++rows;
  CHECK(rows == 6);
  // --every-strain into the same directory: rewrites the tool's own files only
  { std::ofstream(out / "mine.txt") << "keep"; }
  r = run_tool(log.string() + " --out " + out.string() + " --every-strain 0.03 --no-png --no-gif");
  CHECK(r.status == 0);
  CHECK(fs::exists(out / "mine.txt"));
}

TEST_CASE("dem-replay draws the platens where they stand: the bottom one rises in a symmetric test",
          "[replay][tool]") {
  // Crushes are drawn at their absolute z. With the top platen alone the top stands at
  // H0 (1 - strain); with both moving at half the speed each the bottom rises by H0 strain / 2
  // and the top stands at H0 (1 - strain / 2).
  if (!dem::plot::gnuplot_available()) {
    WARN("no gnuplot: dem-replay writes no frame script to check");
    return;
  }
  for (const double v_bottom : {0.0, 0.05}) {
    dem::testing::PlantedRun p;
    p.v_bottom = v_bottom;
    const std::string name = v_bottom > 0 ? "platens-both" : "platens-top";
    const fs::path log = scratch(name + ".db"), out = scratch(name + "-out");
    dem::testing::write_planted_log(log.string(), p);
    const Run r = run_tool(log.string() + " --out " + out.string() + " --frames 3 --no-gif --no-vtk");
    INFO(r.err);
    REQUIRE(r.status == 0);
    std::ifstream in(out / "gnuplot" / "frames.gp");
    const std::string gp((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::string top = "72*(1-S[k])", rise = "72*0.5*S[k]";
    INFO(gp);
    CHECK(gp.find(top) != std::string::npos);
    if (v_bottom > 0) {
      CHECK(gp.find(top + " + " + rise + " w l") != std::string::npos);  // the top platen
      CHECK(gp.find("\\\n       " + rise + " w l") != std::string::npos);  // the bottom one
    } else {
      CHECK(gp.find("S[k] w l", gp.find(top) + top.size()) == std::string::npos);  // no second platen
    }
  }
}

TEST_CASE("dem-replay rejects bad logs with one message, exit 2, and writes nothing", "[replay][tool]") {
  dem::test::check_rejects_bad_logs("dem-replay", run_tool, scratch);
  // Replay also needs a snapshot to start from.
  const fs::path out = scratch("bad-out");
  const fs::path nosnap = scratch("nosnap.db");
  dem::events::LogWriter::create(nosnap.string(), false)->commit();
  const Run r = run_tool(nosnap.string() + " --out " + out.string());
  CHECK(r.status == 2);
  CHECK(r.err.find("no snapshots") != std::string::npos);
  CHECK_FALSE(fs::exists(out));
}
