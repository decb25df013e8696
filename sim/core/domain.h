// A run split across processes (MPI ranks; distributed/slab_domain.h): which particles this
// process holds and how it trades with the others. The single process has no domain. With
// one, each process holds its own particles (Particles::owned(), in the order of their global
// keys) followed by ghosts, copies of the neighbours' particles within reach of the cut, and
// the simulation calls these at the points of the step where the processes must agree. Every
// result the log holds comes out as in the single process, bit for bit: a particle sums its
// pairs in the order of its partners' keys, and a sum over particles is formed in key order.
#pragma once
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "core/effect.h"
#include "core/world.h"
#include "integrate/time_step.h"

namespace dem {

class Domain {
 public:
  virtual ~Domain() = default;
  // Once, before the first lists: every process holds every particle, in the global order (the
  // single process's slots), and the effects' links; each keeps its own particles and its ghosts
  // (within reach of the cut for a Verlet list of this skin [m], and of the longest link), and the
  // links of its own particles (Effect::import_links).
  virtual void distribute(World& w, double skin, const std::vector<Effect*>& effects) = 0;
  // Before the contact stage: the ghosts' positions, velocities and spins from their owners.
  virtual void update_ghosts(World& w) = 0;
  // After the contact stage: keeps this step's wall-pair forces (a rebuild at the end of the step
  // clears the list's) for whole_wall_forces().
  virtual void keep_wall_forces(const World& w) = 0;
  // The walls' forces of the last contact stage, summed over every process's wall pairs in the
  // order of the single process's list, on the root (for the log's stresses). Each process's
  // World::wall_force is its own pairs' share: the platens move at a set speed, so only the
  // energy check's boundary work (a share, summed over processes where it is read) needs it.
  virtual std::vector<Vec3> whole_wall_forces(const World& w) = 0;
  // At a neighbour rebuild, before the lists are built: particles that crossed a cut go to
  // their new owner with their contacts' histories and the effects' links, and the ghosts are
  // chosen again. The old lists are rewritten for the new indices (they carry the histories into
  // the new lists); each effect gets the links of the particles now its own.
  virtual void migrate(World& w, const std::vector<Effect*>& effects) = 0;
  // Each particle's place in the global key order among those held here (VerletBuilder's order).
  virtual const std::vector<std::uint32_t>& key_order() const = 0;
  // The largest of each value over all processes (NaN if any process has a NaN).
  virtual void max_over_processes(double* values, int n) = 0;
  // The sum of each value over all processes, on every process (in rank order: for counts, and
  // for figures the log does not hold).
  virtual void sum_over_processes(double* values, int n) = 0;
  // `terms`: `columns` values for each owned particle, in its order. On the root, sums[c] is
  // column c added up over every particle in key order, as the single process adds it.
  virtual void sum_in_key_order(const std::vector<double>& terms, int columns, double* sums) = 0;
  // The time step: the smallest estimate of all processes, ties to the particle of lowest key.
  virtual TimeStepEstimate smallest(const TimeStepEstimate& here, const Particles& p) = 0;
  // The particles of every process (the one process's count).
  virtual std::size_t total_particles() const = 0;
  // The whole world as the single process holds it, particles in key order with their lists,
  // on the root process (rank 0); an empty world elsewhere. Every process must call it at the same step.
  virtual const World& gather(const World& w) = 0;
  // A checkpoint's whole state on the root: the world as gather() gives it but with every field
  // of both lists, and the Verlet list's reference positions in key order (elsewhere: empty).
  virtual std::pair<World, std::vector<Vec3>> gather_state(const World& w, const std::vector<Vec3>& x_ref) = 0;
  // Resuming: every process holds the whole state of a checkpoint (the single process's, its
  // reference positions x_ref, the effects' links); each keeps its share of it, lists, histories
  // and links as saved.
  virtual void distribute_loaded(World& w, std::vector<Vec3>& x_ref, double skin,
                                 const std::vector<Effect*>& effects) = 0;
  // Each link-holding effect's links (Effect::export_links) of every process, on the root, in
  // the indices of the whole world gather() gives and in its order; elsewhere empty records.
  // Every process must call it at the same step.
  virtual std::vector<LinkRecords> gather_links(const World& w, const std::vector<Effect*>& effects) = 0;
  // Each effect's values per particle (Effect::export_particle_data) for the whole world gather()
  // gives, in its order, on the root; elsewhere empty.
  virtual std::vector<std::vector<double>> gather_particle_data(const World& w,
                                                                const std::vector<Effect*>& effects) = 0;
  // Every process's `mine`, one after another in rank order, on every process.
  virtual std::vector<char> all_gather(const std::vector<char>& mine) = 0;
  // The particle set changes on some process (every process calls it at the same step): each
  // removes its own grains `removed` (indices here) and adds `added` (ids given), and then every
  // particle held, ghosts included, takes its place in the single process's new order (the
  // spatial sort of the whole set after the change, ties in the old order, new particles last),
  // so that the keys are again the single process's slots. Lists, links and values per particle
  // follow; the caller then rebuilds the lists (migrate() moves the grains that are now across a
  // cut).
  virtual void change_particles(World& w, const std::vector<Effect*>& effects, const std::vector<std::size_t>& removed,
                                const std::vector<ParticleSpec>& added) = 0;
  // Events of every process, on the root, in the single process's order: by `place` (the place
  // of what made each: its effect, or the crush whose release it logs) and then, for a bond's
  // break, by the keys of its two grains (the bond list's order); elsewhere emptied. Every
  // process calls it at the same point of the step.
  virtual void gather_events(const Particles& p, std::vector<events::Event>& events,
                             const std::vector<std::uint64_t>& place) = 0;
  // The root's text on every process (a stop reason that all must act on).
  virtual std::string from_root(const std::string& text) = 0;
  // Run-table facts on the traffic, at the end (every process calls it; the root's are whole).
  virtual void end_facts(std::vector<std::pair<std::string, std::string>>& facts) = 0;
  // Ends every process at once, with `why` on stderr: for a stop one process met alone (its
  // log failed, it ran out of memory) while the others wait for it in the step.
  [[noreturn]] virtual void abort_all(const std::string& why) = 0;
  virtual bool root() const = 0;
  virtual int processes() const = 0;
};

}  // namespace dem
