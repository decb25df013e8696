// What becomes of a broken grain (docs/CRUSHING.md): the 8 fragments (geometry, orientations,
// the parent's motion and mass balance, no new overlap) and softening (the series law of its
// contacts, its bonds released, never broken again). Closed forms, not the code's own output.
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
// Fragments

TEST_CASE("the 8 fragments lie inside the parent, touch without overlap, fill 47.2 %, centred on it", "[crushing]") {
  const double r = 1.7e-3;
  Random rng(99);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Matrix3d rot = random_rotation(rng);
    REQUIRE((rot * rot.transpose() - Eigen::Matrix3d::Identity()).norm() < 1e-12);
    REQUIRE(rot.determinant() == Approx(1.0).epsilon(1e-12));
    const auto f = fragment_layout(r, rot);
    double vol = 0;
    Vec3 moment = Vec3::Zero();
    for (int i = 0; i < kFragments; ++i) {
      CHECK(f[i].offset.norm() + f[i].radius <= r * (1 + 1e-12));  // inside the parent
      vol += std::pow(f[i].radius / r, 3);
      moment += std::pow(f[i].radius, 3) * f[i].offset;
      for (int j = i + 1; j < kFragments; ++j)
        CHECK((f[i].offset - f[j].offset).norm() >= (f[i].radius + f[j].radius) * (1 - 1e-12));
    }
    CHECK(vol == Approx(0.4722222222222222).epsilon(1e-12));  // 2 (1/2)^3 + 6 (1/3)^3
    CHECK(moment.norm() / std::pow(r, 4) < 1e-14);           // centre of mass at the parent's
  }
}

TEST_CASE("random fragment orientations are uniform over the sphere", "[crushing]") {
  // The fragment axis R e_z of a uniform rotation is uniform on the sphere: mean 0,
  // E[z^2] = 1/3, Var[z^2] = 1/5 - 1/9 = 4/45.
  Random rng(2024);
  constexpr int kN = 4000;
  Vec3 mean = Vec3::Zero();
  double z2 = 0;
  for (int k = 0; k < kN; ++k) {
    const Vec3 a = random_rotation(rng) * Vec3::UnitZ();
    mean += a / kN;
    z2 += a.z() * a.z() / kN;
  }
  CHECK(mean.norm() < 4 * std::sqrt(1.0 / 3.0 / kN) * std::sqrt(3.0));
  CHECK(std::abs(z2 - 1.0 / 3.0) < 4 * std::sqrt(4.0 / 45.0 / kN));
}

TEST_CASE("fragments carry the parent's rigid-body motion, material and mass balance; dust is 52.8 %", "[crushing]") {
  const double r = 1.5e-3;
  const Vec3 x0(0.01, 0.01, 0.01), v0(0.3, -0.2, 0.7), w0(150, -40, 90);
  World w = box(0.02, 0.02, 0.02, 0);
  ParticleSpec s = grain(x0, r);
  s.velocity = v0;
  s.spin = w0;
  s.material = 3;
  s.friction = 0.4;
  w.particles.add(s);
  w.particles.add(grain({0.003, 0.003, 0.003}, 1e-3));  // a bystander, never touched
  Rig rig = make_rig(std::move(w), crushing(CrushMode::fragments, 40e6), 0.0);
  Simulation& sim = *rig.sim;
  const double m_parent = sphere_mass(r);
  const double dt_before = sim.world().dt;
  std::vector<Event> ev;
  break_now(rig, {{0, 50e6, 450.0, 1.25}}, ev);

  const Particles& p = sim.world().particles;
  REQUIRE(p.size() == 1 + kFragments);
  CHECK(p.id[0] == 1);  // the bystander keeps its id
  REQUIRE(ev.size() == 2 + kFragments);
  CHECK(ev[0].kind == EventKind::crush);
  CHECK(ev[0].mode == "fragments");
  CHECK(ev[0].value == 50e6);
  CHECK(ev[0].force == 450.0);
  CHECK(ev[0].mass == Approx(m_parent).epsilon(1e-12));
  CHECK(ev[1].kind == EventKind::particle_remove);
  CHECK(ev[1].particle == 0);
  double m_frag = 0;
  Vec3 momentum = Vec3::Zero(), com = Vec3::Zero();
  for (int k = 0; k < kFragments; ++k) {
    const std::size_t q = 1 + static_cast<std::size_t>(k);
    const Event& e = ev[2 + k];
    CHECK(e.kind == EventKind::fragment_insert);
    CHECK(e.particle == p.id[q]);
    CHECK(e.particle >= 2);  // new ids, never reused
    CHECK(e.other == 0);
    CHECK(e.x == p.x[q][0]);
    CHECK(e.radius == p.radius[q]);
    CHECK(e.mass == Approx(sphere_mass(p.radius[q])).epsilon(1e-12));  // the parent's density
    const Vec3 arm = p.x[q] - x0;
    CHECK((p.v[q] - (v0 + w0.cross(arm))).norm() < 1e-12);  // v + w x r
    CHECK((p.w[q] - w0).norm() == 0);
    CHECK(p.status[q] == ParticleStatus::fragment);
    CHECK(p.material[q] == 3);
    CHECK(p.friction[q] == 0.4);
    CHECK(p.kn[q] == kBall);
    CHECK(p.ks[q] == kBall);
    m_frag += p.mass[q];
    momentum += p.mass[q] * p.v[q];
    com += p.mass[q] * p.x[q];
  }
  com /= m_frag;
  CHECK(m_frag == Approx(17.0 / 36.0 * m_parent).epsilon(1e-12));
  CHECK((com - x0).norm() < 1e-12 * r);
  CHECK((momentum - m_frag * v0).norm() < 1e-12 * m_frag * v0.norm());  // the COM moves as the parent did
  CHECK(rig.crush->totals().dust_mass == Approx(19.0 / 36.0 * m_parent).epsilon(1e-12));
  CHECK(rig.crush->totals().dust_volume == Approx(19.0 / 36.0 * m_parent / kRho).epsilon(1e-12));
  CHECK(rig.crush->totals().fragments_inserted == kFragments);
  // The time step followed at once: it is set by an R/3 fragment, the lightest particle.
  CHECK(sim.world().dt < dt_before);
  CHECK(sim.time_step_estimate().limiting_mass == Approx(sphere_mass(r / 3)).epsilon(1e-12));
  // The fragments' own strengths were drawn at once (uniform law: the same 40 MPa).
  for (std::size_t q = 1; q < p.size(); ++q) CHECK(rig.crush->strength(q) == 40e6);
}

TEST_CASE("inserted fragments overlap a neighbour no more than the parent did", "[crushing]") {
  // Bound: a fragment of radius r_f centred at c_f inside the parent (|c_f - c| + r_f <= R) and
  // a neighbour at distance d from c overlap by r_f + r_n - |c_f - c_n| <= r_f + r_n - (d - |c_f - c|)
  // <= R + r_n - d, the parent's overlap. Same ball stiffness: no contact force above the
  // parent's. Here 8 to 10 neighbours press on the parent with overlaps up to 150 um, and a wall.
  const double r = 1.5e-3;
  const Vec3 c(0.01, 0.01, r - 40e-6);  // 40 um into the bottom wall
  int touching = 0;  // fragment-neighbour pairs that do overlap, over all trials
  for (std::uint64_t seed : {1u, 2u, 3u, 4u, 5u, 6u}) {
    World w = box(0.02, 0.02, 0.02, 0);
    w.particles.add(grain(c, r));
    Random rng(seed);
    for (int attempt = 0; attempt < 20000 && w.particles.size() < 11; ++attempt) {
      // Neighbours that press on the parent but not on each other.
      Vec3 n(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(0.2, 1));
      n.normalize();
      const double rn = rng.uniform(0.5e-3, 1.5e-3), ov = rng.uniform(20e-6, 150e-6);
      const Vec3 xn = c + (r + rn - ov) * n;
      bool free = true;
      for (std::size_t q = 1; q < w.particles.size(); ++q)
        free = free && (w.particles.x[q] - xn).norm() > w.particles.radius[q] + rn;
      if (free) w.particles.add(grain(xn, rn));
    }
    REQUIRE(w.particles.size() >= 9);
    Rig rig = make_rig(std::move(w), crushing(CrushMode::fragments, 40e6), 0.0, {}, seed);
    Simulation& sim = *rig.sim;
    std::map<std::int64_t, double> before;  // neighbour id -> its overlap with the parent
    const Particles& p = sim.world().particles;
    for (std::size_t q = 1; q < p.size(); ++q)
      before[p.id[q]] = r + p.radius[q] - (p.x[q] - c).norm();
    const double wall_before = r - c.z();
    std::vector<Event> ev;
    break_now(rig, {{0, 1e8, 900, 2}}, ev);
    for (std::size_t f = 0; f < p.size(); ++f) {
      if (p.status[f] != ParticleStatus::fragment) continue;
      CHECK(p.radius[f] - p.x[f].z() <= wall_before * (1 + 1e-9));
      for (std::size_t q = 0; q < p.size(); ++q) {
        if (p.status[q] == ParticleStatus::fragment) continue;
        const double ov = p.radius[f] + p.radius[q] - (p.x[q] - p.x[f]).norm();
        if (ov > 0) ++touching;
        CHECK(ov <= before[p.id[q]] + 1e-12 * r);
      }
    }
    // One step later, no contact force exceeds what that neighbour's contact with the parent had.
    sim.step();
    const ContactList& cl = sim.world().contacts;
    const double k_pair = in_series(kBall, kBall);
    for (std::size_t k = 0; k < cl.size(); ++k) {
      const bool fi = p.status[cl.i[k]] == ParticleStatus::fragment, fj = p.status[cl.j[k]] == ParticleStatus::fragment;
      if (fi == fj) continue;  // sibling-sibling (zero overlap) or bystander pairs
      const std::int64_t neighbour = fi ? p.id[cl.j[k]] : p.id[cl.i[k]];
      CHECK(cl.fn[k] <= k_pair * before[neighbour] * (1 + 1e-9) + 1e-9);
    }
  }
  CHECK(touching >= 3);  // the bound was exercised, not vacuous
}

// ---------------------------------------------------------------------------------------------
// Soften

// Two grains side by side, A pressed into the bottom wall and into B (overlap ov each), with
// a bond effect that records releases: the forces of one step from the same state at rest.
struct SoftenPair {
  static constexpr double r = 1e-3, ov = 20e-6;
  Rig rig;
  FakeBonds* bonds = nullptr;
  std::vector<Vec3> x_start;

  explicit SoftenPair(const CrushingSettings& c) {
    World w = box(0.01, 0.01, 0.01, 0);
    w.particles.add(grain({0.004, 0.005, r - ov}, r));               // A
    w.particles.add(grain({0.004 + 2 * r - ov, 0.005, r - ov}, r));  // B
    std::vector<std::unique_ptr<Effect>> extra;
    extra.push_back(std::make_unique<FakeBonds>());
    bonds = static_cast<FakeBonds*>(extra.back().get());
    rig = make_rig(std::move(w), c, 0.0, std::move(extra));
    x_start = rig.sim->world().particles.x;
  }
  World& world() { return rig.sim->world(); }
  // The A-B contact's force and overlap after one step from the starting state at rest.
  std::pair<double, double> pair_force() {
    World& wd = world();
    wd.particles.x = x_start;
    for (std::size_t q = 0; q < 2; ++q) wd.particles.v[q] = wd.particles.w[q] = Vec3::Zero();
    const double overlap = 2 * r - (wd.particles.x[1] - wd.particles.x[0]).norm();
    rig.sim->step();
    REQUIRE(wd.contacts.size() == 1);
    return {wd.contacts.fn[0], overlap};
  }
  double wall_force(std::size_t q) {  // particle q on the bottom wall, this step
    World& wd = world();
    for (std::size_t k = 0; k < wd.wall_contacts.size(); ++k)
      if (wd.wall_contacts.particle[k] == q && wd.walls[wd.wall_contacts.wall[k]].name == "bottom")
        return wd.wall_contacts.fn[k];
    return 0.0;
  }
};

TEST_CASE("soften divides the grain's kn, ks by the factor: its contacts follow the series law", "[crushing]") {
  // PFC: a contact's stiffness is its two balls' in series. Dividing one ball's kn by 2 turns a
  // contact with an intact grain from k/2 into (k/2 k)/(k/2 + k) = k/3, one between two
  // softened grains into k/4 (exactly half), and one with a wall into (k/2 kw)/(k/2 + kw).
  SoftenPair t(crushing(CrushMode::soften, 40e6));
  World& wd = t.world();
  auto [f0, o0] = t.pair_force();
  CHECK(f0 == Approx(kBall / 2 * o0).epsilon(1e-12));

  std::vector<Event> ev;
  break_now(t.rig, {{0, 45e6, 180, 1.1}}, ev);
  CHECK(wd.particles.kn[0] == kBall / 2);
  CHECK(wd.particles.ks[0] == kBall / 2);
  CHECK(wd.particles.status[0] == ParticleStatus::softened);
  REQUIRE(ev.size() == 3);
  CHECK(ev[0].kind == EventKind::crush);
  CHECK(ev[0].mode == "soften");
  CHECK(ev[1].kind == EventKind::stiffness_reduce);
  CHECK(ev[1].particle == 0);
  CHECK(ev[1].value == 2.0);
  CHECK(ev[2].kind == EventKind::bond_break);
  CHECK(ev[2].mode == "soften");
  CHECK(t.bonds->released == std::vector<std::int64_t>{0});  // release_particle for this grain only

  auto [f1, o1] = t.pair_force();
  CHECK(f1 == Approx(kBall / 3 * o1).epsilon(1e-12));
  CHECK(t.wall_force(0) == Approx(in_series(kBall / 2, kWall) * SoftenPair::ov).epsilon(1e-12));
  CHECK(t.wall_force(1) == Approx(in_series(kBall, kWall) * SoftenPair::ov).epsilon(1e-12));

  ev.clear();
  break_now(t.rig, {{1, 45e6, 180, 1.1}}, ev);
  auto [f2, o2] = t.pair_force();
  CHECK(f2 == Approx(kBall / 4 * o2).epsilon(1e-12));  // both softened: half the intact k/2
  CHECK(t.bonds->released == std::vector<std::int64_t>{0, 1});
}

TEST_CASE("soften_divides = contact: every contact with an intact body at 1/f; soften_bonds = keep",
          "[crushing]") {
  // The other reading of the paper: the grain's contacts, not its ball, lose the factor. The
  // ball kn, ks / (2f - 1) halves its contact with an intact grain (k/2 -> k/4) and, for a wall
  // of the ball's stiffness, its wall contact too; two softened grains: k/2 -> k/6. Kept bonds:
  // no release, no bond_break.
  CrushingSettings c = crushing(CrushMode::soften, 40e6);
  c.soften_divides = SoftenDivides::contact;
  c.soften_keeps_bonds = true;
  SoftenPair t(c);
  World& wd = t.world();
  auto [f0, o0] = t.pair_force();
  const double wall0 = t.wall_force(0);
  CHECK(f0 == Approx(kBall / 2 * o0).epsilon(1e-12));

  std::vector<Event> ev;
  break_now(t.rig, {{0, 45e6, 180, 1.1}}, ev);
  CHECK(wd.particles.kn[0] == kBall / 3);
  CHECK(wd.particles.ks[0] == kBall / 3);
  REQUIRE(ev.size() == 2);  // crush, stiffness_reduce: no bond_break
  CHECK(ev[1].kind == EventKind::stiffness_reduce);
  CHECK(ev[1].value == 3.0);
  CHECK(t.bonds->released.empty());

  auto [f1, o1] = t.pair_force();
  CHECK(f1 == Approx(kBall / 4 * o1).epsilon(1e-12));
  CHECK(t.wall_force(0) == Approx(in_series(kBall / 3, kWall) * SoftenPair::ov).epsilon(1e-12));
  CHECK(t.wall_force(0) == Approx(wall0 / 2).epsilon(1e-12));  // kWall = kBall: halved too

  ev.clear();
  break_now(t.rig, {{1, 45e6, 180, 1.1}}, ev);
  auto [f2, o2] = t.pair_force();
  CHECK(f2 == Approx(kBall / 6 * o2).epsilon(1e-12));
}

TEST_CASE("a softened grain never crushes again", "[crushing]") {
  const double r = 1e-3, sigma = 40e6;
  World w = box(0.01, 0.01, 2 * r, 0.1);
  w.particles.add(grain({0.005, 0.005, r}, r));
  Rig rig = make_rig(std::move(w), crushing(CrushMode::soften, sigma));
  Simulation& sim = *rig.sim;
  std::vector<Event> all;
  double ratio = 0;
  for (int n = 0; n < 400000 && ratio < 3; ++n) {
    sim.step();
    for (const Event& e : sim.take_events()) all.push_back(e);
    ratio = max_normal_force(sim.world())[0] / (4 * r * r) / sigma;
  }
  CHECK(ratio >= 3);
  CHECK(of_kind(all, EventKind::crush).size() == 1);
  CHECK(of_kind(all, EventKind::stiffness_reduce).size() == 1);
  CHECK(sim.world().particles.status[0] == ParticleStatus::softened);
}

