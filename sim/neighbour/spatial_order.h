// Particles in space-filling-curve order, so that grains close in space are close in memory:
// the pair sweep, the gather and the bond update then read neighbours from cache. Without it a
// rained sample (grains in the order they were dropped) or fragments appended at the end of
// the arrays put every neighbour a cache miss away (bench/README.md: the figures).
#pragma once
#include <cstdint>
#include <vector>

#include "core/particles.h"

namespace dem {

// The permutation that sorts the particles along a Morton (Z-order) curve of cells one grain
// diameter wide: order[k] is the particle that goes to index k. Ties (one cell) keep the
// current order, so the result depends on the positions only, not on threads.
std::vector<std::uint32_t> spatial_order(const Particles& p);

}  // namespace dem
