#include "integrate/time_step.h"

#include <cmath>
#include <limits>
#include <sstream>

namespace dem {

std::string TimeStepEstimate::explain() const {
  std::ostringstream s;
  s << "critical step " << critical << " s set by particle " << limiting_id << " (mass "
    << limiting_mass << " kg, translational stiffness sum " << limiting_k_trans
    << " N/m, rotational " << limiting_k_rot << " N m/rad)";
  return s.str();
}

TimeStepEstimate estimate_time_step(const World& w, const std::vector<Effect*>& effects) {
  const Particles& p = w.particles;
  const std::size_t np = p.size();
  std::vector<double> kt(np, 0.0), kr(np, 0.0);
  const ContactList& c = w.contacts;
  for (std::size_t k = 0; k < c.size(); ++k) {
    const double kmax = std::max(c.kn[k], c.ks[k]);
    kt[c.i[k]] += kmax;
    kt[c.j[k]] += kmax;
    kr[c.i[k]] += c.ks[k] * p.radius[c.i[k]] * p.radius[c.i[k]];
    kr[c.j[k]] += c.ks[k] * p.radius[c.j[k]] * p.radius[c.j[k]];
  }
  const WallContactList& wc = w.wall_contacts;
  for (std::size_t k = 0; k < wc.size(); ++k) {
    const std::uint32_t q = wc.particle[k];
    kt[q] += std::max(wc.kn[k], wc.ks[k]);
    kr[q] += wc.ks[k] * p.radius[q] * p.radius[q];
  }
  for (const Effect* e : effects) e->add_stiffness(w, kt, kr);

  TimeStepEstimate est;
  est.critical = std::numeric_limits<double>::infinity();
  for (std::size_t q = 0; q < np; ++q) {
    // A particle with nothing near still gets the step of touching a rigid body with its own
    // stiffness, so a free particle has a finite step.
    const double ktq = std::max(kt[q], std::max(p.kn[q], p.ks[q]));
    const double krq = std::max(kr[q], p.ks[q] * p.radius[q] * p.radius[q]);
    const double dt = std::sqrt(2.0) / std::sqrt(ktq * p.inv_mass[q] + krq * p.inv_inertia[q]);
    if (dt < est.critical) {
      est.critical = dt;
      est.limiting_id = p.id[q];
      est.limiting_mass = p.mass[q];
      est.limiting_k_trans = ktq;
      est.limiting_k_rot = krq;
    }
  }
  return est;
}

}  // namespace dem
