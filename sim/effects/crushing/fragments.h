// The paper's 8-fragment replacement of a crushed sphere (Fig. 3, §3.2.2) and the random
// rotation applied to it. In the parent's frame (radius R, axis a): 2 spheres of R/2 at +-R/2 a,
// and 6 of R/3 at 2R/3 from the centre in the plane normal to a, 60 degrees apart. Each touches
// the parent's surface and its neighbours with zero overlap and the set fills
// 2 (1/2)^3 + 6 (1/3)^3 = 17/36 = 47.2 % of the parent. Its centre of mass is the parent's
// centre (both groups are symmetric about it).
#pragma once
#include <array>

#include "core/vec.h"
#include "core/random.h"

namespace dem {

struct FragmentPlace {
  Vec3 offset;    // [m] fragment centre minus parent centre
  double radius;  // [m]
};

inline constexpr int kFragments = 8;

// The 8 fragments of a sphere of radius r, rotated by `rotation` (a proper rotation matrix).
std::array<FragmentPlace, kFragments> fragment_layout(double r, const Eigen::Matrix3d& rotation);

// A rotation drawn uniformly from SO(3) (Shoemake's unit quaternion from three uniforms).
Eigen::Matrix3d random_rotation(Random& rng);

}  // namespace dem
