// Viscous normal damping set by a coefficient of restitution, a law on a page: a dashpot beside
// each contact's normal spring, c = 2 beta sqrt(m* kn), with the damping ratio beta that makes a
// linear spring-dashpot collision rebound at e times its approach speed (Tsuji et al. 1992,
// LIGGGHTS' hooke with a restitution coefficient): beta = -ln e / sqrt(pi^2 + ln^2 e).
#pragma once
#include <cmath>
#include <numbers>

namespace dem {

struct NormalDashpot {
  // e in (0, 1]: 1 is no damping.
  static double damping_ratio(double e) {
    const double l = std::log(e);
    return -l / std::sqrt(std::numbers::pi * std::numbers::pi + l * l);
  }
  // [N s/m] for the contact's series stiffness kn [N/m] and its reduced mass m* [kg].
  static double coefficient(double beta, double m_eff, double kn) { return 2 * beta * std::sqrt(m_eff * kn); }
  // How much shorter a damped oscillator's stable explicit step is than the undamped 2 / omega:
  // (sqrt(1 + beta^2) - beta). The time step counts the spring as stiffer by 1 / factor^2.
  static double step_factor(double beta) { return std::sqrt(1 + beta * beta) - beta; }
};

}  // namespace dem
