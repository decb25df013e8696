// The stable time step. Each particle's translational and rotational stiffness is summed over
// every spring that may act on it before the next neighbour rebuild (all Verlet pairs and wall
// pairs, plus the effects' springs, e.g. bonds); the critical step of the stiffest
// mass-spring system is then, per particle (Gershgorin bound on the stiffness matrix, as in
// YADE's GlobalStiffnessTimeStepper): dt_p = sqrt(2) / sqrt(Kt/m + Kr/I).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "core/effect.h"
#include "core/world.h"

namespace dem {

struct TimeStepEstimate {
  double critical = 0;        // [s] min over particles of dt_p
  std::int64_t limiting_id = -1;  // the particle that sets it
  double limiting_mass = 0, limiting_k_trans = 0, limiting_k_rot = 0;
  std::string explain() const;  // one line: why this step
};

TimeStepEstimate estimate_time_step(const World& world, const std::vector<Effect*>& effects);

// Mass scaling (scene [timestep] mass_scaling): every particle whose own critical step is
// below `floor` gets a larger inertial mass and moment of inertia, by the same factor, until
// its step is `floor`; its momentum is kept (the kinetic energy that takes is booked in
// world.mass_scaling_loss, part of the energy balance). p.mass stays the true mass (gravity, crush
// events, dust); the integration and the kinetic energy use 1/inv_mass. Scaling is never
// undone, so a particle's inertia never jumps down. Returns the estimate after scaling.
TimeStepEstimate hold_time_step(World& world, const std::vector<Effect*>& effects, double floor);
// [kg] sum over particles of inertial minus true mass: what mass scaling added.
double added_inertial_mass(const Particles& p);

}  // namespace dem
