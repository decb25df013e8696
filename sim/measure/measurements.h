// What the log's macro table and snapshots record, measured from the world.
#pragma once
#include <vector>

#include "core/domain.h"
#include "core/effect.h"
#include "core/world.h"
#include "log_records.h"

namespace dem {

// The box a uniaxial test measures stresses on: walls in BoxWalls order.
struct BoxGeometry {
  double lx = 0, ly = 0;  // [m] base
  double h0 = 0;          // [m] initial platen separation
};

double platen_height(const World& w);  // [m] top - bottom wall position
double axial_strain(const World& w, const BoxGeometry& box);
// [J] particle q's translational + rotational energy (at its inertial mass, mass scaling's)
inline double kinetic_energy_of(const Particles& p, std::size_t q) {
  return 0.5 * (p.v[q].squaredNorm() / p.inv_mass[q] + p.w[q].squaredNorm() / p.inv_inertia[q]);
}
double kinetic_energy(const Particles& p);  // [J] of the owned particles, summed in index order

// The energy budget [J]: kinetic + strain + friction + damping - boundary stays constant in a
// run without body forces or removed particles (energy_balance() is that sum).
struct EnergyBudget {
  double kinetic = 0;
  double strain = 0;         // stored in contact springs: fn^2/2kn + |fs|^2/2ks
  double friction = 0;       // dissipated by sliding since the start
  double damping = 0;        // dissipated by local damping since the start
  double boundary = 0;       // work done on the particles by moving walls
  double mass_scaling = 0;   // kinetic energy taken by mass scaling (momentum kept, speed cut)
  double balance() const { return kinetic + strain + friction + damping + mass_scaling - boundary; }
};
// Of the particles this process owns and the pairs whose i it owns (all of them in one process;
// split across MPI ranks, the ranks' budgets add up to the whole one, the walls' work apart).
EnergyBudget energy_budget(const World& w);
// Largest normal contact force on each particle, walls included [N] (snapshots, tests; a step's
// contact stage keeps the same for crushing in ContactList::largest_fn).
std::vector<double> max_normal_force(const World& w);

// The sums over particles and pairs a macro row holds, each formed in the particles' order.
struct MacroSums {
  std::int64_t particles = 0;
  std::int64_t contacts = 0;  // touching grain pairs
  double volume = 0;          // [m^3] the grains'
  double kinetic = 0;         // [J]
  std::vector<Vec3> wall_force;  // [N] on each wall, summed over the wall pairs in list order
  std::int64_t bonds = 0;     // the effects' counts (Effect::fill_macro): live bonds
};
// Split across MPI ranks (a domain), every rank calls it and the root gets the whole world's
// sums, formed in the particles' global order, as the single process forms them (the effects'
// counts: each process's share, added up).
MacroSums macro_sums(const World& w, const std::vector<Effect*>& effects, Domain* domain = nullptr);
// `sums`: w's own, or, split across MPI ranks, the whole world's (macro_sums with the domain);
// the rest comes from w.
events::MacroRow measure_macro(const World& w, const BoxGeometry& box, const MacroSums& sums);
inline events::MacroRow measure_macro(const World& w, const BoxGeometry& box, const std::vector<Effect*>& effects) {
  return measure_macro(w, box, macro_sums(w, effects));
}
void measure_snapshot(const World& w, const BoxGeometry& box, const std::vector<Effect*>& effects,
                      bool with_contacts, events::SnapshotInfo& info,
                      std::vector<events::SnapshotParticle>& particles,
                      std::vector<events::SnapshotContact>& contacts,
                      std::vector<events::SnapshotBond>& bonds);

}  // namespace dem
