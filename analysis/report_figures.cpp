// The report's gnuplot figures, one function a figure: each returns the commands that draw it
// from the CSV tables, or nothing when its data are missing (gnuplot stops on a plot with no
// points). Drawing them is write_report's (report_files.cpp).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>
#include <sstream>

#include "report_parts.h"

namespace dem::analysis::report {
namespace {

std::string gp_str(const std::string& s) {  // a single-quoted gnuplot string
  std::string q = "'";
  for (char c : s) q += (c == '\'') ? std::string("''") : std::string(1, c);
  return q + "'";
}

// A dashed vertical line at x, arrow number n.
std::string vertical_line(int n, double x) {
  return "set arrow " + std::to_string(n) + " from " + num(x) + ",graph 0 to " + num(x) +
         ",graph 1 nohead dt 2 lc rgb '#888888'\n";
}

// What every title ends with: the log the figure is drawn from.
std::string source(const Report& r) {
  return " (" + std::filesystem::path(r.log_path).filename().string() + ")";
}

// The strain axis' end; 0 for a log without [loading] (a sample at rest), which gets only the
// snapshot figures (fabric, forces).
double strain_axis_end(const Report& r) {
  if (r.macro.empty()) return 0;
  double xmax = r.rates.empty() ? r.macro.back().strain : r.rates.back().strain_hi;
  for (const auto& m : r.macro) xmax = std::max(xmax, m.strain);
  return xmax;
}

Figure stress_strain(const Report& r, const AnalyzeOptions& opt, double xmax) {
  std::ostringstream b;
  b << "set multiplot title " << gp_str("Axial stress, crush rate and bond-break rate against axial strain" + source(r)) << "\n"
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
  return {"stress_strain", b.str()};
}

Figure porosity(const Report& r) {
  std::ostringstream p;
  p << "set title " << gp_str("Porosity against axial strain" + source(r)) << "\nset grid\nset key top right\n"
    << "set xlabel 'axial strain [-]'\nset ylabel 'porosity [-]'\n";
  if (r.front.ok) {
    p << vertical_line(1, r.front.strain_from) << vertical_line(2, r.front.strain_to)
      << "set label 1 " << gp_str("front speed / platen speed: measured " + lbl(r.front.ratio_to_platen) +
                                  ", Olsson Eq. 3 " + lbl(r.front.olsson_ratio) + " (phi " +
                                  lbl(r.front.porosity_before) + " -> " + lbl(r.front.porosity_after) + ")")
      << " at graph 0.03,0.06\n";
  }
  p << "plot 'stress_strain.csv' skip 1 u 3:8 w l lw 2 lc rgb '#1f4e9c' t 'porosity'";
  return {"porosity", p.str()};
}

std::optional<Figure> k0(const Report& r) {
  if (!r.k0.ok) return std::nullopt;
  std::ostringstream k;
  const double xmax = std::isfinite(r.k0.strain_limit) ? 1.5 * r.k0.strain_limit : r.macro.back().strain;
  k << "set title " << gp_str("Lateral over axial stress in the elastic range" + source(r)) << "\nset grid\n"
    << "set xlabel 'axial strain [-]'\nset ylabel '(sigma_xx + sigma_yy) / (2 sigma_zz) [-]'\n"
    << "set xrange [0:" << num(xmax) << "]\nset yrange [0:1]\n"
    << vertical_line(1, r.k0.strain_limit)
    << "plot 'stress_strain.csv' skip 1 u 3:15 w l lw 2 lc rgb '#1f4e9c' t 'K = lateral / axial', "
    << num(r.k0.K0) << " w l dt 2 lw 2 lc rgb '#c0392b' t " << gp_str("K0 = " + lbl(r.k0.K0));
  return Figure{"k0", k.str()};
}

// A front's fitted line, drawn over the strains it was fitted on.
std::string front_line(const Front& fr, const char* colour, const std::string& title) {
  return ", (x >= " + num(fr.strain_from) + " && x <= " + num(fr.strain_to) + ") ? 1e3*(" +
         num(fr.fit.intercept) + " + " + num(fr.fit.slope) + "*x) : 1/0 w l lw 3 lc rgb '" + colour +
         "' t " + gp_str(title);
}

// The mean height of each half and its fit.
std::string half_front_lines(const Report& r) {
  std::string s;
  const char* half_colours[] = {"#1e8449", "#8e44ad"};
  const auto halves = half_fronts(r);
  for (std::size_t k = 0; k < halves.size(); ++k) {
    const auto& [half, platen, h] = halves[k];
    if (h.mean_heights.empty()) continue;  // gnuplot stops on a file without points
    s += ", 'crush_mean_height_" + std::string(half) + ".csv' skip 1 u 3:($4*1e3) w lp pt 4 ps 0.7 lw 1 lc rgb '" +
         half_colours[k] + "' t " + gp_str(std::string(half) + " half: mean height");
    if (h.found)
      s += front_line(h.front, half_colours[k],
                      std::string(half) + " half fit: dz/dstrain = " + lbl(h.front.dz_dstrain) + " m; away from the " +
                          platen + " platen " + lbl(h.away_dz_dt) + " m/s = " + lbl(h.away_ratio_to_platen) + " x platen speed");
  }
  return s;
}

std::optional<Figure> crush_heights(const Report& r, const AnalyzeOptions& opt) {
  if (r.crushes.empty()) return std::nullopt;
  std::ostringstream b;
  b << "set title " << gp_str("Height of every crush against axial strain" + source(r)) << "\nset grid\n"
    << "set key below Left reverse\nset xlabel 'axial strain [-]'\n"  // below: the fronts fill the plot
    << "set ylabel 'crush height z above the bottom platen [mm]'\n";
  if (r.info.H0 > 0) b << "set yrange [0:" << num(r.info.H0 * 1e3) << "]\n";
  b << "plot 'crushes.csv' skip 1 u 2:($6*1e3) w p pt 7 ps 0.35 lc rgb '#999999' t 'a crush'"
    << ", 'crush_mean_height.csv' skip 1 u 3:($4*1e3) w lp pt 5 ps 0.7 lw 2 lc rgb '#1f4e9c' t "
    << gp_str("mean height per " + lbl(opt.front_bin) + " strain");
  if (r.front.ok)
    b << front_line(r.front, "#c0392b", "fit to all crushes: dz/dstrain = " + lbl(r.front.dz_dstrain) + " m, " +
                                            lbl(r.front.dz_dt) + " m/s = " + lbl(r.front.ratio_to_platen) + " x platen speed");
  if (r.info.H0 > 0)
    b << ", 1e3*" << num(0.5 * r.info.H0) << "*(1-x) w l dt 3 lw 2 lc rgb '#666666' t 'H/2: lower | upper half'";
  b << half_front_lines(r);
  return Figure{"crush_heights", b.str()};
}

std::optional<Figure> crushed_radius(const Report& r, const AnalyzeOptions& opt) {
  const CrushedRadii& cr = r.crushed_radii;
  if (cr.before.pdf.counts.empty()) return std::nullopt;  // empty without a crushed radius > 0
  std::ostringstream b;
  b << "set title " << gp_str("Radius of the crushed particles, "
                              + (cr.drop > 0 ? "around " + split_label(cr, opt) : "no stress drop") + source(r))
    << "\nset grid\nset key top right\nset xrange [0:*]\nset offsets 0,0,graph 0.2,0\n"  // room for the key
    << "set xlabel 'radius of the crushed particle [mm]'\nset ylabel 'probability density [1/mm]'\n";
  if (r.info.comminution_radius > 0) {
    const std::string c = num(r.info.comminution_radius * 1e3);
    b << vertical_line(1, r.info.comminution_radius * 1e3)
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
  return Figure{"crushed_radius", b.str()};
}

std::optional<Figure> band_histogram(const Report& r) {
  if (!r.band.found) return std::nullopt;
  const double D = diameter_unit(r);
  std::ostringstream b;
  b << "set title " << gp_str("Crushed grains against height (" + r.window_label + ")" + source(r)) << "\nset grid\n"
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
  return Figure{"band_histogram", b.str()};
}

std::optional<Figure> band_growth(const Report& r) {
  if (r.band.growth.empty()) return std::nullopt;
  std::ostringstream b;
  b << "set title " << gp_str("Band growth: x-y projection of band crushes, coloured by strain" + source(r)) << "\n"
    << "set size ratio -1\nset xlabel 'x [mm]'\nset ylabel 'y [mm]'\nset cblabel 'axial strain at the crush [-]'\n"
    << "set palette rgbformulae 33,13,10\nset key outside bottom center horizontal\n";
  if (r.info.box_x > 0) b << "set xrange [0:" << num(r.info.box_x * 1e3) << "]\n";
  if (r.info.box_y > 0) b << "set yrange [0:" << num(r.info.box_y * 1e3) << "]\n";
  b << "set label 1 'nucleus' at " << num(r.band.nucleus_x * 1e3) << "," << num(r.band.nucleus_y * 1e3)
    << " point pt 3 ps 3 lw 3 lc rgb 'black' offset 1.5,1.5 front\n"
    << "plot 'band_growth.csv' skip 1 u ($4*1e3):($5*1e3):3 w p pt 7 ps 0.8 lc palette t 'crush inside the band'";
  return Figure{"band_growth_xy", b.str()};
}

// Fabric and force figures: one line per snapshot, from its _stepN tables.
void snapshot_figures(const Report& r, const AnalyzeOptions& opt, std::vector<Figure>& figs) {
  if (r.snapshots.empty()) return;
  const std::string src = source(r);
  std::ostringstream fab, fab2, fp, fr;
  fab << "set multiplot layout 1,2 title " << gp_str("Contact-normal fabric" + src) << "\nset grid\nset key top right\n"
      << "set xlabel 'phi, angle of the normal from vertical [deg]'\nset ylabel 'probability density [1/deg]'\nset xrange [0:90]\nplot ";
  fab2 << "set xlabel 'theta, azimuth of the normal [deg]'\nset xrange [-180:180]\nplot ";
  fp << "set title " << gp_str("Maximal normal contact force per grain, outside " + lbl(opt.end_zone * 1e3) + " mm end zones" + src)
     << "\nset grid\nset xlabel 'fmax / mean fmax [-]'\nset ylabel 'probability density [-]'\nplot ";
  fr << "set title " << gp_str("Mean maximal normal force per radius class" + src)
     << "\nset grid\nset key top left\nset xlabel 'grain radius [mm]'\nset ylabel 'mean fmax in the class / mean fmax of all [-]'\nplot ";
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
  if (any_contacts) figs.push_back({"fabric", fab.str()});
  if (any_force) {
    figs.push_back({"force_pdf", fp.str()});
    figs.push_back({"force_by_radius", fr.str()});
  }
}

}  // namespace

std::vector<Figure> figure_scripts(const Report& r, const AnalyzeOptions& opt) {
  std::vector<Figure> figs;
  auto add = [&](std::optional<Figure> f) {
    if (f) figs.push_back(std::move(*f));
  };
  // Figures against strain need strain.
  if (const double xmax = strain_axis_end(r); xmax > 0) {
    figs.push_back(stress_strain(r, opt, xmax));
    figs.push_back(porosity(r));
    add(k0(r));
  }
  add(crush_heights(r, opt));
  add(crushed_radius(r, opt));
  add(band_histogram(r));
  add(band_growth(r));
  snapshot_figures(r, opt, figs);
  return figs;
}

}  // namespace dem::analysis::report
