// The Verlet list: every pair of particles (and particle-wall pair) closer than the skin, with
// the contact's history (shear force) and this step's results. Rebuilt rarely (neighbour/); a
// contact's history lives in its entry and dies when the pair separates or leaves the list.
#pragma once
#include <cstdint>
#include <type_traits>
#include <vector>

#include "core/vec.h"

namespace dem {

struct ContactList {
  // Pairs i < j, sorted by (i, j) when the list is built: by particle index, or, split across
  // processes, by the particles' global keys (core/domain.h), i the lower. A local update after
  // a crush (VerletBuilder::update_locally) keeps no order: a new pair takes the place of one
  // that left, or goes at the end. Every sum over the pairs runs in the list's order, which
  // depends on neither the thread count nor the run's interruptions (checkpoints keep it).
  std::vector<std::uint32_t> i, j;
  std::vector<double> kn, ks, mu;  // [N/m] series stiffness of the two balls; min friction
  std::vector<Vec3> fs;            // [N] shear force on i (history); zero while not touching
  std::vector<double> slip_work;   // [J] energy lost to sliding, per pair since the last rebuild
  double retired_slip_work = 0;    // [J] the same, of all lists before this one
  // Effects' own per-contact history (Effect::contact_slots): slots_per_pair vectors per pair,
  // pair k's at [k slots_per_pair, (k + 1) slots_per_pair), each a quantity on i (a moment) that
  // the neighbour list carries like fs. Empty when no effect declares any.
  std::uint32_t slots_per_pair = 0;
  std::vector<Vec3> slots;
  // Results of this step.
  std::vector<double> fn;          // [N] normal force, > 0 touching, 0 apart
  std::vector<Vec3> f;             // [N] total force on i (on j: -f)
  std::vector<Vec3> nxfs;          // [N] n x fs: the moment on i is (R_i - h) nxfs, on j (R_j - h) nxfs
  std::vector<double> half_overlap; // [m] h, half the overlap
  // [N] Per owned particle, the largest normal force of its pairs and wall pairs this step:
  // filled by the contact stage only when an effect reads it (Effect::reads_largest_normal_force;
  // crushing's test). Derived each step, not state.
  std::vector<double> largest_fn;
  // Per particle p: its pairs are entry[first[p] .. first[p+1]), each (pair << 1) | (p is j).
  // Summing forces through this, in this fixed order, makes results independent of threads.
  std::vector<std::uint32_t> first, entry;

  std::size_t size() const { return i.size(); }
};

struct WallContactList {
  // Pairs sorted by (particle, wall).
  std::vector<std::uint32_t> particle;
  std::vector<std::uint8_t> wall;
  std::vector<double> kn, ks, mu;
  std::vector<Vec3> fs;            // [N] shear force on the particle (history)
  std::vector<double> slip_work;   // [J] as in ContactList
  double retired_slip_work = 0;    // [J]
  std::uint32_t slots_per_pair = 0;  // as in ContactList, on the particle
  std::vector<Vec3> slots;
  std::vector<double> fn;          // [N] normal force this step
  std::vector<Vec3> f, t;          // [N], [N m] force and moment on the particle this step

  std::size_t size() const { return particle.size(); }
};

// Every field, for checkpoints (core/state_io.h): the history and this step's results alike,
// so a restarted run takes the same branches (e.g. "apart and fn != 0") as an uninterrupted one.
// A field added to the lists above goes here too.
template <class V, class C>
  requires std::is_same_v<std::remove_const_t<C>, ContactList>
void visit_state(V& v, C& c) {
  v(c.i), v(c.j), v(c.kn), v(c.ks), v(c.mu), v(c.fs), v(c.slip_work), v(c.retired_slip_work);
  v(c.slots_per_pair), v(c.slots);
  v(c.fn), v(c.f), v(c.nxfs), v(c.half_overlap), v(c.first), v(c.entry);
}
template <class V, class C>
  requires std::is_same_v<std::remove_const_t<C>, WallContactList>
void visit_state(V& v, C& c) {
  v(c.particle), v(c.wall), v(c.kn), v(c.ks), v(c.mu), v(c.fs), v(c.slip_work);
  v(c.retired_slip_work), v(c.slots_per_pair), v(c.slots), v(c.fn), v(c.f), v(c.t);
}

// Every per-pair array but the slots (slots_per_pair vectors a pair): what moves when a pair
// moves within its list. A per-pair field added above goes here too.
template <class V, class C>
  requires std::is_same_v<std::remove_const_t<C>, ContactList>
void visit_pair_arrays(V& v, C& c) {
  v(c.i), v(c.j), v(c.kn), v(c.ks), v(c.mu), v(c.fs), v(c.slip_work), v(c.fn), v(c.f), v(c.nxfs), v(c.half_overlap);
}
template <class V, class C>
  requires std::is_same_v<std::remove_const_t<C>, WallContactList>
void visit_pair_arrays(V& v, C& c) {
  v(c.particle), v(c.wall), v(c.kn), v(c.ks), v(c.mu), v(c.fs), v(c.slip_work), v(c.fn), v(c.f), v(c.t);
}

// Series stiffness of two springs (PFC: a contact's stiffness from its two bodies').
inline double in_series(double a, double b) { return a * b / (a + b); }

}  // namespace dem
