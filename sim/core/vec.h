// Vector type used throughout the solver: Eigen's fixed-size 3-vector of doubles.
#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>  // cross()
#include <vector>

namespace dem {
using Vec3 = Eigen::Vector3d;
static_assert(sizeof(Vec3) == 3 * sizeof(double), "Vec3 is three packed doubles");

// The 3n doubles of a Vec3 array, for the sweeps written on plain scalars. Not
// v.data()->data(): an empty vector's data() may be null, and a member call on it is undefined
// (UBSan stopped scripts/fuzz's seed run there, at a sweep over an empty contact list).
inline double* flat(std::vector<Vec3>& v) { return reinterpret_cast<double*>(v.data()); }
inline const double* flat(const std::vector<Vec3>& v) { return reinterpret_cast<const double*>(v.data()); }
}  // namespace dem
