// The report's CSV tables, one function a table: the data every figure is drawn from, each
// column's unit in its header. Per snapshot: the fabric and force tables, named _stepN.
#include <cmath>
#include <sstream>

#include "report_parts.h"

namespace dem::analysis::report {
namespace {

// CSV rows built with operator<< on values; the header line comes first.
class Csv {
 public:
  explicit Csv(const std::string& header) { s_ << header << '\n'; }
  template <class... T>
  void row(const T&... v) {
    bool first = true;
    ((s_ << (first ? "" : ",") << cell(v), first = false), ...);
    s_ << '\n';
  }
  std::string str() const { return s_.str(); }

 private:
  static std::string cell(double v) { return num(v); }
  static std::string cell(std::size_t v) { return std::to_string(v); }
  static std::string cell(std::int64_t v) { return std::to_string(v); }
  static std::string cell(int v) { return std::to_string(v); }
  static std::string cell(const std::string& v) { return v; }
  std::ostringstream s_;
};

std::string stress_strain(const Report& r) {
  Csv c("step,time_s,strain,stress_zz_Pa,stress_zz_bottom_Pa,stress_xx_Pa,stress_yy_Pa,porosity,"
        "particles,contacts,bonds,coordination,kinetic_energy_J,height_m,K_lateral_over_axial");
  for (const auto& m : r.macro)
    c.row(m.step, m.time, m.strain, m.stress_zz, m.stress_zz_bottom, m.stress_xx, m.stress_yy,
          m.porosity, m.particles, m.contacts, m.bonds, m.coordination, m.kinetic_energy, m.height,
          m.stress_zz > 0 ? 0.5 * (m.stress_xx + m.stress_yy) / m.stress_zz : NAN);
  return c.str();
}

std::string rates(const Report& r) {
  Csv c("strain_lo,strain_hi,strain_mid,crushes_per_interval,bond_breaks_per_interval");
  for (const auto& b : r.rates)
    c.row(b.strain_lo, b.strain_hi, 0.5 * (b.strain_lo + b.strain_hi), b.crushes, b.bond_breaks);
  return c.str();
}

std::string drops(const Report& r) {
  Csv c("drop,strain_start,strain_end,stress_start_Pa,stress_end_Pa,drop_Pa,drop_percent_of_start,crushes");
  for (std::size_t i = 0; i < r.drops.size(); ++i) {
    const auto& d = r.drops[i];
    c.row(i + 1, d.strain_start, d.strain_end, d.stress_start, d.stress_end, d.size(),
          100 * d.size() / d.stress_start, d.crushes);
  }
  return c.str();
}

std::string crushed_radius(const Report& r) {
  Csv c("radius_lo_m,radius_hi_m,radius_mid_m,pdf_before_per_m,pdf_during_per_m,pdf_after_per_m,"
        "crushes_before,crushes_during,crushes_after");
  const CrushedRadii& cr = r.crushed_radii;
  const Histogram& h = cr.before.pdf;  // the sets share their bins
  for (std::size_t i = 0; i < h.counts.size(); ++i)
    c.row(h.bin_lo(i), h.bin_hi(i), h.bin_mid(i), cr.before.pdf.counts[i], cr.during.pdf.counts[i],
          cr.after.pdf.counts[i], cr.before.counts.counts[i], cr.during.counts.counts[i],
          cr.after.counts.counts[i]);
  return c.str();
}

std::string crushes(const Report& r) {
  const double D = diameter_unit(r);
  Csv c("step,strain,particle,x_m,y_m,z_m,z_over_D,radius_m,sigma_ch_Pa,in_window,in_band");
  for (const auto& p : r.crushes) {
    bool win = p.strain >= r.window_from && p.strain <= r.window_to;
    c.row(p.step, p.strain, p.particle, p.x, p.y, p.z, p.z / D, p.radius, p.sigma, int(win),
          int(win && r.band.contains(p.z)));
  }
  return c.str();
}

std::string mean_heights(const std::vector<MeanHeight>& heights) {
  Csv c("strain_lo,strain_hi,strain_mid,mean_z_m,crushes");
  for (const auto& m : heights) c.row(m.strain_lo, m.strain_hi, m.strain_mid(), m.mean_z, m.crushes);
  return c.str();
}

std::string band_histogram(const Report& r) {
  const double D = diameter_unit(r);
  Csv c("z_lo_over_D,z_hi_over_D,z_mid_over_D,z_lo_m,z_hi_m,above_band_bottom_over_D,crushes,in_band");
  const Histogram& h = r.band.hist;
  for (std::size_t i = 0; i < h.counts.size(); ++i)
    c.row(h.bin_lo(i) / D, h.bin_hi(i) / D, h.bin_mid(i) / D, h.bin_lo(i), h.bin_hi(i),
          (h.bin_mid(i) - r.band.lo) / D, h.counts[i],
          int(r.band.found && h.bin_mid(i) >= r.band.lo && h.bin_mid(i) <= r.band.hi));
  return c.str();
}

std::string band_growth(const Report& r) {
  Csv c("order,step,strain,x_m,y_m,z_m,r_from_nucleus_m");
  for (const auto& g : r.band.growth)
    c.row(g.order, g.crush.step, g.crush.strain, g.crush.x, g.crush.y, g.crush.z, g.r_xy);
  return c.str();
}

std::string fabric_phi(const SnapshotStats& s) {
  Csv c("phi_lo_deg,phi_hi_deg,phi_mid_deg,pdf_per_deg,isotropic_pdf_per_deg");
  const Histogram& h = s.fabric.phi_pdf;
  for (std::size_t i = 0; i < h.counts.size(); ++i)
    c.row(h.bin_lo(i), h.bin_hi(i), h.bin_mid(i), h.counts[i], isotropic_phi_pdf(h.bin_mid(i)));
  return c.str();
}

std::string fabric_theta(const SnapshotStats& s) {
  Csv c("theta_lo_deg,theta_hi_deg,theta_mid_deg,pdf_per_deg,isotropic_pdf_per_deg");
  const Histogram& h = s.fabric.theta_pdf;
  for (std::size_t i = 0; i < h.counts.size(); ++i)
    c.row(h.bin_lo(i), h.bin_hi(i), h.bin_mid(i), h.counts[i], 1.0 / 360.0);
  return c.str();
}

std::string force_pdf(const SnapshotStats& s) {
  Csv c("fmax_over_mean_lo,fmax_over_mean_hi,fmax_over_mean_mid,pdf");
  const Histogram& h = s.forces.pdf;
  for (std::size_t i = 0; i < h.counts.size(); ++i) c.row(h.bin_lo(i), h.bin_hi(i), h.bin_mid(i), h.counts[i]);
  return c.str();
}

std::string force_by_radius(const SnapshotStats& s) {
  Csv c("radius_lo_m,radius_hi_m,radius_mid_m,grains,mean_fmax_over_mean");
  for (const auto& k : s.forces.by_radius)
    c.row(k.r_lo, k.r_hi, 0.5 * (k.r_lo + k.r_hi), k.grains, k.mean_fmax_over_mean);
  return c.str();
}

}  // namespace

void write_tables(const Report& r, Folder& f) {
  f.write("stress_strain.csv", stress_strain(r));
  f.write("rates.csv", rates(r));
  f.write("drops.csv", drops(r));
  f.write("crushed_radius.csv", crushed_radius(r));
  f.write("crushes.csv", crushes(r));
  f.write("crush_mean_height.csv", mean_heights(r.mean_heights));
  for (const auto& [half, platen, h] : half_fronts(r))
    f.write("crush_mean_height_" + std::string(half) + ".csv", mean_heights(h.mean_heights));
  f.write("band_histogram.csv", band_histogram(r));
  f.write("band_growth.csv", band_growth(r));
  for (const auto& s : r.snapshots) {
    const std::string tag = "_step" + std::to_string(s.step);
    f.write("fabric_phi" + tag + ".csv", fabric_phi(s));
    f.write("fabric_theta" + tag + ".csv", fabric_theta(s));
    f.write("force_pdf" + tag + ".csv", force_pdf(s));
    f.write("force_by_radius" + tag + ".csv", force_by_radius(s));
  }
}

}  // namespace dem::analysis::report
