// How the step's loops go parallel: parallel_region() runs a body on a team of threads when the
// loop is long enough and there is more than one thread, else on the calling thread alone.
#pragma once
#include <omp.h>

#include <cstddef>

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

}  // namespace dem
