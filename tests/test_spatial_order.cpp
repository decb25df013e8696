// The spatial sort (neighbour/spatial_order.h) only moves particles in memory: it must bring
// neighbours close in index, and a run that reorders its particles, mid-run and with loaded
// contacts and bonds (whose stored forces and moments belong to one side of the pair), must
// follow the same trajectory and log the same events as one that never does.
#include <omp.h>

#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <set>
#include <tuple>

#include "effects/bonds/parallel_bonds.h"
#include "core/parallel.h"
#include "core/simulation.h"
#include "effects/crushing/crushing.h"
#include "neighbour/spatial_order.h"
#include "sample/packing.h"
#include "sim_fixtures.h"

using namespace dem;

namespace {

constexpr double kR = 1e-3;

// n^3 grains of 1 mm on a simple cubic lattice 1e-8 m tighter than touching, added in a random
// order, each with a random velocity (so contacts slide and bonds shear, bend and twist).
Particles shuffled_lattice(int n, std::uint64_t seed, double speed) {
  std::vector<Vec3> x;
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) x.emplace_back(Vec3(i, j, k) * (2 * kR - 1e-8) + Vec3::Constant(kR));
  Random rng(seed);
  for (std::size_t q = x.size() - 1; q > 0; --q) std::swap(x[q], x[rng.next() % (q + 1)]);
  Particles p;
  for (const Vec3& xq : x) {
    const Vec3 v = Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)) * speed;
    p.add(test::ball(xq, kR, v, 4e6, 0.5, 2650));  // Table 1's grain
  }
  return p;
}

// Mean |i - j| over the lattice's touching pairs.
double mean_index_distance(const Particles& p) {
  double sum = 0;
  std::size_t pairs = 0;
  for (std::size_t a = 0; a < p.size(); ++a)
    for (std::size_t b = a + 1; b < p.size(); ++b)
      if ((p.x[a] - p.x[b]).norm() < 2.1 * kR) sum += static_cast<double>(b - a), ++pairs;
  return sum / static_cast<double>(pairs);
}

struct Outcome {
  std::map<std::int64_t, Vec3> x, w;  // by particle id
  // step, kind, particle, other; sorted within a step (simultaneous bond breaks are logged in
  // bond order, which is memory order)
  std::vector<std::tuple<std::int64_t, int, std::int64_t, std::int64_t>> events;
  int reorders = 0;
};

// side^3 bonded grains (1000 by default) shaken for 160 steps, crushing into fragments (Weibull
// strengths, so that a few dozen grains break, fragments among them). `reverse_at`: at that step
// the particle order is reversed by hand, so every pair and every bond swaps its two sides.
Outcome shake(bool spatial_sort, int reverse_at, int side = 10) {
  World w;
  w.particles = shuffled_lattice(side, 3, 0.5);
  BondSettings bs;
  bs.radius_ratio = 0.4;
  bs.normal_stiffness = bs.shear_stiffness = 5e12;
  bs.tensile_strength = bs.shear_strength = 2e6;
  auto bonds = std::make_unique<ParallelBonds>(bs);
  bonds->install(w.particles);
  CrushingSettings cs;
  cs.mode = CrushMode::fragments;
  cs.strength = 0.8e6;
  cs.weibull_modulus = 3;
  cs.weibull_reference_diameter = 2 * kR;
  cs.comminution_radius = 0.3e-3;
  SolverSettings ss;
  ss.skin = 5e-5;
  ss.local_damping = 0.7;
  ss.spatial_sort = spatial_sort;
  Simulation sim(std::move(w), ss);
  sim.add_effect(std::move(bonds));
  sim.add_effect(std::make_unique<Crushing>(cs, 5, sim.world()));
  sim.initialise();
  Outcome out;
  for (int n = 0; n < 160; ++n) {
    if (n == reverse_at) {
      Particles& p = sim.world().particles;
      std::vector<std::uint32_t> order(p.size());
      std::iota(order.rbegin(), order.rend(), 0u);
      sim.particles_changed(p.permute(order));
      ++out.reorders;
    }
    sim.step();
    for (const events::Event& e : sim.take_events())
      out.events.emplace_back(n, static_cast<int>(e.kind), e.particle, e.other);
  }
  std::sort(out.events.begin(), out.events.end());
  const Particles& p = sim.world().particles;
  for (std::size_t q = 0; q < p.size(); ++q) {
    out.x[p.id[q]] = p.x[q];
    out.w[p.id[q]] = p.w[q];
  }
  return out;
}

}  // namespace

TEST_CASE("the spatial order is a permutation that brings lattice neighbours close in index", "[neighbour]") {
  Particles p = shuffled_lattice(12, 1, 0.0);
  const double before = mean_index_distance(p);
  const std::vector<std::uint32_t> order = spatial_order(p);
  std::vector<std::uint32_t> sorted = order;
  std::sort(sorted.begin(), sorted.end());
  for (std::size_t k = 0; k < sorted.size(); ++k) REQUIRE(sorted[k] == k);
  const Particles unsorted = p;
  const std::vector<std::int64_t> remap = p.permute(order);
  for (std::size_t q = 0; q < unsorted.size(); ++q) {  // every array follows its particle
    const std::size_t k = static_cast<std::size_t>(remap[q]);
    REQUIRE(p.x[k] == unsorted.x[q]);
    REQUIRE(p.id[k] == unsorted.id[q]);
    REQUIRE(p.v[k] == unsorted.v[q]);
  }
  const double after = mean_index_distance(p);
  INFO("mean index distance of touching pairs: shuffled " << before << ", sorted " << after);
  // Shuffled: about n/3 = 576 of 1728. Z-order: most neighbours within a few cells' run.
  CHECK(before > 400);
  CHECK(after < before / 5);
  CHECK(spatial_order(p) == [&] {  // sorting a sorted set changes nothing
    std::vector<std::uint32_t> id(p.size());
    std::iota(id.begin(), id.end(), 0u);
    return id;
  }());
}

TEST_CASE("the spatial order is the particles sorted by their cell's Morton code, ties by index", "[neighbour]") {
  // Cells far apart (5e5 cells of 2 mm along each axis: keys of up to 57 bits, six radix
  // passes) and crowded ones (5 cells along each axis: many ties).
  Random rng(7);
  Particles p;
  for (int q = 0; q < 3000; ++q) {
    const double spread = q % 3 == 0 ? 1e3 : 1e-2;  // [m]
    p.add(test::ball(Vec3(rng.uniform(0, spread), rng.uniform(0, spread), rng.uniform(0, spread)), kR, Vec3::Zero(),
                     4e6, 0.5, 2650));
  }
  Vec3 lo = p.x[0];
  for (const Vec3& x : p.x) lo = lo.cwiseMin(x);
  const MortonCells cells = MortonCells::of(lo, kR);
  std::vector<std::uint32_t> expected(p.size());
  std::iota(expected.begin(), expected.end(), 0u);
  std::sort(expected.begin(), expected.end(), [&](std::uint32_t a, std::uint32_t b) {
    const std::uint64_t ka = cells.code(p.x[a]), kb = cells.code(p.x[b]);
    return ka != kb ? ka < kb : a < b;
  });
  CHECK(spatial_order(p) == expected);
}

TEST_CASE("reordering the particles mid-run, with loaded contacts and bonds, changes no result",
          "[neighbour][bonds][crushing]") {
  const Outcome plain = shake(false, -1);
  const Outcome reversed = shake(false, 80);
  const Outcome sorted = shake(true, -1);
  const Outcome both = shake(true, 80);
  int crushes = 0, breaks = 0;
  for (const auto& e : plain.events) {
    crushes += std::get<1>(e) == static_cast<int>(events::EventKind::crush);
    breaks += std::get<1>(e) == static_cast<int>(events::EventKind::bond_break);
  }
  INFO("crushes " << crushes << ", bond breaks " << breaks << ", particles " << plain.x.size());
  REQUIRE(crushes >= 5);  // crushes mid-run: fragments appended, then sorted into place
  REQUIRE(breaks >= 20);
  for (const Outcome* o : {&reversed, &sorted, &both}) {
    // The same events at the same steps: the order of the arrays decides nothing.
    CHECK(o->events == plain.events);
    REQUIRE(o->x.size() == plain.x.size());
    // Trajectories agree to rounding (sums over a particle's contacts change order): a
    // history on the wrong side of a swapped pair (a shear force of ~1 N on a 1e-5 kg grain)
    // would move it by ~1e-6 m within the 80 steps left.
    double dx = 0, dw = 0;
    for (const auto& [id, x] : plain.x) {
      REQUIRE(o->x.count(id) == 1);
      dx = std::max(dx, (o->x.at(id) - x).norm());
      dw = std::max(dw, (o->w.at(id) - plain.w.at(id)).norm());
    }
    INFO("largest position difference " << dx << " m, spin difference " << dw << " rad/s");
    CHECK(dx < 1e-12);
    CHECK(dw < 1e-6);
  }
}

TEST_CASE("a bonded sample crushing into fragments runs bit for bit the same on 1 and 2 threads",
          "[neighbour][bonds][crushing][threads]") {
  // 17^3 = 4913 grains and about 14,000 bonds: above kParallelMinItems (core/parallel.h), so the
  // contact, bond and particle loops all split over both threads. Every sum runs in the
  // particles' order, never in the threads' split, so crushes, fragments and re-sorts included,
  // the trajectories are the same to the last bit (what a resume on another thread count, and a
  // rank decomposition (docs/MPI-PLAN.md), rely on).
  REQUIRE(17 * 17 * 17 > kParallelMinItems);
  omp_set_num_threads(1);
  const Outcome one = shake(true, -1, 17);
  omp_set_num_threads(2);
  const Outcome two = shake(true, -1, 17);
  omp_set_num_threads(1);
  int crushes = 0;
  for (const auto& e : one.events) crushes += std::get<1>(e) == static_cast<int>(events::EventKind::crush);
  INFO("crushes " << crushes << ", events " << one.events.size() << ", particles " << one.x.size());
  REQUIRE(crushes >= 5);
  CHECK(two.events == one.events);
  REQUIRE(two.x.size() == one.x.size());
  std::size_t moved = 0;
  for (const auto& [id, x] : one.x) {
    REQUIRE(two.x.count(id) == 1);
    moved += !(two.x.at(id) == x) || !(two.w.at(id) == one.w.at(id));
  }
  CHECK(moved == 0);
}
