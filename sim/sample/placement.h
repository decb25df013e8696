// Random sequential placement without overlap in an axis-aligned box: the starting cloud of
// both the radius-growth and the pluviation generators.
#pragma once
#include <vector>

#include "core/vec.h"
#include "sample/packing.h"

namespace dem {

// Centres for spheres of radii r, drawn in order from rng, each wholly inside
// [0, lx] x [0, ly] x [0, lz] and overlapping none placed before; a hash grid of cell `cell`
// (>= the largest diameter) finds the neighbours. Throws SceneError naming `who` when a
// sphere finds no room after 100000 attempts (the box is too small for the cloud).
std::vector<Vec3> place_at_random(const std::vector<double>& r, double lx, double ly, double lz,
                                  double cell, Random& rng, const char* who);

}  // namespace dem
