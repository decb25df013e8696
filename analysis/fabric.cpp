// Fabric and force statistics from a snapshot; see fabric.h.
#include "fabric.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <unordered_map>

namespace dem::analysis {

std::vector<ContactNormal> contact_normals(const std::vector<events::SnapshotParticle>& particles,
                                           const std::vector<events::SnapshotContact>& contacts) {
  std::unordered_map<std::int64_t, const events::SnapshotParticle*> by_id;
  by_id.reserve(particles.size());
  for (const auto& p : particles) by_id[p.id] = &p;
  std::vector<ContactNormal> out;
  out.reserve(contacts.size());
  constexpr double deg = 180.0 / std::numbers::pi;
  for (const auto& c : contacts) {
    auto ia = by_id.find(c.a), ib = by_id.find(c.b);
    if (ia == by_id.end() || ib == by_id.end()) continue;
    double nx = ib->second->x - ia->second->x, ny = ib->second->y - ia->second->y,
           nz = ib->second->z - ia->second->z;
    double len = std::sqrt(nx * nx + ny * ny + nz * nz);
    if (len <= 0) continue;
    if (nz < 0) nx = -nx, ny = -ny, nz = -nz;  // a normal and its opposite are the same contact
    ContactNormal n;
    n.phi_deg = std::acos(std::clamp(nz / len, -1.0, 1.0)) * deg;
    n.theta_deg = std::atan2(ny, nx) * deg;
    out.push_back(n);
  }
  return out;
}

Fabric fabric(const std::vector<ContactNormal>& normals, double phi_bin_deg, double theta_bin_deg) {
  Fabric f;
  f.contacts = normals.size();
  std::vector<double> phi, theta;
  for (const auto& n : normals) phi.push_back(n.phi_deg), theta.push_back(n.theta_deg);
  f.phi_pdf = density(phi, 0, 90, phi_bin_deg);
  f.theta_pdf = density(theta, -180, 180, theta_bin_deg);
  return f;
}

double isotropic_phi_pdf(double phi_deg) {
  constexpr double rad = std::numbers::pi / 180.0;
  return std::sin(phi_deg * rad) * rad;
}

ForceStats force_stats(const std::vector<events::SnapshotParticle>& particles, double z_lo,
                       double z_hi, std::size_t classes, double pdf_bin) {
  ForceStats s;
  std::vector<const events::SnapshotParticle*> in;
  for (const auto& p : particles)
    if (p.z >= z_lo && p.z <= z_hi) in.push_back(&p);
  s.grains = in.size();
  if (in.empty()) return s;
  double sum = 0;
  for (auto* p : in) sum += p->fmax;
  s.mean_fmax = sum / static_cast<double>(in.size());
  if (!(s.mean_fmax > 0)) return s;
  std::vector<double> ratio;
  double rmin = in[0]->radius, rmax = in[0]->radius, qmax = 0;
  for (auto* p : in) {
    ratio.push_back(p->fmax / s.mean_fmax);
    qmax = std::max(qmax, ratio.back());
    rmin = std::min(rmin, p->radius);
    rmax = std::max(rmax, p->radius);
  }
  s.pdf = density(ratio, 0, std::max(pdf_bin, std::ceil(qmax / pdf_bin) * pdf_bin), pdf_bin);
  classes = std::max<std::size_t>(classes, 1);
  const double w = rmax > rmin ? (rmax - rmin) / static_cast<double>(classes) : 1;
  s.by_radius.assign(rmax > rmin ? classes : 1, RadiusClass{});
  for (std::size_t k = 0; k < s.by_radius.size(); ++k) {
    s.by_radius[k].r_lo = rmin + w * static_cast<double>(k);
    s.by_radius[k].r_hi = rmax > rmin ? s.by_radius[k].r_lo + w : rmax;
  }
  for (std::size_t i = 0; i < in.size(); ++i) {
    std::size_t k = rmax > rmin ? static_cast<std::size_t>((in[i]->radius - rmin) / w) : 0;
    k = std::min(k, s.by_radius.size() - 1);
    s.by_radius[k].grains += 1;
    s.by_radius[k].mean_fmax_over_mean += ratio[i];
  }
  for (auto& c : s.by_radius)
    if (c.grains) c.mean_fmax_over_mean /= static_cast<double>(c.grains);
  return s;
}

}  // namespace dem::analysis
