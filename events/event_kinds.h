// The event kinds of the run log, declared once. Each kind has a stable code (never reused)
// and the text stored in events.kind; writer, reader, replay and analysis all use this table.
#pragma once
#include <cstdint>
#include <optional>
#include <string_view>

namespace dem::events {

enum class EventKind : std::uint8_t {
  crush = 1,             // a grain met its crushing criterion; value = sigma_ch [Pa], force = F_max [N]
  bond_break = 2,        // a parallel bond broke; particle/other = its grains, value = the stress that broke it [Pa], mode = tension|shear|compression
  fragment_insert = 3,   // a fragment was inserted; particle = the new id, other = the parent id
  particle_remove = 4,   // a particle left the simulation (removed after crushing); mass = its mass [kg]
  stiffness_reduce = 5,  // a grain was softened; value = the factor its kn, ks were divided by
};

inline constexpr EventKind kAllEventKinds[] = {EventKind::crush, EventKind::bond_break,
                                               EventKind::fragment_insert, EventKind::particle_remove,
                                               EventKind::stiffness_reduce};

constexpr std::string_view kind_name(EventKind k) {
  switch (k) {
    case EventKind::crush: return "crush";
    case EventKind::bond_break: return "bond_break";
    case EventKind::fragment_insert: return "fragment_insert";
    case EventKind::particle_remove: return "particle_remove";
    case EventKind::stiffness_reduce: return "stiffness_reduce";
  }
  return "unknown";
}

inline std::optional<EventKind> kind_from_name(std::string_view s) {
  for (EventKind k : kAllEventKinds)
    if (kind_name(k) == s) return k;
  return std::nullopt;
}

// Status of a live particle, as stored in snapshots (snapshot_particles.status).
enum class ParticleStatus : std::uint8_t {
  intact = 0,    // an original grain, never broken
  fragment = 1,  // inserted by a crush in fragments mode
  softened = 2,  // crushed in soften mode: stiffness reduced, never breaks again
};

}  // namespace dem::events
