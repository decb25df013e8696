// How the step's loops go parallel: parallel_region() runs a body on a team of threads when the
// loop is long enough and there is more than one thread, else on the calling thread alone.
#pragma once
#include <omp.h>

#include <cstddef>
#include <cstdint>
#include <utility>

namespace dem {

// Loops shorter than this run on one thread: below it, waking threads costs more than it saves.
inline constexpr std::ptrdiff_t kParallelMinItems = 4096;

// True when a loop over `items` should run on a team.
inline bool parallel_worth(std::ptrdiff_t items) { return items > kParallelMinItems && omp_get_max_threads() > 1; }

// body() inside `#pragma omp parallel` when parallel_worth(items), else called directly. An
// `if (false)` clause is not enough: libgomp still builds a team of one, and the last thread
// at every barrier makes a futex system call (30 a step on a small bonded crushing scene).
// The body's `omp for` loops split their range over the team; called outside a region they
// are orphaned and run the whole range in order, with no library barrier (the same split as a
// team of one, so results do not depend on which path ran). A body that chunks by hand reads
// omp_get_thread_num() / omp_get_num_threads(): 0 and 1 outside a region.
template <class Body>
void parallel_region(std::ptrdiff_t items, Body&& body) {
  if (parallel_worth(items)) {
#pragma omp parallel
    body();
  } else {
    body();
  }
}

// This thread's share [begin, end) of n particles that each sum their pairs through a
// per-particle index (first[q] .. first[q+1], core/pair_index.h), split so that every thread
// gets about as many pairs (plus one for each particle) as the others: an equal count of
// particles is not an equal load where bonds or contacts crowd in one part of the sample (the
// bonds' end zones hold none). Called inside parallel_region; outside it, the whole range.
inline std::pair<std::ptrdiff_t, std::ptrdiff_t> share_by_pairs(const std::uint32_t* first, std::ptrdiff_t n) {
  const int t = omp_get_thread_num(), team = omp_get_num_threads();
  // Where first[q] + q, the work before particle q, reaches a fraction of the whole.
  const auto split = [&](int k) -> std::ptrdiff_t {
    if (k == 0) return 0;
    if (k == team) return n;
    const double goal = (static_cast<double>(first[n]) + static_cast<double>(n)) * k / team;
    std::ptrdiff_t lo = 0, hi = n;
    while (lo < hi) {
      const std::ptrdiff_t mid = lo + (hi - lo) / 2;
      if (static_cast<double>(first[mid]) + static_cast<double>(mid) < goal) lo = mid + 1;
      else hi = mid;
    }
    return lo;
  };
  return {split(t), split(t + 1)};
}

}  // namespace dem
