// Grain crushing (paper §3.2, docs/CRUSHING.md): the criterion F_max / D^2 >= sigma_crush, the
// three post-breakage modes, the end zones, the comminution limit, the log's event stream as a
// complete record of the particle set, and the stability of a dense sample when fragments go in.
// Expected numbers come from closed forms (series springs, the fragment geometry, Weibull
// quantiles, energy conservation), never from the code's own output.
#include <omp.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <numbers>
#include <set>

#include "contact/contact_list.h"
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

using namespace dem;
using events::Event;
using events::EventKind;

namespace {

// These systems have 1 to a few hundred particles: OpenMP's fork/join would cost more than the
// physics (20x on a busy 2-core machine). Results do not depend on the thread count.
const bool kOneThread = (omp_set_num_threads(1), true);

constexpr double kRho = 2650, kBall = 4e6, kWall = 4e6;  // the paper's Table 1
constexpr double kSkin = 5e-5;

double sphere_mass(double r) { return kRho * 4.0 / 3.0 * std::numbers::pi * r * r * r; }

ParticleSpec grain(const Vec3& x, double r) {
  ParticleSpec s;
  s.position = x;
  s.radius = r;
  s.density = kRho;
  s.kn = s.ks = kBall;
  s.friction = 0.5;
  return s;
}

World box(double lx, double ly, double h, double v_platen) {
  World w;
  w.walls = BoxWalls::make(lx, ly, h, kWall, kWall, 0.0, v_platen);
  return w;
}

CrushingSettings crushing(CrushMode mode, double strength) {
  CrushingSettings c;
  c.mode = mode;
  c.strength = strength;
  c.soften_factor = 2;
  c.comminution_radius = 0.25e-3;
  return c;
}

struct Rig {
  std::unique_ptr<Simulation> sim;
  Crushing* crush = nullptr;
};

// A simulation of `w` with the crushing effect (and any extra effects before it).
Rig make_rig(World w, const CrushingSettings& c, double damping = 0.7,
             std::vector<std::unique_ptr<Effect>> extra = {}, std::uint64_t seed = 11) {
  SolverSettings s;
  s.skin = kSkin;
  s.local_damping = damping;
  Rig r;
  r.sim = std::make_unique<Simulation>(std::move(w), s);
  for (auto& e : extra) r.sim->add_effect(std::move(e));
  auto e = std::make_unique<Crushing>(c, seed, r.sim->world());
  r.crush = e.get();
  r.sim->add_effect(std::move(e));
  r.sim->initialise();
  return r;
}

// Breaks chosen grains now, as the checks stage does for the grains that met the criterion, and
// applies what that changes.
void break_now(Rig& rig, const std::vector<Crushing::Candidate>& grains, std::vector<Event>& ev) {
  StepChanges changes;
  rig.crush->break_grains(rig.sim->world(), grains, changes, ev);
  rig.sim->apply(changes, ev);
}

std::vector<Event> of_kind(const std::vector<Event>& ev, EventKind k) {
  std::vector<Event> out;
  for (const Event& e : ev)
    if (e.kind == k) out.push_back(e);
  return out;
}

[[maybe_unused]] std::size_t slot_of(const Particles& p, std::int64_t id) {
  for (std::size_t q = 0; q < p.size(); ++q)
    if (p.id[q] == id) return q;
  FAIL("no live particle with id " << id);
  return 0;
}

// Stands in for the parallel-bond effect: records every release_particle call and logs a
// bond_break for it, as the agreed contract says the bonds effect does.
class FakeBonds final : public Effect {
 public:
  std::string name() const override { return "fake_bonds"; }
  void release_particle(World& w, std::size_t p, std::vector<Event>& out) override {
    released.push_back(w.particles.id[p]);
    Event e;
    e.kind = EventKind::bond_break;
    e.particle = w.particles.id[p];
    e.mode = "soften";
    out.push_back(e);
  }
  std::vector<std::int64_t> released;
};

// Elastic energy stored in every touching contact, from positions (valid even right after the
// lists were rebuilt): normal 1/2 kn overlap^2 plus shear 1/2 |fs|^2 / ks [J].
[[maybe_unused]] double elastic_energy(const World& w) {
  const Particles& p = w.particles;
  double e = 0;
  const ContactList& c = w.contacts;
  for (std::size_t k = 0; k < c.size(); ++k) {
    const double ov = p.radius[c.i[k]] + p.radius[c.j[k]] - (p.x[c.j[k]] - p.x[c.i[k]]).norm();
    if (ov > 0) e += 0.5 * c.kn[k] * ov * ov + 0.5 * c.fs[k].squaredNorm() / c.ks[k];
  }
  const WallContactList& wc = w.wall_contacts;
  for (std::size_t k = 0; k < wc.size(); ++k) {
    const std::uint32_t q = wc.particle[k];
    const double ov = p.radius[q] - w.walls[wc.wall[k]].distance(p.x[q]);
    if (ov > 0) e += 0.5 * wc.kn[k] * ov * ov + 0.5 * wc.fs[k].squaredNorm() / wc.ks[k];
  }
  return e;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// The criterion

TEST_CASE("one grain between two platens crushes when F reaches sigma D^2, within one step", "[crushing]") {
  // R = 1 mm between platens 2R apart; the top one moves down at v. Quasi-statically both wall
  // contacts (each kb kw / (kb + kw) = 2e6 N/m) carry the same force F = k_eff v t with
  // k_eff = 1e6 N/m, so F = sigma D^2 is reached at t* = sigma D^2 / (k_eff v).
  const double r = 1e-3, d = 2 * r, v = 0.05;
  const double k_wall_contact = in_series(kBall, kWall), k_eff = 0.5 * k_wall_contact;
  for (const bool weibull : {false, true}) {
    DYNAMIC_SECTION((weibull ? "Weibull strength" : "uniform 40 MPa")) {
      World w = box(0.01, 0.01, 2 * r, v);
      w.particles.add(grain({0.005, 0.005, r}, r));
      CrushingSettings c = crushing(CrushMode::remove, 40e6);
      if (weibull) {
        c.weibull_modulus = 3;
        c.weibull_reference_diameter = 3e-3;
      }
      Rig rig = make_rig(std::move(w), c);
      const double sigma = rig.crush->strength(0);
      if (!weibull) REQUIRE(sigma == 40e6);
      const double f_crush = sigma * d * d;  // 160 N for 40 MPa
      Simulation& sim = *rig.sim;
      double f_prev = 0;
      std::vector<Event> ev;
      for (int n = 0; n < 200000 && ev.empty(); ++n) {
        sim.step();
        ev = sim.take_events();
        if (ev.empty()) {
          const double f = max_normal_force(sim.world())[0];
          REQUIRE(f < f_crush);  // never late: below sigma D^2 at every step without a crush
          f_prev = f;
        }
      }
      REQUIRE(ev.size() == 2);
      const Event& e = ev[0];
      CHECK(e.kind == EventKind::crush);
      CHECK(e.mode == "remove");
      CHECK(e.particle == 0);
      CHECK(e.force >= f_crush);
      // Within one step: the force at the crush step exceeds sigma D^2 by less than one step's
      // increase, k v dt, and the step before was below it.
      CHECK(f_prev < f_crush);
      CHECK(e.force - f_crush <= k_wall_contact * v * sim.world().dt);
      CHECK(e.value == Approx(e.force / (d * d)).epsilon(1e-12));
      CHECK(e.radius == r);
      CHECK(e.mass == Approx(sphere_mass(r)).epsilon(1e-12));
      CHECK(sim.world().time == Approx(f_crush / (k_eff * v)).epsilon(0.01));
      CHECK(ev[1].kind == EventKind::particle_remove);
      CHECK(ev[1].particle == 0);
      CHECK(sim.world().particles.size() == 0);
      CHECK(rig.crush->totals().dust_mass == Approx(sphere_mass(r)).epsilon(1e-12));
    }
  }
}

TEST_CASE("Weibull strengths follow the survival law exp(-(D/D0)^3 (s/sigma0)^m), reproducibly", "[crushing]") {
  const double sigma0 = 40e6, m = 3, d0 = 3e-3;
  const StrengthLaw law{sigma0, m, d0};
  constexpr int kN = 20000;
  for (const double d : {d0, 2 * d0, 0.5 * d0}) {
    Random rng(5);
    const double scale = sigma0 * std::pow(d / d0, -3.0 / m);  // 37 % survival stress at size d
    int below = 0;
    double mean = 0;
    for (int k = 0; k < kN; ++k) {
      const double s = law.draw(d, rng);
      below += s < scale;
      mean += s / kN;
    }
    const double p = 1 - std::exp(-1.0);  // P(strength < scale)
    CHECK(std::abs(below / double(kN) - p) < 4 * std::sqrt(p * (1 - p) / kN));
    // Mean scale * Gamma(1 + 1/m); the coefficient of variation of Weibull(3) is 0.363.
    CHECK(mean == Approx(scale * std::tgamma(1 + 1 / m)).epsilon(4 * 0.363 / std::sqrt(double(kN))));
  }
  // Per-grain strengths are drawn from the seed: the same seed gives the same sample's strengths.
  World w = box(0.02, 0.02, 0.02, 0);
  for (int k = 0; k < 20; ++k) w.particles.add(grain({0.002 + 0.0008 * k, 0.01, 0.01}, 0.3e-3 + 1e-5 * k));
  CrushingSettings c = crushing(CrushMode::remove, sigma0);
  c.weibull_modulus = m;
  c.weibull_reference_diameter = d0;
  const Crushing a(c, 3, w), b(c, 3, w), other(c, 4, w);
  int differ = 0;
  for (std::size_t q = 0; q < 20; ++q) {
    CHECK(a.strength(q) == b.strength(q));
    differ += a.strength(q) != other.strength(q);
  }
  CHECK(differ == 20);
}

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

TEST_CASE("no particle below the comminution limit is ever broken", "[crushing]") {
  // A confined grain of R = 0.3 mm (above the 0.25 mm limit) in a cube of its own size crushes
  // into fragments of 0.15 and 0.1 mm, all below the limit; the platen then squeezes them to
  // many times their own sigma D^2 and none breaks. A lone 0.2 mm grain never breaks either.
  const double r = 0.3e-3, sigma = 40e6;
  World w = box(2 * r, 2 * r, 2 * r, 0.5);
  w.particles.add(grain({r, r, r}, r));
  Rig rig = make_rig(std::move(w), crushing(CrushMode::fragments, sigma));
  Simulation& sim = *rig.sim;
  std::vector<Event> all;
  double worst_ratio = 0;  // largest sigma_ch / sigma over the fragments
  for (int n = 0; n < 400000 && worst_ratio < 5; ++n) {
    sim.step();
    for (const Event& e : sim.take_events()) all.push_back(e);
    if (all.empty() || n % 50) continue;
    const Particles& p = sim.world().particles;
    const std::vector<double> f = max_normal_force(sim.world());
    for (std::size_t q = 0; q < p.size(); ++q)
      worst_ratio = std::max(worst_ratio, f[q] / (4 * p.radius[q] * p.radius[q]) / sigma);
  }
  const auto crushes = of_kind(all, EventKind::crush);
  REQUIRE(crushes.size() == 1);
  CHECK(crushes[0].radius == r);
  CHECK(worst_ratio >= 5);  // fragments loaded far beyond their strength, unbroken
  CHECK(sim.world().particles.size() == kFragments);

  World w2 = box(0.4e-3, 0.4e-3, 0.4e-3, 0.5);
  w2.particles.add(grain({0.2e-3, 0.2e-3, 0.2e-3}, 0.2e-3));
  Rig rig2 = make_rig(std::move(w2), crushing(CrushMode::fragments, sigma));
  double ratio = 0;
  for (int n = 0; n < 200000 && ratio < 20; ++n) {
    rig2.sim->step();
    REQUIRE(rig2.sim->take_events().empty());
    ratio = max_normal_force(rig2.sim->world())[0] / (4 * 0.2e-3 * 0.2e-3) / sigma;
  }
  CHECK(ratio >= 20);
}

// ---------------------------------------------------------------------------------------------
// Soften

TEST_CASE("soften divides the grain's kn, ks by the factor: its contacts follow the series law", "[crushing]") {
  // PFC: a contact's stiffness is its two balls' in series. Dividing one ball's kn by 2 turns a
  // contact with an intact grain from k/2 into (k/2 k)/(k/2 + k) = k/3, one between two
  // softened grains into k/4 (exactly half), and one with a wall into (k/2 kw)/(k/2 + kw).
  const double r = 1e-3, ov = 20e-6;
  World w = box(0.01, 0.01, 0.01, 0);
  w.particles.add(grain({0.004, 0.005, r - ov}, r));               // A, pressed into the bottom wall
  w.particles.add(grain({0.004 + 2 * r - ov, 0.005, r - ov}, r));  // B beside it, overlap ov
  std::vector<std::unique_ptr<Effect>> extra;
  extra.push_back(std::make_unique<FakeBonds>());
  FakeBonds* bonds = static_cast<FakeBonds*>(extra.back().get());
  Rig rig = make_rig(std::move(w), crushing(CrushMode::soften, 40e6), 0.0, std::move(extra));
  Simulation& sim = *rig.sim;
  World& wd = sim.world();

  const std::vector<Vec3> x_start = wd.particles.x;
  auto pair_force = [&] {  // force of the A-B contact in one step from the starting state at rest
    wd.particles.x = x_start;
    for (std::size_t q = 0; q < 2; ++q) wd.particles.v[q] = wd.particles.w[q] = Vec3::Zero();
    const double overlap = 2 * r - (wd.particles.x[1] - wd.particles.x[0]).norm();
    sim.step();
    REQUIRE(wd.contacts.size() == 1);
    return std::pair{wd.contacts.fn[0], overlap};
  };
  auto wall_force = [&](std::size_t q) {  // force of particle q on the bottom wall, this step
    for (std::size_t k = 0; k < wd.wall_contacts.size(); ++k)
      if (wd.wall_contacts.particle[k] == q && wd.walls[wd.wall_contacts.wall[k]].name == "bottom")
        return wd.wall_contacts.fn[k];
    return 0.0;
  };
  auto [f0, o0] = pair_force();
  CHECK(f0 == Approx(kBall / 2 * o0).epsilon(1e-12));

  std::vector<Event> ev;
  break_now(rig, {{0, 45e6, 180, 1.1}}, ev);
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
  CHECK(bonds->released == std::vector<std::int64_t>{0});  // release_particle for this grain only

  auto [f1, o1] = pair_force();
  CHECK(f1 == Approx(kBall / 3 * o1).epsilon(1e-12));
  CHECK(wall_force(0) == Approx(in_series(kBall / 2, kWall) * ov).epsilon(1e-12));
  CHECK(wall_force(1) == Approx(in_series(kBall, kWall) * ov).epsilon(1e-12));

  ev.clear();
  break_now(rig, {{1, 45e6, 180, 1.1}}, ev);
  auto [f2, o2] = pair_force();
  CHECK(f2 == Approx(kBall / 4 * o2).epsilon(1e-12));  // both softened: half the intact k/2
  CHECK(bonds->released == std::vector<std::int64_t>{0, 1});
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

// ---------------------------------------------------------------------------------------------
// End zones

TEST_CASE("grains starting in the no-crush end zones never crush, however high the load", "[crushing]") {
  // A column of three grains between the platens, 1.5 mm end zones: the bottom grain (centre
  // 1 mm above the bottom platen) and the top one (1 mm below the top) are in them, the middle
  // one (3 mm from each) is not. All three carry the same force; soften keeps them loaded.
  // Strength 1 MPa (sigma D^2 = 4 N) and a load 100 times that.
  const double r = 1e-3, sigma = 1e6;
  World w = box(0.01, 0.01, 6 * r, 0.2);
  for (int k = 0; k < 3; ++k) w.particles.add(grain({0.005, 0.005, (1 + 2 * k) * r}, r));
  CrushingSettings c = crushing(CrushMode::soften, sigma);
  c.no_crush_end_zone = 1.5e-3;
  Rig rig = make_rig(std::move(w), c);
  CHECK(rig.crush->totals().end_zone_grains == 2);
  Simulation& sim = *rig.sim;
  std::vector<Event> all;
  double f_ends = 0;
  for (int n = 0; n < 400000 && f_ends < 100 * sigma * 4 * r * r; ++n) {
    sim.step();
    for (const Event& e : sim.take_events()) all.push_back(e);
    const std::vector<double> f = max_normal_force(sim.world());
    f_ends = std::min(f[0], f[2]);
  }
  CHECK(f_ends >= 400);
  const auto crushes = of_kind(all, EventKind::crush);
  REQUIRE(crushes.size() == 1);
  CHECK(crushes[0].particle == 1);

  // The paper's 9 mm zones cover the whole 6 mm column: nothing crushes at all.
  World w2 = box(0.01, 0.01, 6 * r, 0.2);
  for (int k = 0; k < 3; ++k) w2.particles.add(grain({0.005, 0.005, (1 + 2 * k) * r}, r));
  c.no_crush_end_zone = 9e-3;
  c.mode = CrushMode::remove;
  Rig rig2 = make_rig(std::move(w2), c);
  double f_min = 0;
  for (int n = 0; n < 400000 && f_min < 400; ++n) {
    rig2.sim->step();
    REQUIRE(rig2.sim->take_events().empty());
    const std::vector<double> f = max_normal_force(rig2.sim->world());
    f_min = std::min({f[0], f[1], f[2]});
  }
  CHECK(f_min >= 400);
}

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
    sc.material = {kRho, kBall, kBall, 0.5};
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

// ---------------------------------------------------------------------------------------------
// The scene section and the log, end to end

namespace {

// Left at its growth pressure (seating_stress_Pa far above it): grains crush within the short run.
const std::string kSceneHead = dem::test::grown_sample(5, 200, 0.015, 0.40) + "seating_stress_Pa = 1e9\n" +
                               dem::test::kPaperMaterialAndWalls + R"(
[damping]
local = 0.7
[loading]
platen_velocity_m_s = 0.5
end_strain = 0.012
[output]
macro_every_steps = 500
snapshot_every_steps = 1500
)";

std::string scene_error(const std::string& crushing_section) {
  try {
    parse_scene(std::string(kSceneHead) + crushing_section, "test.toml");
  } catch (const SceneError& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST_CASE("the [crushing] section is validated, unknown keys are errors", "[crushing]") {
  const Scene sc = parse_scene(std::string(kSceneHead) + R"(
[crushing]
mode = "soften"
strength_Pa = 4e7
weibull_modulus = 3.0
weibull_reference_diameter_m = 3e-3
soften_factor = 2.0
no_crush_end_zone_m = 0.009
)", "test.toml");
  const CrushingSettings* crushing = sc.find<CrushingSettings>();
  REQUIRE(crushing);
  CHECK(crushing->mode == CrushMode::soften);
  CHECK(crushing->strength == 4e7);
  CHECK(*crushing->weibull_modulus == 3.0);
  CHECK(crushing->weibull_reference_diameter == 3e-3);
  CHECK(crushing->soften_factor == 2.0);
  CHECK(crushing->comminution_radius == 0);
  CHECK(crushing->no_crush_end_zone == 0.009);
  CHECK(sc.effect_names() == "contacts,damping,loading,crushing(soften)");
  CHECK(!parse_scene(kSceneHead, "test.toml").find<CrushingSettings>());  // absent: off

  using Catch::Matchers::Contains;
  CHECK_THAT(scene_error("[crushing]\nmode = \"remove\"\nstrength_Pa = 4e7\nstrenght = 1\n"),
             Contains("test.toml") && Contains("crushing.strenght") && Contains("unknown key"));
  CHECK_THAT(scene_error("[crushing]\nmode = \"dust\"\nstrength_Pa = 4e7\n"), Contains("crushing.mode"));
  CHECK_THAT(scene_error("[crushing]\nmode = \"remove\"\nstrength_Pa = -1\n"), Contains("crushing.strength_Pa"));
  CHECK_THAT(scene_error("[crushing]\nmode = \"remove\"\n"), Contains("crushing.strength_Pa"));
  CHECK_THAT(scene_error("[crushing]\nmode = \"soften\"\nstrength_Pa = 4e7\n"), Contains("crushing.soften_factor"));
  CHECK_THAT(scene_error("[crushing]\nmode = \"soften\"\nstrength_Pa = 4e7\nsoften_factor = 0.5\n"),
             Contains("crushing.soften_factor"));
  CHECK_THAT(scene_error("[crushing]\nmode = \"remove\"\nstrength_Pa = 4e7\nsoften_factor = 2\n"),
             Contains("crushing.soften_factor"));
  CHECK_THAT(scene_error("[crushing]\nmode = \"fragments\"\nstrength_Pa = 4e7\n"),
             Contains("crushing.comminution_radius_m"));
  CHECK_THAT(scene_error("[crushing]\nmode = \"remove\"\nstrength_Pa = 4e7\nweibull_modulus = 3\n"),
             Contains("crushing.weibull_reference_diameter_m"));
  CHECK_THAT(scene_error("[crushing]\nmode = \"remove\"\nstrength_Pa = 4e7\nweibull_reference_diameter_m = 3e-3\n"),
             Contains("crushing.weibull_reference_diameter_m"));
  CHECK_THAT(scene_error("[crushing]\nmode = \"remove\"\nstrength_Pa = 4e7\nno_crush_end_zone_m = -1\n"),
             Contains("crushing.no_crush_end_zone_m"));
}

TEST_CASE("a crushing run's log: its snapshots are rebuilt from the first one plus the events", "[crushing]") {
  const Scene sc = parse_scene(std::string(kSceneHead) + R"(
[crushing]
mode = "fragments"
strength_Pa = 4e7
weibull_modulus = 3.0
weibull_reference_diameter_m = 3e-3
comminution_radius_m = 0.25e-3
no_crush_end_zone_m = 0.003
)", "test.toml");
  const std::filesystem::path dir(DEM_TEST_SCRATCH);
  std::filesystem::create_directories(dir);
  const std::string db = (dir / "crushing_run.db").string();
  PreparedRun run = prepare_run(sc);
  RunOptions opt;
  opt.out = db;
  opt.overwrite = true;
  const RunOutcome out = execute_run(run, opt);
  REQUIRE(out.ok());

  const events::LogReader log(db);
  CHECK(log.run_value("crushing_mode") == "fragments");
  CHECK(log.run_value("crushing_strength_law") == "weibull");
  CHECK(log.run_value("effects") == "contacts,damping,loading,crushing(fragments)");
  const std::vector<Event> ev = log.events();
  double removed = 0, inserted = 0;
  int crushes = 0;
  for (const Event& e : ev) {
    removed += e.kind == EventKind::particle_remove ? e.mass : 0;
    inserted += e.kind == EventKind::fragment_insert ? e.mass : 0;
    crushes += e.kind == EventKind::crush;
  }
  REQUIRE(crushes >= 3);
  CHECK(log.run_value("crushing_crushes") == std::to_string(crushes));
  // Dust: what left minus what came back, 19/36 of each crushed grain.
  CHECK(std::stod(*log.run_value("crushing_dust_mass_kg")) == Approx(removed - inserted).epsilon(1e-9));
  CHECK(removed - inserted == Approx(19.0 / 36.0 * removed).epsilon(1e-9));

  const auto snaps = log.snapshots();
  REQUIRE(snaps.size() >= 3);
  std::map<std::int64_t, std::pair<ParticleStatus, double>> live;
  for (const auto& p : log.snapshot_particles(snaps.front().step)) live[p.id] = {p.status, p.radius};
  std::size_t next = 0;
  for (const auto& s : snaps) {
    for (; next < ev.size() && ev[next].step <= s.step; ++next) {
      const Event& e = ev[next];
      if (e.kind == EventKind::particle_remove) REQUIRE(live.erase(e.particle) == 1);
      if (e.kind == EventKind::fragment_insert) live[e.particle] = {ParticleStatus::fragment, e.radius};
    }
    std::map<std::int64_t, std::pair<ParticleStatus, double>> solver;
    for (const auto& p : log.snapshot_particles(s.step)) solver[p.id] = {p.status, p.radius};
    INFO("snapshot at step " << s.step);
    CHECK(live == solver);
  }
}
