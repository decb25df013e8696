#include "bonds/parallel_bonds.h"

#include <algorithm>
#include <cmath>

#include "neighbour/verlet_builder.h"

namespace dem {

const char* failure_name(BondFailure f) {
  switch (f) {
    case BondFailure::tension: return "tension";
    case BondFailure::shear: return "shear";
    case BondFailure::compression: return "compression";
    case BondFailure::none: break;
  }
  return "none";
}

ParallelBonds::ParallelBonds(const BondSettings& settings) : settings_(settings) {}

void ParallelBonds::add_bond(const Particles& p, std::size_t a, std::size_t b) {
  if (a == b) throw std::invalid_argument("a bond needs two different particles");
  if (a > b) std::swap(a, b);
  BondList& l = list_;
  // Keep (a, b) order: find the insertion point (installation appends in order already).
  std::size_t k = l.size();
  while (k > 0 && (l.a[k - 1] > a || (l.a[k - 1] == a && l.b[k - 1] > b))) --k;
  if (k > 0 && l.a[k - 1] == a && l.b[k - 1] == b) return;  // already bonded
  auto at = [k](auto& v) { return v.begin() + static_cast<std::ptrdiff_t>(k); };
  l.a.insert(at(l.a), static_cast<std::uint32_t>(a));
  l.b.insert(at(l.b), static_cast<std::uint32_t>(b));
  l.radius.insert(at(l.radius), settings_.radius_ratio * std::min(p.radius[a], p.radius[b]));
  BondState s;
  s.length = (p.x[b] - p.x[a]).norm();
  l.state.insert(at(l.state), s);
  l.f.insert(at(l.f), Vec3::Zero());
  l.ta.insert(at(l.ta), Vec3::Zero());
  l.tb.insert(at(l.tb), Vec3::Zero());
  l.failure.insert(at(l.failure), 0);
  l.failure_stress.insert(at(l.failure_stress), 0.0);
}

BondInstallReport ParallelBonds::install(const Particles& p, double z_bottom, double z_top) {
  BondInstallReport rep;
  rep.grains = p.size();
  const double zone = settings_.unbonded_end_zone;
  std::vector<bool> bondable(p.size());
  for (std::size_t q = 0; q < p.size(); ++q) {
    bondable[q] = !(p.x[q][2] - z_bottom < zone || z_top - p.x[q][2] < zone);
    rep.bonded_zone_grains += bondable[q];
  }
  if (p.size() < 2) return rep;
  // "Touching" allows for rounding (a lattice of spheres placed at exactly 2R).
  double r_max = 0;
  for (double r : p.radius) r_max = std::max(r_max, r);
  const double tol = 1e-9 * r_max;
  // The Verlet builder's pair search, with the gap as its skin: every pair whose surfaces are
  // closer than gap + tol, sorted by (i, j).
  VerletBuilder search(settings_.install_gap + 2 * tol);
  ContactList candidates;
  WallContactList no_walls;
  search.rebuild(p, {}, candidates, no_walls);
  for (std::size_t k = 0; k < candidates.size(); ++k) {
    const std::uint32_t a = candidates.i[k], b = candidates.j[k];
    if (!bondable[a] || !bondable[b]) continue;
    const double gap = (p.x[b] - p.x[a]).norm() - p.radius[a] - p.radius[b];
    if (gap <= settings_.install_gap + tol) add_bond(p, a, b);
  }
  rep.bonds = list_.size();
  return rep;
}

double ParallelBonds::stored_energy() const {
  double e = 0;
  for (std::size_t k = 0; k < list_.size(); ++k)
    e += ParallelBond::energy(list_.state[k], section(k), stiffness());
  return e;
}

void ParallelBonds::take_events(std::vector<events::Event>& out) {
  out.insert(out.end(), pending_.begin(), pending_.end());
  pending_.clear();
}

events::Event ParallelBonds::break_event(const Particles& p, std::size_t k, BondFailure mode,
                                         double stress) const {
  events::Event e;
  e.kind = events::EventKind::bond_break;
  e.particle = p.id[list_.a[k]];
  e.other = p.id[list_.b[k]];
  // The bond centre, where the contact point would be: on the line of centres, splitting the
  // overlap (or the gap) evenly.
  const std::uint32_t a = list_.a[k], b = list_.b[k];
  const Vec3 d = p.x[b] - p.x[a];
  const double dist = d.norm();
  const double la = p.radius[a] - 0.5 * (p.radius[a] + p.radius[b] - dist);
  const Vec3 c = dist > 0 ? Vec3(p.x[a] + (la / dist) * d) : p.x[a];
  e.x = c[0];
  e.y = c[1];
  e.z = c[2];
  e.radius = list_.radius[k];
  e.value = stress;
  e.force = list_.state[k].fn;
  e.mode = mode == BondFailure::none ? "soften" : failure_name(mode);
  return e;
}

void ParallelBonds::add_forces(World& w) {
  Particles& p = w.particles;
  BondList& l = list_;
  const double dt = w.dt;
  const BondStiffness kb = stiffness();
  const double inv_sigma_t = 1.0 / settings_.tensile_strength, inv_tau_c = 1.0 / settings_.shear_strength;
  const double inv_sigma_c = settings_.compressive_strength ? 1.0 / *settings_.compressive_strength : 0.0;
  const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(l.size());
  int broken = 0;

  // 1-2: update every bond and judge it; each writes only its own entry.
#pragma omp parallel for schedule(static) reduction(+ : broken) if (n > 512)
  for (std::ptrdiff_t k = 0; k < n; ++k) {
    const std::uint32_t a = l.a[k], b = l.b[k];
    const Vec3 d = p.x[b] - p.x[a];
    const double dist = d.norm();
    BondKinematics kin;
    kin.n = dist > 0 ? Vec3(d / dist) : Vec3::UnitZ();
    kin.length = dist;
    // The bond sits where the contact point would: on the line of centres, splitting the
    // overlap (or the gap) evenly.
    const double half_overlap = 0.5 * (p.radius[a] + p.radius[b] - dist);
    const double la = p.radius[a] - half_overlap, lb = p.radius[b] - half_overlap;
    kin.v_rel = (p.v[b] - lb * p.w[b].cross(kin.n)) - (p.v[a] + la * p.w[a].cross(kin.n));
    kin.w_rel = p.w[b] - p.w[a];
    kin.spin_n = 0.5 * (p.w[a] + p.w[b]).dot(kin.n);
    const BondSection s = BondSection::of(l.radius[k]);
    BondState& st = l.state[k];
    ParallelBond::update(kin, s, kb, dt, st);

    const Vec3 f_b = st.fn * kin.n + st.fs;
    const Vec3 m_b = st.mn * kin.n + st.ms;
    const Vec3 nxfs = kin.n.cross(st.fs);
    l.f[k] = f_b;
    l.ta[k] = -la * nxfs - m_b;
    l.tb[k] = -lb * nxfs + m_b;

    // Nearly all bonds are far from breaking: a bound without square roots settles them.
    double bound_t, bound_s;
    ParallelBond::stress_bounds(st, s, bound_t, bound_s);
    if (bound_t * inv_sigma_t < 1.0 && bound_s * inv_tau_c < 1.0 && bound_t * inv_sigma_c < 1.0) {
      l.failure[k] = 0;
      continue;
    }
    // The mode that exceeds its strength by the largest ratio breaks it (ties: tension first).
    const BondStresses sg = ParallelBond::stresses(st, s);
    const double ratio[3] = {sg.tensile * inv_sigma_t, sg.shear * inv_tau_c, sg.compressive * inv_sigma_c};
    const double value[3] = {sg.tensile, sg.shear, sg.compressive};
    int worst = 0;
    for (int m = 1; m < 3; ++m)
      if (ratio[m] > ratio[worst]) worst = m;
    const BondFailure mode = ratio[worst] >= 1.0 ? static_cast<BondFailure>(worst + 1) : BondFailure::none;
    l.failure[k] = static_cast<std::uint8_t>(mode);
    l.failure_stress[k] = value[worst];
    broken += mode != BondFailure::none;
  }

  // 3: apply the survivors in bond order; log and drop the broken ones.
  for (std::ptrdiff_t k = 0; k < n; ++k) {
    if (l.failure[k]) {
      pending_.push_back(break_event(p, static_cast<std::size_t>(k),
                                     static_cast<BondFailure>(l.failure[k]), l.failure_stress[k]));
      continue;
    }
    const std::uint32_t a = l.a[k], b = l.b[k];
    p.f[a] -= l.f[k];
    p.f[b] += l.f[k];
    p.torque[a] += l.ta[k];
    p.torque[b] += l.tb[k];
  }
  if (broken) {
    std::vector<bool> keep(l.size());
    for (std::size_t k = 0; k < l.size(); ++k) keep[k] = l.failure[k] == 0;
    compact(keep);
  }
}

void ParallelBonds::add_stiffness(const World& w, std::vector<double>& kt, std::vector<double>& kr) const {
  // Bonds add kappa A to the translational sum; to the rotational sum the shear spring through
  // its lever (ks A R^2, as contacts count theirs) plus the stiffer of bending and twist.
  const Particles& p = w.particles;
  const BondStiffness kb = stiffness();
  for (std::size_t k = 0; k < list_.size(); ++k) {
    const BondSection s = section(k);
    const std::uint32_t a = list_.a[k], b = list_.b[k];
    const double kA = std::max(kb.kn, kb.ks) * s.A;
    const double k_rot = std::max(kb.kn * s.I, kb.ks * s.J);
    kt[a] += kA;
    kt[b] += kA;
    kr[a] += kb.ks * s.A * p.radius[a] * p.radius[a] + k_rot;
    kr[b] += kb.ks * s.A * p.radius[b] * p.radius[b] + k_rot;
  }
}

void ParallelBonds::compact(const std::vector<bool>& keep) {
  BondList& l = list_;
  std::size_t out = 0;
  for (std::size_t k = 0; k < l.size(); ++k) {
    if (!keep[k]) continue;
    l.a[out] = l.a[k];
    l.b[out] = l.b[k];
    l.radius[out] = l.radius[k];
    l.state[out] = l.state[k];
    l.f[out] = l.f[k];
    l.ta[out] = l.ta[k];
    l.tb[out] = l.tb[k];
    l.failure[out] = l.failure[k];
    l.failure_stress[out] = l.failure_stress[k];
    ++out;
  }
  l.a.resize(out);
  l.b.resize(out);
  l.radius.resize(out);
  l.state.resize(out);
  l.f.resize(out);
  l.ta.resize(out);
  l.tb.resize(out);
  l.failure.resize(out);
  l.failure_stress.resize(out);
}

void ParallelBonds::on_particles_changed(World&, const std::vector<std::int64_t>& remap) {
  if (remap.empty()) return;  // particles only appended: indices unchanged
  // A removed grain's bonds vanish with it, unlogged (see the header).
  std::vector<bool> keep(list_.size());
  for (std::size_t k = 0; k < list_.size(); ++k) {
    const std::int64_t a = remap[list_.a[k]], b = remap[list_.b[k]];
    keep[k] = a >= 0 && b >= 0;
    if (keep[k]) {
      list_.a[k] = static_cast<std::uint32_t>(a);
      list_.b[k] = static_cast<std::uint32_t>(b);
    }
  }
  compact(keep);
}

void ParallelBonds::release_particle(World& w, std::size_t p, std::vector<events::Event>& out) {
  std::vector<bool> keep(list_.size(), true);
  bool any = false;
  for (std::size_t k = 0; k < list_.size(); ++k)
    if (list_.a[k] == p || list_.b[k] == p) {
      // value 0: no stress broke it; force is the normal force it carried.
      out.push_back(break_event(w.particles, k, BondFailure::none, 0.0));
      keep[k] = false;
      any = true;
    }
  if (any) compact(keep);
}

void ParallelBonds::fill_macro(const World&, events::MacroRow& m) const {
  m.bonds = static_cast<std::int64_t>(list_.size());
}

void ParallelBonds::fill_snapshot(const World& w, std::vector<events::SnapshotBond>& out) const {
  const Particles& p = w.particles;
  for (std::size_t k = 0; k < list_.size(); ++k) {
    const std::int64_t a = p.id[list_.a[k]], b = p.id[list_.b[k]];
    out.push_back({std::min(a, b), std::max(a, b)});
  }
}

}  // namespace dem
