// An effect is a piece of physics a scene can switch on (gravity, bonds, crushing...). It
// subscribes to the stages of the step it needs by overriding them; the loop only ever calls
// the effects the scene built, so an effect that is off costs nothing.
#pragma once
#include <string>
#include <vector>

#include "core/world.h"
#include "log_records.h"

namespace dem {

class Simulation;
class StateReader;
class StateWriter;

class Effect {
 public:
  virtual ~Effect() = default;
  virtual std::string name() const = 0;
  // Stage "forces": after contact and wall forces, before integration.
  virtual void add_forces(World&) {}
  // Stage "checks": after integration. May change the particle set through the simulation
  // (which then brings lists and time step up to date) and appends its events.
  virtual void after_step(Simulation&, std::vector<events::Event>&) {}
  // Time step: adds this effect's springs to each particle's translational and rotational
  // stiffness sums [N/m], [N m/rad].
  virtual void add_stiffness(const World&, std::vector<double>& /*k_trans*/,
                             std::vector<double>& /*k_rot*/) const {}
  // The particle set changed: old index -> new index, or -1 for a particle that left.
  virtual void on_particles_changed(World&, const std::vector<std::int64_t>& /*remap*/) {}
  // Drop every link this effect holds to particle p (soften mode deletes a grain's bonds),
  // appending an event for each (bond_break with mode "soften").
  virtual void release_particle(World&, std::size_t /*p*/, std::vector<events::Event>&) {}
  // Elastic energy held in this effect's own springs [J] (the bonds'), for an energy budget.
  virtual double stored_energy(const World&) const { return 0; }
  // Measurements for the log.
  virtual void fill_macro(const World&, events::MacroRow&) const {}
  virtual void fill_snapshot(const World&, std::vector<events::SnapshotBond>&) const {}
  // Checkpoints (core/state_io.h): everything this effect holds that changes during a run
  // (histories, per-particle data, random streams), so that a restart continues exactly.
  // Settings that come from the scene are not saved: the resumed run builds the effect from
  // the same scene. An effect without such state keeps these empty. load_state() gets the
  // restored world to check its per-particle data against (StateReader::require).
  virtual void save_state(StateWriter&) const {}
  virtual void load_state(StateReader&, const World&) {}
};

}  // namespace dem
