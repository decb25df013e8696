// The paper's uniaxial compression as a scene built in code, for the benchmarks: Table 1's
// material, frictionless walls, local damping 0.7, platen at 100 mm/s, no gravity.
#pragma once
#include <string>

#include "scene/scene.h"

namespace dem::bench {

inline Scene paper_compression(const std::string& packing_file, int grains_if_grown) {
  Scene s;
  s.path = "(dem-bench)";
  s.seed = 1;
  if (!packing_file.empty()) {
    s.sample.generator = "file";
    s.sample.file = packing_file;
  } else {
    s.sample.count = grains_if_grown;
    s.sample.radius_min = 1e-3;
    s.sample.radius_max = 2e-3;
    s.sample.porosity = 0.42;
  }
  s.sample.box_x = s.sample.box_y = 0.06;
  s.material = {2650.0, 4e6, 4e6, 0.5};
  s.walls = {4e6, 4e6, 0.0};
  s.local_damping = 0.7;
  s.loading = LoadingSettings{0.1, 0.5};
  s.timestep.fixed = 5e-7;  // the peers' deck (shared/bench/peers), for a like-for-like figure
  return s;
}

}  // namespace dem::bench
