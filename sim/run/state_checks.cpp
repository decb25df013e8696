// The run's state checks; see state_checks.h.
#include "run/state_checks.h"

#include <algorithm>
#include <sstream>

#include "core/simulation.h"
#include "walls/walls.h"

namespace dem {

namespace {
std::size_t smaller_of(const Particles& p, std::size_t a, std::size_t b) { return p.radius[a] <= p.radius[b] ? a : b; }
}  // namespace

bool UncappedBodies::operator()(std::size_t q) const {
  if (p.status[q] == ParticleStatus::fragment || p.status[q] == ParticleStatus::softened) return true;
  return std::any_of(effects.begin(), effects.end(), [q](const Effect* e) { return e->never_breaks(q); });
}

double pair_overlap_limit(const UncappedBodies& uncapped, std::size_t a, std::size_t b) {
  const Particles& p = uncapped.p;
  const std::size_t s = smaller_of(p, a, b);
  if (!uncapped(a) && !uncapped(b)) return kMaxRunOverlap * p.radius[s];
  return p.radius[a] + p.radius[b] - kMinCrushedCentreDistance * p.radius[s];
}

double wall_overlap_limit(const UncappedBodies& uncapped, std::size_t q) {
  return (uncapped(q) ? kMaxCrushedWallOverlap : kMaxRunOverlap) * uncapped.p.radius[q];
}

void check_state(const World& w, const BoxGeometry& box, std::optional<double> end_strain,
                 const std::vector<Effect*>& effects, std::optional<double> grains_volume) {
  std::ostringstream m;
  m << "unstable: at step " << w.step << " ";
  auto fail = [&](const std::string& hint) {
    m << "; " << hint;
    throw InstabilityError(m.str());
  };
  const char* too_large = "the time step or the platen speed is too large for this scene";
  const char* too_far = "the grains cannot take this strain at this platen speed, or the time step is too large";
  const double h = platen_height(w);
  if (!(h > 0)) {
    m << "the platens have crossed (height " << h << " m)";
    fail(too_large);
  }
  const double strain = axial_strain(w, box);
  if (end_strain && strain > *end_strain * (1 + kEndStrainOvershoot)) {
    m << "the strain is " << strain << ", past the end strain " << *end_strain << " by more than "
      << kEndStrainOvershoot * 100 << " %";
    fail(too_large);
  }
  const Particles& p = w.particles;
  const UncappedBodies uncapped{p, effects};
  for (std::size_t q = 0; q < p.size(); ++q)
    for (const Wall& wall : w.walls) {
      const double overlap = p.radius[q] - wall.distance(p.x[q]);
      if (overlap <= kMaxRunOverlap * p.radius[q]) continue;  // within every limit; asks no effect
      const double limit = wall_overlap_limit(uncapped, q);
      if (overlap > limit) {
        m << "particle " << p.id[q] << " overlaps the " << wall.name << " wall by " << overlap / p.radius[q]
          << " of its radius" << (overlap > p.radius[q] ? " (its centre is outside the box)" : "")
          << ", more than " << limit / p.radius[q];
        fail(too_far);
      }
    }
  const double porosity = 1 - grains_volume.value_or(p.volume()) / (box.lx * box.ly * h);
  if (!(porosity > 0 && porosity < 1)) {
    m << "the porosity is " << porosity << " (the grains' volume against the box's)";
    fail(too_far);
  }
  const ContactList& c = w.contacts;
  for (std::size_t k = 0; k < c.size(); ++k) {
    const std::uint32_t a = c.i[k], b = c.j[k];
    const std::size_t smaller = smaller_of(p, a, b);
    const double r = p.radius[smaller];
    const double overlap = p.radius[a] + p.radius[b] - (p.x[b] - p.x[a]).norm();
    if (overlap <= kMaxRunOverlap * r) continue;  // within every limit; asks no effect
    const double limit = pair_overlap_limit(uncapped, a, b);
    if (overlap > limit) {
      m << "particles " << p.id[a] << " and " << p.id[b] << " overlap by " << overlap / r
        << " of the smaller radius, more than " << limit / r
        << (uncapped(a) || uncapped(b) ? " (a crushed or unbreakable body, its centre has reached the other's)" : "");
      fail(too_far);
    }
  }
}

}  // namespace dem
