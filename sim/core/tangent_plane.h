// Carrying a stored tangential vector (a contact's shear force; a bond's shear force and bending
// moment) from last step's tangent plane into this step's. Shared by the contact law and the
// bond law so that both stay objective in the same way.
#pragma once
#include <cmath>

namespace dem {

// Drops the part of (x, y, z) along the new unit normal n, turns the rest by the pair's twist
// about n (v += twist n x v), and gives it back its old size: a rigid motion of the pair must
// not load the contact or bond. Plain scalars with selects only, for the SIMD sweeps; a zero
// vector stays zero.
inline void carry_into_plane(double nx, double ny, double nz, double twist, double& x, double& y,
                             double& z) {
  const double old2 = x * x + y * y + z * z;
  const double along = x * nx + y * ny + z * nz;
  const double px = x - along * nx, py = y - along * ny, pz = z - along * nz;
  const double tx = px + twist * (ny * pz - nz * py);
  const double ty = py + twist * (nz * px - nx * pz);
  const double tz = pz + twist * (nx * py - ny * px);
  const double new2 = tx * tx + ty * ty + tz * tz;
  const double scale = new2 > 0 ? std::sqrt(old2 / new2) : 1.0;
  x = tx * scale;
  y = ty * scale;
  z = tz * scale;
}

}  // namespace dem
