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

// The curve's cells: the corner `lo` (the smallest coordinates of all particles) and the cell's
// inverse width (one largest diameter), and the code of the cell a point is in. spatial_order()
// sorts by these codes; a run split across processes forms them from every process's particles.
struct MortonCells {
  Vec3 lo;
  double inv_cell;
  static MortonCells of(const Vec3& lo, double r_max) { return {lo, r_max > 0 ? 1.0 / (2 * r_max) : 1.0}; }
  std::uint64_t code(const Vec3& x) const;
};

}  // namespace dem
