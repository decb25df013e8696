// The bond list at work: the SIMD sweep of the bond law, judging the bonds it marks suspect,
// summing the intact bonds' actions per grain, and the list's bookkeeping (compaction, particle
// changes, releases, snapshots, checkpoints).
#include "effects/bonds/parallel_bonds.h"

#include <algorithm>
#include <cmath>

#include "contact/contact_kinematics.h"
#include "core/pair_index.h"
#include "core/parallel.h"
#include "core/state_io.h"

namespace dem {

const char* failure_name(BondFailure f) {
  switch (f) {
    case BondFailure::tension: return "tension";
    case BondFailure::shear: return "shear";
    case BondFailure::compression: return "compression";
    case BondFailure::released: return "soften";
    case BondFailure::none: break;
  }
  return "none";
}

ParallelBonds::ParallelBonds(const BondSettings& settings) : settings_(settings) {}

double ParallelBonds::stored_energy(const World& w) const {
  double e = 0;
  const std::size_t owned = w.particles.owned();  // a bond to a ghost is counted where its a is owned
  for (std::size_t k = 0; k < list_.size(); ++k)
    if (list_.a[k] < owned) e += ParallelBond::energy(list_.state(k), section(w.particles, k), stiffness());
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
  // overlap (or the gap) evenly, at li / |d| along d.
  const std::uint32_t a = list_.a[k], b = list_.b[k];
  const ContactKinematics kin =
      sphere_pair<CentreDistance::by_root>(flat(p.x), flat(p.v), flat(p.w), p.radius.data(), a, b);
  const Vec3 c = kin.distance > 0 ? Vec3(p.x[a] + (kin.li / kin.distance) * (p.x[b] - p.x[a])) : p.x[a];
  e.x = c[0];
  e.y = c[1];
  e.z = c[2];
  e.radius = bond_radius(p, k);
  e.value = stress;
  e.force = list_.fn[k];
  e.mode = failure_name(mode);
  return e;
}

namespace {

// Step 1: the bond law over every bond, on plain scalars with selects only, so that the compiler
// runs several bonds at once in SIMD lanes (as the contact sweep). Writes each bond's state, its
// force and the two moments, and marks it suspect unless surely intact. A worksharing loop of
// the caller's parallel region; l.f, l.tb and l.suspect are sized for every bond.
void update_bonds(const Particles& p, BondList& l, const BondStiffness& kb, double radius_ratio, double dt,
                  double sigma, double tau, std::size_t& suspects) {
  const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(l.size());
  const double* __restrict X = flat(p.x);
  const double* __restrict V = flat(p.v);
  const double* __restrict W = flat(p.w);
  const double* __restrict R = p.radius.data();
  const std::uint32_t* __restrict IA = l.a.data();
  const std::uint32_t* __restrict IB = l.b.data();
  double* __restrict FN = l.fn.data();
  double* __restrict FS = flat(l.fs);
  double* __restrict MN = l.mn.data();
  double* __restrict MS = flat(l.ms);
  double* __restrict LEN = l.length.data();
  double* __restrict F = flat(l.f);
  double* __restrict TB = flat(l.tb);
  std::uint64_t* __restrict SUSPECT = l.suspect.data();
#pragma omp for simd schedule(static) reduction(+ : suspects)
  for (std::ptrdiff_t k = 0; k < n; ++k) {
    // The bond sits where the contact point would (contact/contact_kinematics.h).
    const ContactKinematics kin = sphere_pair<CentreDistance::by_root>(X, V, W, R, IA[k], IB[k]);
    const BondSection s = BondSection::of(radius_ratio * std::min(R[IA[k]], R[IB[k]]));
    double fn = FN[k], fsx = FS[3 * k], fsy = FS[3 * k + 1], fsz = FS[3 * k + 2];
    double mn = MN[k], msx = MS[3 * k], msy = MS[3 * k + 1], msz = MS[3 * k + 2];
    ParallelBond::update(kin, s, kb, dt, fn, fsx, fsy, fsz, mn, msx, msy, msz, LEN[k]);
    FN[k] = fn, FS[3 * k] = fsx, FS[3 * k + 1] = fsy, FS[3 * k + 2] = fsz;
    MN[k] = mn, MS[3 * k] = msx, MS[3 * k + 1] = msy, MS[3 * k + 2] = msz;

    // Force on b: fn n + fs; moment on b: mn n + ms plus the lever of the shear force.
    F[3 * k] = fn * kin.nx + fsx;
    F[3 * k + 1] = fn * kin.ny + fsy;
    F[3 * k + 2] = fn * kin.nz + fsz;
    const double cx = kin.ny * fsz - kin.nz * fsy, cy = kin.nz * fsx - kin.nx * fsz,
                 cz = kin.nx * fsy - kin.ny * fsx;  // n x fs
    const double mx = mn * kin.nx + msx, my = mn * kin.ny + msy, mz = mn * kin.nz + msz;
    TB[3 * k] = -kin.lj * cx + mx;
    TB[3 * k + 1] = -kin.lj * cy + my;
    TB[3 * k + 2] = -kin.lj * cz + mz;
    const double fs1 = std::abs(fsx) + std::abs(fsy) + std::abs(fsz);
    const double ms1 = std::abs(msx) + std::abs(msy) + std::abs(msz);
    SUSPECT[k] = !ParallelBond::surely_intact(s, sigma, tau, fn, fs1, mn, ms1);
    suspects += SUSPECT[k];
  }
}

}  // namespace

void ParallelBonds::add_forces(World& w) {
  Particles& p = w.particles;
  // The tensile and compressive stresses share one bound: it is checked against the lower strength.
  const double sigma_bound = std::min(settings_.tensile_strength,
                                      settings_.compressive_strength.value_or(settings_.tensile_strength));
  list_.f.resize(list_.size());
  list_.tb.resize(list_.size());
  list_.suspect.resize(list_.size());
  std::size_t suspects = 0, broken = 0;  // shared: the loops' reductions
  parallel_region(static_cast<std::ptrdiff_t>(list_.size()), [&] {
    update_bonds(p, list_, stiffness(), settings_.radius_ratio, w.dt, sigma_bound, settings_.shear_strength, suspects);
    // Each suspect judged on its own (the same verdict on any thread), after the sweep's barrier;
    // every other bond is intact this step. Nearly every step has none: every bond's failure
    // is then none already (a broken bond leaves the list at the step's end).
    if (suspects == 0) return;
#pragma omp for schedule(static) reduction(+ : broken)
    for (std::size_t k = 0; k < list_.size(); ++k) {
      double stress = 0;
      list_.failure[k] = list_.suspect[k] ? judge(p, k, stress) : BondFailure::none;
      broken += list_.failure[k] != BondFailure::none;
    }
  });
  if (broken) log_breaks(p);
  if (index_stale_ || by_grain_first_.size() != p.size() + 1) index_by_grain(p.size());
  apply_intact(p);
  if (broken) {
    std::vector<bool> keep(list_.size());
    for (std::size_t k = 0; k < list_.size(); ++k) keep[k] = list_.failure[k] == BondFailure::none;
    compact(keep);
  }
}

BondFailure ParallelBonds::judge(const Particles& p, std::size_t k, double& stress) const {
  const BondStresses sg = ParallelBond::stresses(list_.state(k), section(p, k));
  const double inv_sigma_t = 1.0 / settings_.tensile_strength, inv_tau_c = 1.0 / settings_.shear_strength;
  const double inv_sigma_c = settings_.compressive_strength ? 1.0 / *settings_.compressive_strength : 0.0;
  const double ratio[3] = {sg.tensile * inv_sigma_t, sg.shear * inv_tau_c, sg.compressive * inv_sigma_c};
  const double value[3] = {sg.tensile, sg.shear, sg.compressive};
  int worst = 0;
  for (int m = 1; m < 3; ++m)
    if (ratio[m] > ratio[worst]) worst = m;
  stress = value[worst];
  return ratio[worst] >= 1.0 ? static_cast<BondFailure>(worst + 1) : BondFailure::none;
}

void ParallelBonds::log_breaks(const Particles& p) {
  for (std::size_t k = 0; k < list_.size(); ++k) {
    // A bond to a ghost breaks on both processes that hold it; the owner of its a logs it.
    if (list_.failure[k] == BondFailure::none || list_.a[k] >= p.owned()) continue;
    double stress = 0;
    const BondFailure mode = judge(p, k, stress);
    pending_.push_back(break_event(p, k, mode, stress));
  }
}

void ParallelBonds::index_by_grain(std::size_t np) {
  index_pairs_by_particle(np, list_.a, list_.b, by_grain_first_, by_grain_entry_);
  bonded_grain_.clear();
  bonded_first_.clear();
  for (std::size_t q = 0; q < np; ++q)
    if (by_grain_first_[q] < by_grain_first_[q + 1]) {
      bonded_grain_.push_back(static_cast<std::uint32_t>(q));
      bonded_first_.push_back(by_grain_first_[q]);
    }
  bonded_first_.push_back(by_grain_first_[np]);
  index_stale_ = false;
}

void ParallelBonds::apply_intact(Particles& p) {
  const std::ptrdiff_t np = static_cast<std::ptrdiff_t>(p.owned());  // a ghost's are its owner's to sum
  const Vec3* __restrict bf = list_.f.data();
  const Vec3* __restrict tb = list_.tb.data();
  const std::uint32_t* __restrict other = list_.b.data();
  const Vec3* __restrict X = p.x.data();
  const BondFailure* __restrict failed = list_.failure.data();
  const std::uint32_t* __restrict entry = by_grain_entry_.data();
  // A grain without bonds would add zeros: skipped, its forces are the same (a contact sum is
  // never -0, so adding +0 changed no bit).
  const std::uint32_t* __restrict grain = bonded_grain_.data();
  const std::uint32_t* __restrict first = bonded_first_.data();
  const std::ptrdiff_t nb = std::lower_bound(bonded_grain_.begin(), bonded_grain_.end(), np) - bonded_grain_.begin();
  parallel_region(nb, [&] {
    const auto [begin, end] = share_by_pairs(first, nb);
    for (std::ptrdiff_t m = begin; m < end; ++m) {
      const std::uint32_t q = grain[m];
      Vec3 f = Vec3::Zero(), t = Vec3::Zero();
      for (std::uint32_t e = first[m]; e < first[m + 1]; ++e) {
        const std::uint32_t k = entry[e] >> 1;
        if (failed[k] != BondFailure::none) continue;
        // q is b: +f and tb. q is a: -f, and the moments about the two centres differ by
        // (x_b - x_a) x f, a lever that is exactly zero from b's side. Arithmetic, not a branch
        // on the side: the sides come mixed, and the branch mispredicted.
        const double sign = 2.0 * static_cast<double>(entry[e] & 1u) - 1.0;
        f += sign * bf[k];
        t += sign * (tb[k] + (X[other[k]] - X[q]).cross(bf[k]));
      }
      p.f[q] += f;
      p.torque[q] += t;
    }
  });
}

double ParallelBonds::memory_bytes() const {
  double bytes = 0;
  auto count = [&bytes](const auto& vec) {
    bytes += static_cast<double>(vec.capacity() * sizeof(vec[0]));
  };
  visit_state(count, list_);
  count(list_.f);
  count(list_.tb);
  count(list_.suspect);
  count(by_grain_first_);
  count(by_grain_entry_);
  count(bonded_grain_);
  count(bonded_first_);
  return bytes;
}

void ParallelBonds::add_stiffness(const World& w, std::vector<double>& kt, std::vector<double>& kr) const {
  // Bonds add kappa A to the translational sum; to the rotational sum the shear spring through
  // its lever (ks A R^2, as contacts count theirs) plus the stiffer of bending and twist.
  const Particles& p = w.particles;
  const BondStiffness kb = stiffness();
  for (std::size_t k = 0; k < list_.size(); ++k) {
    const BondSection s = section(p, k);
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
  index_stale_ = true;
}

void ParallelBonds::on_particles_changed(World&, const std::vector<std::int64_t>& remap) {
  index_stale_ = true;        // the particle count changed, at least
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
      // and the bending moment change sign (actions on the other grain).
      l.fs[k] = -l.fs[k];
      l.ms[k] = -l.ms[k];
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
      // value 0: no stress broke it; force is the normal force it carried. A bond to a ghost goes
      // on both processes that hold it; the owner of its a logs it.
      if (list_.a[k] < w.particles.owned()) out.push_back(break_event(w.particles, k, BondFailure::released, 0.0));
      keep[k] = false;
      any = true;
    }
  if (any) compact(keep);
}

void ParallelBonds::fill_macro(const World& w, events::MacroRow& m) const {
  const std::size_t owned = w.particles.owned();
  m.bonds = std::count_if(list_.a.begin(), list_.a.end(), [owned](std::uint32_t a) { return a < owned; });
}

void ParallelBonds::export_links(const std::vector<std::uint64_t>& key, LinkRecords& out) const {
  out = LinkRecords{};
  out.words = link_words();
  for (std::size_t k = 0; k < list_.size(); ++k) {
    const BondState s = list_.state(k);
    const double state[9] = {s.fn, s.fs[0], s.fs[1], s.fs[2], s.mn, s.ms[0], s.ms[1], s.ms[2], s.length};
    if (!(key[list_.a[k]] < key[list_.b[k]])) throw std::logic_error("ParallelBonds: a bond's a is not its lower key");
    out.add(key[list_.a[k]], key[list_.b[k]], state);
  }
}

void ParallelBonds::import_links(const LinkRecords& in) {
  BondList l;
  for (std::size_t k = 0; k < in.size(); ++k) {
    const double* s = &in.state[k * in.words];
    l.a.push_back(static_cast<std::uint32_t>(in.a[k]));
    l.b.push_back(static_cast<std::uint32_t>(in.b[k]));
    l.fn.push_back(s[0]);
    l.fs.emplace_back(s[1], s[2], s[3]);
    l.mn.push_back(s[4]);
    l.ms.emplace_back(s[5], s[6], s[7]);
    l.length.push_back(s[8]);
    l.failure.push_back(BondFailure::none);
  }
  list_ = std::move(l);
  index_stale_ = true;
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
  for (std::size_t m : {l.b.size(), l.fn.size(), l.fs.size(), l.mn.size(), l.ms.size(), l.length.size(),
                        l.failure.size()})
    in.require(m == n, "bond arrays of different lengths");
  for (std::size_t k = 0; k < n; ++k) {
    in.require(l.a[k] < l.b[k] && l.b[k] < np, "a bond between particles out of range");
    in.require(k == 0 || l.a[k - 1] < l.a[k] || (l.a[k - 1] == l.a[k] && l.b[k - 1] < l.b[k]),
               "bonds out of order");
    in.require(l.failure[k] == BondFailure::none, "a broken bond still listed");  // add_forces relies on it
  }
  std::uint64_t pending = 0;
  in(pending);
  in.require(pending == 0, "bond breaks pending");
  list_ = std::move(l);
  index_stale_ = true;
  pending_.clear();
}

}  // namespace dem
