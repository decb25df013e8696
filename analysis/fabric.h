// Snapshot statistics: the contact-normal fabric (paper Fig. 2) and the per-grain maximal
// normal force (Fig. 9a: pdf of fmax / mean fmax; Fig. 9b: mean fmax / mean per radius class).
#pragma once
#include <cstddef>
#include <vector>

#include "log_records.h"
#include "stats.h"

namespace dem::analysis {

struct ContactNormal {
  double phi_deg = 0;    // angle from the vertical, [0, 90] (normals pointed upwards)
  double theta_deg = 0;  // azimuth in the x-y plane from +x, [-180, 180]
};
// Normals from the two centres of every contact; contacts naming an unknown id are skipped.
std::vector<ContactNormal> contact_normals(const std::vector<events::SnapshotParticle>& particles,
                                           const std::vector<events::SnapshotContact>& contacts);

struct Fabric {
  std::size_t contacts = 0;
  Histogram phi_pdf;    // [1/deg]
  Histogram theta_pdf;  // [1/deg]
};
Fabric fabric(const std::vector<ContactNormal>& normals, double phi_bin_deg = 5, double theta_bin_deg = 10);
// Density of phi [1/deg] for isotropic normals on the upper hemisphere: sin(phi) * pi/180.
double isotropic_phi_pdf(double phi_deg);

struct RadiusClass {
  double r_lo = 0, r_hi = 0;  // [m]
  std::size_t grains = 0;
  double mean_fmax_over_mean = 0;
};

struct ForceStats {
  std::size_t grains = 0;     // sampled (centre inside [z_lo, z_hi])
  double mean_fmax = 0;       // [N]
  Histogram pdf;              // of fmax / mean_fmax
  std::vector<RadiusClass> by_radius;
};
// Grains with z_lo <= z <= z_hi (the paper skips 9 mm at each platen); `classes` equal radius
// classes between the smallest and largest sampled radius; `pdf_bin` for fmax/mean.
ForceStats force_stats(const std::vector<events::SnapshotParticle>& particles, double z_lo,
                       double z_hi, std::size_t classes = 5, double pdf_bin = 0.1);

}  // namespace dem::analysis
