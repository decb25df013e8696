// [viscous_damping]: its parse, the dashpot sweep over the contact lists and its share of the
// time step.
#include "effects/viscous/viscous_damping.h"

#include <ostream>

#include "effects/viscous/normal_dashpot.h"
#include "scene/toml_reader.h"

namespace dem {

std::shared_ptr<const EffectSettings> parse_viscous_damping(TomlReader& t) {
  auto s = std::make_shared<ViscousDampingSettings>();
  const double e = t.required_number("restitution");
  if (!(e > 0 && e <= 1)) t.fail("restitution", "must be in (0, 1] (1: no damping)");
  s->restitution = e;
  t.reject_unknown();
  return s;
}

std::unique_ptr<Effect> ViscousDampingSettings::build(const World&, std::uint64_t, EffectStart) const {
  return std::make_unique<ViscousDamping>(restitution);
}

ViscousDamping::ViscousDamping(double restitution)
    : restitution_(restitution), beta_(NormalDashpot::damping_ratio(restitution)) {}

void ViscousDamping::add_forces(World& w) {
  Particles& p = w.particles;
  const ContactList& c = w.contacts;
  for (std::size_t k = 0; k < c.size(); ++k) {
    if (!(c.fn[k] > 0)) continue;
    const std::uint32_t a = c.i[k], b = c.j[k];
    const Vec3 d = p.x[b] - p.x[a];
    const double dist = d.norm();
    if (!(dist > 0)) continue;
    const Vec3 n = d / dist;
    // The inertial masses (mass scaling included): the rebound follows the dynamics integrated.
    const double ma = 1 / p.inv_mass[a], mb = 1 / p.inv_mass[b];
    const double cn = NormalDashpot::coefficient(beta_, ma * mb / (ma + mb), c.kn[k]);
    const Vec3 f = -cn * (p.v[a] - p.v[b]).dot(n) * n;  // on a: against the approach
    p.f[a] += f;
    p.f[b] -= f;
  }
  const WallContactList& wc = w.wall_contacts;
  for (std::size_t k = 0; k < wc.size(); ++k) {
    if (!(wc.fn[k] > 0)) continue;
    const std::uint32_t q = wc.particle[k];
    const Wall& wall = w.walls[wc.wall[k]];
    const Vec3 n = -wall.normal();  // from the particle towards the wall
    Vec3 v_wall = Vec3::Zero();
    v_wall[wall.axis] = wall.velocity;
    const double cn = NormalDashpot::coefficient(beta_, 1 / p.inv_mass[q], wc.kn[k]);
    const Vec3 f = -cn * (p.v[q] - v_wall).dot(n) * n;
    p.f[q] += f;
    w.wall_force[wc.wall[k]] -= f;
  }
}

void ViscousDamping::add_stiffness(const World& w, std::vector<double>& k_trans, std::vector<double>&) const {
  const double s = NormalDashpot::step_factor(beta_), extra = 1 / (s * s) - 1;
  const ContactList& c = w.contacts;
  for (std::size_t k = 0; k < c.size(); ++k) {
    k_trans[c.i[k]] += extra * c.kn[k];
    k_trans[c.j[k]] += extra * c.kn[k];
  }
  const WallContactList& wc = w.wall_contacts;
  for (std::size_t k = 0; k < wc.size(); ++k) k_trans[wc.particle[k]] += extra * wc.kn[k];
}

void ViscousDamping::describe(std::ostream& out) const {
  out << "viscous damping  restitution " << restitution_ << ": a normal dashpot 2 beta sqrt(m* kn) at each contact, beta "
      << beta_ << "\n";
}

}  // namespace dem
