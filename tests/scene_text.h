// Scene-file pieces shared by the tests, written once so that one test scene differs from
// another only where it means to: Table 1's grains and walls, and a grown sample.
#pragma once
#include <string>

namespace dem::test {

// The paper's material (Table 1) and frictionless walls as stiff as the grains.
inline const std::string kPaperMaterialAndWalls = R"(
[material]
density_kg_m3 = 2650.0
kn_N_m = 4.0e6
ks_N_m = 4.0e6
friction = 0.5
[walls]
kn_N_m = 4.0e6
ks_N_m = 4.0e6
friction = 0.0
)";

// `count` grains of radius 1-2 mm grown to `porosity` in a square box of side `box` [m].
inline std::string grown_sample(int seed, int count, double box, double porosity) {
  return "seed = " + std::to_string(seed) + "\n[sample]\ncount = " + std::to_string(count) +
         "\nradius_min_m = 1.0e-3\nradius_max_m = 2.0e-3\nbox_x_m = " + std::to_string(box) +
         "\nbox_y_m = " + std::to_string(box) + "\nporosity = " + std::to_string(porosity) + "\n";
}

}  // namespace dem::test
