// What the bond tests share (tests/test_bonds*.cpp): the bond settings of
// docs/reference/VERIFICATION.md's table and a Table 1 grain.
#pragma once
#include "core/particles.h"
#include "effects/bonds/bond_settings.h"

namespace dem::bond_test {

// docs/reference/VERIFICATION.md's table: bond radius R = 1 mm, sigma_c = tau_c = 10 MPa, kn_b = ks_b = 1e12.
inline BondSettings table_settings() {
  BondSettings s;
  s.radius_ratio = 1.0;  // grains of 1 mm: the bond radius is 1 mm
  s.normal_stiffness = 1e12;
  s.shear_stiffness = 1e12;
  s.tensile_strength = 1e7;
  s.shear_strength = 1e7;
  return s;
}

inline ParticleSpec grain(const Vec3& x, double r) {
  ParticleSpec s;
  s.position = x;
  s.radius = r;
  s.density = 2650;
  s.kn = s.ks = 4e6;
  s.friction = 0.5;
  return s;
}

}  // namespace dem::bond_test
