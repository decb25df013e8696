// Event sourcing end to end: a real bonded, crushing run is logged with snapshots only at its
// start and end; at random steps in between, the state dem-replay rebuilds from the log (live
// particles, their status, live bonds) equals the solver's own state at that step.
#include <catch2/catch.hpp>
#include <filesystem>
#include <map>
#include <set>

#include "log_reader.h"
#include "measure/measurements.h"
#include "replay_state.h"
#include "run/runner.h"
#include "sample/packing.h"
#include "scene/scene.h"
#include "scene_text.h"

using namespace dem;
namespace fs = std::filesystem;

namespace {

struct SolverState {
  std::map<std::int64_t, events::ParticleStatus> particles;
  std::set<replay::BondKey> bonds;
};

SolverState capture(const Simulation& sim) {
  SolverState s;
  const Particles& p = sim.world().particles;
  for (std::size_t q = 0; q < p.size(); ++q) s.particles[p.id[q]] = p.status[q];
  std::vector<events::SnapshotBond> bonds;
  for (const Effect* e : sim.effects()) e->fill_snapshot(sim.world(), bonds);
  for (const auto& b : bonds) s.bonds.insert(replay::bond_key(b.a, b.b));
  return s;
}

}  // namespace

TEST_CASE("the state replay rebuilds from the log equals the solver's at random steps", "[replay][events]") {
  for (const std::string mode : {"fragments", "soften", "remove"}) {
    fs::create_directories(DEM_TEST_SCRATCH);
    const std::string db = std::string(DEM_TEST_SCRATCH) + "/sourcing-" + mode + ".db";
    fs::remove(db);
    Scene scene = parse_scene(dem::test::bonded_crushing_scene(mode), "sourcing.toml");
    PreparedRun run = prepare_run(scene);
    std::map<std::int64_t, SolverState> seen;
    Random pick(42);
    RunOptions opt;
    opt.out = db;
    opt.on_step = [&](const Simulation& sim) {
      if (pick.uniform() < 0.01) seen[sim.world().step] = capture(sim);
    };
    REQUIRE(execute_run(run, opt).ok());

    events::LogReader log(db);
    REQUIRE(log.snapshots().size() == 2);  // start and end only: replay must use the events
    const auto evs = log.events();
    std::size_t crushes = 0, breaks = 0;
    for (const auto& e : evs) {
      crushes += e.kind == events::EventKind::crush;
      breaks += e.kind == events::EventKind::bond_break;
    }
    INFO("mode " << mode << ": " << crushes << " crushes, " << breaks << " bond breaks, "
                 << seen.size() << " steps compared");
    REQUIRE(crushes >= 5);  // the comparison exercises the crushing events
    REQUIRE(seen.size() >= 8);
    for (const auto& [step, solver] : seen) {
      const replay::ReplayState rebuilt = replay::state_at(log, step);
      std::map<std::int64_t, events::ParticleStatus> ids;
      for (const auto& [id, ps] : rebuilt.particles) ids[id] = ps.status;
      CHECK(ids == solver.particles);
      CHECK(rebuilt.bonds == solver.bonds);
    }
  }
}
