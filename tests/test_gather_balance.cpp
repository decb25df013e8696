// The per-particle gathers' split between threads (core/parallel.h): shares that cover every
// particle once, by pairs, and weights that move towards equal times by the stated rule.
#include <catch2/catch.hpp>

#include <cstdint>
#include <vector>

#include "core/parallel.h"

using namespace dem;

namespace {

// first[] of an index where particle q has pairs[q] entries.
std::vector<std::uint32_t> index_of(const std::vector<std::uint32_t>& pairs) {
  std::vector<std::uint32_t> first(pairs.size() + 1, 0);
  for (std::size_t q = 0; q < pairs.size(); ++q) first[q + 1] = first[q] + pairs[q];
  return first;
}

}  // namespace

TEST_CASE("split_by_pairs: where the work of pairs plus particles reaches a fraction") {
  // 10 particles, the first five with 9 pairs each, the rest none: work 5 x 10 + 5 = 55.
  const auto first = index_of({9, 9, 9, 9, 9, 0, 0, 0, 0, 0});
  const std::uint32_t* f = first.data();
  CHECK(split_by_pairs(f, 10, 0.0) == 0);
  CHECK(split_by_pairs(f, 10, 1.0) == 10);
  // Half the work, 27.5, is first reached before particle 3 (work 30 before it, 20 before 2).
  CHECK(split_by_pairs(f, 10, 0.5) == 3);
  // 0.95 of it, 52.25: the work before particle q >= 5 is 45 + (q - 5) + ... = 50 + (q - 5).
  CHECK(split_by_pairs(f, 10, 0.95) == 8);
}

TEST_CASE("GatherBalance: equal shares by pairs until it has timed a team") {
  const auto first = index_of({9, 9, 9, 9, 9, 0, 0, 0, 0, 0});
  GatherBalance b;
  const auto s0 = b.share(0, 2, first.data(), 10), s1 = b.share(1, 2, first.data(), 10);
  CHECK(s0.first == 0);
  CHECK(s0.second == 3);
  CHECK(s1.first == 3);
  CHECK(s1.second == 10);
  // A team of one takes everything.
  const auto all = b.share(0, 1, first.data(), 10);
  CHECK(all.first == 0);
  CHECK(all.second == 10);
}

TEST_CASE("GatherBalance: the slower thread's share shrinks a quarter of the way to equal times") {
  // 1000 particles of one pair each: the work before q is 2 q, so a fraction x splits at 1000 x.
  const std::vector<std::uint32_t> first = index_of(std::vector<std::uint32_t>(1000, 1));
  GatherBalance b;
  b.took(0, 2, 2.0);  // thread 0 took twice as long for the same work
  b.took(1, 2, 1.0);
  b.rebalance();
  // Speeds 0.5/2 and 0.5/1: equal times at weights 1/3 and 2/3; a quarter of the way from 1/2:
  // 0.75 x 0.5 + 0.25 / 3 = 0.458333...
  const auto s0 = b.share(0, 2, first.data(), 1000), s1 = b.share(1, 2, first.data(), 1000);
  CHECK(s0.first == 0);
  CHECK(s0.second == 459);  // the first q with 2 q >= 2000 x 0.458333 = 916.67
  CHECK(s1.first == 459);
  CHECK(s1.second == 1000);

  // However slow a thread stays, its share keeps at least half an equal one.
  for (int k = 0; k < 50; ++k) {
    b.took(0, 2, 100.0);
    b.took(1, 2, 1.0);
    b.rebalance();
  }
  CHECK(b.share(0, 2, first.data(), 1000).second == 250);

  // A step without both times (a thread that timed nothing) leaves the split as it is.
  b.took(0, 2, 0.0);
  b.took(1, 2, 1.0);
  b.rebalance();
  CHECK(b.share(0, 2, first.data(), 1000).second == 250);

  // A team of another size starts again from equal shares.
  b.took(0, 3, 1.0);
  b.took(1, 3, 1.0);
  b.took(2, 3, 1.0);
  b.rebalance();
  CHECK(b.share(0, 3, first.data(), 1000).second == 334);  // 2 q >= 2000 / 3
  CHECK(b.share(2, 3, first.data(), 1000).first == 667);
}
