// What the log's macro table and snapshots record, measured from the world.
#pragma once
#include <vector>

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
double kinetic_energy(const Particles& p);  // [J] translational + rotational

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
EnergyBudget energy_budget(const World& w);
// Largest normal contact force on each particle, walls included [N].
std::vector<double> max_normal_force(const World& w);
// The same into `fmax` (resized), for callers that measure it every step without allocating.
void max_normal_force(const World& w, std::vector<double>& fmax);

events::MacroRow measure_macro(const World& w, const BoxGeometry& box,
                               const std::vector<Effect*>& effects);
void measure_snapshot(const World& w, const BoxGeometry& box, const std::vector<Effect*>& effects,
                      bool with_contacts, events::SnapshotInfo& info,
                      std::vector<events::SnapshotParticle>& particles,
                      std::vector<events::SnapshotContact>& contacts,
                      std::vector<events::SnapshotBond>& bonds);

}  // namespace dem
