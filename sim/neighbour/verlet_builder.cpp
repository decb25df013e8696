#include "neighbour/verlet_builder.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <new>
#include <omp.h>

#include "core/pair_index.h"
#include "core/parallel.h"

namespace dem {

namespace {

// Linked cells over the particles' bounding box, particles sorted by cell (x fastest), so a run
// of cells along x is one contiguous range of `order`, and of `packed`, which holds the
// particles' x, y, z and r in that order: a scan reads memory in sequence. The cell is the
// median grain's reach (its diameter plus the skin), not the largest's: once crushing has made
// most particles small fragments, cells sized for the intact grains hold hundreds of fragments
// each. Twice that reach: a particle then scans 1-4 rows of cells instead of 9, each longer.
// The rows' own cost is most of the search (late in scene 2, 1.1 million rows of 3.7
// candidates each a rebuild): its late steps ran 4 % faster with cells twice as wide (2.5 and
// 3 times: the same; the whole run 1.5 %), a rebuild of the peers' packing (near one size) 5 %
// slower.
struct CellGrid {
  Vec3 origin;
  double h = 0;
  int n[3] = {1, 1, 1};
  std::vector<std::uint32_t> cell_start;  // size cells + 1
  std::vector<std::uint32_t> order;       // particle indices sorted by cell
  std::vector<double> packed;             // x, y, z, r of particle order[k] at 4 k

  int coord(double x, int axis) const {
    const int c = static_cast<int>(std::floor((x - origin[axis]) / h));
    return std::clamp(c, 0, n[axis] - 1);
  }
  std::size_t cell(int cx, int cy, int cz) const {
    return (static_cast<std::size_t>(cz) * n[1] + cy) * n[0] + cx;
  }
  // Distance from x to cell c's extent along the axis (0 inside it).
  double gap(double x, int c, int axis) const {
    const double lo = origin[axis] + c * h;
    return std::max(std::max(lo - x, x - (lo + h)), 0.0);
  }

  void build(const Particles& p, double skin) {
    const std::size_t np = p.size();
    Vec3 lo = p.x[0], hi = p.x[0];
    for (std::size_t k = 0; k < np; ++k) {
      lo = lo.cwiseMin(p.x[k]);
      hi = hi.cwiseMax(p.x[k]);
    }
    std::vector<double> r(p.radius.begin(), p.radius.end());
    std::nth_element(r.begin(), r.begin() + static_cast<std::ptrdiff_t>(np / 2), r.end());
    origin = lo;
    h = 2 * (2 * r[np / 2] + skin);
    // Keep the grid within a few cells per particle even if one particle strays far.
    const double max_cells = 8.0 * static_cast<double>(np) + 64;
    for (;;) {
      double cells = 1;
      for (int a = 0; a < 3; ++a) {
        n[a] = std::max(1, static_cast<int>(std::ceil((hi[a] - lo[a]) / h)));
        cells *= n[a];
      }
      if (cells <= max_cells) break;
      h *= 1.5;
    }
    const std::size_t cells = static_cast<std::size_t>(n[0]) * n[1] * n[2];
    std::vector<std::uint32_t> cell_of(np);
    cell_start.assign(cells + 1, 0);
    for (std::size_t k = 0; k < np; ++k) {
      cell_of[k] = static_cast<std::uint32_t>(
          cell(coord(p.x[k][0], 0), coord(p.x[k][1], 1), coord(p.x[k][2], 2)));
      ++cell_start[cell_of[k] + 1];
    }
    for (std::size_t c = 0; c < cells; ++c) cell_start[c + 1] += cell_start[c];
    order.resize(np);
    packed.resize(4 * np);
    std::vector<std::uint32_t> fill(cell_start.begin(), cell_start.end() - 1);
    for (std::size_t k = 0; k < np; ++k) {
      const std::uint32_t at = fill[cell_of[k]]++;
      order[at] = static_cast<std::uint32_t>(k);
      packed[4 * at] = p.x[k][0];
      packed[4 * at + 1] = p.x[k][1];
      packed[4 * at + 2] = p.x[k][2];
      packed[4 * at + 3] = p.radius[k];
    }
  }
};

std::uint64_t key(std::uint32_t a, std::uint32_t b) {
  return (static_cast<std::uint64_t>(a) << 32) | b;
}

// The pairs particle a finds among grid places [s, e) into out[used..], which has room: b
// with rb < ra (ties: the higher index) and a gap below the skin. Without branches (the radius
// test goes either way at random): every candidate is written, and kept by advancing `used`.
inline std::size_t scan_run(const CellGrid& g, std::uint32_t a, double xa, double ya, double za, double ra,
                            double skin, std::uint32_t s, std::uint32_t e, std::uint64_t* __restrict out,
                            std::size_t used) {
  const double* __restrict P = g.packed.data();
  const std::uint32_t* __restrict O = g.order.data();
  for (std::uint32_t k = s; k < e; ++k) {
    const std::uint32_t b = O[k];
    const double rb = P[4 * k + 3];
    const double dx = P[4 * k] - xa, dy = P[4 * k + 1] - ya, dz = P[4 * k + 2] - za;
    const double cut = ra + rb + skin;
    const bool found_here = (rb < ra) | ((rb == ra) & (b > a));  // else b finds it (or b is a)
    const bool near = dx * dx + dy * dy + dz * dz < cut * cut;
    out[used] = b < a ? key(b, a) : key(a, b);
    used += found_here & near;
  }
  return used;
}

// The pairs particle a finds, scanning every row of cells its reach covers, into out from
// `used` (out grows as needed); returns the new count.
std::size_t pairs_of(const CellGrid& g, const double* __restrict X, const double* __restrict R, std::uint32_t a,
                     double skin, std::vector<std::uint64_t>& out, std::size_t used) {
  const double xa = X[3 * a], ya = X[3 * a + 1], za = X[3 * a + 2], ra = R[a];
  const double reach = 2 * ra + skin;
  int lo[3], hi[3];
  for (int ax = 0; ax < 3; ++ax) {
    lo[ax] = g.coord(X[3 * a + ax] - reach, ax);
    hi[ax] = g.coord(X[3 * a + ax] + reach, ax);
  }
  // Room for every candidate: the rows' places all lie in [from, to).
  const std::uint32_t from = g.cell_start[g.cell(lo[0], lo[1], lo[2])], to = g.cell_start[g.cell(hi[0], hi[1], hi[2]) + 1];
  if (used + (to - from) > out.size()) out.resize(std::max(2 * out.size(), used + (to - from)));
  std::uint64_t* __restrict buf = out.data();
  // A row of cells wholly beyond the reach holds no partner (with a hair of margin for the
  // rounding of the cell bounds).
  const double reach2 = (reach + 1e-9 * g.h) * (reach + 1e-9 * g.h);
  for (int cz = lo[2]; cz <= hi[2]; ++cz) {
    const double gz = g.gap(za, cz, 2);
    for (int cy = lo[1]; cy <= hi[1]; ++cy) {
      const double gy = g.gap(ya, cy, 1);
      if (gy * gy + gz * gz >= reach2) continue;
      const std::uint32_t s = g.cell_start[g.cell(lo[0], cy, cz)];
      const std::uint32_t e = g.cell_start[g.cell(hi[0], cy, cz) + 1];
      used = scan_run(g, a, xa, ya, za, ra, skin, s, e, buf, used);
    }
  }
  return used;
}

// Candidate pairs (i < j, gap below the skin), sorted by (i, j). Each pair is found by its larger
// particle (ties: the lower index), which need look only as far as its own diameter plus the
// skin: a fragment searches a fragment's reach, not an intact grain's.
std::vector<std::uint64_t> find_pairs(const Particles& p, double skin, VerletBuilder::SearchBuffers& buf) {
  const std::size_t np = p.size();
  if (np < 2) return {};
  CellGrid grid;
  grid.build(p, skin);
  const std::size_t lists = static_cast<std::size_t>(omp_get_max_threads());
  buf.found.resize(lists);
  buf.used.assign(lists, 0);
  // A packing of many coincident grains has pairs beyond any memory: the allocation fails
  // inside the region, where an exception must not leave it. It is rethrown after.
  bool out_of_memory = false;
  const double* X = flat(p.x);
  const double* R = p.radius.data();
  parallel_region(static_cast<std::ptrdiff_t>(np), [&] {
    try {
      // Chunked by the team actually running (one thread for small lists).
      const int t = omp_get_thread_num(), team = omp_get_num_threads();
      const std::size_t begin = np * t / team, end = np * (t + 1) / team;
      std::size_t used = 0;
      for (std::size_t a = begin; a < end; ++a)
        used = pairs_of(grid, X, R, static_cast<std::uint32_t>(a), skin, buf.found[t], used);
      buf.used[t] = used;
    } catch (const std::bad_alloc&) {
#pragma omp atomic write
      out_of_memory = true;
    }
  });
  if (out_of_memory) throw std::bad_alloc();
  // Sorted by (i, j): counted into place by i, each thread placing its own pairs (after those
  // the threads before it found for the same i), then each i's few partners sorted.
  buf.slot.resize(lists);
  std::size_t total = 0;
  for (std::size_t s = 0; s < lists; ++s) {
    buf.slot[s].assign(np, 0);
    total += buf.used[s];
  }
  std::vector<std::uint64_t> all(total);
  std::vector<std::uint32_t> first(np + 1);
  const auto lists_n = static_cast<std::ptrdiff_t>(lists), np_n = static_cast<std::ptrdiff_t>(np);
  parallel_region(static_cast<std::ptrdiff_t>(total), [&] {
#pragma omp for schedule(static, 1)
    for (std::ptrdiff_t s = 0; s < lists_n; ++s)
      for (std::size_t k = 0; k < buf.used[s]; ++k) ++buf.slot[s][buf.found[s][k] >> 32];
#pragma omp single
    {
      std::uint32_t at = 0;
      for (std::size_t q = 0; q < np; ++q) {
        first[q] = at;
        for (std::size_t s = 0; s < lists; ++s) {
          const std::uint32_t here = buf.slot[s][q];
          buf.slot[s][q] = at;
          at += here;
        }
      }
      first[np] = at;
    }
#pragma omp for schedule(static, 1)
    for (std::ptrdiff_t s = 0; s < lists_n; ++s)
      for (std::size_t k = 0; k < buf.used[s]; ++k) all[buf.slot[s][buf.found[s][k] >> 32]++] = buf.found[s][k];
#pragma omp for schedule(static)
    for (std::ptrdiff_t q = 0; q < np_n; ++q) std::sort(all.begin() + first[q], all.begin() + first[q + 1]);
  });
  return all;
}

// The pairs (local indices, i < j) as keys of their places in `order`, the lower first, sorted,
// without the pairs of two ghosts.
std::vector<std::uint64_t> in_order(const std::vector<std::uint64_t>& pairs, const std::vector<std::uint32_t>& order,
                                    std::size_t owned) {
  std::vector<std::uint64_t> out;
  out.reserve(pairs.size());
  for (std::uint64_t k : pairs) {
    const std::uint32_t a = static_cast<std::uint32_t>(k >> 32), b = static_cast<std::uint32_t>(k & 0xffffffffu);
    if (a >= owned && b >= owned) continue;
    out.push_back(key(std::min(order[a], order[b]), std::max(order[a], order[b])));
  }
  std::sort(out.begin(), out.end());
  return out;
}

// A pair's springs from its two particles': the stiffnesses in series, the lesser friction.
inline void set_pair_springs(const Particles& p, ContactList& c, std::size_t k) {
  const std::uint32_t a = c.i[k], b = c.j[k];
  c.kn[k] = in_series(p.kn[a], p.kn[b]);
  c.ks[k] = in_series(p.ks[a], p.ks[b]);
  c.mu[k] = std::min(p.friction[a], p.friction[b]);
}

void set_wall_springs(const Particles& p, const std::vector<Wall>& walls, WallContactList& wc) {
  for (std::size_t k = 0; k < wc.size(); ++k) {
    const std::uint32_t a = wc.particle[k];
    const Wall& w = walls[wc.wall[k]];
    wc.kn[k] = in_series(p.kn[a], w.kn);
    wc.ks[k] = in_series(p.ks[a], w.ks);
    wc.mu[k] = std::min(p.friction[a], w.friction);
  }
}

// v sized n, with room to grow by an eighth when it must grow: a sample that compacts or
// crushes adds pairs at nearly every rebuild, and a fresh allocation each time costs its page
// faults (with the zero fill and the serial writes after it, 12 of a rebuild's 28 ms late in
// scene 2). Old entries are left for the caller to overwrite.
template <class T>
void size_with_room(std::vector<T>& v, std::size_t n) {
  if (n > v.capacity()) {
    v.clear();
    v.reserve(n + n / 8);
  }
  v.resize(n);
}

}  // namespace

void VerletBuilder::refresh_springs(const Particles& p, const std::vector<Wall>& walls,
                                    ContactList& c, WallContactList& wc) {
  const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(c.size());
  parallel_region(n, [&] {
#pragma omp for schedule(static)
    for (std::ptrdiff_t k = 0; k < n; ++k) set_pair_springs(p, c, static_cast<std::size_t>(k));
  });
  set_wall_springs(p, walls, wc);
}

void VerletBuilder::rebuild(const Particles& p, const std::vector<Wall>& walls, ContactList& c,
                            WallContactList& wc, const std::vector<std::int64_t>& remap,
                            const std::vector<std::uint32_t>& order) {
  const std::size_t np = p.size();
  ++builds_;
  // A particle's place in the pairs' order, and the particle at each place.
  const auto place = [&order](std::int64_t q) { return order.empty() ? static_cast<std::uint32_t>(q) : order[q]; };
  std::vector<std::uint32_t> at_place;
  if (!order.empty()) {
    at_place.resize(np);
    for (std::size_t q = 0; q < np; ++q) at_place[order[q]] = static_cast<std::uint32_t>(q);
  }

  for (double wk : c.slip_work) c.retired_slip_work += wk;
  for (double wk : wc.slip_work) wc.retired_slip_work += wk;
  // Old histories (shear force, and the last normal force so measurements right after a
  // rebuild still see the contacts), keyed by (new) indices, in sorted order.
  struct Carried {
    std::uint64_t key;
    Vec3 fs;
    double fn;
    std::uint32_t from;  // its old index: the effects' slots are copied from there
    double sign;         // -1 when a reordering swapped the pair (slots hold quantities on i)
  };
  std::vector<Carried> old_pairs;
  old_pairs.reserve(c.size());
  for (std::size_t k = 0; k < c.size(); ++k) {
    std::int64_t a = c.i[k], b = c.j[k];
    if (!remap.empty()) {
      a = remap[a];
      b = remap[b];
      if (a < 0 || b < 0) continue;
    }
    if (!(c.fn[k] > 0 || c.fs[k].squaredNorm() > 0)) continue;
    // A reordering may swap the pair: fs is the shear force on i, so it changes sign.
    const auto from = static_cast<std::uint32_t>(k);
    const std::uint32_t pa = place(a), pb = place(b);
    if (pa < pb)
      old_pairs.push_back({key(pa, pb), c.fs[k], c.fn[k], from, 1.0});
    else
      old_pairs.push_back({key(pb, pa), -c.fs[k], c.fn[k], from, -1.0});
  }
  std::vector<Carried> old_walls;
  for (std::size_t k = 0; k < wc.size(); ++k) {
    std::int64_t a = wc.particle[k];
    if (!remap.empty() && (a = remap[a]) < 0) continue;
    if (wc.fn[k] > 0 || wc.fs[k].squaredNorm() > 0)
      old_walls.push_back({key(static_cast<std::uint32_t>(a), wc.wall[k]), wc.fs[k], wc.fn[k], static_cast<std::uint32_t>(k), 1.0});
  }
  // Removals keep the order; a reordering of the particles does not.
  const auto by_key = [](const Carried& x, const Carried& y) { return x.key < y.key; };
  for (std::vector<Carried>* v : {&old_pairs, &old_walls})
    if (!std::is_sorted(v->begin(), v->end(), by_key)) std::sort(v->begin(), v->end(), by_key);

  std::vector<Vec3> old_slots, old_wall_slots;
  old_slots.swap(c.slots);
  old_wall_slots.swap(wc.slots);
  // An effect's history of a surviving pair, from its old place (S vectors a pair).
  auto carry_slots = [](const std::vector<Vec3>& from, std::vector<Vec3>& to, std::uint32_t S, std::size_t k,
                        const Carried& old) {
    for (std::uint32_t s = 0; s < S; ++s) to[k * S + s] = old.sign * from[std::size_t(old.from) * S + s];
  };

  // Ball-ball pairs, with the history of those that survive.
  const std::vector<std::uint64_t> pairs =
      order.empty() ? find_pairs(p, skin_, search_) : in_order(find_pairs(p, skin_, search_), order, p.owned());
  const std::size_t n = pairs.size();
  const std::uint32_t S = c.slots_per_pair;
  for (auto* v : {&c.i, &c.j}) size_with_room(*v, n);
  for (auto* v : {&c.kn, &c.ks, &c.mu, &c.slip_work, &c.fn, &c.half_overlap}) size_with_room(*v, n);
  for (auto* v : {&c.fs, &c.f, &c.nxfs}) size_with_room(*v, n);
  size_with_room(c.slots, n * S);
  // Every entry of every array written once, the threads splitting the pairs: the pair, its
  // springs, the history of a pair that survives (the old pairs are sorted by key like the new
  // ones: each thread finds its first by bisection), zero for the rest.
  parallel_region(static_cast<std::ptrdiff_t>(n), [&] {
    const int t = omp_get_thread_num(), team = omp_get_num_threads();
    const std::size_t begin = n * t / team, end = n * (t + 1) / team;
    if (begin == end) return;
    auto o = std::lower_bound(old_pairs.begin(), old_pairs.end(), pairs[begin],
                              [](const Carried& x, std::uint64_t k) { return x.key < k; });
    for (std::size_t k = begin; k < end; ++k) {
      const std::uint32_t pi = static_cast<std::uint32_t>(pairs[k] >> 32), pj = static_cast<std::uint32_t>(pairs[k] & 0xffffffffu);
      c.i[k] = order.empty() ? pi : at_place[pi];
      c.j[k] = order.empty() ? pj : at_place[pj];
      set_pair_springs(p, c, k);
      while (o != old_pairs.end() && o->key < pairs[k]) ++o;
      const bool kept = o != old_pairs.end() && o->key == pairs[k];
      c.fs[k] = kept ? o->fs : Vec3::Zero();
      c.fn[k] = kept ? o->fn : 0.0;
      if (kept)
        carry_slots(old_slots, c.slots, S, k, *o);
      else
        std::fill_n(c.slots.begin() + static_cast<std::ptrdiff_t>(k * S), S, Vec3::Zero());
      c.slip_work[k] = 0;
      c.f[k] = Vec3::Zero();
      c.nxfs[k] = Vec3::Zero();
      c.half_overlap[k] = 0;
    }
  });

  index_pairs_by_particle(np, c.i, c.j, c.first, c.entry);

  // Particle-wall pairs.
  wc.particle.clear();
  wc.wall.clear();
  for (std::size_t q = 0; q < p.owned(); ++q)  // in index order: the owned particles are in key order
    for (std::size_t w = 0; w < walls.size(); ++w)
      if (walls[w].distance(p.x[q]) - p.radius[q] < skin_) {
        wc.particle.push_back(static_cast<std::uint32_t>(q));
        wc.wall.push_back(static_cast<std::uint8_t>(w));
      }
  const std::size_t nw = wc.size();
  wc.kn.assign(nw, 0.0);
  wc.ks.assign(nw, 0.0);
  wc.mu.assign(nw, 0.0);
  wc.fs.assign(nw, Vec3::Zero());
  wc.slip_work.assign(nw, 0.0);
  wc.fn.assign(nw, 0.0);
  wc.f.assign(nw, Vec3::Zero());
  wc.t.assign(nw, Vec3::Zero());
  wc.slots.assign(nw * wc.slots_per_pair, Vec3::Zero());
  std::size_t o = 0;
  for (std::size_t k = 0; k < nw; ++k) {
    const std::uint64_t kk = key(wc.particle[k], wc.wall[k]);
    while (o < old_walls.size() && old_walls[o].key < kk) ++o;
    if (o < old_walls.size() && old_walls[o].key == kk) {
      wc.fs[k] = old_walls[o].fs;
      wc.fn[k] = old_walls[o].fn;
      carry_slots(old_wall_slots, wc.slots, wc.slots_per_pair, k, old_walls[o]);
    }
  }

  set_wall_springs(p, walls, wc);
  x_ref_ = p.x;
  wall_ref_.resize(walls.size());
  for (std::size_t w = 0; w < walls.size(); ++w) wall_ref_[w] = walls[w].position;
}

namespace {

// Pair k of a list moved to place `to` (within the list's size), slots with it.
template <class L>
void move_pair(L& c, std::size_t from, std::size_t to) {
  auto move = [&](auto& vec) { vec[to] = vec[from]; };
  visit_pair_arrays(move, c);
  const std::uint32_t S = c.slots_per_pair;
  std::copy_n(c.slots.begin() + static_cast<std::ptrdiff_t>(from * S), S, c.slots.begin() + static_cast<std::ptrdiff_t>(to * S));
}

template <class L>
void resize_pairs(L& c, std::size_t n) {
  auto resize = [n](auto& vec) { vec.resize(n); };
  visit_pair_arrays(resize, c);
  c.slots.resize(n * c.slots_per_pair);
}

// A new pair at place k: no history, no results yet (the springs are the caller's to set).
void clear_pair(ContactList& c, std::size_t k) {
  c.fs[k] = c.f[k] = c.nxfs[k] = Vec3::Zero();
  c.slip_work[k] = c.fn[k] = c.half_overlap[k] = 0;
  std::fill_n(c.slots.begin() + static_cast<std::ptrdiff_t>(k * c.slots_per_pair), c.slots_per_pair, Vec3::Zero());
}
void clear_pair(WallContactList& c, std::size_t k) {
  c.fs[k] = c.f[k] = c.t[k] = Vec3::Zero();
  c.slip_work[k] = c.fn[k] = 0;
  std::fill_n(c.slots.begin() + static_cast<std::ptrdiff_t>(k * c.slots_per_pair), c.slots_per_pair, Vec3::Zero());
}

}  // namespace

void VerletBuilder::update_locally(const Particles& p, const std::vector<Wall>& walls, ContactList& c,
                                   WallContactList& wc, const std::vector<std::int64_t>& remap,
                                   const std::vector<std::uint32_t>& holder, const std::vector<Vec3>& holder_x) {
  const std::size_t np = p.size(), added = holder.size(), kept = np - added;
  const std::size_t old_np = remap.empty() ? kept : remap.size();
  const auto now = [&remap](std::size_t q) { return remap.empty() ? static_cast<std::int64_t>(q) : remap[q]; };
  ++local_updates_;

  std::vector<Vec3> ref(np);
  for (std::size_t q = 0; q < old_np; ++q)
    if (now(q) >= 0) ref[static_cast<std::size_t>(now(q))] = x_ref_[q];
  for (std::size_t k = 0; k < added; ++k) ref[kept + k] = p.x[kept + k] - (holder_x[k] - x_ref_[holder[k]]);

  // The new particles' pairs, found through their holders' pairs (the old index, in c.first).
  std::vector<std::pair<std::uint32_t, std::uint32_t>> held(added);  // (holder, new index), by holder
  for (std::size_t k = 0; k < added; ++k) held[k] = {holder[k], static_cast<std::uint32_t>(kept + k)};
  std::sort(held.begin(), held.end());
  const auto held_by = [&held](std::uint32_t h) {
    return std::equal_range(held.begin(), held.end(), std::pair<std::uint32_t, std::uint32_t>{h, 0},
                            [](const auto& x, const auto& y) { return x.first < y.first; });
  };
  std::vector<std::uint64_t> found;
  const auto try_pair = [&](std::uint32_t a, std::uint32_t b) {  // the test of a built list, at the references
    const Vec3 d = ref[b] - ref[a];
    const double cut = p.radius[a] + p.radius[b] + skin_;
    if (d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < cut * cut) found.push_back(key(std::min(a, b), std::max(a, b)));
  };
  for (const auto& [h, f] : held) {
    for (auto [s, e] = held_by(h); s != e; ++s)  // its siblings, each pair once
      if (s->second > f) try_pair(f, s->second);
    for (std::uint32_t e = c.first[h]; e < c.first[h + 1]; ++e) {
      const std::uint32_t k = c.entry[e] >> 1, other = (c.entry[e] & 1u) ? c.i[k] : c.j[k];
      if (now(other) >= 0) {
        try_pair(f, static_cast<std::uint32_t>(now(other)));
      } else {  // a partner that left: its new particles, each pair once
        for (auto [s, t] = held_by(other); s != t; ++s)
          if (s->second > f) try_pair(f, s->second);
      }
    }
  }
  std::sort(found.begin(), found.end());

  // The pairs of the particles that left, in place order; their slip work retires with them.
  std::vector<std::uint32_t> gone;
  for (std::size_t q = 0; q < old_np; ++q)
    if (now(q) < 0)
      for (std::uint32_t e = c.first[q]; e < c.first[q + 1]; ++e) gone.push_back(c.entry[e] >> 1);
  std::sort(gone.begin(), gone.end());
  gone.erase(std::unique(gone.begin(), gone.end()), gone.end());
  for (std::uint32_t k : gone) c.retired_slip_work += c.slip_work[k];
  if (!remap.empty()) {
    const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(c.size());
    parallel_region(n, [&] {
#pragma omp for schedule(static)
      for (std::ptrdiff_t k = 0; k < n; ++k) {  // a pair that left gets -1 cast, overwritten below
        c.i[k] = static_cast<std::uint32_t>(remap[c.i[k]]);
        c.j[k] = static_cast<std::uint32_t>(remap[c.j[k]]);
      }
    });
  }

  // The new pairs into the places of those that left, then at the end; places still open take
  // the last pairs (highest place first, so that a moved pair is never one that left).
  const std::size_t reused = std::min(gone.size(), found.size());
  std::size_t n = c.size();
  for (std::size_t g = gone.size(); g-- > reused;) {
    --n;
    if (gone[g] != n) move_pair(c, n, gone[g]);
  }
  const std::size_t first_appended = n;
  resize_pairs(c, n + found.size() - reused);
  for (std::size_t m = 0; m < found.size(); ++m) {
    const std::size_t k = m < reused ? gone[m] : first_appended + (m - reused);
    c.i[k] = static_cast<std::uint32_t>(found[m] >> 32);
    c.j[k] = static_cast<std::uint32_t>(found[m] & 0xffffffffu);
    set_pair_springs(p, c, k);
    clear_pair(c, k);
  }
  index_pairs_by_particle(np, c.i, c.j, c.first, c.entry);

  // Wall pairs, in (particle, wall) order: the survivors', then each new particle's holder's.
  std::size_t w_out = 0;
  std::vector<std::pair<std::uint32_t, std::uint8_t>> holder_walls;  // (old particle, wall) of those that left
  for (std::size_t k = 0; k < wc.size(); ++k) {
    const std::int64_t q = now(wc.particle[k]);
    if (q < 0) {
      holder_walls.emplace_back(wc.particle[k], wc.wall[k]);
      wc.retired_slip_work += wc.slip_work[k];
      continue;
    }
    if (w_out != k) move_pair(wc, k, w_out);
    wc.particle[w_out++] = static_cast<std::uint32_t>(q);
  }
  std::size_t w_new = w_out;
  for (std::size_t k = 0; k < added; ++k)
    for (const auto& [h, wall] : holder_walls) w_new += h == holder[k];
  resize_pairs(wc, w_new);
  for (std::size_t k = 0; k < added; ++k)
    for (const auto& [h, wall] : holder_walls) {
      if (h != holder[k]) continue;
      wc.particle[w_out] = static_cast<std::uint32_t>(kept + k);
      wc.wall[w_out] = wall;
      clear_pair(wc, w_out++);
    }
  set_wall_springs(p, walls, wc);
  x_ref_.swap(ref);
}

bool VerletBuilder::rebuild_due(double max_disp2, const std::vector<Wall>& walls) const {
  const double d = std::sqrt(max_disp2);
  if (2 * d > skin_) return true;
  for (std::size_t w = 0; w < walls.size(); ++w)
    if (d + std::abs(walls[w].position - wall_ref_[w]) > skin_) return true;
  return false;
}

}  // namespace dem
