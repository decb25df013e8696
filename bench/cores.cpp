// dem-bench cores: what a second thread can add on this machine, before any solver is timed. A
// virtual machine's two vCPUs may be two cores or the two hardware threads of one core; lscpu
// inside the guest need not say which. Three loops, each run on one thread alone and then on two
// threads at once (each on its own data), show the ceiling a 2-thread run of the solver works
// under: SIMD arithmetic that keeps the floating-point units busy (the contact and bond laws),
// dependent loads from the core's own cache (the gathers and the pair search), and a stream
// through memory (the sweeps of a large sample).
#include "cores.h"

#include <omp.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <numeric>
#include <random>
#include <vector>

namespace dem::bench {

namespace {

using Clock = std::chrono::steady_clock;

// Twelve independent chains of 8-wide multiply-adds: bound by the SIMD units' throughput, not
// by a chain's latency. GCC's vector type gives zmm registers under -march=x86-64-v4.
typedef double Lanes __attribute__((vector_size(64)));
double simd_arithmetic(long reps) {
  Lanes a[12];
  for (int c = 0; c < 12; ++c)
    for (int l = 0; l < 8; ++l) a[c][l] = 1.0 + 1e-3 * (8 * c + l);
  const Lanes m = {0.9999999, 0.9999999, 0.9999999, 0.9999999, 0.9999999, 0.9999999, 0.9999999, 0.9999999};
  const Lanes k = {1e-7, 1e-7, 1e-7, 1e-7, 1e-7, 1e-7, 1e-7, 1e-7};
  for (long r = 0; r < reps; ++r) {
#pragma GCC unroll 12
    for (int c = 0; c < 12; ++c) a[c] = a[c] * m + k;
  }
  double s = 0;
  for (int c = 0; c < 12; ++c)
    for (int l = 0; l < 8; ++l) s += a[c][l];
  return s;
}

// A random cycle through `bytes` of indices: each load waits for the one before.
std::vector<std::uint32_t> random_cycle(std::size_t bytes, unsigned seed) {
  const std::size_t n = bytes / sizeof(std::uint32_t);
  std::vector<std::uint32_t> order(n), next(n);
  std::iota(order.begin(), order.end(), 0u);
  std::shuffle(order.begin(), order.end(), std::mt19937(seed));
  for (std::size_t k = 0; k < n; ++k) next[order[k]] = order[(k + 1) % n];
  return next;
}
double dependent_loads(const std::vector<std::uint32_t>& next, long loads) {
  std::uint32_t q = 0;
  for (long r = 0; r < loads; ++r) q = next[q];
  return q;
}

// y = a x + y over arrays far larger than the caches.
double memory_stream(std::vector<double>& x, std::vector<double>& y, int passes) {
  for (int r = 0; r < passes; ++r) {
    double* __restrict xp = x.data();
    double* __restrict yp = y.data();
#pragma omp simd
    for (std::size_t k = 0; k < x.size(); ++k) yp[k] += 0.5 * xp[k];
  }
  return y[y.size() / 2];
}

struct Loop {
  const char* name;
  const char* what;
  std::function<double(int thread)> run;  // one thread's work, on its own data; a value keeps it live
};

// Wall time of the loop on `threads` threads at once, each on its own data.
double time_loop(const Loop& loop, int threads, double& sink) {
  double sum = 0;
  const Clock::time_point t0 = Clock::now();
#pragma omp parallel num_threads(threads) reduction(+ : sum)
  sum += loop.run(omp_get_thread_num());
  const double s = std::chrono::duration<double>(Clock::now() - t0).count();
  sink += sum;
  return s;
}

}  // namespace

int cores(bool json) {
  const std::vector<std::uint32_t> cycles[2] = {random_cycle(256 << 10, 1), random_cycle(256 << 10, 2)};  // in L2
  std::vector<double> xs[2], ys[2];  // 64 MB each, 128 MB a thread
  for (int t = 0; t < 2; ++t) xs[t].assign(8 << 20, 1.0), ys[t].assign(8 << 20, 0.0);
  const Loop loops[] = {
      {"simd", "12 independent 8-wide multiply-add chains (the contact and bond laws' kind of work)",
       [](int) { return simd_arithmetic(150'000'000); }},
      {"loads", "dependent loads in 256 KB (the gathers' and the pair search's kind)",
       [&](int t) { return dependent_loads(cycles[t], 60'000'000); }},
      {"memory", "a stream through 128 MB a thread (a large sample's sweeps)",
       [&](int t) { return memory_stream(xs[t], ys[t], 12); }},
  };
  double sink = 0, simd_gain = 0;
  for (const Loop& loop : loops) {
    time_loop(loop, 1, sink);  // warm: pages touched, clocks up
    const double one = time_loop(loop, 1, sink), two = time_loop(loop, 2, sink);
    // Two threads did twice the work in `two` seconds; one did it once in `one`.
    const double gain = 2 * one / two;
    if (&loop == &loops[0]) simd_gain = gain;
    if (json)
      std::printf("{\"bench\":\"cores\",\"loop\":\"%s\",\"one_thread_s\":%.4g,\"two_threads_s\":%.4g,\"gain\":%.3g}\n",
                  loop.name, one, two, gain);
    else
      std::printf("cores %-6s 1 thread %.3f s, 2 threads at once %.3f s: 2 threads do %.2fx the work of 1 (%s)\n",
                  loop.name, one, two, gain, loop.what);
  }
  // Seen on one machine of this project within an hour: 1.0 (the host ran both vCPUs on one core)
  // and 1.9-2.0 (on two), so a 2-thread figure means little without this beside it.
  if (!json)
    std::printf(simd_gain < 1.4 ? "cores: the two threads share one core's SIMD units now: a vectorized step cannot run much "
                                  "faster on 2 threads than on 1\n"
                                : "cores: two cores' SIMD units now: a step that gains less on 2 threads loses it in the "
                                  "code (waits, shared data), not in the machine\n");
  volatile double keep = sink;  // the loops' results used: not optimized away
  (void)keep;
  return 0;
}

}  // namespace dem::bench
