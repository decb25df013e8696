// State rebuild from snapshots + events; the rules are in replay_state.h.
#include "replay_state.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace dem::replay {

using events::EventKind;
using events::ParticleStatus;

ReplayState state_from_snapshot(const events::SnapshotInfo& info,
                                const std::vector<events::SnapshotParticle>& particles,
                                const std::vector<events::SnapshotBond>& bonds) {
  ReplayState s;
  s.step = s.base_snapshot = info.step;
  for (const auto& p : particles)
    s.particles.emplace(p.id, ParticleState{p.id, p.x, p.y, p.z, p.radius, p.status,
                                            p.status == ParticleStatus::softened});
  for (const auto& b : bonds) s.bonds.insert(bond_key(b.a, b.b));
  return s;
}

namespace {
[[noreturn]] void refuse(const events::Event& e, const std::string& why) {
  throw events::LogError("events id " + std::to_string(e.id) + " (" + std::string(events::kind_name(e.kind)) +
                         " at step " + std::to_string(e.step) + "): " + why +
                         "; the log is damaged or was not written by dem-sim");
}
ParticleState& live(ReplayState& s, const events::Event& e) {
  auto it = s.particles.find(e.particle);
  if (it == s.particles.end()) refuse(e, "particle " + std::to_string(e.particle) + " is not live");
  return it->second;
}
}  // namespace

void apply_event(ReplayState& s, const events::Event& e) {
  ++s.events_applied;
  switch (e.kind) {
    case EventKind::crush:
      live(s, e).crushed = true;
      s.crushed_ids.insert(e.particle);
      break;
    case EventKind::particle_remove: {
      live(s, e);
      s.particles.erase(e.particle);
      for (auto it = s.bonds.begin(); it != s.bonds.end();)
        it = (it->first == e.particle || it->second == e.particle) ? s.bonds.erase(it) : std::next(it);
      break;
    }
    case EventKind::fragment_insert:
      if (s.particles.count(e.particle)) refuse(e, "particle " + std::to_string(e.particle) + " is already live");
      if (!(std::isfinite(e.x) && std::isfinite(e.y) && std::isfinite(e.z) && e.radius > 0 && std::isfinite(e.radius)))
        refuse(e, "a fragment needs a finite position and a positive radius");
      s.particles[e.particle] = ParticleState{e.particle, e.x, e.y, e.z, e.radius, ParticleStatus::fragment, false};
      break;
    case EventKind::stiffness_reduce:
      live(s, e).status = ParticleStatus::softened;
      break;
    case EventKind::bond_break:
      if (!s.bonds.erase(bond_key(e.particle, e.other)))
        refuse(e, "no live bond between particles " + std::to_string(e.particle) + " and " + std::to_string(e.other));
      break;
  }
}

void apply_events(ReplayState& s, const std::vector<events::Event>& events, std::int64_t up_to_step) {
  for (const auto& e : events)
    if (e.step > s.step && e.step <= up_to_step) apply_event(s, e);
  s.step = std::max(s.step, up_to_step);
}

namespace {
// Index of the latest snapshot at or before step, or 0 (the earliest).
std::size_t base_index(const std::vector<events::SnapshotInfo>& snaps, std::int64_t step) {
  std::size_t k = 0;
  for (std::size_t i = 0; i < snaps.size(); ++i)
    if (snaps[i].step <= step) k = i;
  return k;
}
}  // namespace

ReplayState state_at(const events::LogReader& log, std::int64_t step) {
  auto snaps = log.snapshots();
  if (snaps.empty()) throw events::LogError(log.path() + ": no snapshots; replay needs at least the step-0 snapshot");
  const auto& info = snaps[base_index(snaps, step)];
  ReplayState s = state_from_snapshot(info, log.snapshot_particles(info.step), log.snapshot_bonds(info.step));
  const auto events = log.events(step);
  for (const auto& e : events)
    if (e.step <= info.step && e.kind == EventKind::crush) s.crushed_ids.insert(e.particle);
  apply_events(s, events, step);
  return s;
}

void check_events(const events::LogReader& log) {
  const auto snaps = log.snapshots();
  if (snaps.empty()) throw events::LogError(log.path() + ": no snapshots; replay needs at least the step-0 snapshot");
  const auto& first = snaps.front();
  ReplayState s = state_from_snapshot(first, log.snapshot_particles(first.step), log.snapshot_bonds(first.step));
  const auto events = log.events();
  std::int64_t last = first.step;
  for (const auto& e : events) last = std::max(last, e.step);
  try {
    apply_events(s, events, last);
  } catch (const events::LogError& e) {
    throw events::LogError(log.path() + ": " + e.what());
  }
}

Replayer::Replayer(const events::LogReader& log) : log_(log), events_(log.events()), snaps_(log.snapshots()) {
  if (snaps_.empty()) throw events::LogError(log.path() + ": no snapshots; replay needs at least the step-0 snapshot");
  load_snapshot(0);
}

void Replayer::load_snapshot(std::size_t index) {
  const auto& info = snaps_[index];
  state_ = state_from_snapshot(info, log_.snapshot_particles(info.step), log_.snapshot_bonds(info.step));
  // skip the events the snapshot already holds
  next_event_ = 0;
  while (next_event_ < events_.size() && events_[next_event_].step <= info.step) {
    if (events_[next_event_].kind == EventKind::crush) state_.crushed_ids.insert(events_[next_event_].particle);
    ++next_event_;
  }
}

const ReplayState& Replayer::advance_to(std::int64_t step) {
  const std::size_t k = base_index(snaps_, step);
  if (step < state_.step || (snaps_[k].step > state_.step && snaps_[k].step <= step)) load_snapshot(k);
  while (next_event_ < events_.size() && events_[next_event_].step <= step) {
    if (events_[next_event_].step > state_.step) apply_event(state_, events_[next_event_]);
    ++next_event_;
  }
  state_.step = std::max(state_.step, step);
  return state_;
}

}  // namespace dem::replay
