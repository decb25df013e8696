// A grain's solid: the volume and mass of a sphere, which the particle store, the sample
// generators and the crushing law all need, written once.
#pragma once
#include <numbers>

namespace dem {

// [kg] of a sphere of radius r [m] and density [kg/m^3]. The density comes first: the rounding
// every log so far was computed with (a grain's mass one ulp off changes a run's events).
inline double sphere_mass(double r, double density) { return density * 4.0 / 3.0 * std::numbers::pi * r * r * r; }

// [m^3] of a sphere of radius r [m]: the same bits as 4/3 pi r^3 written out.
inline double sphere_volume(double r) { return sphere_mass(r, 1.0); }

}  // namespace dem
