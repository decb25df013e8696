#include "integrate/time_step.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "core/parallel.h"

namespace dem {

std::string TimeStepEstimate::explain() const {
  std::ostringstream s;
  s << "critical step " << critical << " s set by particle " << limiting_id << " (mass "
    << limiting_mass << " kg, translational stiffness sum " << limiting_k_trans
    << " N/m, rotational " << limiting_k_rot << " N m/rad)";
  return s.str();
}

namespace {

// Each particle's translational and rotational stiffness: every spring that may act on it
// before the next rebuild. A particle with nothing near still gets the stiffness of touching
// a rigid body with its own springs, so a free particle has a finite step.
void stiffness_sums(const World& w, const std::vector<Effect*>& effects, std::vector<double>& kt,
                    std::vector<double>& kr) {
  const Particles& p = w.particles;
  kt.assign(p.size(), 0.0);
  kr.assign(p.size(), 0.0);
  const ContactList& c = w.contacts;
  if (c.first.size() != p.size() + 1) throw std::logic_error("stiffness_sums: the contact list is not indexed by particle");
  // Each particle sums its pairs through the per-particle index, in list order: the order a
  // serial pass over the list adds them in, so the sums are the same on any thread count.
  const std::ptrdiff_t np = static_cast<std::ptrdiff_t>(p.size());
  parallel_region(static_cast<std::ptrdiff_t>(c.size()), [&] {
    const auto [begin, end] = share_by_pairs(c.first.data(), np);
    for (std::ptrdiff_t q = begin; q < end; ++q) {
      const double rq = p.radius[q];
      double t = 0, r = 0;
      for (std::uint32_t e = c.first[q]; e < c.first[q + 1]; ++e) {
        const std::uint32_t k = c.entry[e] >> 1;
        t += std::max(c.kn[k], c.ks[k]);
        r += c.ks[k] * rq * rq;
      }
      kt[q] = t;
      kr[q] = r;
    }
  });
  const WallContactList& wc = w.wall_contacts;
  for (std::size_t k = 0; k < wc.size(); ++k) {
    const std::uint32_t q = wc.particle[k];
    kt[q] += std::max(wc.kn[k], wc.ks[k]);
    kr[q] += wc.ks[k] * p.radius[q] * p.radius[q];
  }
  for (const Effect* e : effects) e->add_stiffness(w, kt, kr);
  for (std::size_t q = 0; q < p.size(); ++q) {
    kt[q] = std::max(kt[q], std::max(p.kn[q], p.ks[q]));
    kr[q] = std::max(kr[q], p.ks[q] * p.radius[q] * p.radius[q]);
  }
}

double particle_step(const Particles& p, std::size_t q, double kt, double kr) {
  return std::sqrt(2.0) / std::sqrt(kt * p.inv_mass[q] + kr * p.inv_inertia[q]);
}

// The smallest per-particle step and the particle that sets it (the first such), of the
// particles this process owns: a ghost's sums lack its springs on the other side of the cut.
TimeStepEstimate smallest_step(const Particles& p, const std::vector<double>& kt, const std::vector<double>& kr) {
  TimeStepEstimate est;
  est.critical = std::numeric_limits<double>::infinity();
  for (std::size_t q = 0; q < p.owned(); ++q) {
    const double dt = particle_step(p, q, kt[q], kr[q]);
    if (dt < est.critical) {
      est.critical = dt;
      est.limiting_id = p.id[q];
      est.limiting_mass = 1.0 / p.inv_mass[q];
      est.limiting_k_trans = kt[q];
      est.limiting_k_rot = kr[q];
    }
  }
  return est;
}

}  // namespace

TimeStepEstimate estimate_time_step(const World& w, const std::vector<Effect*>& effects) {
  std::vector<double> kt, kr;
  stiffness_sums(w, effects, kt, kr);
  return smallest_step(w.particles, kt, kr);
}

TimeStepEstimate hold_time_step(World& w, const std::vector<Effect*>& effects, double floor) {
  Particles& p = w.particles;
  std::vector<double> kt, kr;
  stiffness_sums(w, effects, kt, kr);
  for (std::size_t q = 0; q < p.owned(); ++q) {
    const double dt = particle_step(p, q, kt[q], kr[q]);
    if (dt >= floor) continue;
    // dt scales as sqrt(inertia): (dt/floor)^2 brings it to the floor (a hair above, so that
    // rounding never leaves it below). Velocities shrink with it: momentum is kept, and
    // kinetic energy can only fall, so scaling never feeds an instability.
    const double lighter = (dt / floor) * (dt / floor) * (1.0 - 1e-12);
    w.mass_scaling_loss += 0.5 * (1.0 - lighter) *
                           (p.v[q].squaredNorm() / p.inv_mass[q] + p.w[q].squaredNorm() / p.inv_inertia[q]);
    p.inv_mass[q] *= lighter;
    p.inv_inertia[q] *= lighter;
    p.v[q] *= lighter;
    p.w[q] *= lighter;
  }
  return smallest_step(p, kt, kr);
}

double added_inertial_mass(const Particles& p) {
  double added = 0;
  for (std::size_t q = 0; q < p.size(); ++q) added += 1.0 / p.inv_mass[q] - p.mass[q];
  return added;
}

}  // namespace dem
