// A run's check of its own state: what no physical uniaxial test can reach (platens crossed,
// a grain outside the box, porosity outside (0, 1), overlaps of a sizeable part of a radius
// (a fragment's whole diameter),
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
// A fragment's limit, in its own radii: it lies wholly inside the other body. Fragments keep
// their parent's ball stiffness (the paper's scheme) and below the comminution limit never break
// again, so nothing caps what a force chain puts on them: on the paper's scene 2, 0.1 mm
// fragments held between grains sat at 0.5-1.7 of their radius for up to 36,000 steps at cm/s,
// the linear model doing what it says. Only a fragment swallowed whole is beyond it.
inline constexpr double kMaxFragmentOverlap = 2.0;

// The overlap particle q may take with another body before the run stops: kMaxRunOverlap of
// its radius for a grain, kMaxFragmentOverlap for a fragment. A pair is judged by its smaller one.
double overlap_limit(const Particles& p, std::size_t q);
// The platen may pass the end strain by a step; by more than this fraction of it, the run had
// fewer than 10 steps: far too large ones (a short test run of 50 has 2 % steps).
inline constexpr double kEndStrainOvershoot = 0.1;

// Throws InstabilityError ("unstable: ...", with the step and the numbers) for the first
// impossible finding. `end_strain`: the loading's, if there is one.
void check_state(const World& w, const BoxGeometry& box, std::optional<double> end_strain);

}  // namespace dem
