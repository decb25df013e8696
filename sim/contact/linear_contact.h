// PFC's linear contact law: normal spring on the overlap, incremental shear spring rotated with
// the contact plane, Coulomb cap |Fs| <= mu Fn. The same law serves ball-ball and ball-wall
// contacts; only the kinematics fed to it differ. The sweeps over contacts are templates over
// a law with this shape, so another law is a new struct, not a new loop.
#pragma once
#include <cmath>

#include "core/vec.h"

namespace dem {

// Geometry and relative motion of one touching contact, as seen from body i.
struct ContactKinematics {
  Vec3 n;            // unit normal from i towards j (or towards the wall)
  double overlap;    // [m] > 0
  Vec3 v_rel;        // [m/s] velocity of j's surface point minus i's, at the contact point
  double spin_n;     // [rad/s] mean angular velocity of the pair about n (rigid twist of the plane)
};

struct ContactSprings {
  double kn, ks;     // [N/m] contact stiffness (the two bodies' in series)
  double mu;         // Coulomb friction coefficient
};

struct LinearContact {
  // Updates the shear force `fs` (force on i, the contact's history) over a step dt and returns
  // the normal force magnitude (compression > 0). The force on i is -fn n + fs. Energy lost to
  // sliding in this step (slip distance times the Coulomb force) is added to `slip_work`.
  static double force(const ContactKinematics& c, const ContactSprings& s, double dt, Vec3& fs,
                      double& slip_work) {
    const double fn = s.kn * c.overlap;
    // Carry the old shear force into the current tangent plane: drop its normal part keeping
    // its size (objectivity under a tilt of the plane), and turn it with the pair's twist.
    const double old_size2 = fs.squaredNorm();
    if (old_size2 > 0) {
      fs -= fs.dot(c.n) * c.n;
      const double new_size2 = fs.squaredNorm();
      if (new_size2 > 0) fs *= std::sqrt(old_size2 / new_size2);
      fs += (c.spin_n * dt) * c.n.cross(fs);
    }
    // j's surface moving by v_t relative to i drags i along +v_t.
    const Vec3 v_t = c.v_rel - c.v_rel.dot(c.n) * c.n;
    fs += (s.ks * dt) * v_t;
    const double limit = s.mu * fn;
    const double size2 = fs.squaredNorm();
    if (size2 > limit * limit) {
      const double trial = std::sqrt(size2);
      slip_work += (trial - limit) * limit / s.ks;
      fs *= limit / trial;
    }
    return fn;
  }
};

}  // namespace dem
