#include "measure/measurements.h"

#include <algorithm>
#include <stdexcept>

#include "core/parallel.h"
#include "core/sphere.h"
#include "walls/walls.h"

namespace dem {

double platen_height(const World& w) {
  return w.walls[BoxWalls::top].position - w.walls[BoxWalls::bottom].position;
}

double axial_strain(const World& w, const BoxGeometry& box) {
  return (box.h0 - platen_height(w)) / box.h0;
}

double kinetic_energy(const Particles& p) {
  double e = 0;
  for (std::size_t q = 0; q < p.owned(); ++q) e += kinetic_energy_of(p, q);
  return e;
}

EnergyBudget energy_budget(const World& w) {
  EnergyBudget e;
  e.kinetic = kinetic_energy(w.particles);
  const ContactList& c = w.contacts;
  const std::size_t owned = w.particles.owned();
  for (std::size_t k = 0; k < c.size(); ++k) {
    if (c.i[k] >= owned) continue;  // a ghost's: its owner counts it
    if (c.fn[k] > 0) e.strain += 0.5 * c.fn[k] * c.fn[k] / c.kn[k] + 0.5 * c.fs[k].squaredNorm() / c.ks[k];
    e.friction += c.slip_work[k];
  }
  const WallContactList& wc = w.wall_contacts;
  for (std::size_t k = 0; k < wc.size(); ++k) {
    if (wc.fn[k] > 0) e.strain += 0.5 * wc.fn[k] * wc.fn[k] / wc.kn[k] + 0.5 * wc.fs[k].squaredNorm() / wc.ks[k];
    e.friction += wc.slip_work[k];
  }
  e.friction += c.retired_slip_work + wc.retired_slip_work;
  e.damping = w.damping_work;
  e.mass_scaling = w.mass_scaling_loss;
  e.boundary = w.boundary_work;
  return e;
}

std::vector<double> max_normal_force(const World& w) {
  const std::ptrdiff_t np = static_cast<std::ptrdiff_t>(w.particles.size());
  std::vector<double> fmax(w.particles.size());
  // Per particle through the contact list's per-particle index: parallel, no write conflicts.
  if (w.contacts.first.size() != w.particles.size() + 1)
    throw std::logic_error("max_normal_force: the contact list is not indexed for these particles");
  const double* __restrict fn = w.contacts.fn.data();
  const std::uint32_t* __restrict first = w.contacts.first.data();
  const std::uint32_t* __restrict entry = w.contacts.entry.data();
  parallel_region(np, [&] {
#pragma omp for schedule(static)
    for (std::ptrdiff_t q = 0; q < np; ++q) {
      double m = 0;
      for (std::uint32_t e = first[q]; e < first[q + 1]; ++e) m = std::max(m, fn[entry[e] >> 1]);
      fmax[q] = m;
    }
  });
  const WallContactList& wc = w.wall_contacts;
  for (std::size_t k = 0; k < wc.size(); ++k)
    fmax[wc.particle[k]] = std::max(fmax[wc.particle[k]], wc.fn[k]);
  return fmax;
}

MacroSums macro_sums(const World& w, const std::vector<Effect*>& effects, Domain* domain) {
  MacroSums s;
  const Particles& p = w.particles;
  events::MacroRow share;
  for (const Effect* e : effects) e->fill_macro(w, share);
  s.bonds = share.bonds;
  if (!domain) {
    s.particles = static_cast<std::int64_t>(p.size());
    for (double fn : w.contacts.fn) s.contacts += fn > 0;
    s.volume = p.volume();
    s.kinetic = kinetic_energy(p);
    s.wall_force = w.wall_force;
    return s;
  }
  // Each owned particle's terms, added up on the root in key order; each pair counted by the
  // rank that owns its i.
  std::vector<double> terms(2 * p.owned());
  for (std::size_t q = 0; q < p.owned(); ++q) {
    terms[2 * q] = sphere_volume(p.radius[q]);
    terms[2 * q + 1] = kinetic_energy_of(p, q);
  }
  double sums[2] = {0, 0};
  domain->sum_in_key_order(terms, 2, sums);
  double touching = 0;
  for (std::size_t k = 0; k < w.contacts.size(); ++k) touching += w.contacts.i[k] < p.owned() && w.contacts.fn[k] > 0;
  double counts[2] = {touching, static_cast<double>(s.bonds)};  // counts: exact in any order
  domain->sum_over_processes(counts, 2);
  touching = counts[0];
  s.bonds = static_cast<std::int64_t>(counts[1]);
  s.particles = static_cast<std::int64_t>(domain->total_particles());
  s.contacts = static_cast<std::int64_t>(touching);
  s.volume = sums[0];
  s.kinetic = sums[1];
  s.wall_force = domain->whole_wall_forces(w);
  return s;
}

events::MacroRow measure_macro(const World& w, const BoxGeometry& box, const MacroSums& sums) {
  events::MacroRow m;
  m.step = w.step;
  m.time = w.time;
  m.dt = w.dt;
  const double h = platen_height(w);
  m.height = h;
  m.strain = axial_strain(w, box);
  // Compression positive: the force the grains push each wall outwards with, over its area.
  const double area_z = box.lx * box.ly;
  const std::vector<Vec3>& f = sums.wall_force;
  m.stress_zz = f[BoxWalls::top][2] / area_z;
  m.stress_zz_bottom = -f[BoxWalls::bottom][2] / area_z;
  m.stress_xx = 0.5 * (f[BoxWalls::x_high][0] - f[BoxWalls::x_low][0]) / (box.ly * h);
  m.stress_yy = 0.5 * (f[BoxWalls::y_high][1] - f[BoxWalls::y_low][1]) / (box.lx * h);
  m.particles = sums.particles;
  m.porosity = 1.0 - sums.volume / (box.lx * box.ly * h);
  m.contacts = sums.contacts;
  m.coordination = sums.particles ? 2.0 * static_cast<double>(sums.contacts) / static_cast<double>(sums.particles) : 0;
  m.kinetic_energy = sums.kinetic;
  m.bonds = sums.bonds;
  return m;
}

void measure_snapshot(const World& w, const BoxGeometry& box, const std::vector<Effect*>& effects,
                      bool with_contacts, events::SnapshotInfo& info,
                      std::vector<events::SnapshotParticle>& particles,
                      std::vector<events::SnapshotContact>& contacts,
                      std::vector<events::SnapshotBond>& bonds) {
  const Particles& p = w.particles;
  info.step = w.step;
  info.time = w.time;
  info.strain = axial_strain(w, box);
  info.height = platen_height(w);
  info.particles = static_cast<std::int64_t>(p.size());
  const std::vector<double> fmax = max_normal_force(w);
  particles.clear();
  for (std::size_t q = 0; q < p.size(); ++q)
    particles.push_back({p.id[q], p.x[q][0], p.x[q][1], p.x[q][2], p.radius[q], p.status[q], fmax[q]});
  contacts.clear();
  if (with_contacts) {
    const ContactList& c = w.contacts;
    for (std::size_t k = 0; k < c.size(); ++k)
      if (c.fn[k] > 0) {
        std::int64_t a = p.id[c.i[k]], b = p.id[c.j[k]];
        contacts.push_back({std::min(a, b), std::max(a, b), c.fn[k]});
      }
  }
  bonds.clear();
  for (const Effect* e : effects) e->fill_snapshot(w, bonds);
}

}  // namespace dem
