// The Potyondy-Cundall (2004) parallel bond: a disc of cement of radius R between two grains,
// acting in parallel with their contact spring. Its force and moment are updated incrementally
// from the relative motion at the bond, and it breaks once its largest tensile, shear or
// (optionally) compressive stress reaches the strength. A law is a plain struct (STYLE 1): the
// loop over bonds (parallel_bonds.cpp) feeds it kinematics and keeps its state.
#pragma once
#include <cmath>
#include <cstdint>
#include <type_traits>
#include <numbers>

#include "core/vec.h"

namespace dem {

// Section of a bond of radius R: area, second moment (bending) and polar moment (twist).
struct BondSection {
  double R = 0;  // [m]
  double A = 0;  // [m^2]   pi R^2
  double I = 0;  // [m^4]   pi R^4 / 4
  double J = 0;  // [m^4]   pi R^4 / 2
  static BondSection of(double R) {
    const double A = std::numbers::pi * R * R;
    return {R, A, 0.25 * A * R * R, 0.5 * A * R * R};
  }
};

// Stiffness per unit area [N/m^3] (kappa in the paper; PFC's kn_b, ks_b).
struct BondStiffness {
  double kn = 0, ks = 0;
};

// What a bond carries, in its current frame (normal n from grain a towards grain b). Every field
// is the bond's action on grain b; grain a receives the opposite. Kept together (array of
// structs) because every step reads and writes all of it for each bond.
struct BondState {
  double fn = 0;              // [N] normal force, > 0 in compression (pushes b away from a)
  Vec3 fs = Vec3::Zero();     // [N] shear force on b, normal to n
  double mn = 0;              // [N m] twisting moment on b, about n
  Vec3 ms = Vec3::Zero();     // [N m] bending moment on b, normal to n
  double length = 0;          // [m] centre distance at the last update
};

// For checkpoints (core/state_io.h).
template <class V, class S>
  requires std::is_same_v<std::remove_const_t<S>, BondState>
void visit_state(V& v, S& s) {
  v(s.fn), v(s.fs), v(s.mn), v(s.ms), v(s.length);
}

// Geometry and relative motion of the two grains this step.
struct BondKinematics {
  Vec3 n;          // unit normal from a towards b
  double length;   // [m] centre distance
  Vec3 v_rel;      // [m/s] velocity of b's point at the bond minus a's (lever arms included)
  Vec3 w_rel;      // [rad/s] w_b - w_a
  double spin_n;   // [rad/s] mean spin of the pair about n (rigid twist of the bond frame)
};

// The largest stresses in the bond's cross-section (beam theory at its rim).
struct BondStresses {
  double tensile = 0;      // [Pa] -Fn/A + |Ms| R/I
  double shear = 0;        // [Pa] |Fs|/A + |Mn| R/J
  double compressive = 0;  // [Pa]  Fn/A + |Ms| R/I
};

struct ParallelBond {
  // Brings the stored vector v (normal to the old n) into the plane normal to the new n and
  // turns it with the pair's twist, keeping its size: a rigid motion of the pair must not load
  // the bond (objectivity).
  static void to_new_frame(Vec3& v, const Vec3& n, double twist) {
    const double size2 = v.squaredNorm();
    if (size2 == 0) return;
    v -= v.dot(n) * n;
    v += twist * n.cross(v);
    const double new2 = v.squaredNorm();
    if (new2 > 0) v *= std::sqrt(size2 / new2);
  }

  // One step dt of the incremental update (P&C 2004 eqs. 5-6):
  //   dFn = kn A dUn, dFs = -ks A dUs, dMn = -ks J dthn, dMs = -kn I dths.
  // The normal increment dUn is the change of the centre distance since the last step. That is
  // the exact integral of the normal relative velocity (the lever terms w x r have no normal
  // part), so a rigid rotation leaves Fn untouched instead of drifting by O(d (w dt)^2) a step.
  static void update(const BondKinematics& k, const BondSection& s, const BondStiffness& kb,
                     double dt, BondState& b) {
    const double twist = k.spin_n * dt;
    to_new_frame(b.fs, k.n, twist);
    to_new_frame(b.ms, k.n, twist);

    b.fn += kb.kn * s.A * (b.length - k.length);
    b.length = k.length;
    const Vec3 v_t = k.v_rel - k.v_rel.dot(k.n) * k.n;
    b.fs -= (kb.ks * s.A * dt) * v_t;
    const double dth_n = k.w_rel.dot(k.n) * dt;
    const Vec3 dth_s = k.w_rel * dt - dth_n * k.n;
    b.mn -= kb.ks * s.J * dth_n;
    b.ms -= (kb.kn * s.I) * dth_s;
  }

  // True when the bond is certainly below both strengths (sigma: the tensile strength, or the
  // compressive one if lower; tau: the shear strength), from upper bounds of its stresses
  // without square roots (|v| <= |x|+|y|+|z|) or divisions (I = A R^2/4, J = A R^2/2, so each
  // bound times A R is R |F| + 4 |Ms| or R |Fs| + 2 |Mn|): nearly every bond of a sample is far
  // from its strength, and this settles it cheaply.
  static bool surely_intact(const BondState& b, const BondSection& s, double sigma, double tau) {
    const double AR = s.A * s.R;
    return s.R * std::abs(b.fn) + 4 * b.ms.cwiseAbs().sum() < sigma * AR &&
           s.R * b.fs.cwiseAbs().sum() + 2 * std::abs(b.mn) < tau * AR;
  }

  static BondStresses stresses(const BondState& b, const BondSection& s) {
    const double bend = b.ms.norm() * s.R / s.I;
    return {-b.fn / s.A + bend, b.fs.norm() / s.A + std::abs(b.mn) * s.R / s.J, b.fn / s.A + bend};
  }

  // Elastic energy stored in the bond's springs [J].
  static double energy(const BondState& b, const BondSection& s, const BondStiffness& kb) {
    return 0.5 * (b.fn * b.fn / (kb.kn * s.A) + b.fs.squaredNorm() / (kb.ks * s.A) +
                  b.mn * b.mn / (kb.ks * s.J) + b.ms.squaredNorm() / (kb.kn * s.I));
  }
};

}  // namespace dem
