// Particle state as contiguous arrays (structure of arrays): hot kinematic data first, then
// per-particle properties, then cold bookkeeping. A particle's index is its slot and may change
// when the set changes; its id is stable for the whole run, never reused, and is what the log uses.
#pragma once
#include <cstdint>
#include <type_traits>
#include <vector>

#include "core/vec.h"
#include "event_kinds.h"

namespace dem {

using ParticleStatus = events::ParticleStatus;

// Properties of one new particle.
struct ParticleSpec {
  Vec3 position = Vec3::Zero();   // [m]
  Vec3 velocity = Vec3::Zero();   // [m/s]
  Vec3 spin = Vec3::Zero();       // [rad/s]
  double radius = 0;              // [m]
  double density = 0;             // [kg/m^3]
  double kn = 0, ks = 0;          // [N/m] the ball's own normal and shear stiffness (PFC)
  double friction = 0;            // Coulomb coefficient
  std::uint16_t material = 0;
  ParticleStatus status = ParticleStatus::intact;
  // Its id: -1 for the next one (Particles::next_id). A run split across processes hands out a
  // fragment's id where every process agrees on it, and the one that owns it adds it.
  std::int64_t id = -1;
};

struct Particles {
  // Hot: read and written every step.
  std::vector<Vec3> x;       // [m] centre
  std::vector<Vec3> v;       // [m/s] velocity at the last half step
  std::vector<Vec3> w;       // [rad/s] angular velocity at the last half step
  std::vector<Vec3> f;       // [N] total force of this step
  std::vector<Vec3> torque;  // [N m] total moment of this step
  // Per-particle properties.
  std::vector<double> radius;       // [m]
  std::vector<double> mass;         // [kg]
  std::vector<double> inv_mass;     // [1/kg]
  std::vector<double> inv_inertia;  // [1/(kg m^2)], solid sphere I = 2/5 m R^2
  std::vector<double> kn, ks;       // [N/m]
  std::vector<double> friction;
  // Cold.
  std::vector<std::int64_t> id;
  std::vector<std::uint16_t> material;
  std::vector<ParticleStatus> status;
  std::int64_t next_id = 0;  // ids are handed out in increasing order and never reused
  // A run split across processes (core/domain.h): the last `ghosts` particles are read-only
  // copies of neighbouring processes' particles, for the contacts across the cut; the rest are
  // this process's own, the only ones it integrates. 0 in a single process.
  std::size_t ghosts = 0;

  std::size_t size() const { return x.size(); }
  std::size_t owned() const { return x.size() - ghosts; }

  // Room for n particles without reallocation (a sample's grains are added one by one).
  void reserve(std::size_t n);
  // Appends a particle and returns its index.
  std::size_t add(const ParticleSpec& s);
  // Sets radius and density-derived mass/inertia of particle p.
  void set_radius(std::size_t p, double radius, double density);
  // Removes the particles whose keep[p] is false, preserving order. Returns old index -> new
  // index (or -1 for removed ones).
  std::vector<std::int64_t> compact(const std::vector<bool>& keep);
  // Reorders the particles: new index k holds old particle order[k] (a permutation). Returns
  // old index -> new index.
  std::vector<std::int64_t> permute(const std::vector<std::uint32_t>& order);
  double volume() const;  // [m^3] sum of the owned particles' sphere volumes, in index order
};

// Every per-particle array: a field added above goes here too (checkpoints, compact, permute).
// P is Particles or const Particles.
template <class P, class F>
  requires std::is_same_v<std::remove_const_t<P>, Particles>
void visit_arrays(P& p, F&& f) {
  f(p.x), f(p.v), f(p.w), f(p.f), f(p.torque);
  f(p.radius), f(p.mass), f(p.inv_mass), f(p.inv_inertia), f(p.kn), f(p.ks), f(p.friction);
  f(p.id), f(p.material), f(p.status);
}

// Every array and counter, for checkpoints (core/state_io.h); the same list writes and reads.
template <class V, class P>
  requires std::is_same_v<std::remove_const_t<P>, Particles>
void visit_state(V& v, P& p) {
  visit_arrays(p, v);
  v(p.next_id);
}

}  // namespace dem
