// An effect is a piece of physics a scene can switch on (gravity, bonds, crushing...). It
// subscribes to the stages of the step it needs by overriding them; the loop only ever calls
// the effects the scene built, so an effect that is off costs nothing. Effects never call back
// into the simulation or into each other: what one changes in the particle set it hands back
// as StepChanges, and the simulation applies it once and tells every effect.
#pragma once
#include <cstdint>
#include <iosfwd>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "core/world.h"
#include "log_records.h"

namespace dem {

class Domain;
class StateReader;
class StateWriter;

// What the "checks" stage changed, for the simulation to apply after it (Simulation::apply).
struct StepChanges {
  // Particles that leave (indices now); the survivors keep their order.
  std::vector<std::size_t> removed;
  // New particles, appended in this order after the removals, each with the id its
  // fragment_insert event names (ParticleSpec::id).
  std::vector<ParticleSpec> added;
  // Split across processes, a process removes and adds only its own grains (and their fragments):
  // whether some process's set changes this step, which every process knows (then all renumber
  // at once, Domain::change_particles), and the id the next particle gets once every process's
  // insertions are in.
  bool changed_somewhere = false;
  std::int64_t next_id = -1;
  // Particles that stay but lose every link an effect holds to them (soften mode deletes a
  // grain's bonds), in this order.
  std::vector<std::size_t> released;
  // For each released particle, the place of its crush among this step's crushes (split across
  // processes, the order of the bond breaks its release logs: core/domain.h).
  std::vector<std::size_t> released_crush;
  // Some particle's kn, ks or friction changed: the contacts' springs and the time step follow.
  bool springs = false;

  bool empty() const {
    return removed.empty() && added.empty() && released.empty() && !springs && !changed_somewhere;
  }
};

// Links an effect holds between two particles (bonds), named by the particles' keys instead of
// their indices: how they travel in a run split across processes (core/domain.h), with the
// particles they join, and how the root gathers them into the whole world. `a` is the lower key;
// each link's state is `words` doubles.
struct LinkRecords {
  std::uint32_t words = 0;
  std::vector<std::uint64_t> a, b;
  std::vector<double> state;

  std::size_t size() const { return a.size(); }
  void add(std::uint64_t ka, std::uint64_t kb, const double* s) {
    a.push_back(ka), b.push_back(kb);
    state.insert(state.end(), s, s + words);
  }
};

// Values an effect keeps per particle (the crushing strengths), named by the particles' ids: how
// they travel with the particles in a run split across processes. `words` doubles a particle.
struct ParticleRecords {
  std::uint32_t words = 0;
  std::vector<std::int64_t> id;
  std::vector<double> value;

  std::size_t size() const { return id.size(); }
  void add(std::int64_t i, const double* v) {
    id.push_back(i);
    value.insert(value.end(), v, v + words);
  }
};

// Run-table facts as key/value text, in the order they are recorded.
using RunFacts = std::vector<std::pair<std::string, std::string>>;

class Effect {
 public:
  virtual ~Effect() = default;
  virtual std::string name() const = 0;
  // Per-contact history this effect keeps: how many vectors per pair (ContactList::slots), and,
  // from the simulation when it is added, the index of its first among each pair's.
  virtual std::uint32_t contact_slots() const { return 0; }
  virtual void set_contact_slot(std::uint32_t /*first*/) {}
  // True when after_step reads each particle's largest contact normal force
  // (ContactList::largest_fn), which the contact stage then fills as it sums the forces.
  virtual bool reads_largest_normal_force() const { return false; }
  // Stage "forces": after contact and wall forces, before integration.
  virtual void add_forces(World&) {}
  // Stage "checks": after integration. Appends its events and what it changes in the particle
  // set; may change particle properties in place (then it says so in `changes`).
  virtual void after_step(World&, StepChanges& /*changes*/, std::vector<events::Event>&) {}
  // Time step: adds this effect's springs to each particle's translational and rotational
  // stiffness sums [N/m], [N m/rad].
  virtual void add_stiffness(const World&, std::vector<double>& /*k_trans*/,
                             std::vector<double>& /*k_rot*/) const {}
  // True when this effect's crush law will never break particle q (an end-zone grain, one below
  // the comminution limit): nothing caps its force, and the state check (run/state_checks.h)
  // holds it only to what no force can undo.
  virtual bool never_breaks(std::size_t /*q*/) const { return false; }
  // The particle set changed: old index -> new index, or -1 for a particle that left.
  virtual void on_particles_changed(World&, const std::vector<std::int64_t>& /*remap*/) {}
  // Drop every link this effect holds to particle p (StepChanges::released), appending an event
  // for each (bond_break with mode "soften").
  virtual void release_particle(World&, std::size_t /*p*/, std::vector<events::Event>&) {}
  // Elastic energy held in this effect's own springs [J] (the bonds'), for an energy budget.
  virtual double stored_energy(const World&) const { return 0; }
  // [J] The most work this effect's body forces can do on the particles over a run in a sample
  // of this height (gravity's m g H): the energy guard counts it as supplied.
  virtual double supplied_energy_bound(const World&, double /*height*/) const { return 0; }
  // Measurements for the log.
  virtual void fill_macro(const World&, events::MacroRow&) const {}
  virtual void fill_snapshot(const World&, std::vector<events::SnapshotBond>&) const {}
  // Its lines of `dem-sim check` (each "name             text\n", the name padded to 17).
  virtual void describe(std::ostream&) const {}
  // Run-table facts: when the run starts (settings and what building it found), and when it
  // ends (totals). A resumed run writes the end facts again, never the start ones.
  virtual void start_facts(RunFacts&) const {}
  virtual void end_facts(RunFacts&) const {}
  // A run split across processes (core/domain.h). An effect that holds links (link_words() > 0)
  // gives them up with `key` (index here -> key) in place of indices, and takes a set back whose
  // a and b are indices here, a the lower key, in the order of (key a, key b): the order its own
  // list keeps, so that every particle sums its links in the single process's order. A link
  // between an owned particle and a ghost is held on both processes, and a count or a sum of the
  // links counts it where its a is owned (Particles::owned()).
  virtual std::uint32_t link_words() const { return 0; }
  virtual void export_links(const std::vector<std::uint64_t>& /*key*/, LinkRecords& /*out*/) const {}
  virtual void import_links(const LinkRecords& /*in*/) {}
  // A link's state seen from its other end (when a new order of the keys swaps its a and b).
  virtual void reverse_link(double* /*state*/) const {}
  // The same for values per particle (particle_words() > 0): its values by id, for every particle
  // held here first, in their order, then for those this step's changes add; and a set back,
  // `words` a particle in the order of the particles held here, NaN for one whose values are not
  // here (a ghost's).
  virtual std::uint32_t particle_words() const { return 0; }
  virtual void export_particle_data(const Particles& /*p*/, ParticleRecords& /*out*/) const {}
  virtual void import_particle_data(const std::vector<double>& /*values*/) {}
  // The run is split across processes: an effect that must agree with the others on something
  // (crushing: which grains break this step, in what order) asks the domain.
  virtual void split_across(Domain* /*domain*/) {}
  // Checkpoints (core/state_io.h): everything this effect holds that changes during a run
  // (histories, per-particle data, random streams), so that a restart continues exactly.
  // Settings that come from the scene are not saved: the resumed run builds the effect from
  // the same scene. An effect without such state keeps these empty. load_state() gets the
  // restored world to check its per-particle data against (StateReader::require).
  virtual void save_state(StateWriter&) const {}
  virtual void load_state(StateReader&, const World&) {}
};

}  // namespace dem
