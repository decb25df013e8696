// How the step's loops go parallel: parallel_region() runs a body on a team of threads when the
// loop is long enough and there is more than one thread, else on the calling thread alone.
#pragma once
#include <omp.h>

#include <algorithm>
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

// Where the work of first[q] + q (core/pair_index.h: a particle's pairs, plus one for the
// particle itself) before particle q first reaches `fraction` of the whole, over n particles.
inline std::ptrdiff_t split_by_pairs(const std::uint32_t* first, std::ptrdiff_t n, double fraction) {
  if (fraction <= 0) return 0;
  if (fraction >= 1) return n;
  const double goal = (static_cast<double>(first[n]) + static_cast<double>(n)) * fraction;
  std::ptrdiff_t lo = 0, hi = n;
  while (lo < hi) {
    const std::ptrdiff_t mid = lo + (hi - lo) / 2;
    if (static_cast<double>(first[mid]) + static_cast<double>(mid) < goal) lo = mid + 1;
    else hi = mid;
  }
  return lo;
}

// How a per-particle gather (each particle sums its pairs through first/entry) splits its
// particles between the threads of a team: by pairs, not by count (the bonds' end zones hold
// none), and moved step by step towards equal times. As many pairs are not as much time on every
// thread: the thread that sums the entries another thread's sweep wrote waits for their cache
// lines, and the vCPUs differ in speed (bench/README.md, session 15). Each particle's sum is its
// own, so results do not depend on the split; only the time does.
class GatherBalance {
 public:
  static constexpr int kMaxTeam = 16;  // larger teams split by pairs alone

  // Thread t's share [begin, end) of n particles, in a team of `team`.
  std::pair<std::ptrdiff_t, std::ptrdiff_t> share(int t, int team, const std::uint32_t* first,
                                                  std::ptrdiff_t n) const {
    const bool tuned = team == team_;
    double before = 0;  // the work of the threads before t
    for (int u = 0; u < t; ++u) before += tuned ? weight_[u] : 1.0 / team;
    const double mine = tuned ? weight_[t] : 1.0 / team;
    return {split_by_pairs(first, n, t == 0 ? 0.0 : before),
            split_by_pairs(first, n, t + 1 == team ? 1.0 : before + mine)};
  }
  // Thread t of a team of `team` took `seconds` over its share (each thread writes its own).
  void took(int t, int team, double seconds) {
    if (t >= kMaxTeam) return;
    seconds_[t] = seconds;
    if (t == 0) seen_team_ = team;
  }
  // After the team's region: each thread's weight moves a quarter of the way towards the one
  // that would have made the times equal (time per unit of work taken as measured), within
  // half and 1.5 times an equal share. Timer noise moves the split, never the results.
  void rebalance() {
    const int team = seen_team_;
    seen_team_ = 0;
    if (team < 2 || team > kMaxTeam) return;
    if (team != team_) {
      team_ = team;
      for (int u = 0; u < team; ++u) weight_[u] = 1.0 / team;
    }
    double speed[kMaxTeam], sum = 0;
    for (int u = 0; u < team; ++u) {
      if (!(seconds_[u] > 0)) return;
      speed[u] = weight_[u] / seconds_[u];
      sum += speed[u];
    }
    double total = 0;
    for (int u = 0; u < team; ++u) {
      const double equal_time = speed[u] / sum;
      weight_[u] = std::clamp(0.75 * weight_[u] + 0.25 * equal_time, 0.5 / team, 1.5 / team);
      total += weight_[u];
    }
    for (int u = 0; u < team; ++u) weight_[u] /= total;
  }

 private:
  int team_ = 0;       // the team the weights are for (0: none yet, equal shares)
  int seen_team_ = 0;  // the team of the last region, as thread 0 saw it
  double weight_[kMaxTeam] = {};
  double seconds_[kMaxTeam] = {};
};

// Runs gather(begin, end) over this thread's share of n particles, inside a parallel region,
// timing it for balance.rebalance() after the region.
template <class Gather>
void balanced_gather(GatherBalance& balance, const std::uint32_t* first, std::ptrdiff_t n, Gather&& gather) {
  const int t = omp_get_thread_num(), team = omp_get_num_threads();
  const double start = team > 1 ? omp_get_wtime() : 0.0;
  const auto [begin, end] = balance.share(t, team, first, n);
  gather(begin, end);
  if (team > 1) balance.took(t, team, omp_get_wtime() - start);
}

}  // namespace dem
