// Random sequential placement; see placement.h.
#include "sample/placement.h"

#include <string>
#include <unordered_map>

namespace dem {

std::vector<Vec3> place_at_random(const std::vector<double>& r, double lx, double ly, double lz,
                                  double cell, Random& rng, const char* who) {
  std::vector<Vec3> x;
  x.reserve(r.size());
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> grid;
  auto key = [&](int a, int b, int c) {
    return (static_cast<std::uint64_t>(a + 1) << 42) | (static_cast<std::uint64_t>(b + 1) << 21) |
           static_cast<std::uint64_t>(c + 1);
  };
  for (std::size_t q = 0; q < r.size(); ++q) {
    for (int attempt = 0;; ++attempt) {
      if (attempt > 100000)
        throw SceneError(std::string(who) + ": cannot place the grains at random; the box is too small");
      const Vec3 c(rng.uniform(r[q], lx - r[q]), rng.uniform(r[q], ly - r[q]), rng.uniform(r[q], lz - r[q]));
      const int ci = static_cast<int>(c[0] / cell), cj = static_cast<int>(c[1] / cell),
                ck = static_cast<int>(c[2] / cell);
      bool free = true;
      for (int a = ci - 1; a <= ci + 1 && free; ++a)
        for (int b = cj - 1; b <= cj + 1 && free; ++b)
          for (int d = ck - 1; d <= ck + 1 && free; ++d) {
            auto it = grid.find(key(a, b, d));
            if (it == grid.end()) continue;
            for (std::uint32_t o : it->second)
              if ((x[o] - c).norm() < r[o] + r[q]) { free = false; break; }
          }
      if (!free) continue;
      grid[key(ci, cj, ck)].push_back(static_cast<std::uint32_t>(q));
      x.push_back(c);
      break;
    }
  }
  return x;
}

}  // namespace dem
