// Small worlds for the physics tests: a few balls, optional walls, stepped by the real solver.
#pragma once
#include <memory>

#include "core/simulation.h"
#include "measure/measurements.h"
#include "walls/walls.h"

namespace dem::test {

inline ParticleSpec ball(const Vec3& x, double r, const Vec3& v = Vec3::Zero(), double k = 1e8,
                         double friction = 0, double density = 2800) {
  ParticleSpec s;
  s.position = x;
  s.velocity = v;
  s.radius = r;
  s.density = density;
  s.kn = k;
  s.ks = k;
  s.friction = friction;
  return s;
}

// A floor at z = 0 facing +z: infinitely stiff against the ball (ball's k alone counts).
inline Wall floor_wall(double kn = 1e30, double ks = 1e30, double friction = 0) {
  Wall w;
  w.name = "floor";
  w.axis = 2;
  w.side = 1;
  w.position = 0;
  w.kn = kn;
  w.ks = ks;
  w.friction = friction;
  return w;
}

inline std::unique_ptr<Simulation> make_sim(World w, double skin, double damping = 0,
                                            std::optional<double> dt = std::nullopt,
                                            double safety = 0.8) {
  SolverSettings s;
  s.skin = skin;
  s.local_damping = damping;
  s.dt_fixed = dt;
  s.dt_safety = safety;
  auto sim = std::make_unique<Simulation>(std::move(w), s);
  sim->initialise();
  return sim;
}

}  // namespace dem::test
