#include "core/particles.h"

#include <algorithm>
#include <utility>

#include "core/sphere.h"

namespace dem {

std::size_t Particles::add(const ParticleSpec& s) {
  x.push_back(s.position);
  v.push_back(s.velocity);
  w.push_back(s.spin);
  f.push_back(Vec3::Zero());
  torque.push_back(Vec3::Zero());
  radius.push_back(0);
  mass.push_back(0);
  inv_mass.push_back(0);
  inv_inertia.push_back(0);
  kn.push_back(s.kn);
  ks.push_back(s.ks);
  friction.push_back(s.friction);
  id.push_back(s.id >= 0 ? s.id : next_id);
  next_id = std::max(next_id, id.back() + 1);
  material.push_back(s.material);
  status.push_back(s.status);
  const std::size_t p = size() - 1;
  set_radius(p, s.radius, s.density);
  return p;
}

void Particles::set_radius(std::size_t p, double r, double density) {
  radius[p] = r;
  mass[p] = sphere_mass(r, density);
  inv_mass[p] = 1.0 / mass[p];
  inv_inertia[p] = 1.0 / (0.4 * mass[p] * r * r);
}

namespace {
// The kept entries as runs [begin, end): a crush removes a few particles of 100,000, and each
// array then moves a few long runs (memmove) instead of testing every entry.
std::vector<std::pair<std::size_t, std::size_t>> kept_runs(const std::vector<bool>& keep) {
  std::vector<std::pair<std::size_t, std::size_t>> runs;
  for (std::size_t p = 0; p < keep.size();) {
    const std::size_t begin = p;
    while (p < keep.size() && keep[p]) ++p;
    if (p > begin) runs.emplace_back(begin, p);
    while (p < keep.size() && !keep[p]) ++p;
  }
  return runs;
}
template <class T>
void compact_vector(std::vector<T>& vec, const std::vector<std::pair<std::size_t, std::size_t>>& runs) {
  std::size_t out = 0;
  for (const auto& [begin, end] : runs) {
    if (out != begin) std::move(vec.begin() + static_cast<std::ptrdiff_t>(begin), vec.begin() + static_cast<std::ptrdiff_t>(end),
                                vec.begin() + static_cast<std::ptrdiff_t>(out));
    out += end - begin;
  }
  vec.resize(out);
}
template <class T>
void permute_vector(std::vector<T>& vec, const std::vector<std::uint32_t>& order) {
  std::vector<T> out(vec.size());
  for (std::size_t k = 0; k < order.size(); ++k) out[k] = vec[order[k]];
  vec.swap(out);
}
}  // namespace

void Particles::reserve(std::size_t n) {
  visit_arrays(*this, [n](auto& vec) { vec.reserve(n); });
}

std::vector<std::int64_t> Particles::permute(const std::vector<std::uint32_t>& order) {
  std::vector<std::int64_t> remap(size());
  for (std::size_t k = 0; k < order.size(); ++k) remap[order[k]] = static_cast<std::int64_t>(k);
  visit_arrays(*this, [&](auto& vec) { permute_vector(vec, order); });
  return remap;
}

std::vector<std::int64_t> Particles::compact(const std::vector<bool>& keep) {
  std::vector<std::int64_t> remap(size(), -1);
  std::int64_t next = 0;
  for (std::size_t p = 0; p < size(); ++p)
    if (keep[p]) remap[p] = next++;
  const auto runs = kept_runs(keep);
  visit_arrays(*this, [&](auto& vec) { compact_vector(vec, runs); });
  return remap;
}

double Particles::volume() const {
  double v = 0;
  for (std::size_t q = 0; q < owned(); ++q) v += sphere_volume(radius[q]);
  return v;
}

}  // namespace dem
