#include "bonds/parallel_bonds.h"

#include <algorithm>
#include <cmath>

#include "core/state_io.h"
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
  // Bonds were inserted one by one: give back the vectors' growth slack (up to half of it).
  auto fit = [](auto& vec) { vec.shrink_to_fit(); };
  visit_state(fit, list_);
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
  // The pair by id, lower first: the log does not depend on where the two sit in memory.
  e.particle = std::min(p.id[list_.a[k]], p.id[list_.b[k]]);
  e.other = std::max(p.id[list_.a[k]], p.id[list_.b[k]]);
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
  // The tensile and compressive stresses share one bound: it is checked against the lower strength.
  const double sigma_bound = std::min(settings_.tensile_strength,
                                      settings_.compressive_strength.value_or(settings_.tensile_strength));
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

    if (ParallelBond::surely_intact(st, s, sigma_bound, settings_.shear_strength)) {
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
  auto keep_marked = [&](auto& vec) {
    std::size_t out = 0;
    for (std::size_t k = 0; k < vec.size(); ++k)
      if (keep[k]) vec[out++] = vec[k];
    vec.resize(out);
  };
  visit_state(keep_marked, list_);
}

void ParallelBonds::on_particles_changed(World&, const std::vector<std::int64_t>& remap) {
  if (remap.empty()) return;  // particles only appended: indices unchanged
  BondList& l = list_;
  // A removed grain's bonds vanish with it, unlogged (see the header).
  std::vector<bool> keep(l.size());
  bool any_gone = false;
  for (std::size_t k = 0; k < l.size(); ++k) {
    const std::int64_t a = remap[l.a[k]], b = remap[l.b[k]];
    keep[k] = a >= 0 && b >= 0;
    any_gone |= !keep[k];
    if (!keep[k]) continue;
    l.a[k] = static_cast<std::uint32_t>(std::min(a, b));
    l.b[k] = static_cast<std::uint32_t>(std::max(a, b));
    if (a > b) {
      // A reordering swapped the pair: the state is b's side of the bond, n runs from a to b.
      // Fn and the twisting moment about n look the same from the other side; the shear force
      // and the bending moment change sign (actions on the other grain), and so do the results.
      BondState& st = l.state[k];
      st.fs = -st.fs;
      st.ms = -st.ms;
      l.f[k] = -l.f[k];
      std::swap(l.ta[k], l.tb[k]);
    }
  }
  if (any_gone) compact(keep);
  // Removals keep the (a, b) order; a reordering of the particles does not.
  std::vector<std::size_t> order(l.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  const auto before = [&l](std::size_t x, std::size_t y) {
    return l.a[x] != l.a[y] ? l.a[x] < l.a[y] : l.b[x] < l.b[y];
  };
  if (std::is_sorted(order.begin(), order.end(), before)) return;
  std::sort(order.begin(), order.end(), before);
  auto sort_by_pair = [&](auto& vec) {
    auto sorted = vec;
    for (std::size_t k = 0; k < order.size(); ++k) sorted[k] = vec[order[k]];
    vec.swap(sorted);
  };
  visit_state(sort_by_pair, l);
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

void ParallelBonds::save_state(StateWriter& out) const {
  visit_state(out, list_);
  out(static_cast<std::uint64_t>(pending_.size()));
  if (!pending_.empty()) throw std::logic_error("ParallelBonds::save_state: bond breaks not yet taken");
}

void ParallelBonds::load_state(StateReader& in, const World& w) {
  BondList l;
  visit_state(in, l);
  const std::size_t n = l.size(), np = w.particles.size();
  for (std::size_t m : {l.b.size(), l.radius.size(), l.state.size(), l.f.size(), l.ta.size(), l.tb.size(),
                        l.failure.size(), l.failure_stress.size()})
    in.require(m == n, "bond arrays of different lengths");
  for (std::size_t k = 0; k < n; ++k) {
    in.require(l.a[k] < l.b[k] && l.b[k] < np, "a bond between particles out of range");
    in.require(k == 0 || l.a[k - 1] < l.a[k] || (l.a[k - 1] == l.a[k] && l.b[k - 1] < l.b[k]),
               "bonds out of order");
    in.require(l.radius[k] > 0, "a bond radius that is not positive");
  }
  std::uint64_t pending = 0;
  in(pending);
  in.require(pending == 0, "bond breaks pending");
  list_ = std::move(l);
  pending_.clear();
}

}  // namespace dem
