// The sample's state at any step, rebuilt from the log alone: the latest snapshot at or before
// the step plus the events after it. This is the event-sourcing contract of DESIGN.md; the
// test against the solver's own state calls state_at() directly.
//
// Rules (in event id order, for events with snapshot step < event step <= target step):
//   crush            the live particle is marked crushed (it stays live until particle_remove)
//   particle_remove  the live particle leaves, and with it every bond it had (logged or not)
//   fragment_insert  a particle `particle`, not live, appears at x, y, z (finite) with
//                    `radius` (> 0), status fragment
//   stiffness_reduce the live particle's status becomes softened
//   bond_break       the live bond (particle, other) is removed
// An event the rules cannot apply (an id that is not live, a second insert, a fragment at
// x = inf or of radius -1) throws LogError naming the event's id: the log is damaged or was
// not written by dem-sim, and nothing read from it can be trusted.
// A snapshot at step S holds the state after every event with step <= S. Snapshots carry no
// crush history, so a particle read from one counts as crushed when it is softened (the only
// crushed particles that stay live), and crushed_ids is always gathered from every crush event
// up to the step, before the base snapshot too. Positions are those of the base snapshot (or
// of the insertion): replay rebuilds who is live, their status and the bonds, not the motion.
#pragma once
#include <cstdint>
#include <map>
#include <set>
#include <utility>
#include <vector>

#include "log_reader.h"
#include "log_records.h"

namespace dem::replay {

struct ParticleState {
  std::int64_t id = 0;
  double x = 0, y = 0, z = 0, radius = 0;  // [m] at the base snapshot, or where inserted
  events::ParticleStatus status = events::ParticleStatus::intact;
  bool crushed = false;                    // crushed and still live (soften mode)
  bool operator==(const ParticleState&) const = default;
};

using BondKey = std::pair<std::int64_t, std::int64_t>;  // a < b
inline BondKey bond_key(std::int64_t a, std::int64_t b) { return a < b ? BondKey{a, b} : BondKey{b, a}; }

struct ReplayState {
  std::int64_t step = 0;           // every event with step <= this is applied
  std::int64_t base_snapshot = 0;  // step of the snapshot it started from
  std::map<std::int64_t, ParticleState> particles;  // live particles by id
  std::set<BondKey> bonds;                          // live bonds
  std::set<std::int64_t> crushed_ids;               // every particle crushed so far (live or not)
  std::size_t events_applied = 0;
};

// The state held by a snapshot.
ReplayState state_from_snapshot(const events::SnapshotInfo& info,
                                const std::vector<events::SnapshotParticle>& particles,
                                const std::vector<events::SnapshotBond>& bonds);

// Applies every event of the log from its first snapshot on: throws LogError for the first one
// the rules cannot apply (the tools call it before they read anything else from the events).
void check_events(const events::LogReader& log);

// Applies, in the order given, the events with state.step < step <= up_to_step; then
// state.step = up_to_step. Events must be in id order.
void apply_events(ReplayState& state, const std::vector<events::Event>& events, std::int64_t up_to_step);
void apply_event(ReplayState& state, const events::Event& e);

// The state at `step`: the latest snapshot at or before it (the earliest if none is), plus the
// events after it. Throws LogError for a log without snapshots.
ReplayState state_at(const events::LogReader& log, std::int64_t step);

// Walks forward through a log frame by frame without rereading it: loads the events once and
// jumps to a newer snapshot when one lies between the current step and the target.
class Replayer {
 public:
  explicit Replayer(const events::LogReader& log);
  // Moves to `step` (>= the current step; an earlier step restarts from a snapshot).
  const ReplayState& advance_to(std::int64_t step);
  const ReplayState& state() const { return state_; }
  const std::vector<events::Event>& events() const { return events_; }
  const std::vector<events::SnapshotInfo>& snapshots() const { return snaps_; }

 private:
  void load_snapshot(std::size_t index);
  const events::LogReader& log_;
  std::vector<events::Event> events_;
  std::vector<events::SnapshotInfo> snaps_;
  std::size_t next_event_ = 0;  // first event not applied yet
  ReplayState state_;
};

}  // namespace dem::replay
