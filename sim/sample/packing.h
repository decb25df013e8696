// Initial samples: a packing is the grains' centres and radii plus the platen height.
//  - radius growth: grains placed at random at a fraction of their size in the final box, then
//    grown in stages while the solver relaxes them, until they reach their full size (and so
//    the scene's porosity); quick, and needs no input files.
//  - a packing file in the text format of shared/bench/peers/start.txt: "# H0 <m>", then
//    "x y z r" per line, metres.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "core/vec.h"
#include "scene/scene.h"

namespace dem {

struct Packing {
  std::vector<Vec3> centre;    // [m]
  std::vector<double> radius;  // [m]
  double height = 0;           // [m] top platen position (bottom at z = 0)
};

// Throws SceneError naming the file and line.
Packing read_packing_file(const std::string& path, double box_x, double box_y);
void write_packing_file(const std::string& path, const Packing& packing);

// Grows scene.sample.count grains to the scene's porosity in its box (seeded by scene.seed).
Packing grow_packing(const Scene& scene);

// Deterministic uniform numbers in [0, 1) from a 64-bit generator (splitmix64), the same on
// every platform and library, unlike std::uniform_real_distribution.
class Random {
 public:
  explicit Random(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // The whole generator state, for checkpoints.
  std::uint64_t state() const { return state_; }
  void set_state(std::uint64_t s) { state_ = s; }

 private:
  std::uint64_t state_;
};

}  // namespace dem
