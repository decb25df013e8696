// What the crushing tests share: Table 1's grains and walls, a box, the crushing settings, a
// simulation rigged with the effect, a way to break chosen grains now, and a stand-in for the
// bonds (tests/test_crushing*.cpp).
#pragma once
#include <omp.h>

#include <catch2/catch.hpp>
#include <memory>
#include <numbers>
#include <vector>

#include "contact/contact_list.h"
#include "core/simulation.h"
#include "effects/crushing/crushing.h"
#include "walls/walls.h"

namespace dem::crush_test {

using events::Event;
using events::EventKind;

inline constexpr double kRho = 2650, kBall = 4e6, kWall = 4e6;  // the paper's Table 1
inline constexpr double kSkin = 5e-5;

inline double sphere_mass(double r) { return kRho * 4.0 / 3.0 * std::numbers::pi * r * r * r; }

inline ParticleSpec grain(const Vec3& x, double r) {
  ParticleSpec s;
  s.position = x;
  s.radius = r;
  s.density = kRho;
  s.kn = s.ks = kBall;
  s.friction = 0.5;
  return s;
}

inline World box(double lx, double ly, double h, double v_platen) {
  World w;
  w.walls = BoxWalls::make(lx, ly, h, kWall, kWall, 0.0, v_platen);
  return w;
}

inline CrushingSettings crushing(CrushMode mode, double strength) {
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
inline Rig make_rig(World w, const CrushingSettings& c, double damping = 0.7,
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
// A grain to break by hand: its slot, sigma_ch [Pa], F_max [N] and sigma_ch over its strength.
struct Break {
  std::size_t slot;
  double sigma_ch, fmax, ratio;
};
inline void break_now(Rig& rig, const std::vector<Break>& breaks, std::vector<Event>& ev) {
  StepChanges changes;
  std::vector<Crushing::Candidate> grains;
  for (const Break& b : breaks)
    grains.push_back(Crushing::Candidate::of(rig.sim->world().particles, b.slot, b.sigma_ch, b.fmax, b.ratio));
  rig.crush->break_grains(rig.sim->world(), grains, changes, ev);
  rig.sim->apply(changes, ev);
}

inline std::vector<Event> of_kind(const std::vector<Event>& ev, EventKind k) {
  std::vector<Event> out;
  for (const Event& e : ev)
    if (e.kind == k) out.push_back(e);
  return out;
}

inline std::size_t slot_of(const Particles& p, std::int64_t id) {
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
inline double elastic_energy(const World& w) {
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


}  // namespace dem::crush_test
