// Parallel bonds (Potyondy & Cundall 2004) against the closed forms of docs/reference/VERIFICATION.md: a bonded
// pair driven kinematically in tension, shear, bending and twist carries kappa*A*u (kappa*I*theta,
// kappa*J*theta) and breaks where the strength says; a rigid rotation loads nothing; a free
// bonded pair oscillates with its piecewise period and keeps its energy. The effect in a
// simulation and a run: test_bonds_effect.cpp.
#include <omp.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <numbers>

#include "effects/bonds/parallel_bonds.h"
#include "core/parallel.h"
#include "core/simulation.h"
#include "integrate/time_step.h"
#include "log_reader.h"
#include "run/runner.h"
#include "sample/packing.h"
#include "scene/scene.h"
#include "scene_text.h"

using namespace dem;
using Catch::Matchers::WithinRel;
using Catch::Matchers::WithinAbs;

#include "bond_fixtures.h"

using namespace dem::bond_test;

namespace {

constexpr double kPi = std::numbers::pi;

// Two grains bonded along x, moved kinematically: each step sets both grains' velocities and
// spins (the half-step values PFC's scheme uses), moves them by v dt, and lets the bond update.
// Only the bond acts: no contact forces are computed, so p.f is the bond's force.
struct DrivenPair {
  World w;
  ParallelBonds bonds;
  std::vector<events::Event> events;
  static constexpr double R = 1e-3;

  explicit DrivenPair(const BondSettings& s, double dt = 1e-6) : bonds(s) {
    w.particles.add(grain(Vec3(0, 0, 0), R));
    w.particles.add(grain(Vec3(2 * R, 0, 0), R));
    w.dt = dt;
    bonds.add_bond(w.particles, 0, 1);
  }
  void step(const Vec3& va, const Vec3& vb, const Vec3& wa = Vec3::Zero(), const Vec3& wb = Vec3::Zero()) {
    Particles& p = w.particles;
    p.v[0] = va, p.v[1] = vb, p.w[0] = wa, p.w[1] = wb;
    for (int q = 0; q < 2; ++q) {
      p.x[q] += p.v[q] * w.dt;
      p.f[q].setZero();
      p.torque[q].setZero();
    }
    bonds.add_forces(w);
    bonds.take_events(events);
    ++w.step;
  }
  bool intact() const { return bonds.bonds().size() == 1; }
  BondState state() const { return bonds.bonds().state(0); }
};

const BondSection kSection = BondSection::of(1e-3);
const double kA = kPi * 1e-6;                 // 3.14159e-6 m^2
const double kBreakForce = 1e7 * kA;          // 31.4159 N

}  // namespace

TEST_CASE("bonded pair pulled apart carries kappa A extension and breaks in tension at sigma_c A", "[bonds]") {
  DrivenPair pair(table_settings());
  const double du = 1e-8;  // extension per step: 1/1000 of the break extension 1e-5 m
  const double v = du / pair.w.dt;
  REQUIRE_THAT(kSection.A, WithinRel(kA, 1e-12));
  REQUIRE_THAT(kBreakForce, WithinRel(31.4159, 1e-5));
  int steps = 0;
  while (pair.intact() && steps < 2000) {
    pair.step(Vec3(-v / 2, 0, 0), Vec3(v / 2, 0, 0));
    ++steps;
    if (!pair.intact()) break;
    const double ext = pair.w.particles.x[1][0] - pair.w.particles.x[0][0] - 2e-3;
    // The bond pulls b back towards a with kappa A u, and a towards b.
    REQUIRE_THAT(pair.w.particles.f[1][0], WithinRel(-1e12 * kA * ext, 0.01));
    REQUIRE_THAT(pair.w.particles.f[0][0], WithinRel(1e12 * kA * ext, 0.01));
    REQUIRE_THAT(pair.state().fn, WithinRel(-1e12 * kA * ext, 1e-6));
    REQUIRE(pair.w.particles.torque[1].norm() < 1e-12);
  }
  REQUIRE(pair.events.size() == 1);
  const events::Event& e = pair.events[0];
  CHECK(e.kind == events::EventKind::bond_break);
  CHECK(e.mode == "tension");
  CHECK(e.particle == 0);
  CHECK(e.other == 1);
  // It breaks at the first step whose extension reaches 1e-5 m: within one step's increment.
  const double ext = pair.w.particles.x[1][0] - pair.w.particles.x[0][0] - 2e-3;
  CHECK(ext >= 1e-5 * (1 - 1e-9));
  CHECK(ext < 1e-5 + du);
  CHECK(-e.force >= kBreakForce * (1 - 1e-9));
  CHECK(-e.force < kBreakForce + 1e12 * kA * du);
  CHECK(e.value >= 1e7 * (1 - 1e-9));
  CHECK(e.value < 1e7 * (1 + 1.01e-3));
  CHECK_THAT(e.x, WithinAbs(1e-3, 1e-8));  // the bond centre, midway
  CHECK_THAT(e.radius, WithinRel(1e-3, 1e-12));
  // The breaking step applies no bond force to either grain.
  CHECK(pair.w.particles.f[0].norm() == 0);
  CHECK(pair.w.particles.f[1].norm() == 0);
}

TEST_CASE("bonded pair in pure shear carries ks A us and breaks at tau_c A", "[bonds]") {
  DrivenPair pair(table_settings());
  const double dus = 1e-8;
  const double v = dus / pair.w.dt;
  double us = 0;
  while (pair.intact()) {
    pair.step(Vec3::Zero(), Vec3(0, v, 0));
    us += dus;
    if (!pair.intact()) break;
    // Force on b resists its motion (-y), of size ks A us; on a the opposite.
    REQUIRE_THAT(pair.w.particles.f[1][1], WithinRel(-1e12 * kA * us, 0.01));
    REQUIRE_THAT(pair.w.particles.f[0][1], WithinRel(1e12 * kA * us, 0.01));
    REQUIRE(us < 2e-5);
  }
  REQUIRE(pair.events.size() == 1);
  const events::Event& e = pair.events[0];
  CHECK(e.mode == "shear");
  CHECK(us >= 1e-5 * (1 - 1e-3));
  CHECK(us < 1e-5 * (1 + 1e-3) + dus);
  CHECK_THAT(e.value, WithinRel(1e7, 2e-3));
  // The normal tilts by us/d only: hardly any normal force.
  CHECK(std::abs(e.force) < 0.01 * kBreakForce);
}

TEST_CASE("bonded pair in pure bending carries kn I theta and breaks when the bending stress reaches sigma_c", "[bonds]") {
  DrivenPair pair(table_settings());
  const double dth = 1e-5;  // relative rotation per step; break at 0.01 rad
  const double w = dth / pair.w.dt;
  double theta = 0;
  // Counter-rotation about y: the two bond-side points move together, so no shear (la = lb).
  while (pair.intact()) {
    pair.step(Vec3::Zero(), Vec3::Zero(), Vec3(0, -w / 2, 0), Vec3(0, w / 2, 0));
    theta += dth;
    if (!pair.intact()) break;
    const double M = 1e12 * kSection.I * theta;
    REQUIRE_THAT(pair.w.particles.torque[1][1], WithinRel(-M, 0.01));
    REQUIRE_THAT(pair.w.particles.torque[0][1], WithinRel(M, 0.01));
    REQUIRE(pair.w.particles.f[1].norm() < 1e-9 * kBreakForce);
    REQUIRE(theta < 0.02);
  }
  const events::Event& e = pair.events.at(0);
  CHECK(e.mode == "tension");  // the bending stress is a tensile stress at the rim
  CHECK(theta >= 0.01 * (1 - 1e-9));
  CHECK(theta < 0.01 + dth * 1.001);
  CHECK_THAT(1e12 * kSection.I * 0.01, WithinRel(7.854e-3, 1e-4));
  CHECK_THAT(e.value, WithinRel(1e7, 1.01e-3));
}

TEST_CASE("bonded pair in pure twist carries ks J theta and breaks at theta = tau_c / (ks R)", "[bonds]") {
  DrivenPair pair(table_settings());
  const double dth = 1e-5;
  const double w = dth / pair.w.dt;
  double theta = 0;
  while (pair.intact()) {
    pair.step(Vec3::Zero(), Vec3::Zero(), Vec3(-w / 2, 0, 0), Vec3(w / 2, 0, 0));
    theta += dth;
    if (!pair.intact()) break;
    const double M = 1e12 * kSection.J * theta;
    REQUIRE_THAT(pair.w.particles.torque[1][0], WithinRel(-M, 0.01));
    REQUIRE_THAT(pair.w.particles.torque[0][0], WithinRel(M, 0.01));
    REQUIRE(theta < 0.02);
  }
  const events::Event& e = pair.events.at(0);
  CHECK(e.mode == "shear");
  CHECK(theta >= 0.01 * (1 - 1e-9));
  CHECK(theta < 0.01 + dth * 1.001);
  CHECK_THAT(1e12 * kSection.J * 0.01, WithinRel(1.5708e-2, 1e-4));
}

TEST_CASE("bonded pair under tension and bending breaks when F/A + M R/I reaches sigma_c", "[bonds]") {
  DrivenPair pair(table_settings());
  const double du = 3e-9, dth = 7e-6;  // per step
  // Closed form: sigma(n) = n (kn du + kn R dth); the first n with sigma >= sigma_c.
  const double per_step = 1e12 * du + 1e12 * 1e-3 * dth;
  const int expected = static_cast<int>(std::ceil(1e7 / per_step - 1e-9));
  const double v = du / pair.w.dt, w = dth / pair.w.dt;
  int n = 0;
  while (pair.intact() && n < 10 * expected) {
    pair.step(Vec3(-v / 2, 0, 0), Vec3(v / 2, 0, 0), Vec3(0, -w / 2, 0), Vec3(0, w / 2, 0));
    ++n;
  }
  CHECK(std::abs(n - expected) <= 1);
  const events::Event& e = pair.events.at(0);
  CHECK(e.mode == "tension");
  CHECK_THAT(e.value, WithinRel(n * per_step, 1e-3));
  // Neither part alone would have broken it.
  CHECK(-e.force / kA < 0.5 * 1e7);
}

TEST_CASE("bonded pair in compression breaks only when a compressive strength is given", "[bonds]") {
  const double du = 1e-8;
  SECTION("no compressive strength: never breaks") {
    DrivenPair pair(table_settings());
    const double v = du / pair.w.dt;
    for (int n = 0; n < 10000; ++n) pair.step(Vec3(v / 2, 0, 0), Vec3(-v / 2, 0, 0));  // 1e-4 m
    CHECK(pair.intact());
    CHECK_THAT(pair.state().fn, WithinRel(1e12 * kA * 1e-4, 1e-6));  // 10 x sigma_c A
    CHECK(pair.events.empty());
  }
  SECTION("compressive strength sigma_c: breaks at sigma_c A in compression") {
    BondSettings s = table_settings();
    s.compressive_strength = 1e7;
    DrivenPair pair(s);
    const double v = du / pair.w.dt;
    int n = 0;
    while (pair.intact() && n < 5000) pair.step(Vec3(v / 2, 0, 0), Vec3(-v / 2, 0, 0)), ++n;
    REQUIRE(pair.events.size() == 1);
    CHECK(pair.events[0].mode == "compression");
    CHECK(pair.events[0].force >= kBreakForce * (1 - 1e-9));
    CHECK(pair.events[0].force < kBreakForce + 1e12 * kA * du);
  }
}

TEST_CASE("a rigid 90-degree rotation of a bonded pair loads the bond by less than 1e-6 of its break force", "[bonds]") {
  const double dth = 5e-5;  // rotation per step [rad]
  const int steps = static_cast<int>(std::round(kPi / 2 / dth));
  // Rotates the pair (centre fixed at the origin) about z to angle th, with the chord velocities
  // the integrator would have and the spin of the rigid rotation.
  auto rotate_to = [&](DrivenPair& pair, double th, double half) {
    const Vec3 u(std::cos(th), std::sin(th), 0);
    const Particles& p = pair.w.particles;
    const Vec3 va = (-half * u - p.x[0]) / pair.w.dt, vb = (half * u - p.x[1]) / pair.w.dt;
    const Vec3 spin(0, 0, dth / pair.w.dt);
    pair.step(va, vb, spin, spin);
  };
  SECTION("unloaded: stays unloaded") {
    DrivenPair pair(table_settings());
    for (int q = 0; q < 2; ++q) pair.w.particles.x[q][0] -= 1e-3;  // centre at the origin
    for (int n = 1; n <= steps; ++n) rotate_to(pair, n * dth, 1e-3);
    REQUIRE(pair.intact());
    const BondState s = pair.state();
    CHECK(std::abs(s.fn) < 1e-6 * kBreakForce);
    CHECK(s.fs.norm() < 1e-6 * kBreakForce);
    const double break_moment = 1e7 * kSection.I / 1e-3;  // bending moment at sigma_c
    CHECK(std::abs(s.mn) < 1e-6 * break_moment);
    CHECK(s.ms.norm() < 1e-6 * break_moment);
    CHECK(pair.w.particles.f[1].norm() < 1e-6 * kBreakForce);
  }
  SECTION("preloaded: forces keep their size and turn with the pair") {
    DrivenPair pair(table_settings());
    for (int q = 0; q < 2; ++q) pair.w.particles.x[q][0] -= 1e-3;
    // Stretch by 4e-6 and shear b by 3e-6 along +y, in 100 steps each.
    for (int n = 0; n < 100; ++n) pair.step(Vec3(-2e-8, 0, 0) / pair.w.dt, Vec3(2e-8, 0, 0) / pair.w.dt);
    for (int n = 0; n < 100; ++n) pair.step(Vec3::Zero(), Vec3(0, 3e-8, 0) / pair.w.dt);
    const BondState before = pair.state();
    REQUIRE_THAT(before.fn, WithinRel(-1e12 * kA * 4e-6, 1e-3));
    REQUIRE_THAT(before.fs.norm(), WithinRel(1e12 * kA * 3e-6, 1e-3));
    // Re-centre on the line of centres' midpoint and rotate the (now slightly tilted) pair.
    const Particles& p = pair.w.particles;
    const Vec3 d = p.x[1] - p.x[0];
    const double th0 = std::atan2(d[1], d[0]), half = 0.5 * d.norm();
    const Vec3 mid = 0.5 * (p.x[0] + p.x[1]);
    for (int q = 0; q < 2; ++q) pair.w.particles.x[q] -= mid;
    for (int n = 1; n <= steps; ++n) rotate_to(pair, th0 + n * dth, half);
    const BondState after = pair.state();
    CHECK_THAT(after.fn, WithinRel(before.fn, 1e-6));
    CHECK_THAT(after.fs.norm(), WithinRel(before.fs.norm(), 1e-6));
    // The shear force on b pointed along -y; turned by 90 degrees about z it points along +x.
    CHECK(after.fs.normalized().dot(Vec3(1, 0, 0)) > 1 - 1e-4);
  }
}

TEST_CASE("bonded pair touching at rest oscillates with the piecewise period and keeps its energy", "[bonds]") {
  omp_set_num_threads(1);  // two grains: threads would only add barrier waits on a busy machine
  const double R = 1e-3, rho = 2650;
  BondSettings s;
  s.radius_ratio = 0.4;
  s.normal_stiffness = s.shear_stiffness = 5e12;  // the paper's kappa
  s.tensile_strength = s.shear_strength = 1e15;   // never breaks here
  World w;
  w.particles.add(grain(Vec3(0, 0, 0), R));
  w.particles.add(grain(Vec3(2 * R, 0, 0), R));
  const double m = rho * 4.0 / 3.0 * kPi * R * R * R, m_star = m / 2;
  const double kc = 2e6;                                // two 4e6 balls in series
  const double kb = 5e12 * kPi * (0.4 * R) * (0.4 * R);  // kappa A = 2.513e6 N/m
  const double T = kPi * std::sqrt(m_star / (kc + kb)) + kPi * std::sqrt(m_star / kb);
  const double v0 = 0.01;  // [m/s] separation speed at the start
  w.particles.v[0] = Vec3(-v0 / 2, 0, 0);
  w.particles.v[1] = Vec3(v0 / 2, 0, 0);
  auto bonds = std::make_unique<ParallelBonds>(s);
  bonds->add_bond(w.particles, 0, 1);
  ParallelBonds* b = bonds.get();
  SolverSettings ss;
  ss.skin = 0.05 * R;
  ss.local_damping = 0;
  ss.dt_fixed = T / 2000;
  Simulation sim(std::move(w), ss);
  sim.add_effect(std::move(bonds));
  sim.initialise();
  const Particles& p = sim.world().particles;
  auto potential = [&](double d) {
    const double ov = std::max(0.0, 2 * R - d);
    return 0.5 * kb * (d - 2 * R) * (d - 2 * R) + 0.5 * kc * ov * ov;
  };
  const double e0 = 0.5 * m * v0 * v0 / 2;  // both grains at v0/2
  double max_drift = 0;
  std::vector<double> crossings;  // times the pair passes d = 2R going apart
  double prev_gap = 0;
  for (int n = 0; n < 2000 * 5 + 10; ++n) {
    const double d = (p.x[1] - p.x[0]).norm();
    const Vec3 va = p.v[0], vb = p.v[1];
    const double t = sim.world().time;
    sim.step();
    // Energy at the whole step: the potential there and the mean of the two half-step velocities.
    const Vec3 ua = 0.5 * (va + p.v[0]), ub = 0.5 * (vb + p.v[1]);
    const double e = 0.5 * m * (ua.squaredNorm() + ub.squaredNorm()) + potential(d);
    max_drift = std::max(max_drift, std::abs(e - e0) / e0);
    const double gap = d - 2 * R;
    if (n > 0 && prev_gap < 0 && gap >= 0) crossings.push_back(t - sim.world().dt * gap / (gap - prev_gap));
    prev_gap = gap;
  }
  REQUIRE(b->bonds().size() == 1);
  REQUIRE(crossings.size() >= 4);
  const double period = (crossings.back() - crossings.front()) / double(crossings.size() - 1);
  CHECK_THAT(period, WithinRel(T, 0.01));
  CHECK(max_drift < 1e-4);
  // And it is not the period of either spring alone.
  CHECK(std::abs(period - 2 * kPi * std::sqrt(m_star / kb)) > 0.05 * T);
}

