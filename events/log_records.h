// Plain rows of the run log, one struct per table. SI units throughout; strain and stress are
// positive in compression. These are what the writer takes and the reader gives back.
#pragma once
#include <cstdint>
#include <string>

#include "event_kinds.h"

namespace dem::events {

struct Event {
  std::int64_t step = 0;
  double time = 0;      // [s]
  double strain = 0;    // axial, (H0 - H) / H0
  EventKind kind = EventKind::crush;
  std::int64_t particle = -1;  // stable particle id
  std::int64_t other = -1;     // second grain of a bond, parent of a fragment; -1 if none
  double x = 0, y = 0, z = 0;  // [m] where it happened (grain centre, bond centre)
  double radius = 0;           // [m] the particle's radius
  double value = 0;            // the kind's own figure (see EventKind)
  double force = 0;            // [N] crush: F_max; bond_break: the bond's normal force
  double mass = 0;             // [kg] crush/particle_remove/fragment_insert: the particle's mass
  std::string mode;            // bond_break: tension|shear|compression; crush: remove|fragments|soften
  std::int64_t id = 0;         // events.id as read back (the writer lets SQLite number them)
};

struct MacroRow {
  std::int64_t step = 0;
  double time = 0;             // [s]
  double strain = 0;
  double stress_zz = 0;        // [Pa] top platen force / platen area
  double stress_zz_bottom = 0; // [Pa] bottom platen force / platen area
  double stress_xx = 0;        // [Pa] mean of the two x walls
  double stress_yy = 0;        // [Pa] mean of the two y walls
  double porosity = 0;
  std::int64_t particles = 0;
  std::int64_t contacts = 0;   // touching grain-grain contacts
  std::int64_t bonds = 0;      // live parallel bonds
  double coordination = 0;     // 2 * contacts / particles
  double kinetic_energy = 0;   // [J] translational + rotational
  double height = 0;           // [m] platen separation
  double dt = 0;               // [s] time step in force
};

struct SnapshotInfo {
  std::int64_t step = 0;
  double time = 0;
  double strain = 0;
  double height = 0;           // [m]
  std::int64_t particles = 0;
};

struct SnapshotParticle {
  std::int64_t id = 0;
  double x = 0, y = 0, z = 0, radius = 0;  // [m]
  ParticleStatus status = ParticleStatus::intact;
  double fmax = 0;             // [N] largest normal contact force on it (walls included)
};

struct SnapshotContact {      // a touching grain-grain contact at the snapshot
  std::int64_t a = 0, b = 0;  // particle ids, a < b
  double fn = 0;              // [N] normal force, positive in compression
};

struct SnapshotBond {          // a live parallel bond at the snapshot
  std::int64_t a = 0, b = 0;  // particle ids, a < b
};

}  // namespace dem::events
