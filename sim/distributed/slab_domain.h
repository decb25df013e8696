// The run split across MPI ranks in slabs along z (core/domain.h; the plan is docs/MPI-PLAN.md):
// the sample is a column loaded along z, so each rank holds a layer of it. The cuts are set at
// the start so that each slab holds as many grains as the others, and move at a neighbour
// rebuild when one slab holds more than its share (rebalance); a particle belongs to the slab
// its centre is in at the last neighbour rebuild. Ghosts are the neighbours'
// particles within reach of the cut (twice the largest radius plus the skin, the longest pair
// the Verlet list holds); a pair across a cut is computed on both ranks from the same inputs,
// so both copies of its history stay equal without sending forces back.
#pragma once
#include <mpi.h>

#include <algorithm>
#include <cstdint>
#include <vector>

#include "core/domain.h"

namespace dem {

class SlabDomain final : public Domain {
 public:
  explicit SlabDomain(MPI_Comm comm);

  void distribute(World& w, double skin, const std::vector<Effect*>& effects) override;
  void update_ghosts(World& w) override;
  void keep_wall_forces(const World& w) override;
  std::vector<Vec3> whole_wall_forces(const World& w) override;
  void migrate(World& w, const std::vector<Effect*>& effects) override;
  const std::vector<std::uint32_t>& key_order() const override { return order_; }
  void max_over_processes(double* values, int n) override;
  void sum_over_processes(double* values, int n) override;
  void sum_in_key_order(const std::vector<double>& terms, int columns, double* sums) override;
  TimeStepEstimate smallest(const TimeStepEstimate& here, const Particles& p) override;
  std::size_t total_particles() const override { return total_; }
  const World& gather(const World& w) override;
  std::pair<World, std::vector<Vec3>> gather_state(const World& w, const std::vector<Vec3>& x_ref) override;
  void distribute_loaded(World& w, std::vector<Vec3>& x_ref, double skin, const std::vector<Effect*>& effects) override;
  std::vector<LinkRecords> gather_links(const World& w, const std::vector<Effect*>& effects) override;
  void gather_events(const Particles& p, std::vector<events::Event>& events,
                     const std::vector<std::uint64_t>& place) override;
  std::vector<std::vector<double>> gather_particle_data(const World& w, const std::vector<Effect*>& effects) override;
  std::vector<char> all_gather(const std::vector<char>& mine) override;
  void change_particles(World& w, const std::vector<Effect*>& effects, const std::vector<std::size_t>& removed,
                        const std::vector<ParticleSpec>& added) override;
  std::string from_root(const std::string& text) override;
  void end_facts(std::vector<std::pair<std::string, std::string>>& facts) override;
  [[noreturn]] void abort_all(const std::string& why) override;
  bool root() const override { return rank_ == 0; }
  int processes() const override { return size_; }

 private:
  int slab_of(double z) const { return slab_in(cuts_, z); }
  static int slab_in(const std::vector<double>& cuts, double z) {
    return static_cast<int>(std::upper_bound(cuts.begin(), cuts.end(), z) - cuts.begin());
  }
  // At a neighbour rebuild, before the grains move: when the fullest slab holds more than
  // kRebalanceAbove times the mean, the cuts move to the grain-count quantiles of z now, but not
  // so far that a grain would cross two cuts or a slab become thinner than the ghost layer
  // (then part of the way, and the rest at later rebuilds).
  void rebalance(const Particles& p);
  static constexpr double kRebalanceAbove = 1.1;
  // The cuts at the z quantiles of the sorted heights z: slabs of equal counts.
  std::vector<double> quantile_cuts(const std::vector<double>& z) const;
  // A grain of slab s at height z is a ghost of slab s - 1 / s + 1: within reach of that cut.
  // The one rule both the sender and the receiver of a ghost apply.
  bool ghost_below(int s, double z) const { return s > 0 && z < cuts_[s - 1] + ghost_width_; }
  bool ghost_above(int s, double z) const { return s + 1 < size_ && z >= cuts_[s] - ghost_width_; }
  // The cuts for grains at `at` (the whole world's positions): slabs of equal counts, and ghosts
  // within reach of a pair of the Verlet list and of the effects' longest link.
  void set_cuts(const Particles& all, const std::vector<Vec3>& at, double skin, const std::vector<Effect*>& effects);
  // From the whole world, in key order, keeps this slab's grains and its ghosts, by the slab
  // positions `at`, with their pairs in the lists and the effects' links; x_ref (if given) the
  // same way.
  void keep_share(World& w, const std::vector<Vec3>& at, std::vector<Vec3>* x_ref, const std::vector<Effect*>& effects);
  // Of `links` (by key, in any order, a link twice allowed), the links of the particles owned
  // here in indices here, in key order, each once, into `out`. Returns the first link whose
  // other particle is not held here, as text ("" if none): one longer than the ghost layer.
  std::string keep_links(const LinkRecords& links, std::size_t owned, LinkRecords& out) const;
  // `mine` from every rank to the root, one block after another in rank order (at[r]: where
  // rank r's begins); elsewhere empty.
  std::vector<char> gather_bytes(const std::vector<char>& mine, std::vector<int>& at);
  // Each effect's values per particle (`data`, by id) to its particles held here (owned; NaN for
  // the ghosts').
  void import_data(const std::vector<Effect*>& effects, const std::vector<ParticleRecords>& data,
                   const Particles& p) const;
  // The whole world to the root in key order (gathered_), with every field of the lists and
  // the reference positions (into whole_ref) when x_ref is given.
  void collect(const World& w, const std::vector<Vec3>* x_ref, std::vector<Vec3>* whole_ref);
  // Makes `mine` (owned particles in key order, with their keys) the particles held here,
  // ghosts chosen again and appended, and sets the keys' order.
  void choose_ghosts(Particles mine, std::vector<std::uint64_t> keys, World& w);
  // Sends out[0] to rank - 1 and out[1] to rank + 1; in[0] receives what rank - 1 sent here,
  // in[1] what rank + 1 sent.
  void exchange(const std::vector<char> (&out)[2], std::vector<char> (&in)[2]);
  // order_ from key_: each particle's place in key order among those held here.
  void set_places();
  // The local index of a key held here, or -1.
  std::int64_t local_of(std::uint64_t key) const { return key < local_at_.size() ? local_at_[key] : -1; }

  MPI_Comm comm_;
  int rank_ = 0, size_ = 1;
  std::vector<double> cuts_;  // [m] slab r is [cuts_[r-1], cuts_[r]) along z, the end slabs open
  double ghost_width_ = 0;    // [m]
  std::size_t total_ = 0;
  std::size_t ghosts_ = 0;  // held here now
  std::vector<std::uint64_t> key_;    // each local particle's global key (its single-process slot)
  std::vector<std::uint32_t> order_;  // each local particle's place in key order among those here
  std::vector<std::int32_t> local_at_;  // each key's local index, -1 if not held here (set_places)
  // [0] towards rank - 1, [1] towards rank + 1: the owned particles that are ghosts there (in key
  // order), and the local ghosts that came from there (in the order it sends them).
  std::vector<std::uint32_t> send_[2], recv_[2];
  World gathered_;
  // The last contact stage's wall pairs: (key, wall, force on the particle), in list order.
  struct WallPush {
    std::uint64_t key;
    std::uint64_t wall;
    Vec3 f;
  };
  std::vector<WallPush> wall_pushes_;
  std::vector<double> scratch_send_, scratch_recv_;  // kept between calls: no fresh pages each time
  // Traffic since the start: bytes this rank sent, messages it took part in (a collective once),
  // grains that left it, steps (ghost updates).
  double sent_bytes_ = 0, messages_ = 0, migrated_ = 0, steps_ = 0;
  std::int64_t rebalances_ = 0;  // times the cuts moved
  void count(double bytes, double messages = 1) { sent_bytes_ += bytes, messages_ += messages; }
};

}  // namespace dem
