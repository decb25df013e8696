// Checkpoints of a Simulation: the complete dynamic state as one byte string (stored by the
// runner in the log's checkpoints table). Layout, in order:
//   "DEMCKPT" magic, format version (kStateFormat), the program version that wrote it,
//   solver settings, the world (particles, walls, both contact lists with their histories and
//   this step's results, clock, energy sums), the Verlet builder's reference positions,
//   the time-step estimate, the displacement since the last rebuild, then each effect as
//   (name, length-prefixed block of its own save_state()); last the checksum of all that
//   (state_checksum, 8 bytes).
// Restoring checks the checksum and then every size and index, so a corrupt blob is refused,
// never trusted.
// Bump kStateFormat whenever the layout changes (a field added to a visit_state() list).
#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>

#include "core/simulation.h"
#include "core/state_io.h"

namespace dem {

namespace {

constexpr std::array<char, 8> kMagic = {'D', 'E', 'M', 'C', 'K', 'P', 'T', '\0'};
constexpr std::uint32_t kStateFormat = 8;  // 2: mass scaling (settings, step floor); 3: its energy; 4: spatial sort; 5: bonds by field, no radius or failure stress; 6: no bond force scratch; 7: checksum; 8: local updates (setting, count, unsorted particles)

template <class V, class S>
  requires std::is_same_v<std::remove_const_t<S>, SolverSettings>
void visit_state(V& v, S& s) {
  visit_settings([&v](const char*, auto& field) { v(field); }, s);
}

// The shortest text that reads back as the value: exact, as a scene would write it.
std::string setting_text(double v) {
  char text[32];
  return std::string(text, std::to_chars(text, text + sizeof text, v).ptr);
}
std::string setting_text(bool v) { return v ? "true" : "false"; }
std::string setting_text(const std::optional<double>& v) { return v ? setting_text(*v) : "none"; }

template <class V, class E>
  requires std::is_same_v<std::remove_const_t<E>, TimeStepEstimate>
void visit_state(V& v, E& e) {
  v(e.critical), v(e.limiting_id), v(e.limiting_mass), v(e.limiting_k_trans), v(e.limiting_k_rot);
}

void read_header(StateReader& r) {
  std::array<char, 8> magic{};
  r(magic);
  if (magic != kMagic) r.fail("not a dem-sim checkpoint");
  std::uint32_t format = 0;
  r(format);
  if (format != kStateFormat)
    r.fail("checkpoint format " + std::to_string(format) + ", this build reads format " +
           std::to_string(kStateFormat));
  std::string version;
  r(version);
}

// The state without its checksum, once the header says it is a checkpoint of this format (its
// messages say more than a checksum's) and the checksum matches.
std::string_view checked_body(std::string_view state) {
  StateReader header(state);
  read_header(header);
  std::uint64_t stored = 0;
  if (state.size() < sizeof stored + 8) header.fail("it ends early");
  const std::string_view body = state.substr(0, state.size() - sizeof stored);
  std::memcpy(&stored, state.data() + body.size(), sizeof stored);
  if (stored != state_checksum(body)) header.fail("its checksum does not match its contents");
  return body;
}

// Everything the step indexes with must be in range: a blob that passes this cannot make the
// solver read out of bounds.
void check_world(const StateReader& r, const World& w) {
  const Particles& p = w.particles;
  const std::size_t np = p.size();
  for (std::size_t n : {p.v.size(), p.w.size(), p.f.size(), p.torque.size(), p.radius.size(), p.mass.size(),
                        p.inv_mass.size(), p.inv_inertia.size(), p.kn.size(), p.ks.size(),
                        p.friction.size(), p.id.size(), p.material.size(), p.status.size()})
    r.require(n == np, "particle arrays of different lengths");
  for (std::size_t q = 0; q < np; ++q) {
    r.require(static_cast<int>(p.status[q]) <= 2, "an unknown particle status");
    r.require(p.id[q] >= 0 && p.id[q] < p.next_id, "a particle id not below next_id");
  }
  // Ids are unique; their order is the spatial sort's, not necessarily increasing.
  std::vector<std::int64_t> ids = p.id;
  std::sort(ids.begin(), ids.end());
  r.require(std::adjacent_find(ids.begin(), ids.end()) == ids.end(), "a particle id twice");
  r.require(w.walls.size() < 256, "too many walls");
  for (const Wall& wall : w.walls) r.require(wall.axis >= 0 && wall.axis < 3, "a wall axis out of range");
  r.require(w.wall_force.size() == w.walls.size(), "wall forces for another number of walls");

  const ContactList& c = w.contacts;
  const std::size_t n = c.size();
  for (std::size_t m : {c.j.size(), c.kn.size(), c.ks.size(), c.mu.size(), c.fs.size(), c.slip_work.size(),
                        c.fn.size(), c.f.size(), c.nxfs.size(), c.half_overlap.size()})
    r.require(m == n, "contact arrays of different lengths");
  for (std::size_t k = 0; k < n; ++k) r.require(c.i[k] < c.j[k] && c.j[k] < np, "a contact pair out of range");
  r.require(c.first.size() == np + 1 && c.entry.size() == 2 * n, "a contact index of the wrong size");
  r.require(c.first[0] == 0 && c.first[np] == c.entry.size(), "a contact index with bad bounds");
  for (std::size_t q = 0; q < np; ++q) r.require(c.first[q] <= c.first[q + 1], "a contact index out of order");
  for (std::uint32_t e : c.entry) r.require((e >> 1) < n, "a contact index entry out of range");

  const WallContactList& wc = w.wall_contacts;
  const std::size_t nw = wc.size();
  for (std::size_t m : {wc.wall.size(), wc.kn.size(), wc.ks.size(), wc.mu.size(), wc.fs.size(),
                        wc.slip_work.size(), wc.fn.size(), wc.f.size(), wc.t.size()})
    r.require(m == nw, "wall contact arrays of different lengths");
  for (std::size_t k = 0; k < nw; ++k)
    r.require(wc.particle[k] < np && wc.wall[k] < w.walls.size(), "a wall contact out of range");
  r.require(w.step >= 0 && std::isfinite(w.time) && w.dt > 0, "a bad clock");
}

}  // namespace

std::string differing_setting(const SolverSettings& saved, const SolverSettings& wanted) {
  std::string found;
  visit_settings(
      [&found](const char* key, const auto& a, const auto& b) {
        if (found.empty() && a != b) found = std::string(key) + " = " + setting_text(a) + " against " + setting_text(b);
      },
      saved, wanted);
  return found;
}

std::string Simulation::save_state() const {
  if (!events_.empty()) throw std::logic_error("Simulation::save_state: events not yet taken");
  if (!domain_) return state_bytes(world_, builder_);
  auto [whole, x_ref] = domain_->gather_state(world_, builder_.reference_positions());
  Lent own = lend_whole();
  if (!domain_->root()) return {};
  VerletBuilder b = builder_;
  b.reference_positions() = std::move(x_ref);
  const WholeView view(this, whole, std::move(own));  // the effects hold the whole world's while they save it
  return state_bytes(whole, b);
}

std::string Simulation::state_bytes(const World& w, const VerletBuilder& b) const {
  StateWriter out;
  out(kMagic);
  out(kStateFormat);
  out(std::string(DEM_VERSION));
  visit_state(out, settings_);
  visit_state(out, w);
  visit_state(out, b);
  visit_state(out, estimate_);
  out(step_floor_);
  out(max_disp2_);
  out(static_cast<std::uint64_t>(unsorted_));
  out(static_cast<std::uint64_t>(effects_.size()));
  for (const Effect* e : effect_ptrs_) {
    StateWriter block;
    e->save_state(block);
    out(e->name());
    out.block(block.bytes());
  }
  out(state_checksum(out.bytes()));
  return out.take();
}

std::pair<SolverSettings, World> Simulation::read_state_world(std::string_view state) {
  StateReader r(checked_body(state));
  read_header(r);
  SolverSettings s;
  visit_state(r, s);
  r.require(s.skin > 0, "a Verlet skin that is not positive");
  World w;
  visit_state(r, w);
  check_world(r, w);
  return {s, std::move(w)};
}

void Simulation::load_state(std::string_view state) {
  StateReader r(checked_body(state));
  read_header(r);
  SolverSettings s;
  visit_state(r, s);
  if (const std::string other = differing_setting(s, settings_); !other.empty())
    r.fail("saved with other solver settings (" + other + ")");
  World w;
  visit_state(r, w);
  check_world(r, w);
  r.require(w.contacts.slots_per_pair == contact_slots_ && w.wall_contacts.slots_per_pair == contact_slots_,
            "effects' contact history of another layout");
  r.require(w.contacts.slots.size() == w.contacts.size() * contact_slots_ &&
                w.wall_contacts.slots.size() == w.wall_contacts.size() * contact_slots_,
            "effects' contact history for another contact count");
  VerletBuilder b(settings_.skin);
  visit_state(r, b);
  r.require(b.reference_positions().size() == w.particles.size(), "reference positions for another particle count");
  TimeStepEstimate est;
  visit_state(r, est);
  double step_floor = 0;
  r(step_floor);
  r.require(std::isfinite(step_floor) && step_floor >= 0, "a bad mass-scaling step floor");
  double max_disp2 = 0;
  r(max_disp2);
  std::uint64_t unsorted = 0;
  r(unsorted);
  std::uint64_t n_effects = 0;
  r(n_effects);
  if (n_effects != effects_.size())
    r.fail("saved with " + std::to_string(n_effects) + " effects, this simulation has " +
           std::to_string(effects_.size()));
  std::vector<std::string> blocks;
  for (const Effect* e : effect_ptrs_) {
    std::string name;
    r(name);
    if (name != e->name()) r.fail("saved with effect '" + name + "' where this simulation has '" + e->name() + "'");
    blocks.push_back(r.block());
  }
  r.expect_end();
  // All read and checked: now replace the state (the world first: effects check their
  // per-particle data against it).
  world_ = std::move(w);
  builder_ = std::move(b);
  estimate_ = est;
  step_floor_ = step_floor;
  max_disp2_ = max_disp2;
  unsorted_ = static_cast<std::size_t>(unsorted);
  take_min_radius();
  choose_contact_sweep();  // for the list just restored (the choice changes no result, only the time)
  events_.clear();
  for (std::size_t k = 0; k < effect_ptrs_.size(); ++k) {
    StateReader er(blocks[k], "checkpoint of effect " + effect_ptrs_[k]->name());
    effect_ptrs_[k]->load_state(er, world_);
    er.expect_end();
  }
}

}  // namespace dem
