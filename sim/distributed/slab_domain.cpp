#include "distributed/slab_domain.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <type_traits>
#include <unordered_map>

#include "core/pair_index.h"
#include "core/simulation.h"
#include "log_manifest.h"
#include "neighbour/spatial_order.h"
#include "scene/scene.h"

namespace dem {

namespace {

// Plain values in and out of a byte buffer (what MPI sends).
struct ByteWriter {
  std::vector<char>& out;
  template <class T>
  void put(const T& v) {
    if constexpr (std::is_same_v<T, Vec3>) {
      put(v[0]), put(v[1]), put(v[2]);
    } else {
      static_assert(std::is_trivially_copyable_v<T>);
      const char* b = reinterpret_cast<const char*>(&v);
      out.insert(out.end(), b, b + sizeof(T));
    }
  }
};
struct ByteReader {
  const char* at;
  template <class T>
  T get() {
    if constexpr (std::is_same_v<T, Vec3>) {
      const double x = get<double>(), y = get<double>(), z = get<double>();
      return Vec3(x, y, z);
    } else {
      T v;
      std::memcpy(&v, at, sizeof(T));
      at += sizeof(T);
      return v;
    }
  }
};

// Particles `which` of p with their keys, every array (Particles' visit_arrays), so a field added
// there travels too.
void pack_particles(const Particles& p, const std::vector<std::uint64_t>& key, const std::vector<std::uint32_t>& which,
                    std::vector<char>& out) {
  ByteWriter w{out};
  w.put<std::uint64_t>(which.size());
  for (std::uint32_t q : which) w.put(key[q]);
  visit_arrays(p, [&](const auto& vec) {
    for (std::uint32_t q : which) w.put(vec[q]);
  });
}
// Appends what pack_particles wrote.
void unpack_particles(ByteReader& r, Particles& p, std::vector<std::uint64_t>& key) {
  const auto n = r.get<std::uint64_t>();
  for (std::uint64_t k = 0; k < n; ++k) key.push_back(r.get<std::uint64_t>());
  visit_arrays(p, [&](auto& vec) {
    using T = typename std::decay_t<decltype(vec)>::value_type;
    for (std::uint64_t k = 0; k < n; ++k) vec.push_back(r.get<T>());
  });
}

// Appends particles `which` of `from` (their keys to `to_keys`) to `to`, every array.
void copy_particles(const Particles& from, const std::vector<std::uint64_t>& key, const std::vector<std::uint32_t>& which,
                    Particles& to, std::vector<std::uint64_t>& to_keys) {
  std::vector<char> bytes;
  pack_particles(from, key, which, bytes);
  ByteReader r{bytes.data()};
  unpack_particles(r, to, to_keys);
}

std::vector<std::uint32_t> all_up_to(std::size_t n) {
  std::vector<std::uint32_t> v(n);
  std::iota(v.begin(), v.end(), 0u);
  return v;
}

// The keys of the whole world, which is held in key order: its indices.
std::vector<std::uint64_t> key_of_whole(std::size_t n) {
  std::vector<std::uint64_t> v(n);
  std::iota(v.begin(), v.end(), std::uint64_t{0});
  return v;
}

// The indices 0..n-1 in the order of their keys.
std::vector<std::uint32_t> by_key(const std::vector<std::uint64_t>& key) {
  std::vector<std::uint32_t> order = all_up_to(key.size());
  std::sort(order.begin(), order.end(), [&key](std::uint32_t a, std::uint32_t b) { return key[a] < key[b]; });
  return order;
}

// Sorts the particles by key (their keys alongside); returns the order (new k held old order[k]).
std::vector<std::uint32_t> sort_by_key(Particles& p, std::vector<std::uint64_t>& key) {
  const std::vector<std::uint32_t> order = by_key(key);
  p.permute(order);
  std::vector<std::uint64_t> sorted(key.size());
  for (std::size_t k = 0; k < order.size(); ++k) sorted[k] = key[order[k]];
  key.swap(sorted);
  return order;
}

// A contact's history as it travels: the two keys (i's lower), the shear force on i, the normal
// force and the effects' slots.
struct TravellingPair {
  std::uint64_t ki, kj;
  Vec3 fs;
  double fn;
  std::vector<Vec3> slots;
};

void put_pair(ByteWriter& w, std::uint64_t ki, std::uint64_t kj, const Vec3& fs, double fn, const Vec3* slots,
              std::uint32_t S) {
  w.put(ki), w.put(kj), w.put(fs), w.put(fn);
  for (std::uint32_t s = 0; s < S; ++s) w.put(slots[s]);
}
TravellingPair get_pair(ByteReader& r, std::uint32_t S) {
  TravellingPair t{r.get<std::uint64_t>(), r.get<std::uint64_t>(), r.get<Vec3>(), r.get<double>(), {}};
  for (std::uint32_t s = 0; s < S; ++s) t.slots.push_back(r.get<Vec3>());
  return t;
}

bool has_history(double fn, const Vec3& fs) { return fn > 0 || fs.squaredNorm() > 0; }

// Links (Effect::export_links) as they travel: the count, then each link's two keys and state.
void put_links(ByteWriter& w, const LinkRecords& l, const std::vector<std::uint32_t>& which) {
  w.put<std::uint64_t>(which.size());
  for (std::uint32_t k : which) {
    w.put(l.a[k]), w.put(l.b[k]);
    for (std::uint32_t m = 0; m < l.words; ++m) w.put(l.state[k * l.words + m]);
  }
}
// Appends what put_links wrote.
void get_links(ByteReader& r, LinkRecords& l) {
  std::vector<double> state(l.words);
  for (auto n = r.get<std::uint64_t>(); n > 0; --n) {
    const auto a = r.get<std::uint64_t>(), b = r.get<std::uint64_t>();
    for (double& v : state) v = r.get<double>();
    l.add(a, b, state.data());
  }
}

// The links' indices in the order of their keys (a, then b).
std::vector<std::uint32_t> in_key_order(const LinkRecords& l) {
  std::vector<std::uint32_t> order = all_up_to(l.size());
  std::sort(order.begin(), order.end(),
            [&l](std::uint32_t x, std::uint32_t y) { return l.a[x] != l.a[y] ? l.a[x] < l.a[y] : l.b[x] < l.b[y]; });
  return order;
}

// Each link-holding effect's links with the keys `key`; records of no words for the others.
std::vector<LinkRecords> export_all(const std::vector<Effect*>& effects, const std::vector<std::uint64_t>& key) {
  std::vector<LinkRecords> out(effects.size());
  for (std::size_t e = 0; e < effects.size(); ++e)
    if (effects[e]->link_words() > 0) effects[e]->export_links(key, out[e]);
  return out;
}

// Each effect's values per particle (Effect::export_particle_data); records of no words for the
// effects without.
std::vector<ParticleRecords> export_data(const std::vector<Effect*>& effects, const Particles& p) {
  std::vector<ParticleRecords> out(effects.size());
  for (std::size_t e = 0; e < effects.size(); ++e)
    if (effects[e]->particle_words() > 0) effects[e]->export_particle_data(p, out[e]);
  return out;
}

// Each effect's records of the particles `which` (indices here: export_particle_data gives the
// particles held here first, in their order), as they travel: the count, then each id and its
// values.
void put_data(ByteWriter& w, const std::vector<ParticleRecords>& data, const std::vector<std::uint32_t>& which) {
  for (const ParticleRecords& d : data) {
    const std::size_t n = d.words > 0 ? which.size() : 0;  // an effect without values sends none
    w.put<std::uint64_t>(n);
    for (std::size_t j = 0; j < n; ++j) {
      const std::size_t k = which[j];
      w.put(d.id[k]);
      for (std::uint32_t m = 0; m < d.words; ++m) w.put(d.value[k * d.words + m]);
    }
  }
}
// Appends what put_data wrote.
void get_data(ByteReader& r, std::vector<ParticleRecords>& data) {
  for (ParticleRecords& d : data) {
    std::vector<double> v(d.words);
    for (auto n = r.get<std::uint64_t>(); n > 0; --n) {
      const auto id = r.get<std::int64_t>();
      for (double& x : v) x = r.get<double>();
      d.add(id, v.data());
    }
  }
}

// An event as it travels to the root, with its place in the step's order.
void put_event(ByteWriter& w, const events::Event& e, std::uint64_t place, std::uint64_t k1, std::uint64_t k2) {
  w.put(place), w.put(k1), w.put(k2);
  w.put(e.kind), w.put(e.particle), w.put(e.other), w.put(e.x), w.put(e.y), w.put(e.z), w.put(e.radius);
  w.put(e.value), w.put(e.force), w.put(e.mass), w.put<std::uint64_t>(e.mode.size());
  w.out.insert(w.out.end(), e.mode.begin(), e.mode.end());
}
struct PlacedEvent {
  std::uint64_t place, k1, k2;
  events::Event e;
};
PlacedEvent get_event(ByteReader& r) {
  PlacedEvent p{r.get<std::uint64_t>(), r.get<std::uint64_t>(), r.get<std::uint64_t>(), {}};
  events::Event& e = p.e;
  e.kind = r.get<events::EventKind>();
  e.particle = r.get<std::int64_t>(), e.other = r.get<std::int64_t>();
  e.x = r.get<double>(), e.y = r.get<double>(), e.z = r.get<double>(), e.radius = r.get<double>();
  e.value = r.get<double>(), e.force = r.get<double>(), e.mass = r.get<double>();
  const auto n = r.get<std::uint64_t>();
  e.mode.assign(r.at, n);
  r.at += n;
  return p;
}

}  // namespace

SlabDomain::SlabDomain(MPI_Comm comm) : comm_(comm) {
  MPI_Comm_rank(comm_, &rank_);
  MPI_Comm_size(comm_, &size_);
}

void SlabDomain::exchange(const std::vector<char> (&out)[2], std::vector<char> (&in)[2]) {
  const int lo = rank_ > 0 ? rank_ - 1 : MPI_PROC_NULL, hi = rank_ + 1 < size_ ? rank_ + 1 : MPI_PROC_NULL;
  // Down (to lo, from hi), then up (to hi, from lo): the sizes, then the bytes.
  for (int d = 0; d < 2; ++d) {
    const int to = d == 0 ? lo : hi, from = d == 0 ? hi : lo;
    std::vector<char>& got = in[1 - d];
    std::uint64_t n_out = out[d].size(), n_in = 0;
    if (to != MPI_PROC_NULL) count(static_cast<double>(n_out + sizeof n_out), 2);
    MPI_Sendrecv(&n_out, 1, MPI_UINT64_T, to, 1, &n_in, 1, MPI_UINT64_T, from, 1, comm_, MPI_STATUS_IGNORE);
    got.assign(n_in, 0);
    MPI_Sendrecv(out[d].data(), static_cast<int>(n_out), MPI_BYTE, to, 2, got.data(), static_cast<int>(n_in), MPI_BYTE,
                 from, 2, comm_, MPI_STATUS_IGNORE);
  }
}

void SlabDomain::set_cuts(const Particles& all, const std::vector<Vec3>& at, double skin,
                          const std::vector<Effect*>& effects) {
  total_ = all.size();
  double r_max = 0;
  for (double r : all.radius) r_max = std::max(r_max, r);
  // The longest link: its other grain must be a ghost wherever one of its grains is owned (the
  // whole world is in key order, so the keys are the indices).
  double longest = 0;
  for (const LinkRecords& l : export_all(effects, key_of_whole(all.size())))
    for (std::size_t k = 0; k < l.size(); ++k) longest = std::max(longest, (at[l.b[k]] - at[l.a[k]]).norm());
  ghost_width_ = std::max(2 * r_max, longest) + skin;
  // Cuts at the grain-count quantiles of z: slabs of equal counts.
  std::vector<double> z(all.size());
  for (std::size_t q = 0; q < all.size(); ++q) z[q] = at[q][2];
  std::sort(z.begin(), z.end());
  cuts_ = quantile_cuts(z);
  for (int r = 1; r + 1 < size_; ++r)
    if (cuts_[r] - cuts_[r - 1] < ghost_width_) {
      std::ostringstream m;
      m << "too many MPI ranks for this sample: with " << size_ << " slabs of " << total_ / size_
        << " grains, slab " << r << " is " << (cuts_[r] - cuts_[r - 1]) * 1e3
        << " mm thick, thinner than the reach of a contact or bond across a cut (" << ghost_width_ * 1e3
        << " mm: twice the largest radius, or the longest bond, plus the skin); run it on fewer ranks";
      throw SceneError(m.str());
    }
}

std::vector<double> SlabDomain::quantile_cuts(const std::vector<double>& z) const {
  std::vector<double> cuts;
  for (int r = 1; r < size_; ++r) cuts.push_back(z[z.size() * static_cast<std::size_t>(r) / static_cast<std::size_t>(size_)]);
  return cuts;
}

void SlabDomain::rebalance(const Particles& p) {
  double most = static_cast<double>(p.owned());
  max_over_processes(&most, 1);
  if (most <= kRebalanceAbove * static_cast<double>(total_) / size_) return;
  // Every grain's height to the root, block by block in rank order.
  std::vector<char> bytes(p.owned() * sizeof(double));
  for (std::size_t q = 0; q < p.owned(); ++q) std::memcpy(&bytes[q * sizeof(double)], &p.x[q][2], sizeof(double));
  std::vector<int> at;
  const std::vector<char> all = gather_bytes(bytes, at);
  std::vector<double> cuts = cuts_;
  if (root()) {
    std::vector<double> z(all.size() / sizeof(double));
    std::memcpy(z.data(), all.data(), all.size());
    std::vector<int> rank_of(z.size());
    for (int r = 0; r < size_; ++r)
      for (std::size_t k = static_cast<std::size_t>(at[r]) / sizeof(double);
           k < (r + 1 < size_ ? static_cast<std::size_t>(at[r + 1]) : all.size()) / sizeof(double); ++k)
        rank_of[k] = r;
    std::vector<double> sorted = z;
    std::sort(sorted.begin(), sorted.end());
    const std::vector<double> wanted = quantile_cuts(sorted);
    const auto fits = [&](const std::vector<double>& c) {
      for (std::size_t r = 1; r < c.size(); ++r)
        if (c[r] - c[r - 1] < ghost_width_) return false;
      for (std::size_t k = 0; k < z.size(); ++k)
        if (std::abs(slab_in(c, z[k]) - rank_of[k]) > 1) return false;
      return true;
    };
    // All the way if it fits, else half as far, and so on.
    for (double share = 1; share > 1.0 / 64; share /= 2) {
      std::vector<double> c(cuts_.size());
      for (std::size_t r = 0; r < c.size(); ++r) c[r] = cuts_[r] + share * (wanted[r] - cuts_[r]);
      if (fits(c)) {
        cuts = c;
        break;
      }
    }
  }
  MPI_Bcast(cuts.data(), static_cast<int>(cuts.size()), MPI_DOUBLE, 0, comm_);
  count(static_cast<double>(cuts.size() * sizeof(double)));
  if (cuts != cuts_) ++rebalances_;
  cuts_ = std::move(cuts);
}

void SlabDomain::distribute(World& w, double skin, const std::vector<Effect*>& effects) {
  set_cuts(w.particles, w.particles.x, skin, effects);
  const std::vector<Vec3> at = w.particles.x;
  keep_share(w, at, nullptr, effects);
}

void SlabDomain::distribute_loaded(World& w, std::vector<Vec3>& x_ref, double skin, const std::vector<Effect*>& effects) {
  // The Verlet list was built from the reference positions: slabs and ghosts by them, as at
  // that rebuild, so every pair the list holds has both its grains here.
  set_cuts(w.particles, x_ref, skin, effects);
  const std::vector<Vec3> at = x_ref;
  keep_share(w, at, &x_ref, effects);
}

void SlabDomain::keep_share(World& w, const std::vector<Vec3>& at, std::vector<Vec3>* x_ref,
                            const std::vector<Effect*>& effects) {
  const Particles& all = w.particles;
  const std::size_t n = all.size();
  const std::vector<LinkRecords> links = export_all(effects, key_of_whole(n));
  const std::vector<ParticleRecords> data = export_data(effects, all);
  key_.resize(n);
  std::iota(key_.begin(), key_.end(), std::uint64_t{0});  // the whole world is in key order
  // This slab's grains, then the ghosts: the neighbours' grains within reach of a cut, in key order.
  std::vector<std::uint32_t> which;
  for (std::size_t q = 0; q < n; ++q)
    if (slab_of(at[q][2]) == rank_) which.push_back(static_cast<std::uint32_t>(q));
  const std::size_t owned = which.size();
  for (auto& v : send_) v.clear();
  for (auto& v : recv_) v.clear();
  for (std::size_t q = 0; q < n; ++q) {
    const int s = slab_of(at[q][2]);
    const double z = at[q][2];
    if (s == rank_ - 1 && ghost_above(s, z)) recv_[0].push_back(static_cast<std::uint32_t>(which.size()));
    else if (s == rank_ + 1 && ghost_below(s, z)) recv_[1].push_back(static_cast<std::uint32_t>(which.size()));
    else continue;
    which.push_back(static_cast<std::uint32_t>(q));
  }
  for (std::size_t k = 0; k < owned; ++k) {
    const double z = at[which[k]][2];
    if (ghost_below(rank_, z)) send_[0].push_back(static_cast<std::uint32_t>(k));
    if (ghost_above(rank_, z)) send_[1].push_back(static_cast<std::uint32_t>(k));
  }
  Particles mine;
  mine.next_id = all.next_id;
  std::vector<std::uint64_t> keys;
  copy_particles(all, key_, which, mine, keys);
  mine.ghosts = ghosts_ = which.size() - owned;
  std::vector<std::int64_t> local(n, -1);  // whole index (= key) -> index here
  for (std::size_t k = 0; k < which.size(); ++k) local[which[k]] = static_cast<std::int64_t>(k);
  if (x_ref) {
    std::vector<Vec3> mine_ref(which.size());
    for (std::size_t k = 0; k < which.size(); ++k) mine_ref[k] = (*x_ref)[which[k]];
    x_ref->swap(mine_ref);
  }
  key_ = std::move(keys);
  set_places();
  w.particles = std::move(mine);

  // The lists as saved (a checkpoint's; empty at a fresh start): the pairs with a grain of this
  // slab, every field kept; each pair's slip counted here only if its i is this slab's.
  const auto is_owned = [owned](std::int64_t q) { return q >= 0 && static_cast<std::size_t>(q) < owned; };
  ContactList& c = w.contacts;
  ContactList kept;
  kept.slots_per_pair = c.slots_per_pair;
  const std::uint32_t S = c.slots_per_pair;
  for (std::size_t k = 0; k < c.size(); ++k) {
    const std::int64_t a = local[c.i[k]], b = local[c.j[k]];
    if (a < 0 || b < 0 || !(is_owned(a) || is_owned(b))) continue;
    kept.i.push_back(static_cast<std::uint32_t>(a)), kept.j.push_back(static_cast<std::uint32_t>(b));
    kept.kn.push_back(c.kn[k]), kept.ks.push_back(c.ks[k]), kept.mu.push_back(c.mu[k]), kept.fs.push_back(c.fs[k]);
    kept.slip_work.push_back(is_owned(a) ? c.slip_work[k] : 0.0);
    for (std::uint32_t q = 0; q < S; ++q) kept.slots.push_back(c.slots[k * S + q]);
    kept.fn.push_back(c.fn[k]), kept.f.push_back(c.f[k]), kept.nxfs.push_back(c.nxfs[k]);
    kept.half_overlap.push_back(c.half_overlap[k]);
  }
  index_pairs_by_particle(w.particles.size(), kept.i, kept.j, kept.first, kept.entry);
  WallContactList& wc = w.wall_contacts;
  WallContactList kept_w;
  kept_w.slots_per_pair = wc.slots_per_pair;
  const std::uint32_t SW = wc.slots_per_pair;
  for (std::size_t k = 0; k < wc.size(); ++k) {
    const std::int64_t q = local[wc.particle[k]];
    if (!is_owned(q)) continue;
    kept_w.particle.push_back(static_cast<std::uint32_t>(q)), kept_w.wall.push_back(wc.wall[k]);
    kept_w.kn.push_back(wc.kn[k]), kept_w.ks.push_back(wc.ks[k]), kept_w.mu.push_back(wc.mu[k]);
    kept_w.fs.push_back(wc.fs[k]), kept_w.slip_work.push_back(wc.slip_work[k]);
    for (std::uint32_t m = 0; m < SW; ++m) kept_w.slots.push_back(wc.slots[k * SW + m]);
    kept_w.fn.push_back(wc.fn[k]), kept_w.f.push_back(wc.f[k]), kept_w.t.push_back(wc.t[k]);
  }
  // The run's energy sums stay with the root, so that the ranks' shares add up to them.
  const bool keeps_sums = root();
  kept.retired_slip_work = keeps_sums ? c.retired_slip_work : 0;
  kept_w.retired_slip_work = keeps_sums ? wc.retired_slip_work : 0;
  if (!keeps_sums) w.damping_work = w.boundary_work = w.mass_scaling_loss = 0;
  c = std::move(kept);
  wc = std::move(kept_w);
  keep_wall_forces(w);
  for (std::size_t e = 0; e < effects.size(); ++e) {
    if (links[e].words == 0) continue;
    LinkRecords mine;
    if (const std::string missing = keep_links(links[e], owned, mine); !missing.empty())
      throw std::logic_error("SlabDomain::keep_share: " + missing);  // the ghost width covers the longest link
    effects[e]->import_links(mine);
  }
  import_data(effects, data, w.particles);
}

void SlabDomain::import_data(const std::vector<Effect*>& effects, const std::vector<ParticleRecords>& data,
                             const Particles& p) const {
  for (std::size_t e = 0; e < effects.size(); ++e) {
    const ParticleRecords& d = data[e];
    if (d.words == 0) continue;
    std::unordered_map<std::int64_t, std::size_t> at;  // a ghost's record (NaN: not known there) is no grain's
    for (std::size_t k = 0; k < d.size(); ++k)
      if (!std::isnan(d.value[k * d.words])) at.emplace(d.id[k], k);
    std::vector<double> values(p.size() * d.words, std::numeric_limits<double>::quiet_NaN());
    for (std::size_t q = 0; q < p.owned(); ++q) {
      const auto it = at.find(p.id[q]);
      if (it == at.end()) throw std::logic_error("SlabDomain: no values of " + effects[e]->name() + " for a grain");
      std::copy_n(&d.value[it->second * d.words], d.words, &values[q * d.words]);
    }
    effects[e]->import_particle_data(values);
  }
}

std::string SlabDomain::keep_links(const LinkRecords& links, std::size_t owned, LinkRecords& out) const {
  out = LinkRecords{};
  out.words = links.words;
  const std::vector<std::uint32_t> order = in_key_order(links);
  const auto is_owned = [owned](std::int64_t q) { return q >= 0 && static_cast<std::size_t>(q) < owned; };
  std::string missing;
  for (std::size_t m = 0; m < order.size(); ++m) {
    const std::uint32_t k = order[m];
    if (m > 0 && links.a[order[m - 1]] == links.a[k] && links.b[order[m - 1]] == links.b[k]) continue;  // sent twice
    const std::int64_t a = local_of(links.a[k]), b = local_of(links.b[k]);
    if (!is_owned(a) && !is_owned(b)) continue;
    if (a < 0 || b < 0) {
      if (missing.empty())
        missing = "the link between the grains of keys " + std::to_string(links.a[k]) + " and " +
                  std::to_string(links.b[k]) + " reaches beyond the ghost layer of rank " + std::to_string(rank_) +
                  " (" + std::to_string(ghost_width_ * 1e3) + " mm)";
      continue;
    }
    out.add(static_cast<std::uint64_t>(a), static_cast<std::uint64_t>(b), &links.state[k * links.words]);
  }
  return missing;
}

std::vector<char> SlabDomain::gather_bytes(const std::vector<char>& mine, std::vector<int>& at) {
  const int n = static_cast<int>(mine.size());
  std::vector<int> counts(size_);
  at.assign(size_, 0);
  MPI_Gather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, comm_);
  std::vector<char> all;
  if (root()) {
    for (int r = 1; r < size_; ++r) at[r] = at[r - 1] + counts[r - 1];
    all.resize(static_cast<std::size_t>(at[size_ - 1]) + counts[size_ - 1]);
  }
  MPI_Gatherv(mine.data(), n, MPI_BYTE, all.data(), counts.data(), at.data(), MPI_BYTE, 0, comm_);
  count(n + sizeof n, 2);
  return all;
}

std::vector<LinkRecords> SlabDomain::gather_links(const World& w, const std::vector<Effect*>& effects) {
  // Each link once: from the rank that owns its a (the lower key).
  const std::size_t owned = w.particles.owned();
  std::vector<LinkRecords> links = export_all(effects, key_);
  std::vector<char> bytes;
  ByteWriter bw{bytes};
  for (const LinkRecords& l : links) {
    std::vector<std::uint32_t> mine;
    for (std::size_t k = 0; k < l.size(); ++k)
      if (const std::int64_t a = local_of(l.a[k]); a >= 0 && a < static_cast<std::int64_t>(owned))
        mine.push_back(static_cast<std::uint32_t>(k));
    put_links(bw, l, mine);
  }
  std::vector<int> at;
  const std::vector<char> all = gather_bytes(bytes, at);
  std::vector<LinkRecords> whole(effects.size());
  if (!root()) return whole;
  for (std::size_t e = 0; e < effects.size(); ++e) whole[e].words = links[e].words;
  for (int r = 0; r < size_; ++r) {
    ByteReader rd{all.data() + at[r]};
    for (LinkRecords& l : whole) get_links(rd, l);
  }
  // In key order; the gathered world's indices are the keys.
  for (LinkRecords& l : whole) {
    LinkRecords sorted;
    sorted.words = l.words;
    for (std::uint32_t k : in_key_order(l)) sorted.add(l.a[k], l.b[k], &l.state[k * l.words]);
    l = std::move(sorted);
  }
  return whole;
}

std::vector<std::vector<double>> SlabDomain::gather_particle_data(const World& w, const std::vector<Effect*>& effects) {
  // Each owned particle's values with its key: its index in the whole world (in key order).
  const Particles& p = w.particles;
  const std::vector<ParticleRecords> data = export_data(effects, p);  // the particles held here first
  std::vector<char> bytes;
  ByteWriter bw{bytes};
  for (const ParticleRecords& d : data) {
    const std::size_t n = d.words > 0 ? p.owned() : 0;
    bw.put<std::uint64_t>(n);
    for (std::size_t q = 0; q < n; ++q) {
      bw.put(key_[q]);
      for (std::uint32_t m = 0; m < d.words; ++m) bw.put(d.value[q * d.words + m]);
    }
  }
  std::vector<int> at;
  const std::vector<char> all = gather_bytes(bytes, at);
  std::vector<std::vector<double>> whole(effects.size());
  if (!root()) return whole;
  for (std::size_t e = 0; e < effects.size(); ++e) whole[e].resize(total_ * data[e].words);
  for (int r = 0; r < size_; ++r) {
    ByteReader rd{all.data() + at[r]};
    for (std::size_t e = 0; e < effects.size(); ++e)
      for (auto n = rd.get<std::uint64_t>(); n > 0; --n) {
        const auto key = rd.get<std::uint64_t>();
        for (std::uint32_t m = 0; m < data[e].words; ++m) whole[e][key * data[e].words + m] = rd.get<double>();
      }
  }
  return whole;
}

std::vector<char> SlabDomain::all_gather(const std::vector<char>& mine) {
  const int n = static_cast<int>(mine.size());
  std::vector<int> counts(size_), at(size_, 0);
  MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, comm_);
  for (int r = 1; r < size_; ++r) at[r] = at[r - 1] + counts[r - 1];
  std::vector<char> all(static_cast<std::size_t>(at[size_ - 1]) + counts[size_ - 1]);
  MPI_Allgatherv(mine.data(), n, MPI_BYTE, all.data(), counts.data(), at.data(), MPI_BYTE, comm_);
  count(n + sizeof n, 2);
  return all;
}

void SlabDomain::change_particles(World& w, const std::vector<Effect*>& effects, const std::vector<std::size_t>& removed,
                                  const std::vector<ParticleSpec>& added) {
  Particles& p = w.particles;
  const std::size_t owned = p.owned();
  const std::uint64_t n_old = total_;
  // What the effects hold, by key and by id, before anything moves (the new grains' values too).
  std::vector<LinkRecords> links = export_all(effects, key_);
  const std::vector<ParticleRecords> data = export_data(effects, p);

  // This rank's grains after the change: those that stay, in key order, then the new ones. The
  // single process sorts the set with ties in its order then: the survivors in key order, the
  // new grains after them in the order they came (their ids).
  std::vector<bool> gone(p.size(), false);
  for (std::size_t q : removed) gone[q] = true;
  std::vector<std::uint32_t> stay;
  for (std::size_t q = 0; q < owned; ++q)
    if (!gone[q]) stay.push_back(static_cast<std::uint32_t>(q));
  Particles mine;
  mine.next_id = p.next_id;
  std::vector<std::uint64_t> tie;
  copy_particles(p, key_, stay, mine, tie);
  for (const ParticleSpec& s : added) {
    mine.add(s);
    tie.push_back(n_old + static_cast<std::uint64_t>(s.id));
  }

  // The spatial sort's cells, from every rank's grains; every grain's cell code and tie, to all.
  double most[4] = {-std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
                    -std::numeric_limits<double>::infinity(), 0.0};  // -lo, the largest radius
  for (std::size_t q = 0; q < mine.size(); ++q) {
    for (int a = 0; a < 3; ++a) most[a] = std::max(most[a], -mine.x[q][a]);
    most[3] = std::max(most[3], mine.radius[q]);
  }
  max_over_processes(most, 4);
  const MortonCells cells = MortonCells::of(Vec3(-most[0], -most[1], -most[2]), most[3]);
  struct Place {
    std::uint64_t code, tie;
    bool operator<(const Place& o) const { return code != o.code ? code < o.code : tie < o.tie; }
  };
  std::vector<char> bytes(mine.size() * sizeof(Place));
  std::vector<Place> here(mine.size());
  for (std::size_t q = 0; q < mine.size(); ++q) {
    here[q] = {cells.code(mine.x[q]), tie[q]};
    std::memcpy(&bytes[q * sizeof(Place)], &here[q], sizeof(Place));
  }
  const std::vector<char> all_bytes = all_gather(bytes);
  std::vector<Place> all(all_bytes.size() / sizeof(Place));
  std::memcpy(all.data(), all_bytes.data(), all_bytes.size());
  std::sort(all.begin(), all.end());
  // The new keys: each grain's place in that order; an old key's new one (-1: the grain left).
  const auto new_key = [&all](const Place& pl) {
    return static_cast<std::uint64_t>(std::lower_bound(all.begin(), all.end(), pl) - all.begin());
  };
  std::vector<std::int64_t> renamed(n_old, -1);
  for (std::size_t k = 0; k < all.size(); ++k)
    if (all[k].tie < n_old) renamed[all[k].tie] = static_cast<std::int64_t>(k);
  total_ = all.size();

  // The particles held here in the new order: this rank's, then the ghosts that stay, each by
  // new key; every old index's new one, for the lists.
  std::vector<std::uint64_t> keys(mine.size());
  for (std::size_t q = 0; q < mine.size(); ++q) keys[q] = new_key(here[q]);
  const std::vector<std::uint32_t> order = sort_by_key(mine, keys);
  std::vector<std::int64_t> moved(p.size(), -1);
  for (std::size_t k = 0; k < order.size(); ++k)
    if (order[k] < stay.size()) moved[stay[order[k]]] = static_cast<std::int64_t>(k);
  std::vector<std::uint32_t> ghosts;
  for (std::size_t q = owned; q < p.size(); ++q)
    if (renamed[key_[q]] >= 0) ghosts.push_back(static_cast<std::uint32_t>(q));
  std::sort(ghosts.begin(), ghosts.end(), [&](std::uint32_t x, std::uint32_t y) { return renamed[key_[x]] < renamed[key_[y]]; });
  const std::size_t now_owned = mine.size();
  {
    std::vector<std::uint64_t> old_keys;
    copy_particles(p, key_, ghosts, mine, old_keys);
    for (std::size_t k = 0; k < ghosts.size(); ++k) {
      keys.push_back(static_cast<std::uint64_t>(renamed[old_keys[k]]));
      moved[ghosts[k]] = static_cast<std::int64_t>(now_owned + k);
    }
  }
  mine.ghosts = ghosts_ = ghosts.size();

  // The lists as migrate() takes them (indices, histories), without the pairs of a grain that
  // left; their slip work retired first, as at any rebuild.
  ContactList& c = w.contacts;
  WallContactList& wc = w.wall_contacts;
  const std::uint32_t S = c.slots_per_pair, SW = wc.slots_per_pair;
  ContactList kept;
  kept.slots_per_pair = S;
  kept.retired_slip_work = c.retired_slip_work;
  for (std::size_t k = 0; k < c.size(); ++k) {
    const std::int64_t a = moved[c.i[k]], b = moved[c.j[k]];
    if (a >= 0 && b >= 0) {
      kept.i.push_back(static_cast<std::uint32_t>(a)), kept.j.push_back(static_cast<std::uint32_t>(b));
      kept.fs.push_back(c.fs[k]), kept.fn.push_back(c.fn[k]), kept.slip_work.push_back(c.slip_work[k]);
      for (std::uint32_t m = 0; m < S; ++m) kept.slots.push_back(c.slots[k * S + m]);
    } else if (c.i[k] < owned) {
      kept.retired_slip_work += c.slip_work[k];
    }
  }
  WallContactList kept_w;
  kept_w.slots_per_pair = SW;
  kept_w.retired_slip_work = wc.retired_slip_work;
  for (std::size_t k = 0; k < wc.size(); ++k) {
    const std::int64_t q = moved[wc.particle[k]];
    if (q < 0) {
      kept_w.retired_slip_work += wc.slip_work[k];
      continue;
    }
    kept_w.particle.push_back(static_cast<std::uint32_t>(q)), kept_w.wall.push_back(wc.wall[k]);
    kept_w.fs.push_back(wc.fs[k]), kept_w.fn.push_back(wc.fn[k]), kept_w.slip_work.push_back(wc.slip_work[k]);
    for (std::uint32_t m = 0; m < SW; ++m) kept_w.slots.push_back(wc.slots[k * SW + m]);
  }
  c = std::move(kept);
  wc = std::move(kept_w);

  key_ = std::move(keys);
  set_places();
  w.particles = std::move(mine);
  // The links by their new keys, without those of a grain that left; a new order that puts a
  // link's b first turns it round.
  for (std::size_t e = 0; e < effects.size(); ++e) {
    LinkRecords& l = links[e];
    if (l.words == 0) continue;
    LinkRecords renamed_links;
    renamed_links.words = l.words;
    for (std::size_t k = 0; k < l.size(); ++k) {
      const std::int64_t a = renamed[l.a[k]], b = renamed[l.b[k]];
      if (a < 0 || b < 0) continue;
      double* state = &l.state[k * l.words];
      if (a > b) effects[e]->reverse_link(state);
      renamed_links.add(static_cast<std::uint64_t>(std::min(a, b)), static_cast<std::uint64_t>(std::max(a, b)), state);
    }
    LinkRecords kept_links;
    if (const std::string missing = keep_links(renamed_links, now_owned, kept_links); !missing.empty())
      throw std::logic_error("SlabDomain::change_particles: " + missing);  // both ends were held before
    effects[e]->import_links(kept_links);
  }
  import_data(effects, data, w.particles);
}

void SlabDomain::gather_events(const Particles& p, std::vector<events::Event>& events,
                               const std::vector<std::uint64_t>& place) {
  double any = static_cast<double>(events.size());
  max_over_processes(&any, 1);
  if (any == 0) return;
  // Within one place, a bond's break by the keys of its grains (the lower first): the bonds'
  // order. Every other event is made on the root alone (crushing's: effects/crushing), in order.
  std::unordered_map<std::int64_t, std::uint64_t> key_of_id;
  for (const events::Event& e : events)
    if (e.kind == events::EventKind::bond_break) key_of_id.emplace(e.particle, 0), key_of_id.emplace(e.other, 0);
  for (std::size_t q = 0; q < p.size(); ++q)
    if (auto it = key_of_id.find(p.id[q]); it != key_of_id.end()) it->second = key_[q];
  std::vector<char> bytes;
  ByteWriter bw{bytes};
  bw.put<std::uint64_t>(events.size());
  for (std::size_t k = 0; k < events.size(); ++k) {
    const events::Event& e = events[k];
    const bool bond = e.kind == events::EventKind::bond_break;
    const std::uint64_t kp = bond ? key_of_id.at(e.particle) : 0, ko = bond ? key_of_id.at(e.other) : 0;
    put_event(bw, e, place[k], std::min(kp, ko), std::max(kp, ko));
  }
  events.clear();
  std::vector<int> at;
  const std::vector<char> all = gather_bytes(bytes, at);
  if (!root()) return;
  std::vector<PlacedEvent> placed;
  for (int r = 0; r < size_; ++r) {
    ByteReader rd{all.data() + at[r]};
    for (auto n = rd.get<std::uint64_t>(); n > 0; --n) placed.push_back(get_event(rd));
  }
  std::stable_sort(placed.begin(), placed.end(), [](const PlacedEvent& x, const PlacedEvent& y) {
    return x.place != y.place ? x.place < y.place : x.k1 != y.k1 ? x.k1 < y.k1 : x.k2 < y.k2;
  });
  for (PlacedEvent& e : placed) events.push_back(std::move(e.e));
}

void SlabDomain::choose_ghosts(Particles mine, std::vector<std::uint64_t> keys, World& w) {
  const std::size_t owned = mine.size();
  for (auto& s : send_) s.clear();
  for (std::size_t q = 0; q < owned; ++q) {
    const double z = mine.x[q][2];
    if (ghost_below(rank_, z)) send_[0].push_back(static_cast<std::uint32_t>(q));
    if (ghost_above(rank_, z)) send_[1].push_back(static_cast<std::uint32_t>(q));
  }
  std::vector<char> out[2], in[2];
  for (int d = 0; d < 2; ++d) pack_particles(mine, keys, send_[d], out[d]);
  exchange(out, in);
  std::size_t from_lo = 0;
  for (int d = 0; d < 2; ++d) {
    if (in[d].empty()) continue;
    ByteReader r{in[d].data()};
    unpack_particles(r, mine, keys);
    if (d == 0) from_lo = mine.size() - owned;
  }
  // The ghosts in key order; recv_ keeps where each neighbour's went.
  std::vector<std::uint32_t> order = all_up_to(mine.size());
  std::sort(order.begin() + static_cast<std::ptrdiff_t>(owned), order.end(),
            [&keys](std::uint32_t a, std::uint32_t b) { return keys[a] < keys[b]; });
  const std::vector<std::int64_t> moved = mine.permute(order);
  for (auto& r : recv_) r.clear();
  for (std::size_t g = owned; g < moved.size(); ++g)
    recv_[g < owned + from_lo ? 0 : 1].push_back(static_cast<std::uint32_t>(moved[g]));
  key_.assign(keys.size(), 0);
  for (std::size_t q = 0; q < keys.size(); ++q) key_[static_cast<std::size_t>(moved[q])] = keys[q];
  mine.ghosts = ghosts_ = mine.size() - owned;
  set_places();
  w.particles = std::move(mine);
}

void SlabDomain::set_places() {
  const std::vector<std::uint32_t> sorted = by_key(key_);
  order_.assign(key_.size(), 0);
  for (std::size_t k = 0; k < sorted.size(); ++k) order_[sorted[k]] = static_cast<std::uint32_t>(k);
  local_at_.assign(total_, -1);
  for (std::size_t q = 0; q < key_.size(); ++q) local_at_[key_[q]] = static_cast<std::int32_t>(q);
}

void SlabDomain::update_ghosts(World& w) {
  Particles& p = w.particles;
  const int lo = rank_ > 0 ? rank_ - 1 : MPI_PROC_NULL, hi = rank_ + 1 < size_ ? rank_ + 1 : MPI_PROC_NULL;
  ++steps_;
  std::vector<double> out, in;
  for (int d = 0; d < 2; ++d) {
    const int to = d == 0 ? lo : hi, from = d == 0 ? hi : lo;
    const std::vector<std::uint32_t>& got = recv_[1 - d];
    out.clear();
    for (std::uint32_t q : send_[d])
      for (const Vec3* a : {&p.x[q], &p.v[q], &p.w[q]}) out.insert(out.end(), a->data(), a->data() + 3);
    in.assign(9 * got.size(), 0.0);
    if (to != MPI_PROC_NULL) count(static_cast<double>(out.size() * sizeof(double)));
    MPI_Sendrecv(out.data(), static_cast<int>(out.size()), MPI_DOUBLE, to, 3, in.data(), static_cast<int>(in.size()),
                 MPI_DOUBLE, from, 3, comm_, MPI_STATUS_IGNORE);
    for (std::size_t g = 0; g < got.size(); ++g) {
      const double* s = &in[9 * g];
      p.x[got[g]] = Vec3(s[0], s[1], s[2]);
      p.v[got[g]] = Vec3(s[3], s[4], s[5]);
      p.w[got[g]] = Vec3(s[6], s[7], s[8]);
    }
  }
}

void SlabDomain::keep_wall_forces(const World& w) {
  const WallContactList& c = w.wall_contacts;
  wall_pushes_.resize(c.size());
  for (std::size_t k = 0; k < c.size(); ++k) wall_pushes_[k] = {key_[c.particle[k]], c.wall[k], c.f[k]};
}

std::vector<Vec3> SlabDomain::whole_wall_forces(const World& w) {
  // Every rank's wall pairs to the root, merged into the single list's order there.
  const std::vector<WallPush>& mine = wall_pushes_;
  const int bytes = static_cast<int>(mine.size() * sizeof(WallPush));
  count(bytes + sizeof bytes, 2);
  std::vector<int> counts(size_), at(size_, 0);
  MPI_Gather(&bytes, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, comm_);
  std::vector<WallPush> all;
  if (root()) {
    for (int r = 1; r < size_; ++r) at[r] = at[r - 1] + counts[r - 1];
    all.resize(static_cast<std::size_t>(at[size_ - 1] + counts[size_ - 1]) / sizeof(WallPush));
  }
  MPI_Gatherv(mine.data(), bytes, MPI_BYTE, all.data(), counts.data(), at.data(), MPI_BYTE, 0, comm_);
  std::vector<Vec3> force(w.walls.size(), Vec3::Zero());
  if (!root()) return force;
  // Each rank's block is in its list's order already: merged, not sorted.
  const auto before = [](const WallPush& a, const WallPush& b) { return a.key != b.key ? a.key < b.key : a.wall < b.wall; };
  for (int r = 1; r < size_; ++r)
    std::inplace_merge(all.begin(), all.begin() + at[r] / static_cast<int>(sizeof(WallPush)),
                       all.begin() + (at[r] + counts[r]) / static_cast<int>(sizeof(WallPush)), before);
  for (const WallPush& e : all) force[e.wall] -= e.f;
  return force;
}

void SlabDomain::migrate(World& w, const std::vector<Effect*>& effects) {
  Particles& p = w.particles;
  ContactList& c = w.contacts;
  WallContactList& wc = w.wall_contacts;
  const std::size_t owned = p.owned();
  const std::uint32_t S = c.slots_per_pair, SW = wc.slots_per_pair;
  rebalance(p);
  // Where each owned particle goes: 0 stays, 1 to rank - 1, 2 to rank + 1.
  std::vector<std::uint8_t> goes(p.size(), 0);
  std::vector<std::uint32_t> stay, leave[2];
  std::ostringstream too_far;
  for (std::size_t q = 0; q < owned; ++q) {
    const int s = slab_of(p.x[q][2]);
    if (s == rank_) {
      stay.push_back(static_cast<std::uint32_t>(q));
      continue;
    }
    if (std::abs(s - rank_) > 1 && too_far.tellp() == 0)
      too_far << "unstable: particle " << p.id[q] << " crossed a whole slab (rank " << rank_ << " to " << s
              << ") between two neighbour rebuilds at step " << w.step;
    const int d = s < rank_ ? 0 : 1;
    goes[q] = static_cast<std::uint8_t>(d + 1);
    ++migrated_;
    leave[d].push_back(static_cast<std::uint32_t>(q));
  }
  double crossed = too_far.tellp() > 0;  // every rank stops, or none
  max_over_processes(&crossed, 1);
  if (crossed > 0)
    throw InstabilityError(too_far.tellp() > 0 ? too_far.str() : "unstable: a particle crossed a whole slab between two neighbour rebuilds at step " + std::to_string(w.step));
  // The leavers, then the histories of their contacts and wall contacts.
  std::vector<char> out[2], in[2], pairs_out[2], walls_out[2];
  std::uint64_t pair_count[2] = {0, 0}, wall_count[2] = {0, 0};
  for (std::size_t k = 0; k < c.size(); ++k) {
    if (!has_history(c.fn[k], c.fs[k])) continue;
    const std::uint32_t a = c.i[k], b = c.j[k];
    for (int d = 0; d < 2; ++d)
      if (goes[a] == d + 1 || goes[b] == d + 1) {
        ByteWriter bw{pairs_out[d]};
        put_pair(bw, key_[a], key_[b], c.fs[k], c.fn[k], S ? &c.slots[k * S] : nullptr, S);
        ++pair_count[d];
      }
  }
  for (std::size_t k = 0; k < wc.size(); ++k) {
    const std::uint32_t q = wc.particle[k];
    if (!goes[q] || !has_history(wc.fn[k], wc.fs[k])) continue;
    const int d = goes[q] - 1;
    ByteWriter bw{walls_out[d]};
    put_pair(bw, key_[q], wc.wall[k], wc.fs[k], wc.fn[k], SW ? &wc.slots[k * SW] : nullptr, SW);
    ++wall_count[d];
  }
  // The effects' links of the leavers (a link to a grain that stays goes too: the new owner
  // needs it, and the old keeps it if the other grain is still its own).
  std::vector<LinkRecords> links = export_all(effects, key_);
  std::vector<ParticleRecords> data = export_data(effects, p);
  std::vector<std::uint32_t> links_out[2];
  for (int d = 0; d < 2; ++d) {
    pack_particles(p, key_, leave[d], out[d]);
    ByteWriter bw{out[d]};
    bw.put(pair_count[d]);
    out[d].insert(out[d].end(), pairs_out[d].begin(), pairs_out[d].end());
    bw.put(wall_count[d]);
    out[d].insert(out[d].end(), walls_out[d].begin(), walls_out[d].end());
    for (const LinkRecords& l : links) {
      links_out[d].clear();
      for (std::size_t k = 0; k < l.size() && !leave[d].empty(); ++k) {
        const std::int64_t a = local_of(l.a[k]), b = local_of(l.b[k]);
        const auto leaves = [&](std::int64_t q) { return q >= 0 && goes[static_cast<std::size_t>(q)] == d + 1; };
        if (leaves(a) || leaves(b)) links_out[d].push_back(static_cast<std::uint32_t>(k));
      }
      put_links(bw, l, links_out[d]);
    }
    put_data(bw, data, leave[d]);
  }
  // Slip work is counted once, by the rank that owns a pair's i, and retired here, before the
  // lists are rewritten (the pairs a rank no longer holds take theirs with them).
  for (std::size_t k = 0; k < c.size(); ++k)
    if (c.i[k] < owned) c.retired_slip_work += c.slip_work[k];
  for (double s : wc.slip_work) wc.retired_slip_work += s;
  exchange(out, in);

  // The new owned particles: those that stay, and the arrivals, in key order.
  const std::vector<std::uint64_t> old_key = key_;
  Particles mine;
  mine.next_id = p.next_id;
  std::vector<std::uint64_t> keys;
  copy_particles(p, key_, stay, mine, keys);
  std::vector<TravellingPair> arrived_pairs, arrived_walls;
  for (int d = 0; d < 2; ++d) {
    if (in[d].empty()) continue;
    ByteReader r{in[d].data()};
    unpack_particles(r, mine, keys);
    for (auto n = r.get<std::uint64_t>(); n > 0; --n) arrived_pairs.push_back(get_pair(r, S));
    for (auto n = r.get<std::uint64_t>(); n > 0; --n) arrived_walls.push_back(get_pair(r, SW));
    for (LinkRecords& l : links) get_links(r, l);  // with the links held here, by key
    get_data(r, data);
  }
  sort_by_key(mine, keys);

  // The old lists, kept for their histories (VerletBuilder carries them into the new lists),
  // rewritten for the new indices, with the arrivals' histories added.
  ContactList old_c = std::move(c);
  WallContactList old_wc = std::move(wc);
  c = ContactList{};
  wc = WallContactList{};
  c.slots_per_pair = S, wc.slots_per_pair = SW;
  c.retired_slip_work = old_c.retired_slip_work, wc.retired_slip_work = old_wc.retired_slip_work;
  choose_ghosts(std::move(mine), std::move(keys), w);
  const std::size_t now_owned = w.particles.owned();
  auto keep_pair = [&](std::uint64_t ki, std::uint64_t kj, const Vec3& fs, double fn, const Vec3* slots) {
    const std::int64_t a = local_of(ki), b = local_of(kj);
    if (a < 0 || b < 0 || (a >= static_cast<std::int64_t>(now_owned) && b >= static_cast<std::int64_t>(now_owned))) return;
    c.i.push_back(static_cast<std::uint32_t>(a));
    c.j.push_back(static_cast<std::uint32_t>(b));
    c.fs.push_back(fs);
    c.fn.push_back(fn);
    for (std::uint32_t s = 0; s < S; ++s) c.slots.push_back(slots[s]);
  };
  auto keep_wall = [&](std::uint64_t key, std::uint64_t wall, const Vec3& fs, double fn, const Vec3* slots) {
    const std::int64_t q = local_of(key);
    if (q < 0 || q >= static_cast<std::int64_t>(now_owned)) return;  // wall pairs are the owner's
    wc.particle.push_back(static_cast<std::uint32_t>(q));
    wc.wall.push_back(static_cast<std::uint8_t>(wall));
    wc.fs.push_back(fs);
    wc.fn.push_back(fn);
    for (std::uint32_t s = 0; s < SW; ++s) wc.slots.push_back(slots[s]);
  };
  for (std::size_t k = 0; k < old_c.size(); ++k)
    if (has_history(old_c.fn[k], old_c.fs[k]))
      keep_pair(old_key[old_c.i[k]], old_key[old_c.j[k]], old_c.fs[k], old_c.fn[k], S ? &old_c.slots[k * S] : nullptr);
  for (const TravellingPair& t : arrived_pairs) keep_pair(t.ki, t.kj, t.fs, t.fn, t.slots.data());
  for (std::size_t k = 0; k < old_wc.size(); ++k)
    if (has_history(old_wc.fn[k], old_wc.fs[k]))
      keep_wall(old_key[old_wc.particle[k]], old_wc.wall[k], old_wc.fs[k], old_wc.fn[k],
                SW ? &old_wc.slots[k * SW] : nullptr);
  for (const TravellingPair& t : arrived_walls) keep_wall(t.ki, t.kj, t.fs, t.fn, t.slots.data());
  c.slip_work.assign(c.size(), 0.0);  // retired above
  wc.slip_work.assign(wc.size(), 0.0);

  std::string missing;
  std::vector<LinkRecords> kept_links(effects.size());
  for (std::size_t e = 0; e < effects.size(); ++e)
    if (links[e].words > 0)
      if (std::string m = keep_links(links[e], now_owned, kept_links[e]); missing.empty()) missing = std::move(m);
  double stretched = !missing.empty();  // every rank stops, or none
  max_over_processes(&stretched, 1);
  if (stretched > 0)
    throw InstabilityError("unstable: " + (missing.empty() ? std::string("a bond") : missing) + " at step " +
                           std::to_string(w.step) + ": a bond stretched that far without breaking");
  for (std::size_t e = 0; e < effects.size(); ++e)
    if (links[e].words > 0) effects[e]->import_links(kept_links[e]);
  import_data(effects, data, w.particles);
}

void SlabDomain::max_over_processes(double* values, int n) {
  // MPI_MAX of a NaN is undefined: each NaN travels as a flag beside the value.
  std::vector<double> both(2 * static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    const bool nan = std::isnan(values[k]);
    both[k] = nan ? -std::numeric_limits<double>::infinity() : values[k];
    both[n + k] = nan ? 1.0 : 0.0;
  }
  MPI_Allreduce(MPI_IN_PLACE, both.data(), 2 * n, MPI_DOUBLE, MPI_MAX, comm_);
  count(static_cast<double>(both.size() * sizeof(double)));
  for (int k = 0; k < n; ++k) values[k] = both[n + k] > 0 ? std::nan("") : both[k];
}

void SlabDomain::sum_over_processes(double* values, int n) {
  MPI_Allreduce(MPI_IN_PLACE, values, n, MPI_DOUBLE, MPI_SUM, comm_);
  count(static_cast<double>(n * sizeof(double)));
}

void SlabDomain::sum_in_key_order(const std::vector<double>& terms, int columns, double* sums) {
  // Each owned particle's key and terms to the root, which adds them up in key order.
  const std::size_t owned = terms.size() / static_cast<std::size_t>(columns);
  const std::size_t row = 1 + static_cast<std::size_t>(columns);
  std::vector<double>& mine = scratch_send_;
  mine.resize(owned * row);
  for (std::size_t q = 0; q < owned; ++q) {
    std::memcpy(&mine[q * row], &key_[q], sizeof(double));  // the key's bits travel as a double
    std::copy_n(&terms[q * columns], columns, &mine[q * row + 1]);
  }
  const int n = static_cast<int>(mine.size());
  std::vector<int> counts(size_), at(size_, 0);
  MPI_Gather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, comm_);
  std::vector<double>& all = scratch_recv_;
  if (root()) {
    for (int r = 1; r < size_; ++r) at[r] = at[r - 1] + counts[r - 1];
    all.resize(static_cast<std::size_t>(at[size_ - 1] + counts[size_ - 1]));
  }
  MPI_Gatherv(mine.data(), n, MPI_DOUBLE, all.data(), counts.data(), at.data(), MPI_DOUBLE, 0, comm_);
  count(static_cast<double>(n * sizeof(double) + sizeof n), 2);
  if (!root()) return;
  const std::size_t rows = all.size() / row;
  std::vector<std::uint64_t> keys(rows);
  for (std::size_t k = 0; k < rows; ++k) std::memcpy(&keys[k], &all[k * row], sizeof(std::uint64_t));
  const std::vector<std::uint32_t> order = by_key(keys);
  for (int c = 0; c < columns; ++c) {
    double s = 0;
    for (std::uint32_t k : order) s += all[k * row + 1 + static_cast<std::size_t>(c)];
    sums[c] = s;
  }
}

TimeStepEstimate SlabDomain::smallest(const TimeStepEstimate& here, const Particles& p) {
  struct Candidate {
    double critical;
    std::uint64_t key;
    std::int64_t id;
    double mass, k_trans, k_rot;
  };
  Candidate mine{here.critical, std::numeric_limits<std::uint64_t>::max(), here.limiting_id,
                 here.limiting_mass, here.limiting_k_trans, here.limiting_k_rot};
  for (std::size_t q = 0; q < p.owned(); ++q)
    if (p.id[q] == here.limiting_id) mine.key = key_[q];
  std::vector<Candidate> all(size_);
  MPI_Allgather(&mine, sizeof(Candidate), MPI_BYTE, all.data(), sizeof(Candidate), MPI_BYTE, comm_);
  count(sizeof(Candidate));
  const Candidate& best = *std::min_element(all.begin(), all.end(), [](const Candidate& a, const Candidate& b) {
    return a.critical != b.critical ? a.critical < b.critical : a.key < b.key;
  });
  TimeStepEstimate e;
  e.critical = best.critical;
  e.limiting_id = best.id;
  e.limiting_mass = best.mass;
  e.limiting_k_trans = best.k_trans;
  e.limiting_k_rot = best.k_rot;
  return e;
}

const World& SlabDomain::gather(const World& w) {
  collect(w, nullptr, nullptr);
  return gathered_;
}

std::pair<World, std::vector<Vec3>> SlabDomain::gather_state(const World& w, const std::vector<Vec3>& x_ref) {
  std::vector<Vec3> whole_ref;
  collect(w, &x_ref, &whole_ref);
  return {std::move(gathered_), std::move(whole_ref)};
}

void SlabDomain::collect(const World& w, const std::vector<Vec3>* x_ref, std::vector<Vec3>* whole_ref) {
  std::vector<Vec3> wall_force = whole_wall_forces(w);
  const Particles& p = w.particles;
  const std::size_t owned = p.owned();
  const ContactList& c = w.contacts;
  const WallContactList& wc = w.wall_contacts;
  const std::uint32_t S = c.slots_per_pair, SW = wc.slots_per_pair;
  const bool whole_state = x_ref != nullptr;  // a checkpoint's: every field, and the reference positions
  // Every owned particle; every pair whose i is owned (so each pair comes once); every wall pair.
  std::vector<char> bytes;
  pack_particles(p, key_, all_up_to(owned), bytes);
  ByteWriter bw{bytes};
  if (whole_state)
    for (std::size_t q = 0; q < owned; ++q) bw.put((*x_ref)[q]);
  std::uint64_t pairs = 0;
  for (std::size_t k = 0; k < c.size(); ++k) pairs += c.i[k] < owned;
  bw.put(pairs);
  for (std::size_t k = 0; k < c.size(); ++k)
    if (c.i[k] < owned) {
      bw.put(key_[c.i[k]]), bw.put(key_[c.j[k]]), bw.put(c.kn[k]), bw.put(c.ks[k]), bw.put(c.mu[k]);
      bw.put(c.fs[k]), bw.put(c.slip_work[k]), bw.put(c.fn[k]);
      if (!whole_state) continue;
      bw.put(c.f[k]), bw.put(c.nxfs[k]), bw.put(c.half_overlap[k]);
      for (std::uint32_t m = 0; m < S; ++m) bw.put(c.slots[k * S + m]);
    }
  bw.put<std::uint64_t>(wc.size());
  for (std::size_t k = 0; k < wc.size(); ++k) {
    bw.put(key_[wc.particle[k]]), bw.put<std::uint64_t>(wc.wall[k]), bw.put(wc.kn[k]), bw.put(wc.ks[k]);
    bw.put(wc.mu[k]), bw.put(wc.fs[k]), bw.put(wc.slip_work[k]), bw.put(wc.fn[k]);
    if (!whole_state) continue;
    bw.put(wc.f[k]), bw.put(wc.t[k]), bw.put(0.0);
    for (std::uint32_t m = 0; m < SW; ++m) bw.put(wc.slots[k * SW + m]);
  }
  for (double s : {c.retired_slip_work, wc.retired_slip_work, w.damping_work, w.mass_scaling_loss, w.boundary_work})
    bw.put(s);

  std::vector<int> at;
  std::vector<char> all = gather_bytes(bytes, at);
  std::vector<char>().swap(bytes);
  gathered_ = World{};
  if (!root()) return;

  World& g = gathered_;
  g.walls = w.walls;
  g.wall_force = std::move(wall_force);
  g.step = w.step, g.time = w.time, g.dt = w.dt;
  g.particles.next_id = p.next_id;
  g.contacts.slots_per_pair = S;
  g.wall_contacts.slots_per_pair = SW;
  // One record for a pair and for a wall pair (kj: the wall); f2 and h are a pair's n x fs and
  // half overlap, a wall pair's moment (and no h).
  struct Pair {
    std::uint64_t ki, kj;
    double kn, ks, mu;
    Vec3 fs;
    double slip, fn;
    Vec3 f, f2;
    double h;
    std::vector<Vec3> slots;
  };
  std::vector<Pair> gp, gw;
  std::vector<std::uint64_t> keys;
  std::vector<Vec3> refs;
  for (int r = 0; r < size_; ++r) {
    ByteReader rd{all.data() + at[r]};
    const std::size_t before = keys.size();
    unpack_particles(rd, g.particles, keys);
    if (whole_state)
      for (std::size_t q = before; q < keys.size(); ++q) refs.push_back(rd.get<Vec3>());
    for (auto [list, slots] : {std::pair{&gp, S}, std::pair{&gw, SW}})
      for (auto m = rd.get<std::uint64_t>(); m > 0; --m) {
        Pair e{rd.get<std::uint64_t>(), rd.get<std::uint64_t>(), rd.get<double>(), rd.get<double>(),
               rd.get<double>(), rd.get<Vec3>(), rd.get<double>(), rd.get<double>(), Vec3::Zero(), Vec3::Zero(), 0, {}};
        if (whole_state) {
          e.f = rd.get<Vec3>(), e.f2 = rd.get<Vec3>(), e.h = rd.get<double>();
          for (std::uint32_t k = 0; k < slots; ++k) e.slots.push_back(rd.get<Vec3>());
        }
        list->push_back(std::move(e));
      }
    g.contacts.retired_slip_work += rd.get<double>();
    g.wall_contacts.retired_slip_work += rd.get<double>();
    g.damping_work += rd.get<double>();
    g.mass_scaling_loss += rd.get<double>();
    g.boundary_work += rd.get<double>();
  }
  std::vector<char>().swap(all);
  // In key order: the particles (with their reference positions), then both lists.
  const std::vector<std::uint32_t> order = sort_by_key(g.particles, keys);
  if (whole_ref) {
    whole_ref->resize(refs.size());
    for (std::size_t k = 0; k < order.size(); ++k) (*whole_ref)[k] = refs[order[k]];
  }
  const auto index = [&keys](std::uint64_t k) {
    return static_cast<std::uint32_t>(std::lower_bound(keys.begin(), keys.end(), k) - keys.begin());
  };
  const auto by_keys = [](const Pair& a, const Pair& b) { return a.ki != b.ki ? a.ki < b.ki : a.kj < b.kj; };
  std::sort(gp.begin(), gp.end(), by_keys);
  std::sort(gw.begin(), gw.end(), by_keys);
  ContactList& gc = g.contacts;
  for (const Pair& e : gp) {
    gc.i.push_back(index(e.ki)), gc.j.push_back(index(e.kj));
    gc.kn.push_back(e.kn), gc.ks.push_back(e.ks), gc.mu.push_back(e.mu), gc.fs.push_back(e.fs);
    gc.slip_work.push_back(e.slip), gc.fn.push_back(e.fn);
    if (!whole_state) continue;
    gc.f.push_back(e.f), gc.nxfs.push_back(e.f2), gc.half_overlap.push_back(e.h);
    gc.slots.insert(gc.slots.end(), e.slots.begin(), e.slots.end());
  }
  index_pairs_by_particle(g.particles.size(), gc.i, gc.j, gc.first, gc.entry);
  WallContactList& gwc = g.wall_contacts;
  for (const Pair& e : gw) {
    gwc.particle.push_back(index(e.ki)), gwc.wall.push_back(static_cast<std::uint8_t>(e.kj));
    gwc.kn.push_back(e.kn), gwc.ks.push_back(e.ks), gwc.mu.push_back(e.mu), gwc.fs.push_back(e.fs);
    gwc.slip_work.push_back(e.slip), gwc.fn.push_back(e.fn);
    if (!whole_state) continue;
    gwc.f.push_back(e.f), gwc.t.push_back(e.f2);
    gwc.slots.insert(gwc.slots.end(), e.slots.begin(), e.slots.end());
  }
}

void SlabDomain::end_facts(std::vector<std::pair<std::string, std::string>>& facts) {
  const double owned = static_cast<double>(order_.size() - ghosts_), ghosts = static_cast<double>(ghosts_);
  double sums[] = {sent_bytes_, migrated_};
  double most[] = {messages_, owned, -owned, ghosts};
  MPI_Allreduce(MPI_IN_PLACE, sums, 2, MPI_DOUBLE, MPI_SUM, comm_);
  MPI_Allreduce(MPI_IN_PLACE, most, 4, MPI_DOUBLE, MPI_MAX, comm_);
  const double steps = std::max(steps_, 1.0);
  std::ostringstream b, m, g;
  b << std::llround(sums[0] / steps);
  m << std::round(10 * most[0] / steps) / 10;
  g << std::llround(-most[2]) << "-" << std::llround(most[1]) << ", " << std::llround(most[3]);
  facts.emplace_back(events::run_key::mpi_bytes_per_step, b.str());
  facts.emplace_back(events::run_key::mpi_messages_per_step, m.str());
  facts.emplace_back(events::run_key::mpi_migrations, std::to_string(std::llround(sums[1])));
  facts.emplace_back(events::run_key::mpi_grains_per_rank, g.str());
  facts.emplace_back(events::run_key::mpi_rebalances, std::to_string(rebalances_));
}

void SlabDomain::abort_all(const std::string& why) {
  std::fprintf(stderr, "%s (rank %d ends all %d)\n", why.c_str(), rank_, size_);
  MPI_Abort(comm_, 1);
  std::abort();  // MPI_Abort does not return
}

std::string SlabDomain::from_root(const std::string& text) {
  std::uint64_t n = text.size();
  MPI_Bcast(&n, 1, MPI_UINT64_T, 0, comm_);
  std::string out = root() ? text : std::string(n, '\0');
  MPI_Bcast(out.data(), static_cast<int>(n), MPI_CHAR, 0, comm_);
  return out;
}

}  // namespace dem
