#include "neighbour/spatial_order.h"

#include <algorithm>
#include <cmath>

namespace dem {

namespace {

// The lowest 21 bits of v, spread to every third bit.
std::uint64_t spread_bits(std::uint64_t v) {
  v &= 0x1fffff;
  v = (v | v << 32) & 0x1f00000000ffffULL;
  v = (v | v << 16) & 0x1f0000ff0000ffULL;
  v = (v | v << 8) & 0x100f00f00f00f00fULL;
  v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
  v = (v | v << 2) & 0x1249249249249249ULL;
  return v;
}

struct Keyed {
  std::uint64_t key;
  std::uint32_t index;
};

// Sorted by key, ties by index: a least-significant-digit radix sort, stable from the index
// order it is given in, one pass per 11 bits of the largest key (two or three for a sample's
// cells). std::sort took 7 ms of every rebuild after a crush in late scene 2 (100,000
// particles), for this same order.
void sort_by_key(std::vector<Keyed>& keyed) {
  constexpr int kBits = 11;
  constexpr std::uint64_t kMask = (std::uint64_t{1} << kBits) - 1;
  std::uint64_t all = 0;
  for (const Keyed& k : keyed) all |= k.key;
  std::vector<Keyed> other(keyed.size());
  std::vector<std::uint32_t> start(kMask + 2);
  for (int shift = 0; shift < 64 && (all >> shift) != 0; shift += kBits) {
    std::fill(start.begin(), start.end(), 0u);
    for (const Keyed& k : keyed) ++start[((k.key >> shift) & kMask) + 1];
    for (std::size_t d = 0; d <= kMask; ++d) start[d + 1] += start[d];
    for (const Keyed& k : keyed) other[start[(k.key >> shift) & kMask]++] = k;
    keyed.swap(other);
  }
}

}  // namespace

std::uint64_t MortonCells::code(const Vec3& x) const {
  std::uint64_t key = 0;
  for (int a = 0; a < 3; ++a) {
    const double c = std::floor((x[a] - lo[a]) * inv_cell);
    key |= spread_bits(c >= 0 ? static_cast<std::uint64_t>(std::min(c, 2097151.0)) : 0) << a;
  }
  return key;
}

std::vector<std::uint32_t> spatial_order(const Particles& p) {
  const std::size_t n = p.size();
  std::vector<std::uint32_t> order(n);
  if (n == 0) return order;
  Vec3 lo = p.x[0];
  double r_max = 0;
  for (std::size_t q = 0; q < n; ++q) {
    lo = lo.cwiseMin(p.x[q]);
    r_max = std::max(r_max, p.radius[q]);
  }
  const MortonCells cells = MortonCells::of(lo, r_max);
  std::vector<Keyed> keyed(n);
  for (std::size_t q = 0; q < n; ++q) keyed[q] = {cells.code(p.x[q]), static_cast<std::uint32_t>(q)};
  sort_by_key(keyed);
  for (std::size_t k = 0; k < n; ++k) order[k] = keyed[k].index;
  return order;
}

}  // namespace dem
