// The step: the contact stage (the contact law over the Verlet pairs and the wall pairs, summed
// per particle in a fixed order), the effects' stages, integration and its guard, and the
// particle-set changes and neighbour rebuilds that follow.
#include "core/simulation.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "contact/linear_contact.h"
#include "core/number_text.h"
#include "core/parallel.h"
#include "integrate/integrator.h"
#include "neighbour/spatial_order.h"

namespace dem {

namespace {

// The force phase runs in one parallel region (Simulation::contact_and_wall_forces): the sweeps
// below are its worksharing loops and the gather its threads' shares (orphaned, so serial, on
// one thread). Static splits: the same thread count splits them the same way, and every sum
// runs in a fixed order, so runs repeat bit for bit.

// Thread s's static share [pair_share(n, s, team), pair_share(n, s + 1, team)) of n pairs.
inline std::ptrdiff_t pair_share(std::ptrdiff_t n, int s, int team) { return n * s / team; }

// A contact's new history and its force on i, -fn n + fs, into the list's arrays at k.
inline void store_contact(const ContactKinematics& kin, double fn, const ShearHistory& h, std::ptrdiff_t k,
                          double* __restrict FS, double* __restrict SLIP, double* __restrict FN,
                          double* __restrict F) {
  FS[3 * k] = h.fx;
  FS[3 * k + 1] = h.fy;
  FS[3 * k + 2] = h.fz;
  SLIP[k] = h.slip_work;
  FN[k] = fn;
  F[3 * k] = h.fx - fn * kin.nx;
  F[3 * k + 1] = h.fy - fn * kin.ny;
  F[3 * k + 2] = h.fz - fn * kin.nz;
}

// The contact law over pairs [begin, end): each writes only its own entry, so the pairs split
// freely between threads, and the loop is written on plain scalars without branches so that
// the compiler runs several pairs at once in SIMD lanes (omp simd). Per pair it stores the force
// on i and n x Fs with the half overlap, not the two moments: the moment on each side is
// (R - overlap/2) n x Fs, which the gather forms from the particle's own radius. A pair that is
// apart gets zero force and history.
template <class Law>
void sweep_pairs(const Particles& p, ContactList& c, double dt, std::ptrdiff_t begin, std::ptrdiff_t end) {
  const double* __restrict X = flat(p.x);
  const double* __restrict V = flat(p.v);
  const double* __restrict W = flat(p.w);
  const double* __restrict R = p.radius.data();
  const std::uint32_t* __restrict I = c.i.data();
  const std::uint32_t* __restrict J = c.j.data();
  const double* __restrict KN = c.kn.data();
  const double* __restrict KS = c.ks.data();
  const double* __restrict MU = c.mu.data();
  double* __restrict FS = flat(c.fs);
  double* __restrict SLIP = c.slip_work.data();
  double* __restrict FN = c.fn.data();
  double* __restrict F = flat(c.f);
  double* __restrict M = flat(c.nxfs);
  double* __restrict H = c.half_overlap.data();
#pragma omp simd
  for (std::ptrdiff_t k = begin; k < end; ++k) {
    const ContactKinematics kin = sphere_pair<CentreDistance::by_inverse>(X, V, W, R, I[k], J[k]);
    ShearHistory h{FS[3 * k], FS[3 * k + 1], FS[3 * k + 2], SLIP[k]};
    const double fn = Law::force(kin, {KN[k], KS[k], MU[k]}, dt, h);
    store_contact(kin, fn, h, k, FS, SLIP, FN, F);
    M[3 * k] = kin.ny * h.fz - kin.nz * h.fy;
    M[3 * k + 1] = kin.nz * h.fx - kin.nx * h.fz;
    M[3 * k + 2] = kin.nx * h.fy - kin.ny * h.fx;
    H[k] = kin.touching ? 0.5 * kin.overlap : 0.0;
  }
}

// The law over the picked pairs k = picks[m], m in [0, count): run through the list's places,
// it is scalar (GCC does not vectorize the stores through the picks) and waits on the chain of
// roots and divisions of each pair in turn (perf: about 50 ns a pick late in scene 2). So the
// picks go in chunks through `chunk` (PickedPairs::chunks: a few hundred consecutive entries, in
// cache), the law runs over each chunk in SIMD lanes, and the results go back to their places.
template <class Law>
void sweep_picks(const Particles& p, ContactList& c, double dt, const std::uint32_t* __restrict picks,
                 std::ptrdiff_t count, ContactList& chunk) {
  const std::ptrdiff_t room = static_cast<std::ptrdiff_t>(chunk.size());
  for (std::ptrdiff_t from = 0; from < count; from += room) {
    const std::ptrdiff_t n = std::min(room, count - from);
    for (std::ptrdiff_t m = 0; m < n; ++m) {
      const std::uint32_t k = picks[from + m];
      chunk.i[m] = c.i[k], chunk.j[m] = c.j[k];
      chunk.kn[m] = c.kn[k], chunk.ks[m] = c.ks[k], chunk.mu[m] = c.mu[k];
      chunk.fs[m] = c.fs[k], chunk.slip_work[m] = c.slip_work[k];
    }
    sweep_pairs<Law>(p, chunk, dt, 0, n);
    for (std::ptrdiff_t m = 0; m < n; ++m) {
      const std::uint32_t k = picks[from + m];
      c.fs[k] = chunk.fs[m], c.slip_work[k] = chunk.slip_work[m], c.fn[k] = chunk.fn[m];
      c.f[k] = chunk.f[m], c.nxfs[k] = chunk.nxfs[m], c.half_overlap[k] = chunk.half_overlap[m];
    }
  }
}

// This thread's pairs of the contact stage; no barrier at its end (the wall sweep is
// independent of it). Dense (picked null): its static share of the list, every pair. Sparse,
// for a list whose pairs are mostly apart (loose fragments in a skin wider than themselves):
// from its share of the list (PickedPairs::split), the pairs the law must visit, those touching
// now or left with a normal force or overlap by the last step, are picked first, and the law
// runs over those. The rest the law would leave as they are: apart, no force, no history (with
// fn = 0 the shear force is 0 too: |fs| <= mu fn), no overlap. Each thread runs the law over its
// own picks: their pairs and particles are in its cache from the pass just made (late in scene 2
// a thread took 1.7 times as long over picks from the other's share).
template <class Law>
void sweep_contact_pairs(const Particles& p, ContactList& c, double dt, PickedPairs* picked) {
  const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(c.size());
  const int t = omp_get_thread_num(), team = omp_get_num_threads();
  if (!picked) {
    sweep_pairs<Law>(p, c, dt, pair_share(n, t, team), pair_share(n, t + 1, team));
    return;
  }
  // The planned shares, or equal ones if another team runs (a short list runs on one thread).
  const bool planned = picked->split.size() == static_cast<std::size_t>(team) + 1;
  const std::ptrdiff_t begin = planned ? picked->split[t] : pair_share(n, t, team);
  const std::ptrdiff_t end = planned ? picked->split[t + 1] : pair_share(n, t + 1, team);
  const double* __restrict X = flat(p.x);
  const double* __restrict R = p.radius.data();
  const std::uint32_t* __restrict I = c.i.data();
  const std::uint32_t* __restrict J = c.j.data();
  const double* __restrict FN = c.fn.data();
  const double* __restrict H = c.half_overlap.data();
  std::uint32_t* __restrict mine = picked->visit.data() + begin;
  std::ptrdiff_t found = 0;
  for (std::ptrdiff_t k = begin; k < end; ++k) {  // kept by advancing the count: no branch
    mine[found] = static_cast<std::uint32_t>(k);
    found += spheres_touch(X, R, I[k], J[k]) | (FN[k] != 0) | (H[k] != 0);
  }
  picked->from[t] = begin;
  picked->count[t] = found;
  if (t == 0) picked->team = team;
  sweep_picks<Law>(p, c, dt, mine, found, picked->chunks[t]);
}

// Between steps: the next sparse sweep's shares of the list, from this one's picks, so that
// each thread's pass over its share plus the law over its picks weigh the same. A picked pair
// counts as kPickWeight listed pairs (the law over a pick against the test of a pair; late
// scene 2 ran fastest with 4-16, by 3 % over 0, equal shares of the list).
void balance_picks(PickedPairs& picked, std::ptrdiff_t n) {
  constexpr std::ptrdiff_t kPickWeight = 8;
  const int team = picked.team;
  picked.split.resize(static_cast<std::size_t>(team) + 1);
  // The picks before list place k: those of the shares before k's, and of its own below k.
  const auto picks_before = [&](std::ptrdiff_t k) {
    std::ptrdiff_t before = 0;
    for (int s = 0; s < team; ++s) {
      const std::uint32_t* first = picked.visit.data() + picked.from[s];
      const std::ptrdiff_t share_end = s + 1 < team ? picked.from[s + 1] : n;
      if (k >= share_end) {
        before += picked.count[s];
        continue;
      }
      return before + (std::lower_bound(first, first + picked.count[s], static_cast<std::uint32_t>(k)) - first);
    }
    return before;
  };
  const auto weight = [&](std::ptrdiff_t k) { return k + kPickWeight * picks_before(k); };
  const std::ptrdiff_t whole = weight(n);
  picked.split[0] = 0;
  for (int s = 1; s < team; ++s) {  // the first place whose weight reaches s / team of the whole
    std::ptrdiff_t lo = picked.split[s - 1], hi = n;
    while (lo < hi) {
      const std::ptrdiff_t mid = lo + (hi - lo) / 2;
      if (weight(mid) * team < whole * s) lo = mid + 1;
      else hi = mid;
    }
    picked.split[s] = lo;
  }
  picked.split[team] = n;
}

// The wall pairs are few: every thread scans them all and adds those of its own particles
// [begin, end) (in list order, as a serial sum after the pairs would: the same forces to the
// bit), so the other thread does not wait for one to add them all.
template <bool Largest>
void add_wall_pairs(Particles& p, const WallContactList& wc, double* __restrict largest, std::ptrdiff_t begin,
                    std::ptrdiff_t end) {
  for (std::size_t k = 0; k < wc.size(); ++k) {
    const std::ptrdiff_t q = wc.particle[k];
    if (q < begin || q >= end) continue;
    p.f[q] += wc.f[k];
    p.torque[q] += wc.t[k];
    if constexpr (Largest) largest[q] = std::max(largest[q], wc.fn[k]);
  }
}

// Each particle sums its pairs' forces in the fixed order of the per-particle index (the
// list's order), then its wall pairs'. With Largest, it also keeps the largest normal force
// among its pairs and wall pairs (ContactList::largest_fn): reading it here costs one load a
// pair, where a pass of its own read the whole index again. The owned particles only: a ghost's
// forces are its owner's to sum.
template <bool Largest>
void gather_pairs(Particles& p, ContactList& c, const WallContactList& wc) {
  const std::ptrdiff_t np = static_cast<std::ptrdiff_t>(p.owned());
  const Vec3* __restrict cf = c.f.data();
  const Vec3* __restrict cm = c.nxfs.data();
  const double* __restrict ch = c.half_overlap.data();
  const double* __restrict fn = c.fn.data();
  double* __restrict largest = c.largest_fn.data();
  const std::uint32_t* __restrict first = c.first.data();
  const std::uint32_t* __restrict entry = c.entry.data();
  const auto [begin, end] = share_by_pairs(first, np);
  for (std::ptrdiff_t q = begin; q < end; ++q) {
    Vec3 f = Vec3::Zero(), t = Vec3::Zero();
    double most = 0;
    const double r = p.radius[q];
    for (std::uint32_t e = first[q]; e < first[q + 1]; ++e) {
      const std::uint32_t k = entry[e] >> 1;
      // j receives -f. Arithmetic, not a select: GCC made the select a branch, which the
      // sides' mixed order mispredicts.
      const double sign = 1.0 - 2.0 * static_cast<double>(entry[e] & 1u);
      f += sign * cf[k];
      t += (r - ch[k]) * cm[k];
      if constexpr (Largest) most = std::max(most, fn[k]);
    }
    p.f[q] = f;
    p.torque[q] = t;
    if constexpr (Largest) largest[q] = most;
  }
  add_wall_pairs<Largest>(p, wc, largest, begin, end);
}

// gather_pairs after a sparse sweep: only the pairs it visited can hold a force, so each thread
// reads those (every thread all of them, in list order) and adds the ones of its own particles.
// A particle's terms come in the order gather_pairs takes them, less the zeros: the same sums
// to the bit. `picked` as sweep_contact_pairs left it.
template <bool Largest>
void gather_visited(Particles& p, ContactList& c, const WallContactList& wc, const PickedPairs& picked) {
  const std::ptrdiff_t np = static_cast<std::ptrdiff_t>(p.owned());
  const Vec3* __restrict cf = c.f.data();
  const Vec3* __restrict cm = c.nxfs.data();
  const double* __restrict ch = c.half_overlap.data();
  const double* __restrict fn = c.fn.data();
  const double* __restrict R = p.radius.data();
  const std::uint32_t* __restrict I = c.i.data();
  const std::uint32_t* __restrict J = c.j.data();
  double* __restrict largest = c.largest_fn.data();
  const auto [begin, end] = share_by_pairs(c.first.data(), np);
  for (std::ptrdiff_t q = begin; q < end; ++q) {
    p.f[q] = Vec3::Zero();
    p.torque[q] = Vec3::Zero();
    if constexpr (Largest) largest[q] = 0;
  }
  const auto mine = [begin, end](std::uint32_t q) { return q >= begin && q < end; };
  for (int s = 0; s < picked.team; ++s) {
    const std::uint32_t* theirs = picked.visit.data() + picked.from[s];  // where sweep_contact_pairs put thread s's
    for (std::ptrdiff_t m = 0; m < picked.count[s]; ++m) {
      const std::uint32_t k = theirs[m], a = I[k], b = J[k];
      if (mine(a)) {
        p.f[a] += cf[k];
        p.torque[a] += (R[a] - ch[k]) * cm[k];
        if constexpr (Largest) largest[a] = std::max(largest[a], fn[k]);
      }
      if (mine(b)) {
        p.f[b] -= cf[k];
        p.torque[b] += (R[b] - ch[k]) * cm[k];
        if constexpr (Largest) largest[b] = std::max(largest[b], fn[k]);
      }
    }
  }
  add_wall_pairs<Largest>(p, wc, largest, begin, end);
}

// Sweep over particle-wall pairs, in the same SIMD-friendly form as sweep_pairs. The walls are
// axis-aligned planes: the normal from the particle towards wall w is -side e_axis. WI: each
// pair's wall, 4 bytes wide: the narrowest type a SIMD loop touches sets how many lanes GCC
// runs (a byte: 64, as the bond sweep's failure code once did).
constexpr std::size_t kMaxWalls = 16;
template <class Law>
void sweep_walls(const Particles& p, const std::vector<Wall>& walls, WallContactList& c,
                 const std::uint32_t* __restrict WI, double dt) {
  const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(c.size());
  // Per wall: its normal (3), n . (a point of the plane), its velocity (3), padding; flat and
  // through a pointer, so that the loop's loads of it are gathers like those of the particles'.
  double planes[8 * kMaxWalls] = {};
  for (std::size_t k = 0; k < walls.size(); ++k) {
    double* pl = &planes[8 * k];
    pl[walls[k].axis] = -walls[k].side;
    pl[3] = -walls[k].side * walls[k].position;
    pl[4 + walls[k].axis] = walls[k].velocity;
  }
  const double* __restrict PL = planes;
  const double* __restrict X = flat(p.x);
  const double* __restrict V = flat(p.v);
  const double* __restrict W = flat(p.w);
  const double* __restrict R = p.radius.data();
  const std::uint32_t* __restrict P = c.particle.data();
  const double* __restrict KN = c.kn.data();
  const double* __restrict KS = c.ks.data();
  const double* __restrict MU = c.mu.data();
  double* __restrict FS = flat(c.fs);
  double* __restrict SLIP = c.slip_work.data();
  double* __restrict FN = c.fn.data();
  double* __restrict F = flat(c.f);
  double* __restrict T = flat(c.t);
  // The barrier at its end ends both sweeps: the gather reads the pairs'.
#pragma omp for simd schedule(static)
  for (std::ptrdiff_t k = 0; k < n; ++k) {
    const std::uint32_t pl = 8 * WI[k];
    const ContactKinematics kin = sphere_plane(X, V, W, R, P[k], PL[pl], PL[pl + 1], PL[pl + 2], PL[pl + 3],
                                               PL[pl + 4], PL[pl + 5], PL[pl + 6]);
    ShearHistory h{FS[3 * k], FS[3 * k + 1], FS[3 * k + 2], SLIP[k]};
    const double fn = Law::force(kin, {KN[k], KS[k], MU[k]}, dt, h);
    store_contact(kin, fn, h, k, FS, SLIP, FN, F);
    const double lt = kin.touching ? kin.li : 0.0;
    T[3 * k] = lt * (kin.ny * h.fz - kin.nz * h.fy);
    T[3 * k + 1] = lt * (kin.nz * h.fx - kin.nx * h.fz);
    T[3 * k + 2] = lt * (kin.nx * h.fy - kin.ny * h.fx);
  }
}

}  // namespace

Simulation::Simulation(World world, SolverSettings settings)
    : world_(std::move(world)), settings_(settings), builder_(settings.skin) {
  if (!(settings_.skin > 0)) throw std::invalid_argument("Verlet skin must be > 0");
}

void Simulation::add_effect(std::unique_ptr<Effect> e) {
  if (const std::uint32_t n = e->contact_slots()) {
    e->set_contact_slot(contact_slots_);
    contact_slots_ += n;
  }
  largest_fn_read_ = largest_fn_read_ || e->reads_largest_normal_force();
  effect_ptrs_.push_back(e.get());
  effects_.push_back(std::move(e));
}

void Simulation::set_domain(std::unique_ptr<Domain> d) {
  if (!settings_.spatial_sort) throw std::invalid_argument("a run split across processes needs the spatial sort");
  domain_ = std::move(d);
  for (Effect* e : effect_ptrs_) e->split_across(domain_.get());
}

void Simulation::split_loaded(std::unique_ptr<Domain> d) {
  set_domain(std::move(d));
  domain_->distribute_loaded(world_, builder_.reference_positions(), settings_.skin, effect_ptrs_);
  take_min_radius();
}

void Simulation::initialise() {
  world_.wall_force.assign(world_.walls.size(), Vec3::Zero());
  world_.contacts.slots_per_pair = world_.wall_contacts.slots_per_pair = contact_slots_;
  const std::vector<std::int64_t> sorted = sort_particles({});
  if (domain_) domain_->distribute(world_, settings_.skin, effect_ptrs_);  // the keys are the slots just sorted
  rebuild(domain_ ? std::vector<std::int64_t>{} : sorted);
  // What step 0 measures: the forces of the overlaps as they are, the contact stage run over no
  // time (no shear spring loaded, nothing slid, the lists' fresh histories unchanged).
  contact_and_wall_forces(0.0);
}

void Simulation::rebuild(const std::vector<std::int64_t>& remap) {
  if (domain_) {
    domain_->migrate(world_, effect_ptrs_);  // rewrites the old lists for the new indices
    builder_.rebuild(world_.particles, world_.walls, world_.contacts, world_.wall_contacts, {}, domain_->key_order());
  } else {
    builder_.rebuild(world_.particles, world_.walls, world_.contacts, world_.wall_contacts, remap);
  }
  max_disp2_ = 0;
  choose_contact_sweep();
  take_min_radius();
  update_time_step();
}

void Simulation::set_contact_sweep(ContactSweep s) {
  contact_sweep_ = s;
  choose_contact_sweep();
}

void Simulation::choose_contact_sweep() {
  if (contact_sweep_ != ContactSweep::automatic) {
    sparse_sweep_ = contact_sweep_ == ContactSweep::sparse;
    return;
  }
  // Picking the pairs first pays when most of them are apart (loose fragments in a skin wider
  // than themselves: 6 % of scene 2's pairs touch late in the run, 60 % of scene 1's).
  const ContactList& c = world_.contacts;
  const double* x = flat(world_.particles.x);
  const double* r = world_.particles.radius.data();
  const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(c.size());
  std::ptrdiff_t touching = 0;
  parallel_region(n, [&] {
#pragma omp for schedule(static) reduction(+ : touching)
    for (std::ptrdiff_t k = 0; k < n; ++k) touching += spheres_touch(x, r, c.i[k], c.j[k]);
  });
  sparse_sweep_ = 2 * touching < n;
}

void Simulation::take_min_radius() {
  const std::vector<double>& r = world_.particles.radius;
  min_radius_ = r.empty() ? 0.0 : *std::min_element(r.begin(), r.end());
  if (domain_) {
    double negative = -min_radius_;
    domain_->max_over_processes(&negative, 1);
    min_radius_ = -negative;
  }
}

void Simulation::update_time_step() {
  // Mass scaling holds the first estimate (step_floor_ is 0 until then).
  const bool hold = settings_.mass_scaling && step_floor_ > 0;
  estimate_ = hold ? hold_time_step(world_, effect_ptrs_, step_floor_) : estimate_time_step(world_, effect_ptrs_);
  if (domain_) estimate_ = domain_->smallest(estimate_, world_.particles);
  if (settings_.mass_scaling && step_floor_ == 0) step_floor_ = estimate_.critical;
  world_.dt = settings_.dt_fixed ? *settings_.dt_fixed : settings_.dt_safety * estimate_.critical;
}

void Simulation::particles_changed(const std::vector<std::int64_t>& remap) {
  if (domain_) throw std::logic_error("Simulation::particles_changed: split across processes, apply() renumbers");
  for (Effect* e : effect_ptrs_) e->on_particles_changed(world_, remap);
  rebuild(sort_particles(remap));
}

std::vector<std::int64_t> Simulation::sort_particles(const std::vector<std::int64_t>& remap) {
  if (!settings_.spatial_sort) return remap;
  unsorted_ = 0;
  const std::vector<std::uint32_t> order = spatial_order(world_.particles);
  bool identity = true;
  for (std::size_t k = 0; k < order.size() && identity; ++k) identity = order[k] == k;
  if (identity) return remap;
  const std::vector<std::int64_t> moved = world_.particles.permute(order);
  for (Effect* e : effect_ptrs_) e->on_particles_changed(world_, moved);
  if (remap.empty()) return moved;  // the lists' indices were the current ones
  std::vector<std::int64_t> both(remap.size());
  for (std::size_t q = 0; q < remap.size(); ++q)
    both[q] = remap[q] < 0 ? -1 : moved[static_cast<std::size_t>(remap[q])];
  return both;
}

void Simulation::apply(const StepChanges& ch, std::vector<events::Event>& events) {
  // The releases' events come after the effects'; split across processes each process logs its
  // share, placed after every effect's by the crush that released the grain, and the root
  // gathers them (every process softens every crush's copies, so all of them know: springs).
  std::vector<events::Event> released;
  std::vector<std::uint64_t> place;
  // A release logs where its bond was, from both grains' places after this step's integration:
  // a ghost's too.
  if (domain_ && ch.springs) domain_->update_ghosts(world_);
  const std::uint64_t after_effects = std::uint64_t{effect_ptrs_.size()} << 32;
  for (std::size_t k = 0; k < ch.released.size(); ++k)
    for (Effect* e : effect_ptrs_) {
      e->release_particle(world_, ch.released[k], released);
      place.resize(released.size(), after_effects | (k < ch.released_crush.size() ? ch.released_crush[k] : k));
    }
  if (domain_ && ch.springs) domain_->gather_events(world_.particles, released, place);
  events.insert(events.end(), std::make_move_iterator(released.begin()), std::make_move_iterator(released.end()));
  if (ch.removed.empty() && ch.added.empty() && !ch.changed_somewhere) {
    if (ch.springs) springs_changed();
    return;
  }
  if (domain_) {  // every process renumbers at once, in the single process's new order
    domain_->change_particles(world_, effect_ptrs_, ch.removed, ch.added);
    world_.particles.next_id = std::max(world_.particles.next_id, ch.next_id);
    rebuild({});
    return;
  }
  Particles& p = world_.particles;
  // Where the particles that leave were: a new particle inside one of them is paired locally.
  std::vector<Vec3> removed_x;
  std::vector<double> removed_r;
  if (settings_.local_updates)
    for (std::size_t q : ch.removed) removed_x.push_back(p.x[q]), removed_r.push_back(p.radius[q]);
  std::vector<std::int64_t> remap;
  if (!ch.removed.empty()) {
    std::vector<bool> keep(p.size(), true);
    for (std::size_t q : ch.removed) {
      if (!keep[q]) throw std::logic_error("a particle removed twice in one step");
      keep[q] = false;
    }
    remap = p.compact(keep);
  }
  for (const ParticleSpec& s : ch.added) p.add(s);
  // Lists, contact histories (carried over for the survivors), every effect's per-particle data
  // (the new particles' crushing strengths among them) and the time step.
  if (!(settings_.local_updates && update_locally(ch, remap, removed_x, removed_r))) particles_changed(remap);
}

bool Simulation::update_locally(const StepChanges& ch, const std::vector<std::int64_t>& remap,
                                const std::vector<Vec3>& removed_x, const std::vector<double>& removed_r) {
  // Each new particle's holder: the first particle that left whose sphere holds it (a fragment
  // touches its parent's surface: the tolerance is the rounding of its offset).
  std::vector<std::uint32_t> holder(ch.added.size());
  std::vector<Vec3> holder_x(ch.added.size());
  for (std::size_t k = 0; k < ch.added.size(); ++k) {
    const ParticleSpec& s = ch.added[k];
    std::size_t m = 0;
    while (m < ch.removed.size() && !((s.position - removed_x[m]).norm() + s.radius <= removed_r[m] * (1 + 1e-12))) ++m;
    if (m == ch.removed.size()) return false;
    holder[k] = static_cast<std::uint32_t>(ch.removed[m]);
    holder_x[k] = removed_x[m];
  }
  for (Effect* e : effect_ptrs_) e->on_particles_changed(world_, remap);
  World& w = world_;
  builder_.update_locally(w.particles, w.walls, w.contacts, w.wall_contacts, remap, holder, holder_x);
  if (settings_.spatial_sort) unsorted_ += ch.added.size();
  take_min_radius();
  update_time_step();
  return true;
}

void Simulation::springs_changed() {
  VerletBuilder::refresh_springs(world_.particles, world_.walls, world_.contacts, world_.wall_contacts);
  update_time_step();
}

Simulation::WholeView Simulation::whole() {
  if (!domain_) return WholeView(nullptr, world_);
  const World& w = domain_->gather(world_);
  Lent own = lend_whole();
  return domain_->root() ? WholeView(this, w, std::move(own)) : WholeView(nullptr, w);
}

Simulation::WholeView::~WholeView() {
  if (sim_) sim_->give_back(own_);
}

Simulation::Lent Simulation::lend_whole() const {
  const std::vector<LinkRecords> links = domain_->gather_links(world_, effect_ptrs_);
  const std::vector<std::vector<double>> values = domain_->gather_particle_data(world_, effect_ptrs_);
  Lent own;
  if (!domain_->root()) return own;
  const std::vector<std::uint32_t>& place = domain_->key_order();
  const std::vector<std::uint64_t> by_place(place.begin(), place.end());
  own.links.resize(effect_ptrs_.size());
  own.values.resize(effect_ptrs_.size());
  for (std::size_t e = 0; e < effect_ptrs_.size(); ++e) {
    Effect& fx = *effect_ptrs_[e];
    if (fx.link_words() > 0) {
      fx.export_links(by_place, own.links[e]);
      fx.import_links(links[e]);
    }
    if (const std::uint32_t words = fx.particle_words(); words > 0) {
      ParticleRecords mine;  // the particles held here first, in their order
      fx.export_particle_data(world_.particles, mine);
      own.values[e].assign(mine.value.begin(), mine.value.begin() + static_cast<std::ptrdiff_t>(world_.particles.size() * words));
      fx.import_particle_data(values[e]);
    }
  }
  return own;
}

void Simulation::give_back(const Lent& own) const {
  const std::vector<std::uint32_t>& place = domain_->key_order();
  std::vector<std::uint64_t> at_place(place.size());
  for (std::size_t q = 0; q < place.size(); ++q) at_place[place[q]] = q;
  for (std::size_t e = 0; e < effect_ptrs_.size(); ++e) {
    Effect& fx = *effect_ptrs_[e];
    if (fx.link_words() > 0) {
      LinkRecords l = own.links[e];
      for (std::size_t k = 0; k < l.size(); ++k) l.a[k] = at_place[l.a[k]], l.b[k] = at_place[l.b[k]];
      fx.import_links(l);
    }
    if (fx.particle_words() > 0) fx.import_particle_data(own.values[e]);
  }
}

std::vector<events::Event> Simulation::take_events() {
  std::vector<events::Event> out;
  out.swap(events_);
  return out;
}

void Simulation::contact_and_wall_forces(double dt) {
  World& w = world_;
  // Thrown here: an exception must not leave a parallel region.
  if (w.walls.size() > kMaxWalls) throw std::invalid_argument("more than 16 walls");
  const std::ptrdiff_t items = static_cast<std::ptrdiff_t>(w.contacts.size() + w.wall_contacts.size());
  const bool largest = largest_fn_read_;
  if (largest) {  // the gather writes every owned particle's; a ghost's is 0, its owner's to test
    w.contacts.largest_fn.resize(w.particles.size());
    std::fill(w.contacts.largest_fn.begin() + static_cast<std::ptrdiff_t>(w.particles.owned()),
              w.contacts.largest_fn.end(), 0.0);
  }
  std::fill(w.wall_force.begin(), w.wall_force.end(), Vec3::Zero());
  wall_of_pair_.assign(w.wall_contacts.wall.begin(), w.wall_contacts.wall.end());
  const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(w.contacts.size());
  if (sparse_sweep_) {
    const std::size_t most = static_cast<std::size_t>(omp_get_max_threads());
    picked_.visit.resize(w.contacts.size());
    picked_.from.resize(most);
    picked_.count.resize(most);
    if (picked_.chunks.size() < most) {
      picked_.chunks.resize(most);
      auto room = [](auto& v) { v.resize(kPickChunk); };
      for (ContactList& chunk : picked_.chunks) visit_pair_arrays(room, chunk);
    }
    if (picked_.split.empty() || picked_.split.back() != n) picked_.split.clear();  // another list: equal shares
  }
  PickedPairs* picked = sparse_sweep_ ? &picked_ : nullptr;
  parallel_region(items, [&] {
    sweep_contact_pairs<LinearContact>(w.particles, w.contacts, dt, picked);
    sweep_walls<LinearContact>(w.particles, w.walls, w.wall_contacts, wall_of_pair_.data(), dt);
    // The walls' reactions, in list order, by the first thread past the sweeps' barrier; this
    // process's share, split across processes (core/domain.h).
#pragma omp single nowait
    {
      const WallContactList& c = w.wall_contacts;
      for (std::size_t k = 0; k < c.size(); ++k) w.wall_force[c.wall[k]] -= c.f[k];
    }
    if (picked)
      largest ? gather_visited<true>(w.particles, w.contacts, w.wall_contacts, *picked)
              : gather_visited<false>(w.particles, w.contacts, w.wall_contacts, *picked);
    else
      largest ? gather_pairs<true>(w.particles, w.contacts, w.wall_contacts)
              : gather_pairs<false>(w.particles, w.contacts, w.wall_contacts);
  });
  if (picked) balance_picks(*picked, n);
  if (domain_) domain_->keep_wall_forces(w);
}

void Simulation::step() {
  World& w = world_;
  PhaseClock clock(phase_times_);
  if (domain_) domain_->update_ghosts(w);
  contact_and_wall_forces(w.dt);
  clock.lap(StepPhase::contacts);
  for (Effect* e : effect_ptrs_) e->add_forces(w);
  clock.lap(StepPhase::forces);

  IntegrationResult r =
      settings_.local_damping > 0
          ? integrate<true>(w.particles, builder_.reference_positions(), settings_.local_damping, w.dt)
          : integrate<false>(w.particles, builder_.reference_positions(), 0.0, w.dt);
  w.damping_work += r.damping_work;  // this process's share (not logged: the energy check's)
  if (domain_) {  // the guard and the rebuild decide for all processes alike
    double largest[2] = {r.max_step2, r.max_disp2};
    domain_->max_over_processes(largest, 2);
    r.max_step2 = largest[0], r.max_disp2 = largest[1];
  }
  for (std::size_t k = 0; k < w.walls.size(); ++k) {
    Wall& wall = w.walls[k];
    w.boundary_work -= w.wall_force[k][wall.axis] * wall.velocity * w.dt;
    wall.position += wall.velocity * w.dt;
  }
  w.time += w.dt;
  ++w.step;
  clock.lap(StepPhase::integrate);

  // The neighbour list needs no bound here: a particle that moves half the skin, in one step or
  // many, triggers a rebuild before the next force evaluation (rebuild_due below). What one step
  // must not do is carry a particle through a neighbour between two evaluations: half the
  // smallest radius of it and of the particles it may touch is the bound. A step that large
  // means the integration has blown up (or is about to); slower blow-ups are caught by the
  // runner's energy balance. Past half the smallest radius of all, the particles are judged by
  // their partners at the end of the step (judge_fast_steps).
  if (std::isnan(r.max_step2)) {
    std::ostringstream s;
    s << "unstable: a particle's position or velocity is not finite at step " << w.step;
    throw InstabilityError(s.str());
  }
  const double limit = 0.5 * min_radius_;
  const bool fast_step = !(r.max_step2 <= limit * limit);
  std::vector<FastStep> fast;
  if (fast_step) fast = fast_steps(std::sqrt(r.max_step2));
  max_disp2_ = r.max_disp2;

  StepChanges changes;
  std::vector<events::Event> made;  // this step's; split across processes, each event's place beside it
  std::vector<std::uint64_t> made_by;
  for (std::size_t k = 0; k < effect_ptrs_.size(); ++k) {
    effect_ptrs_[k]->after_step(w, changes, made);
    if (domain_) made_by.resize(made.size(), std::uint64_t{k} << 32);
  }
  clock.lap(StepPhase::checks);
  // To the root, in order, by the keys the bonds broke under (apply() may renumber the grains).
  if (domain_ && !effect_ptrs_.empty()) domain_->gather_events(w.particles, made, made_by);
  apply(changes, made);
  events_.insert(events_.end(), std::make_move_iterator(made.begin()), std::make_move_iterator(made.end()));
  clock.lap(StepPhase::changes);
  if (builder_.rebuild_due(max_disp2_, w.walls))
    rebuild(32 * unsorted_ > w.particles.size() ? sort_particles({}) : std::vector<std::int64_t>{});
  if (fast_step) judge_fast_steps(fast);
  clock.lap(StepPhase::rebuild);
}

std::vector<Simulation::FastStep> Simulation::fast_steps(double largest) const {
  const World& w = world_;
  const double limit = 0.5 * min_radius_;
  // Each particle's partners at the end of the step include every particle it may have passed
  // in it only while the two steps together stay below the skin (judge_fast_steps): beyond that,
  // the smallest radius of all is the bound. So it is split across processes too: a particle
  // may move to another process at the rebuild.
  const bool past_skin = !(largest < 0.5 * settings_.skin);
  if (past_skin || domain_) {
    std::ostringstream s;
    s << "unstable: a particle moved " << largest << " m in one step at step " << w.step
      << ", more than half the smallest radius (" << min_radius_ << " m)"
      << (past_skin ? " and half the Verlet skin (" + short_text(0.5 * settings_.skin) + " m)" : "")
      << ", so it may pass through a neighbour unseen; the time step " << w.dt << " s is too large for this scene";
    throw InstabilityError(s.str());
  }
  std::vector<FastStep> fast;
  const Particles& p = w.particles;
  for (std::size_t q = 0; q < p.owned(); ++q)  // the step just taken: x moved by v dt
    if (const double step = p.v[q].norm() * w.dt; step > limit) fast.push_back({p.id[q], step});
  return fast;
}

void Simulation::judge_fast_steps(const std::vector<FastStep>& fast) {
  // The list now holds every particle a fast one may have passed in its step: rebuilt if the step
  // took some particle half the skin from its reference, else still valid, so that nothing came
  // within reach that it does not list; either way, with both steps below half the skin, a
  // particle passed in the step ends within the skin. A crushed particle is judged no more.
  const World& w = world_;
  const Particles& p = w.particles;
  const ContactList& c = w.contacts;
  const auto owned_end = p.id.begin() + static_cast<std::ptrdiff_t>(p.owned());
  for (const FastStep& f : fast) {
    const auto at = std::find(p.id.begin(), owned_end, f.id);
    if (at == owned_end) continue;
    const std::size_t q = static_cast<std::size_t>(at - p.id.begin());
    double smallest = p.radius[q];
    for (std::uint32_t e = c.first[q]; e < c.first[q + 1]; ++e) {
      const std::uint32_t k = c.entry[e] >> 1;
      smallest = std::min(smallest, p.radius[(c.entry[e] & 1u) ? c.i[k] : c.j[k]]);
    }
    if (f.step <= 0.5 * smallest) continue;
    std::ostringstream s;
    s << "unstable: a particle moved " << f.step << " m in one step at step " << w.step
      << ", more than half the smallest radius of it and the particles it may touch (" << smallest
      << " m), so it may pass through a neighbour unseen; the time step " << w.dt << " s is too large for this scene";
    throw InstabilityError(s.str());
  }
}

}  // namespace dem
