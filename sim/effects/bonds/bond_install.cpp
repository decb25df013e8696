// Installing the bonds on the initial sample (install, add_bond) and what it found: the run
// facts and the lines of `dem-sim check`.
#include <algorithm>
#include <ostream>

#include "effects/bonds/parallel_bonds.h"
#include "core/number_text.h"
#include "core/state_io.h"
#include "log_manifest.h"
#include "neighbour/verlet_builder.h"

namespace dem {

namespace run_key = events::run_key;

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
  BondState s;
  s.length = (p.x[b] - p.x[a]).norm();
  l.fn.insert(at(l.fn), s.fn);
  l.fs.insert(at(l.fs), s.fs);
  l.mn.insert(at(l.mn), s.mn);
  l.ms.insert(at(l.ms), s.ms);
  l.length.insert(at(l.length), s.length);
  l.failure.insert(at(l.failure), BondFailure::none);
  index_stale_ = true;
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
  if (p.size() < 2) return installed_ = rep;
  // "Touching" allows for rounding (a lattice of spheres placed at exactly 2R).
  double r_max = 0, r_sum = 0;
  for (double r : p.radius) r_max = std::max(r_max, r), r_sum += r;
  rep.mean_radius = r_sum / static_cast<double>(p.size());
  const double tol = 1e-9 * r_max;
  const std::vector<double> fractions{0, 0.0025, 0.005, 0.01, 0.02, 0.05, 0.1};
  // The Verlet builder's pair search, with the largest gap of interest as its skin: every pair
  // whose surfaces are closer than that, sorted by (i, j).
  const double reach = std::max(settings_.install_gap, fractions.back() * rep.mean_radius) + 2 * tol;
  VerletBuilder search(settings_.target_bonds ? std::max(reach, r_max) : reach);
  ContactList candidates;
  WallContactList no_walls;
  search.rebuild(p, {}, candidates, no_walls);
  std::vector<double> gaps;  // of the bondable candidate pairs, in candidate order
  std::vector<std::uint32_t> pair_of;
  for (std::size_t k = 0; k < candidates.size(); ++k) {
    const std::uint32_t a = candidates.i[k], b = candidates.j[k];
    if (!bondable[a] || !bondable[b]) continue;
    gaps.push_back((p.x[b] - p.x[a]).norm() - p.radius[a] - p.radius[b]);
    pair_of.push_back(static_cast<std::uint32_t>(k));
  }
  std::vector<double> sorted = gaps;
  std::sort(sorted.begin(), sorted.end());
  for (double f : fractions)
    rep.pairs_within.emplace_back(
        f * rep.mean_radius,
        std::upper_bound(sorted.begin(), sorted.end(), f * rep.mean_radius + tol) - sorted.begin());
  rep.gap = settings_.install_gap;
  if (settings_.target_bonds) {
    const std::size_t target = *settings_.target_bonds;
    if (target > sorted.size())
      throw SceneError("bonds.target_bonds: " + std::to_string(target) + " bonds, but only " +
                       std::to_string(sorted.size()) + " pairs outside the end zones are within " +
                       std::to_string(r_max) + " m of each other");
    rep.gap = std::max(0.0, sorted[target - 1]);
  }
  for (std::size_t k = 0; k < gaps.size(); ++k)
    if (gaps[k] <= rep.gap + tol) add_bond(p, candidates.i[pair_of[k]], candidates.j[pair_of[k]]);
  // Bonds were inserted one by one: give back the vectors' growth slack (up to half of it).
  auto fit = [](auto& vec) { vec.shrink_to_fit(); };
  visit_state(fit, list_);
  rep.bonds = list_.size();
  return installed_ = rep;
}

void ParallelBonds::describe(std::ostream& out) const {
  const BondSettings& b = settings_;
  out << "bonds            radius " << b.radius_ratio << " x min(R1, R2), kn " << b.normal_stiffness
      << " N/m^3, ks " << b.shear_stiffness << " N/m^3, strength tensile " << b.tensile_strength
      << " Pa, shear " << b.shear_strength << " Pa, compressive "
      << (b.compressive_strength ? exact_text(*b.compressive_strength) + " Pa" : std::string("off"))
      << "\n                 installed at gaps <= "
      << (b.target_bonds ? "the gap that gives " + std::to_string(*b.target_bonds) + " bonds"
                         : exact_text(b.install_gap) + " m")
      << ", none within " << b.unbonded_end_zone << " m of a platen\n";
}

void ParallelBonds::start_facts(RunFacts& facts) const {
  const BondInstallReport& rep = installed_;
  facts.emplace_back(run_key::bonds_installed, std::to_string(rep.bonds));
  facts.emplace_back(run_key::bonds_per_grain, exact_text(rep.per_grain()));
  facts.emplace_back(run_key::bonded_zone_grains, std::to_string(rep.bonded_zone_grains));
  facts.emplace_back(run_key::bonds_per_bonded_zone_grain, exact_text(rep.per_bonded_zone_grain()));
  facts.emplace_back(run_key::bonds_install_gap_m, exact_text(rep.gap));
  facts.emplace_back(run_key::bonds_install_gap_per_mean_radius, exact_text(rep.gap / rep.mean_radius));
  std::string within;
  for (const auto& [gap, pairs] : rep.pairs_within)
    within += (within.empty() ? "" : ", ") + short_text(gap / rep.mean_radius) + ": " + std::to_string(pairs);
  facts.emplace_back(run_key::bondable_pairs_within, within);
}

}  // namespace dem
