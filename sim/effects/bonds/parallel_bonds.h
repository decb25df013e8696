// Parallel bonds as an effect (cemented sandstone): its own list of bonds, installed once at the
// contacts of the unstressed sample, updated and broken in the "forces" stage. A scene without
// [bonds] never builds it, so the contact loop knows nothing of bonds and pays nothing.
//
// Step (add_forces, after contact and wall forces are in):
//   1. every bond's force and moment are updated from this step's positions and velocities, and
//      a cheap bound clears nearly every bond as surely intact (a parallel SIMD sweep, each bond
//      writing only its own entry);
//   2. the few bonds the bound could not clear are judged (in parallel, each on its own); those
//      whose stress reached a strength are marked broken and logged in bond order (bond_break).
//      A broken bond applies no force this step, to either grain, so a break is symmetric
//      whatever the order (docs/reference/VERIFICATION.md, hazard 5);
//   3. each grain adds its surviving bonds' forces in the fixed order of a per-grain index (in
//      parallel over grains), and the broken bonds are dropped: results and event order do not
//      depend on the thread count.
// A broken bond is gone for good; the contact it sat on, if any, carries on as a plain contact.
//
// Bonds that vanish with a grain: when a grain leaves the simulation (crush in remove or
// fragments mode), on_particles_changed() drops its bonds silently. They are not logged as
// bond_break: the crush and particle_remove events already say what happened, and replay drops
// a removed grain's bonds with it. release_particle() (soften mode) is different: the grain
// stays, its bonds are deleted, and each is logged as bond_break with mode "soften".
#pragma once
#include <algorithm>
#include <cstdint>
#include <limits>
#include <type_traits>
#include <vector>

#include "effects/bonds/bond_settings.h"
#include "effects/bonds/parallel_bond.h"
#include "core/effect.h"

namespace dem {

// How a bond failed. `released`: deleted with a softened grain (release_particle), not broken by
// a stress.
enum class BondFailure : std::uint8_t { none = 0, tension = 1, shear = 2, compression = 3, released = 4 };

// The bonds, sorted by (a, b), a < b particle indices (slots; ids for the log come from the
// particles). compact() keeps the order; a reordering of the particles re-sorts the list. Split
// across processes (core/domain.h), a process holds the bonds of its own grains, a bond to a
// ghost included, with a the end of lower key and the list in the order of the keys: the single
// process's bonds, in its order, less those it does not need.
struct BondList {
  std::vector<std::uint32_t> a, b;
  // History, one array per field of BondState (arrays, not structs: the SIMD sweep loads each
  // field of several bonds at once).
  std::vector<double> fn;        // [N] normal force, > 0 in compression
  std::vector<Vec3> fs;          // [N] shear force on b
  std::vector<double> mn;        // [N m] twisting moment on b
  std::vector<Vec3> ms;          // [N m] bending moment on b
  std::vector<double> length;    // [m] centre distance at the last update
  std::vector<BondFailure> failure;   // none while intact, else the mode that broke it
  // Scratch of add_forces, from the sweep to the per-grain sums (not state: not checkpointed,
  // compacted or sorted; sized by each sweep).
  std::vector<Vec3> f;           // [N] force on b (on a: -f)
  std::vector<Vec3> tb;          // [N m] total moment on b (bond moment + lever of f); a's is
                                 // -tb - (x_b - x_a) x f, formed where it is summed (24 B a bond less)
  // 1 where the sweep's cheap bound could not clear the bond (judge decides). Eight bytes, not
  // one: a byte-wide store in the SIMD sweep had GCC run 64 bonds a pass, their doubles spilled
  // to an 18 KB stack frame (2.9 KB with this; the bond stage a fifth quicker, bench/README.md).
  std::vector<std::uint64_t> suspect;

  std::size_t size() const { return a.size(); }
  BondState state(std::size_t k) const { return {fn[k], fs[k], mn[k], ms[k], length[k]}; }
};

// Every state array of the bond list: checkpoints, compact() and the re-sort after a reordering
// go through this one list.
template <class V, class L>
  requires std::is_same_v<std::remove_const_t<L>, BondList>
void visit_state(V& v, L& l) {
  v(l.a), v(l.b), v(l.fn), v(l.fs), v(l.mn), v(l.ms), v(l.length), v(l.failure);
}

const char* failure_name(BondFailure f);

// What installation found, for `dem-sim check` and the run table.
struct BondInstallReport {
  std::size_t bonds = 0;
  std::size_t grains = 0;              // all grains
  std::size_t bonded_zone_grains = 0;  // grains outside the unbonded end zones
  double gap = 0;                      // [m] the install gap used (install_gap or target_bonds')
  double mean_radius = 0;              // [m] of all grains, the scale of the gaps below
  // Bondable pairs (both grains outside the end zones) within gaps of 0, 0.25, 0.5, 1, 2, 5 and
  // 10 % of the mean radius: how the count depends on the touching tolerance.
  std::vector<std::pair<double, std::size_t>> pairs_within;  // ([m], pairs)
  // Bonds per grain, counted as the paper does (19,742 bonds / 6707 bonded-zone grains = 2.9):
  double per_grain() const { return grains ? double(bonds) / double(grains) : 0; }
  double per_bonded_zone_grain() const {
    return bonded_zone_grains ? double(bonds) / double(bonded_zone_grains) : 0;
  }
};

class ParallelBonds final : public Effect {
 public:
  explicit ParallelBonds(const BondSettings& settings);

  // Bonds every pair whose surfaces are at most install_gap apart (touching, within rounding, for
  // gap 0; with target_bonds, the smallest gap that bonds that many), except pairs with a grain
  // whose centre lies within unbonded_end_zone of the plane z_bottom or z_top (the platens).
  // Bonds start unloaded. Call before Simulation::initialise() so that the first time step
  // already counts the bonds' stiffness. The report is kept for the run facts.
  BondInstallReport install(const Particles& p,
                            double z_bottom = -std::numeric_limits<double>::infinity(),
                            double z_top = std::numeric_limits<double>::infinity());
  // One bond between particles a != b, unloaded at their present distance (tests, tools).
  void add_bond(const Particles& p, std::size_t a, std::size_t b);

  const BondList& bonds() const { return list_; }
  // [B] what the bonds hold in memory: the list and the per-grain index.
  double memory_bytes() const;
  const BondSettings& settings() const { return settings_; }
  // A bond's radius is lambda min(Ra, Rb) of the grains it joins, taken from their radii (which
  // do not change while they are bonded) rather than stored.
  double bond_radius(const Particles& p, std::size_t k) const {
    return settings_.radius_ratio * std::min(p.radius[list_.a[k]], p.radius[list_.b[k]]);
  }
  BondSection section(const Particles& p, std::size_t k) const { return BondSection::of(bond_radius(p, k)); }
  BondStiffness stiffness() const { return {settings_.normal_stiffness, settings_.shear_stiffness}; }
  double stored_energy(const World& w) const override;  // [J] in all live bonds (this process's share)
  // Breaks found since the last call (after_step hands them to the simulation).
  void take_events(std::vector<events::Event>& out);

  std::string name() const override { return "bonds"; }
  void add_forces(World& w) override;
  void after_step(World&, StepChanges&, std::vector<events::Event>& out) override { take_events(out); }
  void add_stiffness(const World& w, std::vector<double>& k_trans,
                     std::vector<double>& k_rot) const override;
  void on_particles_changed(World& w, const std::vector<std::int64_t>& remap) override;
  void release_particle(World& w, std::size_t p, std::vector<events::Event>& out) override;
  void fill_macro(const World&, events::MacroRow& m) const override;
  void describe(std::ostream& out) const override;
  // What installation found: bonds_installed, the gap used, the bondable pairs per gap.
  void start_facts(RunFacts& facts) const override;
  void fill_snapshot(const World& w, std::vector<events::SnapshotBond>& out) const override;
  // Across processes a bond travels as its state: fn, fs, mn, ms, length.
  std::uint32_t link_words() const override { return 9; }
  void export_links(const std::vector<std::uint64_t>& key, LinkRecords& out) const override;
  void import_links(const LinkRecords& in) override;
  // Seen from its other end, the shear force and the bending moment change sign (as in
  // on_particles_changed).
  void reverse_link(double* state) const override {
    for (int m : {1, 2, 3, 5, 6, 7}) state[m] = -state[m];
  }
  void save_state(StateWriter& out) const override;
  void load_state(StateReader& in, const World& w) override;

 private:
  // Keeps the bonds whose keep[k] is true, in order.
  void compact(const std::vector<bool>& keep);
  // Step 2, for a bond step 1 left suspect: the mode that exceeds its strength by the largest
  // ratio (ties: tension first), or none; that mode's stress in `stress`.
  BondFailure judge(const Particles& p, std::size_t k, double& stress) const;
  // The broken bonds' events, in bond order.
  void log_breaks(const Particles& p);
  // Step 3: every grain adds its intact bonds' forces and moments (by_grain_ order).
  void apply_intact(Particles& p);
  // The per-grain index of the bonds, rebuilt when the list or the particle count changed.
  void index_by_grain(std::size_t np);
  events::Event break_event(const Particles& p, std::size_t k, BondFailure mode, double stress) const;

  BondSettings settings_;
  BondList list_;
  // Per grain q its bonds are by_grain_entry_[by_grain_first_[q] .. by_grain_first_[q+1]), each
  // (bond << 1) | (q is b). Derived from the list, so not part of a checkpoint.
  std::vector<std::uint32_t> by_grain_first_, by_grain_entry_;
  // The grains with a bond, in index order, and where each one's entries begin (then the end):
  // step 3 visits only these (late in scene 2, 5390 of 98,550 grains: fragments carry no bonds).
  std::vector<std::uint32_t> bonded_grain_, bonded_first_;
  bool index_stale_ = true;
  std::vector<events::Event> pending_;
  BondInstallReport installed_;  // the last install()
};

}  // namespace dem
