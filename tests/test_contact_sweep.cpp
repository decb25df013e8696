// The contact stage's two ways over the Verlet pairs (ContactSweep, core/simulation.h): every
// pair, or first the pairs near touching and then only those. They must give the same run to
// the bit, on 2 threads, through collisions, crushes into fragments and rebuilds.
#include <omp.h>

#include <catch2/catch.hpp>

#include "crushing_fixtures.h"
#include "sample/packing.h"

using namespace dem;
using namespace dem::crush_test;

namespace {

// A lattice of grains 0.1 mm apart (inside the 0.2 mm skin: every neighbour listed, none
// touching), thrown at each other at up to 3 m/s in a box whose platen comes down; with
// `breakable`, grains that crush into fragments.
Rig shaken_lattice(ContactSweep sweep, bool breakable = true) {
  const int n = 12;
  const double r = 1e-3, spacing = 2.1e-3, side = n * spacing;
  World w = box(side, side, side, 0.5);
  Random rng(7);
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n; ++b)
      for (int c = 0; c < n; ++c) {
        ParticleSpec s = grain(Vec3((a + 0.5) * spacing, (b + 0.5) * spacing, (c + 0.5) * spacing), r);
        s.velocity = Vec3(rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-3, 3));
        w.particles.add(s);
      }
  SolverSettings s;
  s.skin = 2e-4;
  s.local_damping = 0.7;
  s.spatial_sort = true;
  Rig rig;
  rig.sim = std::make_unique<Simulation>(std::move(w), s);
  // Weak grains (0.5 MPa: a 2 mm grain breaks at 2 N, a 1 um overlap), so fragments come early.
  if (breakable) {
    auto e = std::make_unique<Crushing>(crushing(CrushMode::fragments, 5e5), 3, rig.sim->world());
    rig.crush = e.get();
    rig.sim->add_effect(std::move(e));
  }
  rig.sim->initialise();
  rig.sim->set_contact_sweep(sweep);
  return rig;
}

}  // namespace

// Unbreakable, the lattice keeps one list for 60 steps and more, and its grains meet far from
// where the list was made: the sparse sweep must pick those pairs from the list as they come.
TEST_CASE("the sparse contact sweep gives the dense sweep's run to the bit", "[contact][threads]") {
  const bool breakable = GENERATE(true, false);
  INFO("breakable " << breakable);
  const int threads_before = omp_get_max_threads();
  omp_set_num_threads(2);
  Rig dense = shaken_lattice(ContactSweep::dense, breakable), sparse = shaken_lattice(ContactSweep::sparse, breakable);
  REQUIRE(dense.sim->world().contacts.size() > 4096);  // long enough for both threads
  REQUIRE(sparse.sim->sparse_contact_sweep());
  REQUIRE_FALSE(dense.sim->sparse_contact_sweep());
  std::size_t crushes = 0, touching_most = 0;
  for (int step = 0; step < 600; ++step) {
    dense.sim->step();
    sparse.sim->step();
    const Particles &a = dense.sim->world().particles, &b = sparse.sim->world().particles;
    REQUIRE(a.size() == b.size());
    REQUIRE(a.id == b.id);
    REQUIRE(a.x == b.x);
    REQUIRE(a.v == b.v);
    REQUIRE(a.w == b.w);
    REQUIRE(a.f == b.f);
    REQUIRE(a.torque == b.torque);
    REQUIRE(dense.sim->world().wall_force == sparse.sim->world().wall_force);
    REQUIRE(dense.sim->world().contacts.largest_fn == sparse.sim->world().contacts.largest_fn);
    const std::vector<Event> ea = dense.sim->take_events(), eb = sparse.sim->take_events();
    REQUIRE(ea.size() == eb.size());
    for (std::size_t e = 0; e < ea.size(); ++e) {
      REQUIRE(ea[e].kind == eb[e].kind);
      REQUIRE(ea[e].particle == eb[e].particle);
      REQUIRE(ea[e].other == eb[e].other);
      REQUIRE(Vec3(ea[e].x, ea[e].y, ea[e].z) == Vec3(eb[e].x, eb[e].y, eb[e].z));
      REQUIRE(ea[e].force == eb[e].force);
    }
    crushes += of_kind(ea, EventKind::crush).size();
    std::size_t touching = 0;
    for (double fn : sparse.sim->world().contacts.fn) touching += fn > 0;
    touching_most = std::max(touching_most, touching);
  }
  // The run did what it is here to test: pairs came into contact, and grains broke, or the list
  // was rebuilt a few times only.
  CHECK(touching_most > (breakable ? 200 : 150));  // unbreakable: 194 at most
  if (breakable) CHECK(crushes > 50);
  else CHECK(sparse.sim->neighbour_builds() <= 12);  // 10 in 600 steps
  omp_set_num_threads(threads_before);
}

TEST_CASE("the contact sweep is sparse where most listed pairs are apart, dense where most touch", "[contact]") {
  Rig loose = shaken_lattice(ContactSweep::automatic);
  CHECK(loose.sim->sparse_contact_sweep());  // no neighbour touches at the start
  // The same lattice squeezed: every neighbour overlaps by 0.02 mm.
  World w = box(0.03, 0.03, 0.03, 0.0);
  for (int a = 0; a < 10; ++a)
    for (int b = 0; b < 10; ++b)
      for (int c = 0; c < 10; ++c) w.particles.add(grain(Vec3(a + 1, b + 1, c + 1) * 1.98e-3, 1e-3));
  SolverSettings s;
  s.skin = 2e-4;
  Simulation tight(std::move(w), s);
  tight.initialise();
  CHECK_FALSE(tight.sparse_contact_sweep());
}
