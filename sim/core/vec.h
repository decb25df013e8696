// Vector type used throughout the solver: Eigen's fixed-size 3-vector of doubles.
#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>  // cross()

namespace dem {
using Vec3 = Eigen::Vector3d;
}
