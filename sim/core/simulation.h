// The time-step loop. One step runs these stages, in order:
//   contacts  - linear contact forces of all Verlet pairs, then of all wall pairs
//   forces    - effects' forces (gravity, bonds...)
//   integrate - PFC's explicit central-difference update with local damping
//   walls     - walls move at their set velocity (strain control)
//   checks    - effects' checks (crushing, bond breaking); what they change in the particle set
//               is applied once, after all of them (apply)
//   rebuild   - the Verlet list, only when some particle moved more than half the skin
// Forces are summed per particle in a fixed order, so a run's results do not depend on the
// thread count.
#pragma once
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "core/domain.h"
#include "core/effect.h"
#include "core/step_phases.h"
#include "core/world.h"
#include "integrate/time_step.h"
#include "log_records.h"
#include "neighbour/verlet_builder.h"
#include "scene/scene.h"

namespace dem {

struct SolverSettings {
  double skin = 0;                 // [m] Verlet skin
  double local_damping = 0;        // PFC alpha; 0 is off
  double dt_safety = TimeStepSettings::kDefaultSafety;  // dt = safety * critical estimate
  std::optional<double> dt_fixed;  // [s] used as given when set
  // Mass scaling: the critical step never falls below the one of the initial state; a
  // particle that would need less (a small fragment, a grain gaining contacts) is made
  // heavier instead (integrate/time_step.h: hold_time_step).
  bool mass_scaling = false;
  // Keep the particles in space-filling-curve order (neighbour/spatial_order.h): sorted when the
  // simulation starts and whenever the particle set changes. Off for the sample generators,
  // whose callers read grain q at index q.
  bool spatial_sort = false;
  // After a crush, the Verlet list is updated around the grains that left instead of built
  // again (VerletBuilder::update_locally), and the spatial sort waits for a later rebuild.
  // Speed only, but another rounding than a build's (docs/CRUSHING.md: why it is off by default).
  bool local_updates = false;
};

// The settings' one field list, each with the scene key it comes from: it serves the checkpoint
// (in this order), the check that a checkpoint fits the scene it is resumed with, and that
// check's message, so a setting added here is saved and compared without more code. With two
// settings, v sees each field of both: v(key, a.field, b.field).
template <class V, class... S>
  requires(std::is_same_v<std::remove_const_t<S>, SolverSettings> && ...)
void visit_settings(V&& v, S&... s) {
  v("neighbour.skin_m", s.skin...);
  v("damping.local", s.local_damping...);
  v("timestep.safety_factor", s.dt_safety...);
  v("timestep.fixed_s", s.dt_fixed...);
  v("timestep.mass_scaling", s.mass_scaling...);
  v("neighbour.spatial_sort", s.spatial_sort...);
  v("neighbour.local_updates", s.local_updates...);
}

// The first setting in which `saved` and `wanted` differ, as "key = saved value against wanted
// value"; empty when they agree.
std::string differing_setting(const SolverSettings& saved, const SolverSettings& wanted);

// Thrown when the run goes numerically wrong; the run stops with "stopped: unstable".
class InstabilityError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// How the contact stage visits the Verlet pairs (sweep_contact_pairs in simulation.cpp): every
// pair, or first those near touching and then only those. The results are the same to the bit;
// only the time differs. Automatic: sparse when fewer than half the pairs touch at a rebuild.
enum class ContactSweep { automatic, dense, sparse };

// The sparse sweep's picks (sweep_contact_pairs in simulation.cpp), kept from step to step: each
// thread picks from its share of the list and runs the law over its own picks, and the shares
// follow the picks (balance_picks) so that the threads' loads stay even.
struct PickedPairs {
  std::vector<std::uint32_t> visit;        // a place per pair: thread s's picks at visit[from[s] ..)
  std::vector<std::ptrdiff_t> from, count;  // per thread of the last sweep: its share's first pair, its picks
  int team = 0;                            // the threads of the last sweep
  std::vector<std::ptrdiff_t> split;       // the next sweep's shares: thread s's [split[s], split[s + 1])
  std::vector<ContactList> chunks;         // per thread, kPickChunk entries: the law's consecutive copy of picks
};
// The picks a chunk holds: its entries (about 150 bytes each) stay in cache between the copies.
inline constexpr std::size_t kPickChunk = 512;

class Simulation {
 public:
  Simulation(World world, SolverSettings settings);

  void add_effect(std::unique_ptr<Effect> e);
  // Splits the run across processes (core/domain.h); before initialise(). Without one, this
  // process holds every particle.
  void set_domain(std::unique_ptr<Domain> d);
  // A simulation restored from a checkpoint (load_state) goes on split across processes: each
  // keeps its share of the state as saved (Domain::distribute_loaded).
  void split_loaded(std::unique_ptr<Domain> d);
  Domain* domain() const { return domain_.get(); }
  // The whole run as the single process holds it, for measurements and checks of the whole
  // (snapshots, the decisive state check): without a domain, this process's world; split across
  // processes, on the root, the world gathered in key order (Domain::gather) with every effect
  // holding its links and values per particle of the whole world until the view ends; elsewhere
  // an empty world. Every process takes it at the same step.
  // What the root's effects hold of their own while they hold the whole world's.
  struct Lent {
    std::vector<LinkRecords> links;  // by their place in key order
    std::vector<std::vector<double>> values;  // per particle held here
  };
  class WholeView {
   public:
    const World& world;
    WholeView(const WholeView&) = delete;
    WholeView& operator=(const WholeView&) = delete;
    ~WholeView();

   private:
    friend class Simulation;
    WholeView(const Simulation* s, const World& w, Lent own = {}) : world(w), sim_(s), own_(std::move(own)) {}
    const Simulation* sim_;  // the root's, to give the effects their own back; else null
    Lent own_;
  };
  WholeView whole();
  // Builds the neighbour lists and the time step; call once before stepping.
  void initialise();
  // One step. Throws InstabilityError when a particle's position or velocity is not finite or
  // it moved so far in one step that it could pass through a neighbour (half the smallest radius
  // of it and its partners; of all particles when the step is half the skin too, or split
  // across processes).
  void step();

  // Applies what the checks changed (StepChanges, core/effect.h): every effect drops its links
  // to the released particles (appending their events to `events`), the removed particles go,
  // the new ones are appended and their fragment_insert events completed; then lists,
  // histories and the time step are brought up to date once. step() calls it after the checks;
  // tests call it to apply a change they made by hand.
  void apply(const StepChanges& changes, std::vector<events::Event>& events);
  // The particle set changed (compact() and/or add()): lists, histories and time step are
  // brought up to date at once. remap: old index -> new index or -1 (empty if only appended).
  void particles_changed(const std::vector<std::int64_t>& remap);
  // Some particle's kn/ks/friction changed.
  void springs_changed();

  World& world() { return world_; }
  const World& world() const { return world_; }
  const SolverSettings& settings() const { return settings_; }
  const TimeStepEstimate& time_step_estimate() const { return estimate_; }
  const std::vector<Effect*>& effects() const { return effect_ptrs_; }
  // Events the checks produced since the last take_events().
  std::vector<events::Event> take_events();
  int neighbour_builds() const { return builder_.builds(); }
  int neighbour_local_updates() const { return builder_.local_updates(); }
  // For tests and benchmarks: the contact sweep fixed (or automatic again), from the next step.
  void set_contact_sweep(ContactSweep s);
  bool sparse_contact_sweep() const { return sparse_sweep_; }
  // Sums each stage's wall time into `times` from now on (nullptr: off, the default).
  void time_phases(PhaseTimes* times) { phase_times_ = times; }
  // Positions at the last neighbour rebuild (one per particle; memory accounting, tests).
  const std::vector<Vec3>& reference_positions() const { return builder_.reference_positions(); }

  // Checkpoints (core/simulation_state.cpp): the complete dynamic state as bytes - world,
  // Verlet list with its reference positions, time-step estimate and every effect's state -
  // so that a simulation restored from it takes exactly the steps the saved one would have.
  // Call between steps (after take_events()). Split across processes, every process calls it
  // and the root gets the whole state, the bytes the single process saves (but for the rounding
  // of the energy sums); the others get "".
  std::string save_state() const;
  // Restores a state from save_state() into a simulation with the same settings and the same
  // effects in the same order (built from the same scene). Throws CheckpointError for a blob
  // that does not fit: corrupt, from another build, or from a scene with other effects (if an
  // effect's own block is refused, the simulation is left half-restored: discard it).
  void load_state(std::string_view state);
  // The solver settings and world saved in a state, to build the simulation it came from
  // (then add the scene's effects and call load_state()).
  static std::pair<SolverSettings, World> read_state_world(std::string_view state);

 private:
  void rebuild(const std::vector<std::int64_t>& remap);
  // With spatial_sort: reorders the particles (effects are told) and returns `remap` followed
  // by the reordering, for the lists built before both; else returns `remap`.
  std::vector<std::int64_t> sort_particles(const std::vector<std::int64_t>& remap);
  void update_time_step();
  // The contact stage: every contact's law over dt, the forces and moments summed per particle
  // and per wall.
  void contact_and_wall_forces(double dt);
  void take_min_radius();
  // Split across processes, every process: the whole world's links and values per particle
  // (Domain::gather_links, gather_particle_data) to the root, whose effects take them (after
  // Domain::gather); on the root, what they held of their own, for give_back().
  // (Const: they change the effects, not the simulation, and end as they began.)
  Lent lend_whole() const;
  void give_back(const Lent& own) const;
  std::string state_bytes(const World& w, const VerletBuilder& b) const;

  World world_;
  SolverSettings settings_;
  VerletBuilder builder_;
  TimeStepEstimate estimate_;
  double step_floor_ = 0;  // [s] mass scaling: the initial critical step, held from then on
  std::vector<std::unique_ptr<Effect>> effects_;
  std::vector<Effect*> effect_ptrs_;
  std::vector<events::Event> events_;
  std::unique_ptr<Domain> domain_;
  std::uint32_t contact_slots_ = 0;  // the effects' per-contact history vectors, per pair
  bool largest_fn_read_ = false;     // some effect reads ContactList::largest_fn: the contact stage fills it
  std::vector<std::uint32_t> wall_of_pair_;  // the wall pairs' walls, widened for the wall sweep (each step)
  // The contact sweep's choice and scratch (sweep_contact_pairs in simulation.cpp).
  void choose_contact_sweep();
  ContactSweep contact_sweep_ = ContactSweep::automatic;
  bool sparse_sweep_ = false;
  PickedPairs picked_;
  double max_disp2_ = 0;  // [m^2] largest squared displacement since the last rebuild
  // With spatial_sort: the particles local updates appended since the last sort, at the end of
  // the arrays, away from their neighbours. A rebuild sorts once they are a 32nd of all: scene 2's
  // builds took 18 ms with a sort and 13 without (session 19), and a few fragments out of place
  // cost the sweeps little.
  std::size_t unsorted_ = 0;
  // apply()'s change by a local update of the lists, when every new particle lies inside one
  // that left; false, changing nothing, otherwise.
  bool update_locally(const StepChanges& ch, const std::vector<std::int64_t>& remap,
                      const std::vector<Vec3>& removed_x, const std::vector<double>& removed_r);
  // A step past half the smallest radius of all: the particles that took one (their ids: the
  // step's changes may renumber them), judged at the end of the step by the radii of their
  // partners then. fast_steps throws at once when the step is past half the skin as well, or
  // the run is split across processes.
  struct FastStep {
    std::int64_t id;
    double step;  // [m]
  };
  std::vector<FastStep> fast_steps(double largest) const;
  void judge_fast_steps(const std::vector<FastStep>& fast);
  // [m] the smallest radius, taken at every rebuild and local update (radii change only with the
  // particle set, and every change does one of them): the per-step guard's scale.
  double min_radius_ = 0;
  PhaseTimes* phase_times_ = nullptr;
};

}  // namespace dem
