// The Verlet list against brute force: it must hold every pair within the skin when built, and
// every touching pair at every step in between, for polydisperse grains up to 25:1 in radius.
#include <catch2/catch.hpp>
#include <map>
#include <set>

#include "sample/packing.h"
#include "sim_fixtures.h"

using namespace dem;
using namespace dem::test;

namespace {

using PairSet = std::set<std::pair<std::int64_t, std::int64_t>>;

PairSet brute_force(const Particles& p, double gap) {
  PairSet s;
  for (std::size_t a = 0; a < p.size(); ++a)
    for (std::size_t b = a + 1; b < p.size(); ++b)
      if ((p.x[a] - p.x[b]).norm() < p.radius[a] + p.radius[b] + gap) s.insert({p.id[a], p.id[b]});
  return s;
}

PairSet listed(const World& w, bool touching_only) {
  PairSet s;
  const ContactList& c = w.contacts;
  const Particles& p = w.particles;
  for (std::size_t k = 0; k < c.size(); ++k) {
    if (touching_only && !((p.x[c.i[k]] - p.x[c.j[k]]).norm() < p.radius[c.i[k]] + p.radius[c.j[k]])) continue;
    s.insert({p.id[c.i[k]], p.id[c.j[k]]});
  }
  return s;
}

// Grains of radius 2 mm and fragments down to 0.08 mm (25:1), overlapping freely, moving fast.
World mixed_sizes(int big, int small, std::uint64_t seed) {
  World w;
  Random rng(seed);
  const double L = 0.02;
  for (int q = 0; q < big + small; ++q) {
    const double r = q < big ? rng.uniform(1.0e-3, 2.0e-3) : rng.uniform(0.08e-3, 0.3e-3);
    const Vec3 x(rng.uniform(0, L), rng.uniform(0, L), rng.uniform(0, L));
    const Vec3 v(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    w.particles.add(ball(x, r, 2.0 * v, 1e-3, 0.0, 2650));  // near-zero stiffness: overlaps stay harmless
  }
  return w;
}

}  // namespace

TEST_CASE("the Verlet list holds exactly the pairs within the skin when built", "[neighbour]") {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const double skin = 1e-4;
    auto sim = make_sim(mixed_sizes(300, 1200, seed), skin, 0, 1e-6);
    const World& w = sim->world();
    CHECK(listed(w, false) == brute_force(w.particles, skin));
  }
}

TEST_CASE("every touching pair is in the list at every step while particles move", "[neighbour]") {
  const double skin = 1e-4;
  auto sim = make_sim(mixed_sizes(200, 800, 9), skin, 0, 2e-6);
  int builds_before = sim->neighbour_builds();
  for (int s = 0; s < 400; ++s) {
    sim->step();
    if (s % 20 == 0) {
      const World& w = sim->world();
      REQUIRE(listed(w, true) == brute_force(w.particles, 0.0));
    }
  }
  // Particles moved by many skins: the list was rebuilt along the way.
  CHECK(sim->neighbour_builds() - builds_before > 5);
}

TEST_CASE("contact histories survive a rebuild", "[neighbour]") {
  // A sheared heap: many touching pairs carry shear forces. A rebuild (forced through
  // particles_changed) must hand every surviving pair its shear force unchanged.
  World w = mixed_sizes(400, 0, 4);
  for (std::size_t q = 0; q < w.particles.size(); ++q) {
    w.particles.kn[q] = w.particles.ks[q] = 1e5;
    w.particles.friction[q] = 0.5;
  }
  auto sim = make_sim(std::move(w), 1e-4, 0, 1e-7);
  for (int s = 0; s < 50; ++s) sim->step();
  const World& wd = sim->world();
  std::map<std::pair<std::int64_t, std::int64_t>, Vec3> before;
  for (std::size_t k = 0; k < wd.contacts.size(); ++k)
    if (wd.contacts.fs[k].squaredNorm() > 0)
      before[{wd.particles.id[wd.contacts.i[k]], wd.particles.id[wd.contacts.j[k]]}] = wd.contacts.fs[k];
  REQUIRE(before.size() > 50);
  const int builds = sim->neighbour_builds();
  sim->particles_changed({});
  REQUIRE(sim->neighbour_builds() == builds + 1);
  std::size_t matched = 0;
  for (std::size_t k = 0; k < wd.contacts.size(); ++k) {
    auto it = before.find({wd.particles.id[wd.contacts.i[k]], wd.particles.id[wd.contacts.j[k]]});
    if (it == before.end()) continue;
    CHECK(wd.contacts.fs[k] == it->second);
    ++matched;
  }
  CHECK(matched == before.size());
}

TEST_CASE("a ball moving ten times half the skin per step still meets its neighbour: the head-on exchange",
          "[neighbour][collision]") {
  // Two equal balls (r 1 mm) head-on at 50 m/s each, dt 1e-7 s: 5 um a step, against a skin of
  // 1 um. A rebuild follows every step that takes a ball half the skin from its reference, so
  // no contact is missed, and the elastic exchange is the closed form: the velocities swap.
  // Pair stiffness k/2 = 1.45e7 N/m: contact time pi sqrt(m/2 / (k/2)) = 2.0e-6 s, 20 steps;
  // largest overlap 100 m/s sqrt(m/k) = 64 um (6 % of r).
  World w;
  const double r = 1e-3, v = 50, k = 2.9e7;
  w.particles.add(ball({-1.5e-3, 0, 0}, r, {v, 0, 0}, k));
  w.particles.add(ball({1.5e-3, 0, 0}, r, {-v, 0, 0}, k));
  auto sim = make_sim(std::move(w), 1e-6, 0.0, 1e-7);
  const Particles& p = sim->world().particles;
  double deepest = 0;
  for (int s = 0; s < 400; ++s) {
    sim->step();
    deepest = std::max(deepest, 2 * r - (p.x[1] - p.x[0]).norm());
  }
  const double m = p.mass[0];
  CHECK(deepest == Approx(2 * v * std::sqrt(m / k)).epsilon(0.02));
  CHECK(p.v[0][0] == Approx(-v).epsilon(1e-3));
  CHECK(p.v[1][0] == Approx(v).epsilon(1e-3));
  CHECK(sim->neighbour_builds() > 300);  // about one a step
}

TEST_CASE("a step past half the smallest radius of all goes on while the particle's neighbours are larger", "[neighbour][stability]") {
  // 3 km/s and dt 1e-7 s: 0.3 mm a step, below half its own radius (0.5 mm) and half the skin
  // (0.5 mm), above half the smallest radius (0.1 mm: a 0.2 mm ball 20 mm off its path, never its
  // neighbour): free flight, x = v t.
  World w;
  w.particles.add(ball({0, 0, 0}, 1e-3, {3e3, 0, 0}));
  w.particles.add(ball({0, 2e-2, 0}, 2e-4));
  auto sim = make_sim(std::move(w), 1e-3, 0.0, 1e-7);
  for (int s = 0; s < 20; ++s) sim->step();
  const Particles& p = sim->world().particles;
  CHECK(p.x[0][0] == Approx(6e-3).epsilon(1e-12));
  CHECK(p.x[1].norm() == Approx(2e-2).epsilon(1e-15));
  CHECK(sim->neighbour_builds() >= 10);  // a rebuild every second step: 0.6 mm, past half the skin
}

TEST_CASE("a fast particle stops the run before it reaches a neighbour smaller than twice its step", "[neighbour][stability]") {
  // As above, the 0.2 mm ball on the path, 8.8 mm ahead: it joins the fast ball's partners at a
  // rebuild within the skin of it, and the run stops there, before the two touch (step 30).
  World w;
  w.particles.add(ball({0, 0, 0}, 1e-3, {3e3, 0, 0}));
  w.particles.add(ball({1e-2, 0, 0}, 2e-4));
  auto sim = make_sim(std::move(w), 1e-3, 0.0, 1e-7);
  std::string reason;
  try {
    for (int s = 0; s < 40; ++s) sim->step();
  } catch (const InstabilityError& e) {
    reason = e.what();
  }
  const World& v = sim->world();
  INFO(reason);
  CHECK(v.step >= 20);
  CHECK(v.step < 30);
  CHECK((v.particles.x[1] - v.particles.x[0]).norm() > 1.2e-3);  // still apart
  CHECK_THAT(reason, Catch::Matchers::StartsWith("unstable: a particle moved 0.0003 m in one step at step " + std::to_string(v.step)) &&
                         Catch::Matchers::Contains("more than half the smallest radius of it and the particles it may touch (0.0002 m)"));
}

TEST_CASE("one step of more than half the smallest radius stops the run", "[neighbour][stability]") {
  // 6 km/s and dt 1e-7 s: 0.6 mm in one step, more than half of r = 1 mm. Such a particle could
  // pass through a neighbour between two force evaluations.
  World w;
  w.particles.add(ball({0, 0, 0}, 1e-3, {6e3, 0, 0}));
  w.particles.add(ball({0, 0, 1e-2}, 2e-3));
  auto sim = make_sim(std::move(w), 1e-4, 0.0, 1e-7);
  std::string reason;
  try {
    sim->step();
  } catch (const InstabilityError& e) {
    reason = e.what();
  }
  CHECK_THAT(reason, Catch::Matchers::StartsWith("unstable: a particle moved 0.0006 m in one step at step 1") &&
                         Catch::Matchers::Contains("more than half the smallest radius (0.001 m) and half the Verlet skin (5e-05 m)"));
}
