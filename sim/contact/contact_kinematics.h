// Contact-point kinematics: where two spheres (or a sphere and a wall) touch, how deep, and how
// the two surfaces move there. Computed once, here, for the contact sweeps and the bond sweep, so
// that the contact law and the bond law see the same geometry. Plain scalars, selects only:
// every function is inlined into a SIMD loop, and what a caller does not read is never computed.
#pragma once
#include <cmath>
#include <cstddef>

namespace dem {

// One contact this step, seen from body i (j: the other sphere or the wall).
struct ContactKinematics {
  double nx, ny, nz;  // unit normal from i towards j (coincident centres: +z)
  double distance;    // [m] centre to centre (a wall: centre to plane)
  double overlap;     // [m] sum of radii minus distance; < 0: a gap
  bool touching;      // the two overlap
  double li, lj;      // [m] lever arms from each centre to the contact point, R - overlap/2 (wall: 0)
  double vx, vy, vz;  // [m/s] velocity of j's surface minus i's, at the contact point
  double wx, wy, wz;  // [rad/s] spin of j minus spin of i
  double spin_n;      // [rad/s] the pair's mean spin about n (the twist of the contact plane)
};

// How the centre distance is formed from |d|^2. The contact sweep takes |d|^2 / |d| on the
// 1 / |d| its normal needs; the bond law takes sqrt(|d|^2), an exact integral of the normal
// motion for its length. The two differ in the last bit; each keeps its own, so the logs written
// before this header existed are reproduced bit for bit.
enum class CentreDistance { by_inverse, by_root };

// Whether spheres i and j (flat arrays as below) overlap: sphere_pair's `touching`, by the
// same operations.
inline bool spheres_touch(const double* x, const double* r, std::size_t i, std::size_t j) {
  const std::size_t a = 3 * i, b = 3 * j;
  const double dx = x[b] - x[a], dy = x[b + 1] - x[a + 1], dz = x[b + 2] - x[a + 2];
  const double rsum = r[i] + r[j];
  return dx * dx + dy * dy + dz * dz < rsum * rsum;
}

// Two spheres i, j from flat arrays (x, v, w: 3 doubles a particle; r: radii). The contact point
// lies on the line of centres and splits the overlap (or the gap) evenly; the relative velocity
// there is v_j - v_i - (li w_i + lj w_j) x n.
template <CentreDistance D>
inline ContactKinematics sphere_pair(const double* x, const double* v, const double* w, const double* r,
                                     std::size_t i, std::size_t j) {
  const std::size_t a = 3 * i, b = 3 * j;
  const double dx = x[b] - x[a], dy = x[b + 1] - x[a + 1], dz = x[b + 2] - x[a + 2];
  const double ri = r[i], rj = r[j], rsum = ri + rj;
  const double dist2 = dx * dx + dy * dy + dz * dz;
  ContactKinematics k;
  k.touching = dist2 < rsum * rsum;  // as spheres_touch
  // Coincident centres (a fragment at its sibling's centre): pushed apart along z.
  const bool apart_centres = dist2 > 0;
  const double root = std::sqrt(dist2);
  const double inv = apart_centres ? 1.0 / root : 0.0;
  k.nx = dx * inv, k.ny = dy * inv, k.nz = apart_centres ? dz * inv : 1.0;
  k.distance = D == CentreDistance::by_root ? root : dist2 * inv;
  k.overlap = rsum - k.distance;
  const double h = 0.5 * k.overlap;
  k.li = ri - h, k.lj = rj - h;
  const double ax = w[a], ay = w[a + 1], az = w[a + 2];
  const double bx = w[b], by = w[b + 1], bz = w[b + 2];
  const double sx = k.li * ax + k.lj * bx, sy = k.li * ay + k.lj * by, sz = k.li * az + k.lj * bz;
  k.vx = (v[b] - v[a]) - (sy * k.nz - sz * k.ny);
  k.vy = (v[b + 1] - v[a + 1]) - (sz * k.nx - sx * k.nz);
  k.vz = (v[b + 2] - v[a + 2]) - (sx * k.ny - sy * k.nx);
  k.wx = bx - ax, k.wy = by - ay, k.wz = bz - az;
  k.spin_n = 0.5 * ((ax + bx) * k.nx + (ay + by) * k.ny + (az + bz) * k.nz);
  return k;
}

// Sphere q against a plane: (nx, ny, nz) the unit normal from the sphere towards the wall,
// `offset` = n . p for any point p of the plane, (ux, uy, uz) the wall's velocity. The wall does
// not spin, so the twist is half the sphere's spin about n.
inline ContactKinematics sphere_plane(const double* x, const double* v, const double* w, const double* r,
                                      std::size_t q, double nx, double ny, double nz, double offset,
                                      double ux, double uy, double uz) {
  const std::size_t a = 3 * q;
  ContactKinematics k;
  k.nx = nx, k.ny = ny, k.nz = nz;
  k.distance = -(nx * x[a] + ny * x[a + 1] + nz * x[a + 2]) + offset;
  k.overlap = r[q] - k.distance;
  k.touching = k.overlap > 0;
  k.li = r[q] - 0.5 * k.overlap, k.lj = 0;
  const double wx = w[a], wy = w[a + 1], wz = w[a + 2];
  k.vx = ux - (v[a] + k.li * (wy * nz - wz * ny));
  k.vy = uy - (v[a + 1] + k.li * (wz * nx - wx * nz));
  k.vz = uz - (v[a + 2] + k.li * (wx * ny - wy * nx));
  k.wx = -wx, k.wy = -wy, k.wz = -wz;
  k.spin_n = 0.5 * (wx * nx + wy * ny + wz * nz);
  return k;
}

}  // namespace dem
