// [rolling_resistance]: its parse, the moment sweep over the contact lists, its springs in the
// time step and the energy books.
#include "effects/rolling/rolling_resistance.h"

#include <ostream>

#include "core/state_io.h"
#include "effects/rolling/rolling_law.h"
#include "scene/toml_reader.h"

namespace dem {

std::shared_ptr<const EffectSettings> parse_rolling_resistance(TomlReader& t) {
  auto s = std::make_shared<RollingSettings>();
  s->coefficient = t.non_negative("coefficient", t.required_number("coefficient"));
  t.reject_unknown();
  return s;
}

std::unique_ptr<Effect> RollingSettings::build(const World&, std::uint64_t, EffectStart) const {
  return std::make_unique<RollingResistance>(coefficient);
}

void RollingResistance::add_forces(World& w) {
  Particles& p = w.particles;
  ContactList& c = w.contacts;
  for (std::size_t k = 0; k < c.size(); ++k) {
    const std::uint32_t a = c.i[k], b = c.j[k];
    Vec3& m = c.slots[k * c.slots_per_pair + slot_];
    const Vec3 d = p.x[b] - p.x[a];
    const double dist = d.norm();
    const Vec3 n = dist > 0 ? Vec3(d / dist) : Vec3(0, 0, 1);  // as the contact sweep's
    const double twist = 0.5 * (p.w[a] + p.w[b]).dot(n) * w.dt;
    const double r_eff = RollingLaw::effective_radius(p.radius[a], p.radius[b]);
    dissipated_ += RollingLaw::update(n, twist, p.w[a] - p.w[b], r_eff, c.ks[k], c.fn[k], mu_r_, w.dt, m);
    p.torque[a] += m;
    p.torque[b] -= m;
  }
  WallContactList& wc = w.wall_contacts;
  for (std::size_t k = 0; k < wc.size(); ++k) {
    const std::uint32_t q = wc.particle[k];
    Vec3& m = wc.slots[k * wc.slots_per_pair + slot_];
    const Vec3 n = -w.walls[wc.wall[k]].normal();  // from the particle towards the wall
    const double twist = 0.5 * p.w[q].dot(n) * w.dt;
    dissipated_ += RollingLaw::update(n, twist, p.w[q], p.radius[q], wc.ks[k], wc.fn[k], mu_r_, w.dt, m);
    p.torque[q] += m;
  }
}

void RollingResistance::add_stiffness(const World& w, std::vector<double>&, std::vector<double>& k_rot) const {
  const Particles& p = w.particles;
  const ContactList& c = w.contacts;
  for (std::size_t k = 0; k < c.size(); ++k) {
    const double kr = RollingLaw::stiffness(c.ks[k], RollingLaw::effective_radius(p.radius[c.i[k]], p.radius[c.j[k]]));
    k_rot[c.i[k]] += kr;
    k_rot[c.j[k]] += kr;
  }
  const WallContactList& wc = w.wall_contacts;
  for (std::size_t k = 0; k < wc.size(); ++k)
    k_rot[wc.particle[k]] += RollingLaw::stiffness(wc.ks[k], p.radius[wc.particle[k]]);
}

double RollingResistance::stored_energy(const World& w) const {
  const Particles& p = w.particles;
  double e = 0;
  const ContactList& c = w.contacts;
  for (std::size_t k = 0; k < c.size(); ++k) {
    const double kr = RollingLaw::stiffness(c.ks[k], RollingLaw::effective_radius(p.radius[c.i[k]], p.radius[c.j[k]]));
    e += 0.5 * c.slots[k * c.slots_per_pair + slot_].squaredNorm() / kr;
  }
  const WallContactList& wc = w.wall_contacts;
  for (std::size_t k = 0; k < wc.size(); ++k)
    e += 0.5 * wc.slots[k * wc.slots_per_pair + slot_].squaredNorm() /
         RollingLaw::stiffness(wc.ks[k], p.radius[wc.particle[k]]);
  return e;
}

void RollingResistance::describe(std::ostream& out) const {
  out << "rolling          resistance mu_r " << mu_r_
      << ": a moment spring ks R*^2 on each contact's relative rolling, capped at mu_r R* Fn\n";
}

void RollingResistance::save_state(StateWriter& out) const { out(dissipated_); }
void RollingResistance::load_state(StateReader& in, const World&) { in(dissipated_); }

}  // namespace dem
