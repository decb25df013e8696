// A run's check of its own state: what no physical uniaxial test can reach (platens crossed,
// a grain outside the box, porosity outside (0, 1), a grain overlapping by a sizeable part of
// its radius or an uncapped body with no contact normal left, the platen past the end strain) means
// the integration has gone wrong, whatever the energy balance says. The runner calls it with the energy check and once more at the end.
#pragma once
#include <optional>
#include <vector>

#include "core/effect.h"
#include "core/world.h"
#include "measure/measurements.h"

namespace dem {

// A grain-grain or grain-wall overlap beyond this fraction of the smaller radius is outside
// what linear springs on small overlaps describe (a sample loaded to tens of MPa has a few %).
inline constexpr double kMaxRunOverlap = 0.5;
// A crushed body (a fragment, or a softened grain) is judged only by what no force can undo.
// Neither breaks again, so nothing caps what a force chain puts on it: fragments keep their
// parent's ball stiffness (the paper's scheme), and a 0.1 mm fragment between two grains at
// 300 N overlaps each by 1.5 of its radius; on the paper's scene 2 such fragments sat at 0.5-1.7
// radii for up to 36,000 steps at cm/s (sample s1) and passed 2 radii (s2). A softened grain
// has a softer spring and the same uncapped force: in scene 3 with the crushed grain's bonds
// kept, a softened 1.34 mm grain and an intact one reached half the smaller radius at strain
// 0.074, and with every contact of a softened grain halved, two softened grains at 0.072. The linear
// model doing what it says. So against a wall a crushed body may go until it lies wholly
// outside the box (2 radii), and a pair with a crushed body until their centres are closer
// than this fraction of the smaller radius, where the contact has no normal left to push along.
// The same holds for a grain that the scene's crushing never breaks (Effect::never_breaks: the
// no-crush end zones, the comminution limit): in scene 3 with the bonds kept, intact end-zone
// grains reached half a radius against a platen at strains 0.077 and 0.125 (samples s1, s2).
// A scene without crushing keeps the half radius for all its grains: its grains are elastic
// spheres at small overlaps, and half a radius there is a sample loaded far beyond its scene.
inline constexpr double kMaxCrushedWallOverlap = 2.0;
inline constexpr double kMinCrushedCentreDistance = 0.01;

// Which bodies nothing caps: crushed bodies (fragments, softened grains) and the grains that
// one of `effects` never breaks.
struct UncappedBodies {
  const Particles& p;
  const std::vector<Effect*>& effects;
  bool operator()(std::size_t q) const;
};
// The overlap a pair (a, b) or particle q against a wall may take before the run stops: for
// capped grains kMaxRunOverlap of the (smaller) radius, with an uncapped body the limits above.
double pair_overlap_limit(const UncappedBodies& uncapped, std::size_t a, std::size_t b);
double wall_overlap_limit(const UncappedBodies& uncapped, std::size_t q);
// The platen may pass the end strain by a step; by more than this fraction of it, the run had
// fewer than 10 steps: far too large ones (a short test run of 50 has 2 % steps).
inline constexpr double kEndStrainOvershoot = 0.1;

// Throws InstabilityError ("unstable: ...", with the step and the numbers) for the first
// impossible finding. `end_strain`: the loading's, if there is one; `effects`: the simulation's;
// `grains_volume` [m^3]: the volume of every grain, when w holds only a share of them (one MPI
// rank's), else w's own.
void check_state(const World& w, const BoxGeometry& box, std::optional<double> end_strain,
                 const std::vector<Effect*>& effects, std::optional<double> grains_volume = {});

}  // namespace dem
