// A per-particle index of a list of pairs (the Verlet pairs, the bonds): the forces of a pair
// list are summed per particle through it, in parallel over particles and in a fixed order, so
// the sums do not depend on the thread count.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

namespace dem {

// For particle q, entry[first[q] .. first[q+1]) are its pairs in list order, each stored as
// (k << 1) | (q is j[k]).
inline void index_pairs_by_particle(std::size_t np, const std::vector<std::uint32_t>& i,
                                    const std::vector<std::uint32_t>& j, std::vector<std::uint32_t>& first,
                                    std::vector<std::uint32_t>& entry) {
  const std::size_t n = i.size();
  first.assign(np + 1, 0);
  for (std::size_t k = 0; k < n; ++k) {
    ++first[i[k] + 1];
    ++first[j[k] + 1];
  }
  for (std::size_t q = 0; q < np; ++q) first[q + 1] += first[q];
  entry.assign(2 * n, 0);
  std::vector<std::uint32_t> fill(first.begin(), first.end() - 1);
  for (std::size_t k = 0; k < n; ++k) {
    entry[fill[i[k]]++] = static_cast<std::uint32_t>(k << 1);
    entry[fill[j[k]]++] = static_cast<std::uint32_t>((k << 1) | 1u);
  }
}

}  // namespace dem
