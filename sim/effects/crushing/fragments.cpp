#include "effects/crushing/fragments.h"

#include <cmath>
#include <numbers>

namespace dem {

std::array<FragmentPlace, kFragments> fragment_layout(double r, const Eigen::Matrix3d& rot) {
  std::array<FragmentPlace, kFragments> f;
  f[0] = {rot * Vec3(0, 0, 0.5 * r), 0.5 * r};
  f[1] = {rot * Vec3(0, 0, -0.5 * r), 0.5 * r};
  for (int k = 0; k < 6; ++k) {
    const double phi = k * std::numbers::pi / 3.0;
    f[2 + k] = {rot * Vec3(2.0 / 3.0 * r * std::cos(phi), 2.0 / 3.0 * r * std::sin(phi), 0), r / 3.0};
  }
  return f;
}

Eigen::Matrix3d random_rotation(Random& rng) {
  const double u1 = rng.uniform(), u2 = rng.uniform(), u3 = rng.uniform();
  const double a = std::sqrt(1.0 - u1), b = std::sqrt(u1);
  const double t2 = 2.0 * std::numbers::pi * u2, t3 = 2.0 * std::numbers::pi * u3;
  const Eigen::Quaterniond q(b * std::cos(t3), a * std::sin(t2), a * std::cos(t2), b * std::sin(t3));
  return q.normalized().toRotationMatrix();
}

}  // namespace dem
