// [gravity]: its parse, its line of `dem-sim check` and the bound on the work it can do.
#include "effects/gravity/gravity.h"

#include <algorithm>
#include <ostream>

#include "scene/toml_reader.h"

namespace dem {

std::shared_ptr<const EffectSettings> parse_gravity(TomlReader& t) {
  auto g = std::make_shared<GravitySettings>();
  const auto a = t.vector3("acceleration_m_s2");
  if (!a) t.fail("acceleration_m_s2", "missing (e.g. [0, 0, -9.81])");
  g->acceleration = *a;
  t.reject_unknown();
  return g;
}

double Gravity::supplied_energy_bound(const World& w, double height) const {
  // Every grain falling the whole height (at least 1 mm, for a scene without a sample height).
  double mass = 0;
  for (double m : w.particles.mass) mass += m;
  return mass * g_.norm() * std::max(height, 1e-3);
}

void Gravity::describe(std::ostream& out) const {
  out << "gravity          (" << g_[0] << ", " << g_[1] << ", " << g_[2] << ") m/s^2\n";
}

}  // namespace dem
