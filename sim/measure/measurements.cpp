#include "measure/measurements.h"

#include <algorithm>
#include <stdexcept>

#include "core/parallel.h"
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
  for (std::size_t q = 0; q < p.size(); ++q)
    e += 0.5 * (p.v[q].squaredNorm() / p.inv_mass[q] + p.w[q].squaredNorm() / p.inv_inertia[q]);  // inertial mass
  return e;
}

EnergyBudget energy_budget(const World& w) {
  EnergyBudget e;
  e.kinetic = kinetic_energy(w.particles);
  const ContactList& c = w.contacts;
  for (std::size_t k = 0; k < c.size(); ++k) {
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
  std::vector<double> fmax;
  max_normal_force(w, fmax);
  return fmax;
}

void max_normal_force(const World& w, std::vector<double>& fmax) {
  const std::ptrdiff_t np = static_cast<std::ptrdiff_t>(w.particles.size());
  fmax.resize(w.particles.size());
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
}

events::MacroRow measure_macro(const World& w, const BoxGeometry& box,
                               const std::vector<Effect*>& effects) {
  events::MacroRow m;
  m.step = w.step;
  m.time = w.time;
  m.dt = w.dt;
  const double h = platen_height(w);
  m.height = h;
  m.strain = axial_strain(w, box);
  // Compression positive: the force the grains push each wall outwards with, over its area.
  const double area_z = box.lx * box.ly;
  m.stress_zz = w.wall_force[BoxWalls::top][2] / area_z;
  m.stress_zz_bottom = -w.wall_force[BoxWalls::bottom][2] / area_z;
  m.stress_xx = 0.5 * (w.wall_force[BoxWalls::x_high][0] - w.wall_force[BoxWalls::x_low][0]) / (box.ly * h);
  m.stress_yy = 0.5 * (w.wall_force[BoxWalls::y_high][1] - w.wall_force[BoxWalls::y_low][1]) / (box.lx * h);
  const Particles& p = w.particles;
  m.particles = static_cast<std::int64_t>(p.size());
  m.porosity = 1.0 - p.volume() / (box.lx * box.ly * h);
  std::int64_t touching = 0;
  for (double fn : w.contacts.fn) touching += fn > 0;
  m.contacts = touching;
  m.coordination = p.size() ? 2.0 * static_cast<double>(touching) / static_cast<double>(p.size()) : 0;
  m.kinetic_energy = kinetic_energy(p);
  for (const Effect* e : effects) e->fill_macro(w, m);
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
