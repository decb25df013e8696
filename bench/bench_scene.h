// The paper's uniaxial compression as scenes built in code, for the benchmarks: Table 1's
// material, frictionless walls, local damping 0.7, platen at 100 mm/s, no gravity; variants
// with the paper's parallel bonds and with crushing into fragments. Also a jittered-lattice
// packing of any size for the scaling benchmark (no radius growth: 1e6 grains in seconds).
#pragma once
#include <cstdio>
#include <random>
#include <stdexcept>
#include <string>

#include "effects/bonds/bond_settings.h"
#include "effects/crushing/crushing_settings.h"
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
  s.material = {2650.0, 4e6, 4e6, 0.5, ""};  // no name: material 0
  s.walls = {4e6, 4e6, 0.0};
  s.local_damping = 0.7;
  s.loading = LoadingSettings{0.1, 0.5};
  s.timestep.fixed = 5e-7;  // the peers' deck (../shared/bench/peers on the project machines), for a like-for-like figure
  return s;
}

// Table 1's parallel bonds: kappa 5e12 N/m^3, radius 0.4 R, 400 MPa, none within 9 mm of a platen.
inline BondSettings paper_bonds() {
  BondSettings b;
  b.radius_ratio = 0.4;
  b.normal_stiffness = b.shear_stiffness = 5e12;
  b.tensile_strength = b.shear_strength = 400e6;
  b.install_gap = 0;
  b.unbonded_end_zone = 9e-3;
  return b;
}

// Eq. 1 at 40 MPa, fragments, comminution limit 0.25 mm, 9 mm unbreakable end zones.
inline CrushingSettings paper_crushing(CrushMode mode = CrushMode::fragments) {
  CrushingSettings c;
  c.mode = mode;
  c.strength = 40e6;
  c.comminution_radius = 0.25e-3;
  c.no_crush_end_zone = 9e-3;
  return c;
}

// The benchmark variants by name: "unbonded", "bonded", "fragments" (bonded + crushing); the
// bonded ones with `bonds`.
inline Scene paper_variant(const std::string& variant, const std::string& packing_file, int grains,
                           const BondSettings& bonds = paper_bonds()) {
  Scene s = paper_compression(packing_file, grains);
  if (variant == "bonded" || variant == "fragments") {
    s.effects.push_back(std::make_shared<BondSettings>(bonds));
    s.timestep.fixed = 4e-7;  // the bonds' stiffness puts the estimate at 4.85e-7 s on the peers' packing
  }
  if (variant == "fragments") s.effects.push_back(std::make_shared<CrushingSettings>(paper_crushing()));
  if (variant != "unbonded" && variant != "bonded" && variant != "fragments")
    throw std::invalid_argument("unknown variant '" + variant + "' (unbonded, bonded, fragments)");
  return s;
}

// Writes a packing file ('# H0', then 'x y z r') of about n grains on a simple cubic lattice of
// spacing s = 1.985 r_max in a square-based box, radii uniform in [0.985, 1] r_max, centres
// jittered by +-0.1 % of s: about half the lattice neighbours touch, overlapping by at most
// 0.019 r_max (about 6 MPa of stress), and every lattice neighbour is inside the Verlet skin.
// The start is near rest, so the timed steps measure the step: a lattice overlapping by up to
// 0.11 r_max relaxed through the timed steps and rebuilt its lists every 5-7 steps.
// Returns the base side [m].
inline double write_lattice_packing(const std::string& path, long n, double r_max = 1.5e-3,
                                    unsigned seed = 1) {
  const double s = 1.985 * r_max;
  // Base of nx x nx cells, height nz = 1.2 nx (like the paper's 60 x 60 x 72 mm).
  long nx = 1;
  while (nx * nx * static_cast<long>(1.2 * nx) < n) ++nx;
  const long nz = (n + nx * nx - 1) / (nx * nx);
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) throw std::runtime_error("cannot write " + path);
  const double side = nx * s;
  std::fprintf(f, "# H0 %.9e\n# x y z r (m), jittered lattice\n", nz * s);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  long written = 0;
  for (long k = 0; k < nz && written < n; ++k)
    for (long j = 0; j < nx && written < n; ++j)
      for (long i = 0; i < nx && written < n; ++i, ++written) {
        const double jx = 0.002 * s * (u(rng) - 0.5), jy = 0.002 * s * (u(rng) - 0.5), jz = 0.002 * s * (u(rng) - 0.5);
        const double r = r_max * (0.985 + 0.015 * u(rng));
        std::fprintf(f, "%.9e %.9e %.9e %.9e\n", (i + 0.5) * s + jx, (j + 0.5) * s + jy, (k + 0.5) * s + jz, r);
      }
  std::fclose(f);
  return side;
}

}  // namespace dem::bench
