// Crushing in dense samples under load: the log's events rebuild the solver's particle set
// (event sourcing), and a sample stays bounded in energy and speed when fragments go in.
#include <omp.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <numbers>
#include <set>

#include "core/simulation.h"
#include "effects/crushing/crushing.h"
#include "effects/crushing/fragments.h"
#include "effects/crushing/strength.h"
#include "log_reader.h"
#include "measure/measurements.h"
#include "run/runner.h"
#include "sample/packing.h"
#include "scene/scene.h"
#include "scene_text.h"
#include "walls/walls.h"
#include "crushing_fixtures.h"

using namespace dem;
using namespace dem::crush_test;

namespace {
// These systems have 1 to a few hundred particles: OpenMP's fork/join would cost more than the
// physics (20x on a busy 2-core machine). Results do not depend on the thread count.
const bool kOneThread = (omp_set_num_threads(1), true);
}  // namespace

// ---------------------------------------------------------------------------------------------
// Dense samples under load

namespace {

// A dense random sample of the paper's grains (radius 1-2 mm) grown in a 15 x 15 mm box,
// loaded by the top platen at v_platen. Grown once and shared: growing is the slow part.
World dense_sample(double v_platen) {
  static const Packing pk = [] {
    Scene sc;
    sc.seed = 3;
    sc.sample.count = 250;
    sc.sample.radius_min = 1e-3;
    sc.sample.radius_max = 2e-3;
    sc.sample.box_x = sc.sample.box_y = 0.015;
    sc.sample.porosity = 0.40;
    sc.sample.seating_stress = 1e9;  // left at its growth pressure: crushes within a few thousand steps
    sc.material = {kRho, kBall, kBall, 0.5, ""};
    sc.walls = {kWall, kWall, 0.0};
    return grow_packing(sc);
  }();
  World w = box(0.015, 0.015, pk.height, v_platen);
  for (std::size_t q = 0; q < pk.centre.size(); ++q) w.particles.add(grain(pk.centre[q], pk.radius[q]));
  return w;
}

CrushingSettings weibull(CrushMode mode, double sigma0) {
  CrushingSettings c = crushing(mode, sigma0);
  c.weibull_modulus = 3;
  c.weibull_reference_diameter = 3e-3;
  return c;
}

// The live particle set as the log tells it: the initial sample plus the events.
struct Replayed {
  std::map<std::int64_t, std::pair<ParticleStatus, double>> live;  // id -> status, radius

  explicit Replayed(const Particles& p) {
    for (std::size_t q = 0; q < p.size(); ++q) live[p.id[q]] = {p.status[q], p.radius[q]};
  }
  void apply(const Event& e) {
    switch (e.kind) {
      case EventKind::crush: REQUIRE(live.count(e.particle)); break;
      case EventKind::particle_remove: REQUIRE(live.erase(e.particle) == 1); break;
      case EventKind::fragment_insert:
        REQUIRE(!live.count(e.particle));
        live[e.particle] = {ParticleStatus::fragment, e.radius};
        break;
      case EventKind::stiffness_reduce:
        REQUIRE(live.count(e.particle));
        live[e.particle].first = ParticleStatus::softened;
        break;
      case EventKind::bond_break: break;
    }
  }
  static std::map<std::int64_t, std::pair<ParticleStatus, double>> of(const Particles& p) {
    std::map<std::int64_t, std::pair<ParticleStatus, double>> m;
    for (std::size_t q = 0; q < p.size(); ++q) m[p.id[q]] = {p.status[q], p.radius[q]};
    return m;
  }
};

}  // namespace

TEST_CASE("event sourcing: the initial sample plus the crushing events give the solver's particle set", "[crushing]") {
  for (const CrushMode mode : {CrushMode::remove, CrushMode::fragments, CrushMode::soften}) {
    DYNAMIC_SECTION("mode " << crush_mode_name(mode)) {
      Rig rig = make_rig(dense_sample(0.5), weibull(mode, 40e6));
      Simulation& sim = *rig.sim;
      Replayed replay(sim.world().particles);
      int crushes = 0, compared = 0;
      for (int n = 1; n <= 6000; ++n) {
        sim.step();
        const std::vector<Event> ev = sim.take_events();
        for (const Event& e : ev) {
          replay.apply(e);
          crushes += e.kind == EventKind::crush;
          if (e.kind == EventKind::fragment_insert) {  // where the log says, at that step
            const Particles& p = sim.world().particles;
            const std::size_t q = slot_of(p, e.particle);
            CHECK(Vec3(e.x, e.y, e.z) == p.x[q]);
            CHECK(e.mass == p.mass[q]);
          }
        }
        if (!ev.empty() || n % 500 == 0) {
          REQUIRE(replay.live == Replayed::of(sim.world().particles));
          ++compared;
        }
      }
      INFO("crushes " << crushes);
      CHECK(crushes >= 5);
      CHECK(compared >= 12);
      // Nothing refers to a particle that left: every list index is a live slot.
      const World& w = sim.world();
      for (std::size_t k = 0; k < w.contacts.size(); ++k) CHECK(w.contacts.j[k] < w.particles.size());
      for (std::size_t k = 0; k < w.wall_contacts.size(); ++k) CHECK(w.wall_contacts.particle[k] < w.particles.size());
    }
  }
}

// Records the energies at the checks stage just before the crushing effect acts (it runs
// first), so the change a crush makes is measured at fixed positions and velocities.
class EnergyProbe final : public Effect {
 public:
  std::string name() const override { return "energy_probe"; }
  void after_step(World& w, StepChanges&, std::vector<Event>&) override {
    kinetic = kinetic_energy(w.particles);
    elastic = elastic_energy(w);
  }
  double kinetic = 0, elastic = 0;  // [J]
};

TEST_CASE("a dense sample under load stays bounded when fragments go in", "[crushing]") {
  // 250 grains, 40 MPa, loaded at the paper's 0.1 m/s, damping 0.7, followed for at least 3 ms
  // after the first crush and 6 crushes (fragments of fragments among them). Stated bounds:
  //  - a crush never adds energy: right after the insertion both the kinetic energy and the
  //    stored spring energy are at most what they were just before (the probe effect reads
  //    them at the same stage, before crushing acts). For the kinetic energy this is exact:
  //    the fragments have 17/36 of the mass and a moment of inertia about the parent's centre
  //    of 0.196 M R^2 < 0.4 M R^2. For the springs it follows from the overlap bound;
  //  - no particle is faster than 2 v_r, v_r = F / sqrt(k m) the speed a linear spring k
  //    (ball-ball, kb/2) loaded to the crushing force F gives the lightest fragment m
  //    (M/27) when it lets go: the most a fragment can take from the overlaps it inherits,
  //    with a factor 2 for a second contact pushing the same way. With 160 N on an R/3
  //    fragment of a 1 mm grain v_r = 177 m/s: spring release, not an explosion;
  //  - after every crush, the kinetic energy it released has decayed to 5 % of its peak
  //    above the pre-crush level (the step before that crush) within 0.5 ms, unless another
  //    crush comes first: about 30 periods 2 pi sqrt(m/k) of a 1 mm grain, each taking two
  //    local-damping factors (1 - 0.7)/(1 + 0.7) = 0.18 of an oscillation's energy; what is
  //    slower is the neighbours' damped slide into the space the crush opened. (The pre-crush
  //    level of a quasi-static test is tiny, and a run whose crushes keep coming never gets
  //    back to the first one's, so each crush is judged against its own.)
  std::vector<std::unique_ptr<Effect>> extra;
  extra.push_back(std::make_unique<EnergyProbe>());
  EnergyProbe* probe = static_cast<EnergyProbe*>(extra.back().get());
  Rig rig = make_rig(dense_sample(0.1), crushing(CrushMode::fragments, 40e6), 0.7, std::move(extra));
  Simulation& sim = *rig.sim;
  World& w = sim.world();
  const double k_pair = in_series(kBall, kBall);
  constexpr double kRecovery = 0.5e-3;  // [s]
  double t_first = -1, v_bound = 0, v_max = 0;
  double t_crush = -1, ke_pre = 0, ke_peak = 0, slowest_recovery = 0;  // the latest crush
  bool recovering = false;
  int recoveries = 0, late = 0;
  int crushes = 0, fragments = 0, refragmented = 0;
  std::set<std::int64_t> fragment_ids;
  double ke = kinetic_energy(w.particles);
  for (int n = 1; n <= 250000; ++n) {
    const double ke_prev = ke;
    REQUIRE_NOTHROW(sim.step());  // throws on a non-finite state or a jump past half the skin
    const std::vector<Event> ev = sim.take_events();
    ke = kinetic_energy(w.particles);
    for (const Event& e : ev) {
      if (e.kind == EventKind::fragment_insert) ++fragments, fragment_ids.insert(e.particle);
      if (e.kind != EventKind::crush) continue;
      ++crushes;
      refragmented += fragment_ids.count(e.particle) > 0;
      CHECK(e.radius >= 0.25e-3);
      v_bound = std::max(v_bound, 2 * e.force / std::sqrt(k_pair * e.mass / 27));
    }
    if (recovering) ke_peak = std::max(ke_peak, ke);
    if (!ev.empty()) {
      CHECK(ke <= probe->kinetic);
      CHECK(elastic_energy(w) <= probe->elastic);
      if (t_first < 0) t_first = w.time;
      if (recovering && w.time - t_crush > kRecovery) ++late;
      t_crush = w.time;
      ke_pre = ke_prev;
      ke_peak = ke;
      recovering = true;
    } else if (recovering && ke <= ke_pre + 0.05 * (ke_peak - ke_pre)) {
      recovering = false;
      ++recoveries;
      slowest_recovery = std::max(slowest_recovery, w.time - t_crush);
    } else if (recovering && w.time - t_crush > kRecovery) {
      recovering = false;
      ++late;
    }
    if (t_first < 0) continue;
    bool finite = true;
    for (std::size_t q = 0; q < w.particles.size(); ++q) {
      finite = finite && std::isfinite(w.particles.x[q].squaredNorm() + w.particles.v[q].squaredNorm());
      v_max = std::max(v_max, w.particles.v[q].norm());
    }
    REQUIRE(finite);
    // At least 3 ms and 6 crushes: which grain breaks when is chaotic, and rounding (an FMA
    // build) moves the sixth crush past 3 ms.
    if (w.time - t_first > 3e-3 && !recovering && crushes >= 6) break;
    if (w.time - t_first > 8e-3) break;  // the step cap above covers 8 ms at the fragments' step
  }
  REQUIRE(t_first > 0);
  INFO("after " << w.time - t_first << " s, step " << w.step << ", crushes " << crushes << " (" << refragmented << " of fragments), fragments " << fragments << ", fastest " << v_max << " m/s, bound "
                  << v_bound << " m/s, " << recoveries << " recoveries, slowest " << slowest_recovery
                  << " s, " << late << " late");
  CHECK(crushes >= 6);
  CHECK(refragmented > 0);  // fragments broke again
  CHECK(fragments == 8 * crushes);
  CHECK(v_max <= v_bound);
  CHECK(recoveries >= 1);
  CHECK(late == 0);
}


TEST_CASE("after crushes into fragments, a locally updated Verlet list holds every pair a build would", "[crushing][neighbour]") {
  // The dense sample crushing under load, with neighbour.local_updates: after each crush the
  // list is updated around the crushed grains (VerletBuilder::update_locally), not built. At
  // every step its pairs must be exactly those within the skin of each other at the reference
  // positions, the set a build at those positions gives (brute force over all pairs, the
  // builder's test: centre distance squared below (ra + rb + skin)^2); and every touching pair
  // and every particle touching a wall must be listed.
  SolverSettings s;
  s.skin = kSkin;
  s.local_damping = 0.7;
  s.spatial_sort = true;
  s.local_updates = true;
  Simulation sim(dense_sample(0.1), s);
  sim.add_effect(std::make_unique<Crushing>(crushing(CrushMode::fragments, 40e6), 11, sim.world()));
  sim.initialise();
  const World& w = sim.world();
  const Particles& p = w.particles;
  using PairSet = std::set<std::pair<std::int64_t, std::int64_t>>;
  const auto id_pair = [&p](std::size_t a, std::size_t b) { return std::minmax(p.id[a], p.id[b]); };
  int crushes = 0, checked = 0;
  for (int n = 1; n <= 200000 && crushes < 12; ++n) {
    sim.step();
    const std::vector<Event> ev = sim.take_events();
    const bool crushed = !of_kind(ev, EventKind::crush).empty();
    crushes += static_cast<int>(of_kind(ev, EventKind::crush).size());
    if (crushes == 0 || !(crushed || n % 97 == 0)) continue;
    ++checked;
    const std::vector<Vec3>& ref = sim.reference_positions();
    REQUIRE(ref.size() == p.size());
    PairSet listed, within_skin, touching;
    for (std::size_t k = 0; k < w.contacts.size(); ++k) {
      REQUIRE(w.contacts.i[k] < w.contacts.j[k]);
      listed.insert(id_pair(w.contacts.i[k], w.contacts.j[k]));
    }
    for (std::size_t a = 0; a < p.size(); ++a)
      for (std::size_t b = a + 1; b < p.size(); ++b) {
        const Vec3 d = ref[b] - ref[a];
        const double cut = p.radius[a] + p.radius[b] + kSkin;
        if (d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < cut * cut) within_skin.insert(id_pair(a, b));
        if ((p.x[a] - p.x[b]).norm() < p.radius[a] + p.radius[b]) touching.insert(id_pair(a, b));
      }
    REQUIRE(listed.size() == w.contacts.size());  // no pair twice
    REQUIRE(listed == within_skin);
    REQUIRE(std::includes(listed.begin(), listed.end(), touching.begin(), touching.end()));
    std::set<std::pair<std::int64_t, int>> wall_listed;
    for (std::size_t k = 0; k < w.wall_contacts.size(); ++k) {
      if (k > 0) REQUIRE(w.wall_contacts.particle[k - 1] <= w.wall_contacts.particle[k]);  // the reactions' order
      wall_listed.insert({p.id[w.wall_contacts.particle[k]], w.wall_contacts.wall[k]});
    }
    for (std::size_t q = 0; q < p.size(); ++q)
      for (std::size_t m = 0; m < w.walls.size(); ++m)
        if (w.walls[m].distance(p.x[q]) < p.radius[q]) REQUIRE(wall_listed.count({p.id[q], static_cast<int>(m)}));
  }
  INFO("crushes " << crushes << ", lists checked " << checked);
  CHECK(crushes >= 12);
  CHECK(sim.neighbour_local_updates() >= 6);  // some steps crush more than one grain
  CHECK(checked > 20);
}
