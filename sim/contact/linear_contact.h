// PFC's linear contact law: normal spring on the overlap, incremental shear spring rotated with
// the contact plane, Coulomb cap |Fs| <= mu Fn. The same law serves ball-ball and ball-wall
// contacts; only the kinematics fed to it differ. The sweeps over contacts are templates over
// a law with this shape, so another law is a new struct, not a new loop.
#pragma once
#include <cmath>

#include "core/tangent_plane.h"

namespace dem {

struct LinearContact {
  // Updates the shear force (fx, fy, fz: force on i, the contact's history) over a step dt and
  // returns the normal force magnitude (compression > 0); the force on i is -fn n + fs.
  // (n: unit normal from i towards j or the wall; v: velocity of j's surface point minus i's at
  // the contact point; spin_n: the pair's mean spin about n.) Energy lost to sliding in this
  // step (slip distance times the Coulomb force) is added to `slip_work`. Plain scalars and no
  // branches (selects only), so that the sweeps run several contacts at once in SIMD lanes.
  static inline double force(double nx, double ny, double nz, double overlap, double vx, double vy,
                             double vz, double spin_n, double kn, double ks, double mu, double dt,
                             double& fx, double& fy, double& fz, double& slip_work) {
    const double fn = kn * overlap;
    // Carry the old shear force into the current tangent plane, keeping its size, turned with
    // the pair's twist.
    double sx = fx, sy = fy, sz = fz;
    carry_into_plane(nx, ny, nz, spin_n * dt, sx, sy, sz);
    // j's surface moving by v_t relative to i drags i along +v_t.
    const double vdn = vx * nx + vy * ny + vz * nz;
    const double ksdt = ks * dt;
    sx += ksdt * (vx - vdn * nx);
    sy += ksdt * (vy - vdn * ny);
    sz += ksdt * (vz - vdn * nz);
    const double limit = mu * fn;
    const double size2 = sx * sx + sy * sy + sz * sz;
    const bool slips = size2 > limit * limit;
    const double trial = std::sqrt(size2);
    const double cap = slips ? limit / trial : 1.0;
    slip_work += slips ? (trial - limit) * limit / ks : 0.0;
    fx = sx * cap;
    fy = sy * cap;
    fz = sz * cap;
    return fn;
  }
};

}  // namespace dem
