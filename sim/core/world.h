// Everything the time-step loop reads and writes: particles, walls, the contact lists and the
// clock. Effects receive it at the stages they subscribe to.
#pragma once
#include <cstdint>
#include <type_traits>
#include <vector>

#include "contact/contact_list.h"
#include "core/particles.h"
#include "walls/walls.h"

namespace dem {

struct World {
  Particles particles;
  std::vector<Wall> walls;
  ContactList contacts;
  WallContactList wall_contacts;
  std::vector<Vec3> wall_force;  // [N] force the particles exert on each wall, this step
  std::int64_t step = 0;
  double time = 0;               // [s]
  double dt = 0;                 // [s] the step in force
  // Energy bookkeeping [J], accumulated over the run (see measure/measurements.h energy()).
  double damping_work = 0;       // removed by local damping
  double boundary_work = 0;      // done on the particles by moving walls
  double mass_scaling_loss = 0;  // kinetic energy mass scaling took when it slowed particles
};

// All of it, for checkpoints (core/state_io.h): a field added above goes here too.
template <class V, class W>
  requires std::is_same_v<std::remove_const_t<W>, World>
void visit_state(V& v, W& w) {
  visit_state(v, w.particles);
  v(w.walls);
  visit_state(v, w.contacts);
  visit_state(v, w.wall_contacts);
  v(w.wall_force), v(w.step), v(w.time), v(w.dt), v(w.damping_work), v(w.boundary_work),
      v(w.mass_scaling_loss);
}

}  // namespace dem
