// A run's check of its own state: what no physical uniaxial test can reach (platens crossed,
// a grain outside the box, porosity outside (0, 1), overlaps of a sizeable part of a radius,
// the platen past the end strain) means the integration has gone wrong, whatever the energy
// balance says. The runner calls it with the energy check and once more at the end.
#pragma once
#include <optional>

#include "core/world.h"
#include "measure/measurements.h"

namespace dem {

// A grain-grain or grain-wall overlap beyond this fraction of the smaller radius is outside
// what linear springs on small overlaps describe (a sample loaded to tens of MPa has a few %).
inline constexpr double kMaxRunOverlap = 0.5;
// The platen may pass the end strain by a step; by more than this fraction of it, the run had
// fewer than 10 steps: far too large ones (a short test run of 50 has 2 % steps).
inline constexpr double kEndStrainOvershoot = 0.1;

// Throws InstabilityError ("unstable: ...", with the step and the numbers) for the first
// impossible finding. `end_strain`: the loading's, if there is one.
void check_state(const World& w, const BoxGeometry& box, std::optional<double> end_strain);

}  // namespace dem
