// Linked cells + Verlet list. Builds the pair lists of contact/contact_list.h from positions,
// carrying every surviving pair's history over, and says when a rebuild is due: only when some
// particle has moved more than half the skin (or a wall and a particle together by the skin).
// Cells are sized from the median grain's reach; each particle scans the cells its own reach
// covers, so a 0.08 mm fragment beside 2 mm grains costs no more than a grain does (radius
// ratios to 25+).
#pragma once
#include <type_traits>
#include <vector>

#include "contact/contact_list.h"
#include "core/particles.h"
#include "walls/walls.h"

namespace dem {

class VerletBuilder {
 public:
  explicit VerletBuilder(double skin) : skin_(skin) {}
  double skin() const { return skin_; }

  // Rebuilds both lists. `remap` (old index -> new index or -1), if non-empty, maps the old
  // lists' particle indices after a change of the particle set. `order` (empty: the index) is
  // each particle's place in the order the pairs follow: a run split across processes
  // (core/domain.h) orders them by the particles' global keys, so that every particle sums its
  // pairs in the order the single process does. Pairs of two ghosts are left out, and wall
  // pairs are the owned particles' only (Particles::ghosts).
  void rebuild(const Particles& p, const std::vector<Wall>& walls, ContactList& contacts,
               WallContactList& wall_contacts, const std::vector<std::int64_t>& remap = {},
               const std::vector<std::uint32_t>& order = {});

  // After a change of the particle set that removed particles and appended new ones, each lying
  // inside one that left (a crushed grain's fragments), brings both lists up to date without a
  // search: the survivors keep their pairs, histories and reference positions; a new particle is
  // paired with those of its holder's partners (the holder's other new particles, and the new
  // ones of a partner that left too, among them) within the skin of it at the reference
  // positions, and its reference position is its holder's, moved by its offset from the holder.
  // Its sphere there lies inside the holder's, so every particle it can meet before the next
  // rebuild was the holder's partner: the list holds, as a built one does, every pair that can
  // touch before a particle moves half the skin from its reference (up to the rounding of the
  // containment, a part in 1e12 of the holder's radius). A left pair's place takes a new pair,
  // the others go at the end (ContactList: no order). Not split across processes.
  //   remap: old index -> new index or -1 (empty: nothing left); holder[k], holder_x[k]: the old
  //   index of the particle that held appended particle k (index p.size() - holder.size() + k)
  //   and its position when it left.
  void update_locally(const Particles& p, const std::vector<Wall>& walls, ContactList& contacts,
                      WallContactList& wall_contacts, const std::vector<std::int64_t>& remap,
                      const std::vector<std::uint32_t>& holder, const std::vector<Vec3>& holder_x);

  // Contact stiffness and friction of each pair from the particles' current properties
  // (after a grain's stiffness changes, without a rebuild).
  static void refresh_springs(const Particles& p, const std::vector<Wall>& walls,
                              ContactList& contacts, WallContactList& wall_contacts);

  // True when some pair could have come into contact unseen since the last rebuild.
  // max_disp2: the largest squared displacement of a particle since the last rebuild.
  bool rebuild_due(double max_disp2, const std::vector<Wall>& walls) const;

  const std::vector<Vec3>& reference_positions() const { return x_ref_; }
  // A run split across processes swaps in the reference positions of the particles it holds
  // (resuming a checkpoint) or of the whole world (saving one).
  std::vector<Vec3>& reference_positions() { return x_ref_; }
  // For checkpoints (core/state_io.h): the reference positions decide when the next rebuild
  // (and so the next time-step change) happens. The skin comes from the settings.
  template <class V, class B>
    requires std::is_same_v<std::remove_const_t<B>, VerletBuilder>
  friend void visit_state(V& v, B& b) {
    v(b.x_ref_), v(b.wall_ref_), v(b.builds_), v(b.local_updates_);
  }
  int builds() const { return builds_; }
  int local_updates() const { return local_updates_; }

  // The pair search's buffers, per thread, kept at their grown size from one rebuild to the
  // next (a fresh allocation each time grew by doubling, zero-filled and copied). Not state.
  struct SearchBuffers {
    std::vector<std::vector<std::uint64_t>> found;  // each thread's pairs, found[t][0 .. used[t])
    std::vector<std::size_t> used;
    std::vector<std::vector<std::uint32_t>> slot;   // per thread and particle i: where its next pair goes
  };

 private:
  double skin_;
  std::vector<Vec3> x_ref_;           // positions at the last rebuild
  std::vector<double> wall_ref_;      // wall positions at the last rebuild
  int builds_ = 0;
  int local_updates_ = 0;             // update_locally() calls
  SearchBuffers search_;
};

}  // namespace dem
