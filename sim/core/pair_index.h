// A per-particle index of a list of pairs (the Verlet pairs, the bonds): the forces of a pair
// list are summed per particle through it, in parallel over particles and in a fixed order, so
// the sums do not depend on the thread count.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/parallel.h"

namespace dem {

// For particle q, entry[first[q] .. first[q+1]) are its pairs in list order, each stored as
// (k << 1) | (q is j[k]).
inline void index_pairs_by_particle(std::size_t np, const std::vector<std::uint32_t>& i,
                                    const std::vector<std::uint32_t>& j, std::vector<std::uint32_t>& first,
                                    std::vector<std::uint32_t>& entry) {
  const std::size_t n = i.size();
  // Each thread indexes its static share of the pairs: per particle, its entries go after those
  // of the threads before it, so every particle's entries stay in list order.
  const std::size_t lists = static_cast<std::size_t>(omp_get_max_threads());
  std::vector<std::vector<std::uint32_t>> slot(lists, std::vector<std::uint32_t>(np, 0));
  first.resize(np + 1);
  entry.resize(2 * n);
  parallel_region(static_cast<std::ptrdiff_t>(n), [&] {
    const int t = omp_get_thread_num(), team = omp_get_num_threads();
    const std::size_t begin = n * t / team, end = n * (t + 1) / team;
    std::uint32_t* mine = slot[t].data();
    for (std::size_t k = begin; k < end; ++k) {
      ++mine[i[k]];
      ++mine[j[k]];
    }
#pragma omp barrier
#pragma omp single
    {
      std::uint32_t at = 0;
      for (std::size_t q = 0; q < np; ++q) {
        first[q] = at;
        for (std::size_t s = 0; s < lists; ++s) {
          const std::uint32_t here = slot[s][q];
          slot[s][q] = at;
          at += here;
        }
      }
      first[np] = at;
    }
    for (std::size_t k = begin; k < end; ++k) {
      entry[mine[i[k]]++] = static_cast<std::uint32_t>(k << 1);
      entry[mine[j[k]]++] = static_cast<std::uint32_t>((k << 1) | 1u);
    }
  });
}

}  // namespace dem
