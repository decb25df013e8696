// Report -> files. CSV first (the data every figure is drawn from), then the summaries, then
// one gnuplot script per figure. A figure is only scripted when its data exist, since gnuplot
// stops on a plot with no points.
#include "report_files.h"

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "gnuplot.h"

namespace dem::analysis {
namespace {

std::string num(double v) {
  if (!std::isfinite(v)) return "nan";
  char b[32];
  std::snprintf(b, sizeof b, "%.10g", v);
  return b;
}

std::string lbl(double v) {  // figure text: 4 significant digits
  if (!std::isfinite(v)) return "n/a";
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

std::string txt(double v) {  // summary.txt: 6 significant digits
  if (!std::isfinite(v)) return "n/a";
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

class Files {
 public:
  explicit Files(std::string dir) : dir_(std::move(dir)) {}
  void write(const std::string& name, const std::string& text) {
    std::filesystem::path p = std::filesystem::path(dir_) / name;
    std::filesystem::create_directories(p.parent_path());
    std::ofstream out(p, std::ios::binary | std::ios::trunc);
    out << text;
    out.close();
    if (!out) throw std::runtime_error(p.string() + ": cannot write");
    written.push_back(name);
  }
  const std::string& dir() const { return dir_; }
  std::vector<std::string> written;

 private:
  std::string dir_;
};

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

// A minimal JSON writer: objects and arrays nest; NaN and infinities become null.
class Json {
 public:
  Json() { open('{'); }
  void key(const std::string& k) { sep(); s_ << quote(k) << ": "; fresh_ = true; }
  void value(double v) { item(); s_ << (std::isfinite(v) ? num(v) : "null"); }
  void value(std::size_t v) { item(); s_ << v; }
  void value(std::int64_t v) { item(); s_ << v; }
  void value(bool v) { item(); s_ << (v ? "true" : "false"); }
  void value(const std::string& v) { item(); s_ << quote(v); }
  void value(const char* v) { value(std::string(v)); }
  template <class T>
  void field(const std::string& k, const T& v) { key(k); value(v); }
  void begin_object(const std::string& k) { key(k); item(); open('{'); }
  void begin_object() { item(); open('{'); }
  void begin_array(const std::string& k) { key(k); item(); open('['); }
  void end() {
    char c = stack_.back() == '{' ? '}' : ']';
    stack_.pop_back();
    s_ << '\n' << std::string(2 * stack_.size(), ' ') << c;
    first_ = false;
  }
  std::string str() {
    while (!stack_.empty()) end();
    return s_.str() + "\n";
  }

 private:
  void open(char c) { s_ << c; stack_.push_back(c); first_ = true; }
  void sep() {
    s_ << (first_ ? "" : ",") << '\n' << std::string(2 * stack_.size(), ' ');
    first_ = false;
  }
  void item() {
    if (fresh_) { fresh_ = false; return; }  // the value of a key
    sep();
  }
  static std::string quote(const std::string& v) {
    std::string q = "\"";
    for (char c : v) {
      if (c == '"' || c == '\\') q += '\\', q += c;
      else if (c == '\n') q += "\\n";
      else if (static_cast<unsigned char>(c) < 0x20) {
        char b[8];
        std::snprintf(b, sizeof b, "\\u%04x", c);
        q += b;
      } else q += c;
    }
    return q + "\"";
  }
  std::ostringstream s_;
  std::vector<char> stack_;
  bool first_ = true, fresh_ = false;
};

std::string gp_str(const std::string& s) {  // a single-quoted gnuplot string
  std::string q = "'";
  for (char c : s) q += (c == '\'') ? std::string("''") : std::string(1, c);
  return q + "'";
}

// The crushed-radius sets in the order of their columns in crushed_radius.csv.
struct NamedRadiusSet {
  const char* name;
  const RadiusSet& set;
};
std::array<NamedRadiusSet, 3> radius_sets(const CrushedRadii& c) {
  return {{{"before", c.before}, {"during", c.during}, {"after", c.after}}};
}

// The fronts of the two halves in the order of their summary entries, with the platen each
// grows from.
struct NamedHalfFront {
  const char* half;    // "lower" or "upper": summary.json front_HALF, crush_mean_height_HALF.csv
  const char* platen;
  const HalfFront& front;
};
std::array<NamedHalfFront, 2> half_fronts(const Report& r) {
  return {{{"lower", "bottom", r.front_lower}, {"upper", "top", r.front_upper}}};
}
const char* direction(const Front& f) { return f.dz_dstrain >= 0 ? "up" : "down"; }

std::string split_label(const CrushedRadii& c, const AnalyzeOptions& opt) {
  return "stress drop " + std::to_string(c.drop) + (opt.drop > 0 ? "" : " (the instability: the first at least half the largest)");
}

}  // namespace

WrittenFiles write_report(const Report& r, const AnalyzeOptions& opt, const std::string& dir,
                          bool plots) {
  Files f(dir);
  WrittenFiles out;
  const double D = r.info.mean_diameter > 0 ? r.info.mean_diameter : 1;
  const std::string logname = std::filesystem::path(r.log_path).filename().string();

  // ---- tables ----
  {
    Csv c("step,time_s,strain,stress_zz_Pa,stress_zz_bottom_Pa,stress_xx_Pa,stress_yy_Pa,porosity,"
          "particles,contacts,bonds,coordination,kinetic_energy_J,height_m,K_lateral_over_axial");
    for (const auto& m : r.macro)
      c.row(m.step, m.time, m.strain, m.stress_zz, m.stress_zz_bottom, m.stress_xx, m.stress_yy,
            m.porosity, m.particles, m.contacts, m.bonds, m.coordination, m.kinetic_energy, m.height,
            m.stress_zz > 0 ? 0.5 * (m.stress_xx + m.stress_yy) / m.stress_zz : NAN);
    f.write("stress_strain.csv", c.str());
  }
  {
    Csv c("strain_lo,strain_hi,strain_mid,crushes_per_interval,bond_breaks_per_interval");
    for (const auto& b : r.rates)
      c.row(b.strain_lo, b.strain_hi, 0.5 * (b.strain_lo + b.strain_hi), b.crushes, b.bond_breaks);
    f.write("rates.csv", c.str());
  }
  {
    Csv c("drop,strain_start,strain_end,stress_start_Pa,stress_end_Pa,drop_Pa,drop_percent_of_start,crushes");
    for (std::size_t i = 0; i < r.drops.size(); ++i) {
      const auto& d = r.drops[i];
      c.row(i + 1, d.strain_start, d.strain_end, d.stress_start, d.stress_end, d.size(),
            100 * d.size() / d.stress_start, d.crushes);
    }
    f.write("drops.csv", c.str());
  }
  {
    Csv c("radius_lo_m,radius_hi_m,radius_mid_m,pdf_before_per_m,pdf_during_per_m,pdf_after_per_m,"
          "crushes_before,crushes_during,crushes_after");
    const CrushedRadii& cr = r.crushed_radii;
    const Histogram& h = cr.before.pdf;  // the sets share their bins
    for (std::size_t i = 0; i < h.counts.size(); ++i)
      c.row(h.bin_lo(i), h.bin_hi(i), h.bin_mid(i), cr.before.pdf.counts[i], cr.during.pdf.counts[i],
            cr.after.pdf.counts[i], cr.before.counts.counts[i], cr.during.counts.counts[i],
            cr.after.counts.counts[i]);
    f.write("crushed_radius.csv", c.str());
  }
  {
    Csv c("step,strain,particle,x_m,y_m,z_m,z_over_D,radius_m,sigma_ch_Pa,in_window,in_band");
    for (const auto& p : r.crushes) {
      bool win = p.strain >= r.window_from && p.strain <= r.window_to;
      c.row(p.step, p.strain, p.particle, p.x, p.y, p.z, p.z / D, p.radius, p.sigma, int(win),
            int(win && r.band.contains(p.z)));
    }
    f.write("crushes.csv", c.str());
  }
  auto write_mean_heights = [&](const std::string& name, const std::vector<MeanHeight>& heights) {
    Csv c("strain_lo,strain_hi,strain_mid,mean_z_m,crushes");
    for (const auto& m : heights) c.row(m.strain_lo, m.strain_hi, m.strain_mid(), m.mean_z, m.crushes);
    f.write(name, c.str());
  };
  write_mean_heights("crush_mean_height.csv", r.mean_heights);
  for (const auto& [half, platen, h] : half_fronts(r))
    write_mean_heights("crush_mean_height_" + std::string(half) + ".csv", h.mean_heights);
  {
    Csv c("z_lo_over_D,z_hi_over_D,z_mid_over_D,z_lo_m,z_hi_m,above_band_bottom_over_D,crushes,in_band");
    const Histogram& h = r.band.hist;
    for (std::size_t i = 0; i < h.counts.size(); ++i)
      c.row(h.bin_lo(i) / D, h.bin_hi(i) / D, h.bin_mid(i) / D, h.bin_lo(i), h.bin_hi(i),
            (h.bin_mid(i) - r.band.lo) / D, h.counts[i],
            int(r.band.found && h.bin_mid(i) >= r.band.lo && h.bin_mid(i) <= r.band.hi));
    f.write("band_histogram.csv", c.str());
  }
  {
    Csv c("order,step,strain,x_m,y_m,z_m,r_from_nucleus_m");
    for (const auto& g : r.band.growth)
      c.row(g.order, g.crush.step, g.crush.strain, g.crush.x, g.crush.y, g.crush.z, g.r_xy);
    f.write("band_growth.csv", c.str());
  }
  for (const auto& s : r.snapshots) {
    const std::string tag = "_step" + std::to_string(s.step);
    Csv phi("phi_lo_deg,phi_hi_deg,phi_mid_deg,pdf_per_deg,isotropic_pdf_per_deg");
    const Histogram& hp = s.fabric.phi_pdf;
    for (std::size_t i = 0; i < hp.counts.size(); ++i)
      phi.row(hp.bin_lo(i), hp.bin_hi(i), hp.bin_mid(i), hp.counts[i], isotropic_phi_pdf(hp.bin_mid(i)));
    f.write("fabric_phi" + tag + ".csv", phi.str());
    Csv th("theta_lo_deg,theta_hi_deg,theta_mid_deg,pdf_per_deg,isotropic_pdf_per_deg");
    const Histogram& ht = s.fabric.theta_pdf;
    for (std::size_t i = 0; i < ht.counts.size(); ++i)
      th.row(ht.bin_lo(i), ht.bin_hi(i), ht.bin_mid(i), ht.counts[i], 1.0 / 360.0);
    f.write("fabric_theta" + tag + ".csv", th.str());
    Csv fp("fmax_over_mean_lo,fmax_over_mean_hi,fmax_over_mean_mid,pdf");
    const Histogram& hf = s.forces.pdf;
    for (std::size_t i = 0; i < hf.counts.size(); ++i) fp.row(hf.bin_lo(i), hf.bin_hi(i), hf.bin_mid(i), hf.counts[i]);
    f.write("force_pdf" + tag + ".csv", fp.str());
    Csv fr("radius_lo_m,radius_hi_m,radius_mid_m,grains,mean_fmax_over_mean");
    for (const auto& k : s.forces.by_radius)
      fr.row(k.r_lo, k.r_hi, 0.5 * (k.r_lo + k.r_hi), k.grains, k.mean_fmax_over_mean);
    f.write("force_by_radius" + tag + ".csv", fr.str());
  }

  // ---- summary.json ----
  {
    Json j;
    j.field("log", r.log_path);
    j.begin_object("run");
    j.field("status", r.info.status);
    j.field("incomplete", r.info.incomplete);
    j.field("crushing_mode", r.info.crushing_mode);
    j.field("effects", r.info.effects);
    j.field("H0_m", r.info.H0);
    j.field("platen_velocity_m_per_s", r.info.v_platen);
    j.field("mean_diameter_m", r.info.mean_diameter);
    j.field("box_x_m", r.info.box_x);
    j.field("box_y_m", r.info.box_y);
    j.field("comminution_radius_m", r.info.comminution_radius);
    j.end();
    j.begin_array("warnings");
    for (const auto& w : r.warnings) j.value(w);
    j.end();
    j.begin_object("counts");
    j.field("macro_rows", r.macro.size());
    j.field("crushes", r.crushes.size());
    j.field("bond_breaks", r.bond_break_strains.size());
    j.field("bonds_initial", r.bonds_initial);
    j.field("crushes_before_peak", r.crushes_before_peak);
    j.field("bond_breaks_before_peak", r.bond_breaks_before_peak);
    j.end();
    auto first = [&](const std::string& k, const FirstEvent& e) {
      j.begin_object(k);
      j.field("found", e.found);
      if (e.found) {
        j.field("step", e.step);
        j.field("strain", e.strain);
        j.field("stress_zz_Pa", e.stress);
        j.field("x_m", e.x), j.field("y_m", e.y), j.field("z_m", e.z);
      }
      j.end();
    };
    first("first_crush", r.first_crush);
    first("tenth_crush", r.tenth_crush);
    first("first_bond_break", r.first_bond_break);
    j.begin_object("peak");
    j.field("found", r.peak.ok);
    if (r.peak.ok) j.field("strain", r.peak.strain), j.field("stress_zz_Pa", r.peak.stress);
    j.end();
    j.field("drop_threshold_Pa", r.drop_threshold);
    j.begin_array("stress_drops");
    for (const auto& d : r.drops) {
      j.begin_object();
      j.field("strain_start", d.strain_start);
      j.field("strain_end", d.strain_end);
      j.field("stress_start_Pa", d.stress_start);
      j.field("stress_end_Pa", d.stress_end);
      j.field("drop_Pa", d.size());
      j.field("crushes", d.crushes);
      j.end();
    }
    j.end();
    j.begin_object("crushed_radius");
    const CrushedRadii& cr = r.crushed_radii;
    j.field("split_at_drop", cr.drop);
    if (cr.drop > 0) {
      j.field("drop_strain_start", r.drops[cr.drop - 1].strain_start);
      j.field("drop_strain_end", r.drops[cr.drop - 1].strain_end);
    }
    j.field("bin_m", opt.radius_bin);
    for (const auto& [name, s] : radius_sets(cr)) {
      j.begin_object(name);
      j.field("crushes", s.crushes);
      j.field("mean_radius_m", s.mean_radius);
      j.field("fragments", s.fragments);
      j.field("fragment_share", s.crushes > 0 ? static_cast<double>(s.fragments) / static_cast<double>(s.crushes) : NAN);
      j.end();
    }
    j.end();
    j.begin_object("band");
    j.field("window", r.window_label);
    j.field("window_strain_from", r.window_from);
    j.field("window_strain_to", r.window_to);
    j.field("crushes_in_window", r.window_crushes.size());
    j.field("found", r.band.found);
    j.field("edge_fraction_of_max_bin", opt.band_fraction);
    if (r.band.found) {
      j.field("lo_m", r.band.lo);
      j.field("hi_m", r.band.hi);
      j.field("centre_m", r.band.centre);
      j.field("width_m", r.band.width);
      j.field("width_mean_diameters", r.band.width / D);
      j.field("centre_mean_diameters", r.band.centre / D);
      j.field("crushes_inside", r.band.inside);
      j.field("share_inside", r.band.share);
      j.field("onset_found", r.band.onset_found);
      if (r.band.onset_found) {
        j.field("onset_strain", r.band.onset_strain);
        j.field("share_inside_after_onset", r.band.share_after_onset);
        j.field("share_in_5d_after_onset", r.band.share_after_onset_5d);
        j.field("width99_after_onset_mean_diameters", r.band.width99_after_onset / D);
        j.begin_object("nucleus");
        j.field("x_m", r.band.nucleus_x), j.field("y_m", r.band.nucleus_y), j.field("z_m", r.band.nucleus_z);
        j.field("crushes_used", std::min(opt.nucleus_count, r.band.growth.size()));
        j.field("strain_reached", r.band.nucleus_strain);
        j.end();
      }
    }
    j.end();
    auto front_fit = [&](const Front& fr) {
      j.field("strain_from", fr.strain_from);
      j.field("strain_to", fr.strain_to);
      j.field("crushes_fitted", fr.fit.n);
      j.field("dz_dstrain_m", fr.dz_dstrain);
      j.field("dz_dstrain_stderr_m", fr.fit.slope_stderr);
      j.field("intercept_m", fr.fit.intercept);
      j.field("r2", fr.fit.r2);
      j.field("velocity_m_per_s", fr.dz_dt);
      j.field("ratio_to_platen_speed", fr.ratio_to_platen);
    };
    j.begin_object("front");
    j.field("found", r.front.ok);
    j.field("fit_from_strain_option", r.front_from);
    if (r.front.ok) {
      front_fit(r.front);
      j.field("porosity_before", r.front.porosity_before);
      j.field("porosity_after", r.front.porosity_after);
      j.field("olsson_eq3_ratio", r.front.olsson_ratio);
    }
    j.end();
    for (const auto& [half, platen, h] : half_fronts(r)) {
      j.begin_object("front_" + std::string(half));
      j.field("found", h.found);
      j.field("from_platen", platen);
      j.field("bins", h.mean_heights.size());
      if (h.found) {
        front_fit(h.front);
        j.field("direction", direction(h.front));
        j.field("away_from_platen_dz_dstrain_m", h.away_dz_dstrain);
        j.field("away_from_platen_velocity_m_per_s", h.away_dz_dt);
        j.field("away_from_platen_ratio_to_platen_speed", h.away_ratio_to_platen);
      }
      j.end();
    }
    j.begin_object("K0");
    j.field("found", r.k0.ok);
    j.field("value", r.k0.K0);
    j.field("min", r.k0.K0_min);
    j.field("max", r.k0.K0_max);
    j.field("rows", r.k0.rows);
    j.field("stress_zz_from_Pa", r.k0.stress_from);
    j.field("stress_zz_to_Pa", r.k0.stress_to);
    j.field("below_strain", r.k0.strain_limit);
    j.end();
    j.begin_array("snapshots");
    for (const auto& s : r.snapshots) {
      j.begin_object();
      j.field("step", s.step);
      j.field("strain", s.strain);
      j.field("stress_zz_Pa", s.stress_zz);
      j.field("particles", s.particles);
      j.field("contacts", s.fabric.contacts);
      j.field("grains_sampled_for_forces", s.forces.grains);
      j.field("mean_fmax_N", s.forces.mean_fmax);
      j.end();
    }
    j.end();
    f.write("summary.json", j.str());
  }

  // ---- summary.txt ----
  {
    std::ostringstream t;
    auto mpa = [](double pa) { return txt(pa / 1e6) + " MPa"; };
    t << "dem-analyze summary of " << r.log_path << "\n";
    t << "status: " << (r.info.status.empty() ? "(none)" : r.info.status)
      << (r.info.incomplete ? "  (INCOMPLETE RUN)" : "") << "\n";
    if (!r.info.crushing_mode.empty()) t << "crushing mode: " << r.info.crushing_mode << "\n";
    t << "H0 = " << txt(r.info.H0) << " m, platen speed = " << txt(r.info.v_platen)
      << " m/s, mean diameter D = " << txt(r.info.mean_diameter) << " m\n";
    for (const auto& w : r.warnings) t << "warning: " << w << "\n";
    t << "\ncrushes: " << r.crushes.size() << ", bond breaks: " << r.bond_break_strains.size()
      << " (of " << r.bonds_initial << " bonds at the first snapshot)\n";
    if (r.first_crush.found)
      t << "first crush: strain " << txt(r.first_crush.strain) << ", stress " << mpa(r.first_crush.stress)
        << ", z = " << txt(r.first_crush.z) << " m\n";
    if (r.tenth_crush.found)
      t << "tenth crush: strain " << txt(r.tenth_crush.strain) << ", stress " << mpa(r.tenth_crush.stress) << "\n";
    if (r.first_bond_break.found)
      t << "first bond break: strain " << txt(r.first_bond_break.strain) << ", stress "
        << mpa(r.first_bond_break.stress) << "\n";
    if (r.peak.ok)
      t << "peak: " << mpa(r.peak.stress) << " at strain " << txt(r.peak.strain) << "; before it "
        << r.crushes_before_peak << " crushes and " << r.bond_breaks_before_peak << " bond breaks\n";
    t << "\nstress drops larger than " << mpa(r.drop_threshold) << ": " << r.drops.size() << "\n";
    for (std::size_t i = 0; i < r.drops.size(); ++i) {
      const auto& d = r.drops[i];
      t << "  " << i + 1 << ": strain " << txt(d.strain_start) << " -> " << txt(d.strain_end) << ", "
        << mpa(d.stress_start) << " -> " << mpa(d.stress_end) << " (drop " << mpa(d.size()) << "), "
        << d.crushes << " crushes during it\n";
    }
    const CrushedRadii& cr = r.crushed_radii;
    t << "\ncrushed radius (Fig. 6): ";
    if (cr.drop > 0)
      t << "split at " << split_label(cr, opt) << ", strain " << txt(r.drops[cr.drop - 1].strain_start)
        << " .. " << txt(r.drops[cr.drop - 1].strain_end) << "\n";
    else t << "no stress drop, so every crush counts as before\n";
    for (const auto& [name, s] : radius_sets(cr))
      t << "  " << name << ": " << s.crushes << " crushes, mean radius " << txt(s.mean_radius) << " m, "
        << s.fragments << " of them fragments\n";
    t << "\nband (" << r.window_label << ", " << r.window_crushes.size() << " crushes):";
    if (r.band.found) {
      t << " z = " << txt(r.band.lo) << " .. " << txt(r.band.hi) << " m, centre " << txt(r.band.centre)
        << " m (" << txt(r.band.centre / D) << " D), width " << txt(r.band.width) << " m ("
        << txt(r.band.width / D) << " D); " << r.band.inside << " crushes inside ("
        << txt(100 * r.band.share) << " %)\n";
      if (r.band.onset_found)
        t << "  onset at strain " << txt(r.band.onset_strain) << ", after it "
          << txt(100 * r.band.share_after_onset) << " % inside, " << txt(100 * r.band.share_after_onset_5d)
          << " % within 2.5 D of the centre, 99 % within " << txt(r.band.width99_after_onset / D)
          << " D; nucleus at (x, y, z) = ("
          << txt(r.band.nucleus_x) << ", " << txt(r.band.nucleus_y) << ", " << txt(r.band.nucleus_z) << ") m\n";
    } else t << " none\n";
    auto front_fit = [&](const Front& fr) {
      t << " dz/dstrain = " << txt(fr.dz_dstrain) << " m (+- " << txt(fr.fit.slope_stderr) << "), r2 = "
        << txt(fr.fit.r2) << ", over strain " << txt(fr.strain_from) << " .. " << txt(fr.strain_to) << " ("
        << fr.fit.n << " crushes";
    };
    t << "\ncrushing front (fit for strain >= " << txt(r.front_from) << "):";
    if (r.front.ok) {
      front_fit(r.front);
      t << ")\n  front velocity " << txt(r.front.dz_dt) << " m/s = " << txt(r.front.ratio_to_platen)
        << " x platen speed\n";
      t << "  Olsson Eq. 3: porosity " << txt(r.front.porosity_before) << " -> " << txt(r.front.porosity_after)
        << " predicts " << txt(r.front.olsson_ratio) << " x platen speed\n";
    } else t << " too few crushes\n";
    for (const auto& [half, platen, h] : half_fronts(r)) {
      t << "  " << half << " half (from the " << platen << " platen):";
      if (h.found) {
        front_fit(h.front);
        t << ", " << h.mean_heights.size() << " intervals of " << txt(opt.front_bin) << ")\n    moves "
          << direction(h.front) << "; away from the " << platen << " platen "
          << txt(h.away_dz_dstrain) << " m per strain, " << txt(h.away_dz_dt) << " m/s = "
          << txt(h.away_ratio_to_platen) << " x platen speed\n";
      } else t << " none (crushes in " << h.mean_heights.size() << " strain intervals, 2 needed)\n";
    }
    t << "\nK0 (elastic range, " << r.k0.rows << " rows, stress_zz " << mpa(r.k0.stress_from) << " .. "
      << mpa(r.k0.stress_to) << "): " << txt(r.k0.K0) << "\n";
    for (const auto& s : r.snapshots)
      t << "snapshot step " << s.step << ": strain " << txt(s.strain) << ", " << mpa(s.stress_zz) << ", "
        << s.particles << " particles, " << s.fabric.contacts << " contacts, mean fmax "
        << txt(s.forces.mean_fmax) << " N over " << s.forces.grains << " grains outside the end zones\n";
    f.write("summary.txt", t.str());
  }

  // ---- figures ----
  if (!plots) {
    out.files = f.written;
    return out;
  }
  if (!gnuplot_available()) {
    out.notes.push_back("gnuplot not found: wrote the CSV tables and summaries but no plots "
                        "(install gnuplot-nox, see scripts/install-deps)");
    out.files = f.written;
    return out;
  }
  std::vector<std::pair<std::string, std::string>> figs;  // name, body
  const std::string src = " (" + logname + ")";
  // Figures against strain need strain: a log without [loading] (a sample at rest) has none,
  // and gets only the snapshot figures (fabric, forces).
  double xmax = 0;
  if (!r.macro.empty()) {
    xmax = r.rates.empty() ? r.macro.back().strain : r.rates.back().strain_hi;
    for (const auto& m : r.macro) xmax = std::max(xmax, m.strain);
  }
  if (xmax > 0) {
    std::ostringstream b;
    b << "set multiplot title " << gp_str("Axial stress, crush rate and bond-break rate against axial strain" + src) << "\n"
      << "set lmargin 12\nset rmargin 4\n"
      << "set xrange [0:" << num(xmax) << "]\n"
      << "set origin 0,0.36\nset size 1,0.58\nset key top left\nset grid\n"
      << "set xlabel ''\nset format x ''\nset ylabel 'axial stress sigma_zz [MPa]'\n";
    if (r.first_crush.found)
      b << "set label 1 'first crush' at " << num(r.first_crush.strain) << "," << num(r.first_crush.stress / 1e6)
        << " point pt 6 ps 1.5 offset 1,-1\n";
    b << "plot 'stress_strain.csv' skip 1 u 3:($4/1e6) w l lw 2 lc rgb '#1f4e9c' t 'sigma_zz (top platen)'";
    if (!r.drops.empty())
      b << ", 'drops.csv' skip 1 u 2:($4/1e6) w p pt 9 ps 1.3 lc rgb '#c0392b' t 'drop start'"
        << ", '' skip 1 u 3:($5/1e6) w p pt 11 ps 1.3 lc rgb '#c0392b' t 'drop end'";
    b << "\nunset label 1\nset origin 0,0\nset size 1,0.38\nset format x '%g'\nset key top left\n"
      << "set xlabel 'axial strain (H0-H)/H0 [-]'\n"
      << "set ylabel 'events per " << num(opt.rate_bin) << " strain [-]'\n"
      << "set style fill solid 0.6 noborder\nset boxwidth " << num(opt.rate_bin) << " absolute\n"
      << "plot 'rates.csv' skip 1 u 3:4 w boxes lc rgb '#e67e22' t 'crushes', '' skip 1 u 3:5 w steps lw 2 lc rgb '#27ae60' t 'bond breaks'\n"
      << "unset multiplot";
    figs.emplace_back("stress_strain", b.str());

    std::ostringstream p;
    p << "set title " << gp_str("Porosity against axial strain" + src) << "\nset grid\nset key top right\n"
      << "set xlabel 'axial strain [-]'\nset ylabel 'porosity [-]'\n";
    if (r.front.ok) {
      p << "set arrow 1 from " << num(r.front.strain_from) << ",graph 0 to " << num(r.front.strain_from)
        << ",graph 1 nohead dt 2 lc rgb '#888888'\n"
        << "set arrow 2 from " << num(r.front.strain_to) << ",graph 0 to " << num(r.front.strain_to)
        << ",graph 1 nohead dt 2 lc rgb '#888888'\n"
        << "set label 1 " << gp_str("front speed / platen speed: measured " + lbl(r.front.ratio_to_platen) +
                                    ", Olsson Eq. 3 " + lbl(r.front.olsson_ratio) + " (phi " +
                                    lbl(r.front.porosity_before) + " -> " + lbl(r.front.porosity_after) + ")")
        << " at graph 0.03,0.06\n";
    }
    p << "plot 'stress_strain.csv' skip 1 u 3:8 w l lw 2 lc rgb '#1f4e9c' t 'porosity'";
    figs.emplace_back("porosity", p.str());

    if (r.k0.ok) {
      std::ostringstream k;
      const double xmax = std::isfinite(r.k0.strain_limit) ? 1.5 * r.k0.strain_limit : r.macro.back().strain;
      k << "set title " << gp_str("Lateral over axial stress in the elastic range" + src) << "\nset grid\n"
        << "set xlabel 'axial strain [-]'\nset ylabel '(sigma_xx + sigma_yy) / (2 sigma_zz) [-]'\n"
        << "set xrange [0:" << num(xmax) << "]\nset yrange [0:1]\n"
        << "set arrow 1 from " << num(r.k0.strain_limit) << ",graph 0 to " << num(r.k0.strain_limit)
        << ",graph 1 nohead dt 2 lc rgb '#888888'\n"
        << "plot 'stress_strain.csv' skip 1 u 3:15 w l lw 2 lc rgb '#1f4e9c' t 'K = lateral / axial', "
        << num(r.k0.K0) << " w l dt 2 lw 2 lc rgb '#c0392b' t " << gp_str("K0 = " + lbl(r.k0.K0));
      figs.emplace_back("k0", k.str());
    }
  }
  if (!r.crushes.empty()) {
    std::ostringstream b;
    b << "set title " << gp_str("Height of every crush against axial strain" + src) << "\nset grid\n"
      << "set key below Left reverse\nset xlabel 'axial strain [-]'\n"  // below: the fronts fill the plot
      << "set ylabel 'crush height z above the bottom platen [mm]'\n";
    if (r.info.H0 > 0) b << "set yrange [0:" << num(r.info.H0 * 1e3) << "]\n";
    b << "plot 'crushes.csv' skip 1 u 2:($6*1e3) w p pt 7 ps 0.35 lc rgb '#999999' t 'a crush'"
      << ", 'crush_mean_height.csv' skip 1 u 3:($4*1e3) w lp pt 5 ps 0.7 lw 2 lc rgb '#1f4e9c' t "
      << gp_str("mean height per " + lbl(opt.front_bin) + " strain");
    auto plot_fit = [&](const Front& fr, const char* colour, const std::string& title) {
      b << ", (x >= " << num(fr.strain_from) << " && x <= " << num(fr.strain_to) << ") ? 1e3*("
        << num(fr.fit.intercept) << " + " << num(fr.fit.slope) << "*x) : 1/0 w l lw 3 lc rgb '" << colour
        << "' t " << gp_str(title);
    };
    if (r.front.ok)
      plot_fit(r.front, "#c0392b", "fit to all crushes: dz/dstrain = " + lbl(r.front.dz_dstrain) + " m, " +
                                       lbl(r.front.dz_dt) + " m/s = " + lbl(r.front.ratio_to_platen) + " x platen speed");
    if (r.info.H0 > 0)
      b << ", 1e3*" << num(0.5 * r.info.H0) << "*(1-x) w l dt 3 lw 2 lc rgb '#666666' t 'H/2: lower | upper half'";
    const char* half_colours[] = {"#1e8449", "#8e44ad"};
    const auto halves = half_fronts(r);
    for (std::size_t k = 0; k < halves.size(); ++k) {
      const auto& [half, platen, h] = halves[k];
      if (h.mean_heights.empty()) continue;  // gnuplot stops on a file without points
      b << ", 'crush_mean_height_" << half << ".csv' skip 1 u 3:($4*1e3) w lp pt 4 ps 0.7 lw 1 lc rgb '"
        << half_colours[k] << "' t " << gp_str(std::string(half) + " half: mean height");
      if (h.found)
        plot_fit(h.front, half_colours[k],
                 std::string(half) + " half fit: dz/dstrain = " + lbl(h.front.dz_dstrain) + " m; away from the " +
                     platen + " platen " + lbl(h.away_dz_dt) + " m/s = " + lbl(h.away_ratio_to_platen) + " x platen speed");
    }
    figs.emplace_back("crush_heights", b.str());
  }
  if (!r.crushed_radii.before.pdf.counts.empty()) {  // empty without a crushed radius > 0
    const CrushedRadii& cr = r.crushed_radii;
    std::ostringstream b;
    b << "set title " << gp_str("Radius of the crushed particles, "
                                + (cr.drop > 0 ? "around " + split_label(cr, opt) : "no stress drop") + src)
      << "\nset grid\nset key top right\nset xrange [0:*]\nset offsets 0,0,graph 0.2,0\n"  // room for the key
      << "set xlabel 'radius of the crushed particle [mm]'\nset ylabel 'probability density [1/mm]'\n";
    if (r.info.comminution_radius > 0) {
      const std::string c = num(r.info.comminution_radius * 1e3);
      b << "set arrow 1 from " << c << ",graph 0 to " << c << ",graph 1 nohead dt 2 lc rgb '#888888'\n"
        << "set label 1 'comminution limit' at " << c << ",graph 0.95 offset 0.5,0\n";
    }
    const char* colours[] = {"#999999", "#c0392b", "#1f4e9c"};
    const auto sets = radius_sets(cr);
    std::string sep = "plot ";
    for (std::size_t k = 0; k < sets.size(); ++k) {
      if (sets[k].set.crushes == 0) continue;  // an all-zero line would only hide the axis
      const std::string what = cr.drop > 0 ? std::string(sets[k].name) + " the drop" : "every crush";
      b << sep << "'crushed_radius.csv' skip 1 u ($3*1e3):($" << 4 + k << "/1e3) w histeps lw 2 lc rgb '"
        << colours[k] << "' t " << gp_str(what + " (" + std::to_string(sets[k].set.crushes) + " crushes)");
      sep = ", ";
    }
    figs.emplace_back("crushed_radius", b.str());
  }
  if (r.band.found) {
    std::ostringstream b;
    b << "set title " << gp_str("Crushed grains against height (" + r.window_label + ")" + src) << "\nset grid\n"
      << "set xlabel 'height above the bottom platen / mean diameter D [-]'\nset ylabel 'crushes per bin of 1 D [-]'\n"
      // An absolute width: a relative one is measured between the plotted points, and the bins
      // each series leaves out (1/0) made its boxes several bins wide.
      << "set style fill solid 0.7 border -1\nset boxwidth " << num(0.9 * r.band.hist.width / D)
      << " absolute\nset key top right\n"
      << "set label 1 " << gp_str("band: " + lbl(r.band.lo / D) + " .. " + lbl(r.band.hi / D) + " D, centre " +
                                  lbl(r.band.centre / D) + " D, " + lbl(100 * r.band.share) + " % of crushes")
      << " at graph 0.02,0.95\n"
      << "plot 'band_histogram.csv' skip 1 u 3:($8 > 0.5 ? $7 : 1/0) w boxes lc rgb '#c0392b' t 'inside the band'"
      << ", '' skip 1 u 3:($8 > 0.5 ? 1/0 : $7) w boxes lc rgb '#aaaaaa' t 'outside'";
    figs.emplace_back("band_histogram", b.str());
  }
  if (!r.band.growth.empty()) {
    std::ostringstream b;
    b << "set title " << gp_str("Band growth: x-y projection of band crushes, coloured by strain" + src) << "\n"
      << "set size ratio -1\nset xlabel 'x [mm]'\nset ylabel 'y [mm]'\nset cblabel 'axial strain at the crush [-]'\n"
      << "set palette rgbformulae 33,13,10\nset key outside bottom center horizontal\n";
    if (r.info.box_x > 0) b << "set xrange [0:" << num(r.info.box_x * 1e3) << "]\n";
    if (r.info.box_y > 0) b << "set yrange [0:" << num(r.info.box_y * 1e3) << "]\n";
    b << "set label 1 'nucleus' at " << num(r.band.nucleus_x * 1e3) << "," << num(r.band.nucleus_y * 1e3)
      << " point pt 3 ps 3 lw 3 lc rgb 'black' offset 1.5,1.5 front\n"
      << "plot 'band_growth.csv' skip 1 u ($4*1e3):($5*1e3):3 w p pt 7 ps 0.8 lc palette t 'crush inside the band'";
    figs.emplace_back("band_growth_xy", b.str());
  }
  if (!r.snapshots.empty()) {
    std::ostringstream fab, fp, fr;
    fab << "set multiplot layout 1,2 title " << gp_str("Contact-normal fabric" + src) << "\nset grid\nset key top right\n"
        << "set xlabel 'phi, angle of the normal from vertical [deg]'\nset ylabel 'probability density [1/deg]'\nset xrange [0:90]\nplot ";
    fp << "set title " << gp_str("Maximal normal contact force per grain, outside " + lbl(opt.end_zone * 1e3) + " mm end zones" + src)
       << "\nset grid\nset xlabel 'fmax / mean fmax [-]'\nset ylabel 'probability density [-]'\nplot ";
    fr << "set title " << gp_str("Mean maximal normal force per radius class" + src)
       << "\nset grid\nset key top left\nset xlabel 'grain radius [mm]'\nset ylabel 'mean fmax in the class / mean fmax of all [-]'\nplot ";
    std::ostringstream fab2;
    fab2 << "set xlabel 'theta, azimuth of the normal [deg]'\nset xrange [-180:180]\nplot ";
    bool first = true;
    for (const auto& s : r.snapshots) {
      const std::string tag = "_step" + std::to_string(s.step);
      const std::string title = gp_str("step " + std::to_string(s.step) + ", strain " + lbl(s.strain) + ", " +
                                       lbl(s.stress_zz / 1e6) + " MPa");
      const std::string sep = first ? "" : ", ";
      fab << sep << "'fabric_phi" << tag << ".csv' skip 1 u 3:4 w lp pt 7 ps 0.5 t " << title;
      fab2 << sep << "'fabric_theta" << tag << ".csv' skip 1 u 3:4 w lp pt 7 ps 0.5 t " << title;
      fp << sep << "'force_pdf" << tag << ".csv' skip 1 u 3:4 w lp pt 7 ps 0.5 t " << title;
      fr << sep << "'force_by_radius" << tag << ".csv' skip 1 u ($3*1e3):($4 > 0 ? $5 : 1/0) w lp pt 7 t " << title;
      first = false;
    }
    const std::string tag0 = "_step" + std::to_string(r.snapshots.front().step);
    fab << ", 'fabric_phi" << tag0 << ".csv' skip 1 u 3:5 w l dt 2 lc rgb 'black' t 'isotropic'\n";
    fab2 << ", 'fabric_theta" << tag0 << ".csv' skip 1 u 3:5 w l dt 2 lc rgb 'black' t 'isotropic'\n";
    fab << fab2.str() << "unset multiplot";
    bool any_contacts = false, any_force = false;
    for (const auto& s : r.snapshots) any_contacts |= s.fabric.contacts > 0, any_force |= s.forces.mean_fmax > 0;
    if (any_contacts) figs.emplace_back("fabric", fab.str());
    if (any_force) {
      figs.emplace_back("force_pdf", fp.str());
      figs.emplace_back("force_by_radius", fr.str());
    }
  }
  bool all_ok = true;
  for (const auto& [name, body] : figs) {
    const std::string script = "gnuplot/" + name + ".gp";
    f.write(script, gnuplot_two_terminals(name, body, name == "fabric" ? 1200 : 900,
                                          name == "crush_heights" ? 800 : 650));  // its key is below
    bool ok = run_gnuplot(dir, script, "gnuplot/" + name + ".log");
    for (const char* ext : {".png", ".svg"}) {
      std::error_code ec;
      auto p = std::filesystem::path(dir) / (name + ext);
      if (ok && std::filesystem::file_size(p, ec) > 0 && !ec) f.written.push_back(name + ext);
      else ok = false;
    }
    if (!ok) {
      all_ok = false;
      out.notes.push_back("gnuplot failed on " + script + " (see gnuplot/" + name + ".log)");
    }
  }
  out.plots_drawn = all_ok && !figs.empty();
  out.files = f.written;
  return out;
}

}  // namespace dem::analysis
