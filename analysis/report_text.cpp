// summary.txt: the report for a reader (dem-analyze prints it unless --quiet), one function a
// paragraph: the run, first events and peak, stress drops, crushed radii, band, fronts, K0.
#include <sstream>

#include "report_parts.h"

namespace dem::analysis::report {
namespace {

std::string mpa(double pa) { return txt(pa / 1e6) + " MPa"; }

void run(std::ostream& t, const Report& r) {
  t << "dem-analyze summary of " << r.log_path << "\n";
  t << "status: " << (r.info.status.empty() ? "(none)" : r.info.status)
    << (r.info.incomplete ? "  (INCOMPLETE RUN)" : "") << "\n";
  if (!r.info.crushing_mode.empty()) t << "crushing mode: " << r.info.crushing_mode << "\n";
  t << "H0 = " << txt(r.info.H0) << " m, platen speed = " << txt(r.info.v_platen)
    << " m/s, mean diameter D = " << txt(r.info.mean_diameter) << " m\n";
  for (const auto& w : r.warnings) t << "warning: " << w << "\n";
}

void first_events(std::ostream& t, const Report& r) {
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
}

void drops(std::ostream& t, const Report& r) {
  t << "\nstress drops larger than " << mpa(r.drop_threshold) << ": " << r.drops.size() << "\n";
  for (std::size_t i = 0; i < r.drops.size(); ++i) {
    const auto& d = r.drops[i];
    t << "  " << i + 1 << ": strain " << txt(d.strain_start) << " -> " << txt(d.strain_end) << ", "
      << mpa(d.stress_start) << " -> " << mpa(d.stress_end) << " (drop " << mpa(d.size()) << "), "
      << d.crushes << " crushes during it\n";
  }
}

void crushed_radius(std::ostream& t, const Report& r, const AnalyzeOptions& opt) {
  const CrushedRadii& cr = r.crushed_radii;
  t << "\ncrushed radius (Fig. 6): ";
  if (cr.drop > 0)
    t << "split at " << split_label(cr, opt) << ", strain " << txt(r.drops[cr.drop - 1].strain_start)
      << " .. " << txt(r.drops[cr.drop - 1].strain_end) << "\n";
  else t << "no stress drop, so every crush counts as before\n";
  for (const auto& [name, s] : radius_sets(cr))
    t << "  " << name << ": " << s.crushes << " crushes, mean radius " << txt(s.mean_radius) << " m, "
      << s.fragments << " of them fragments\n";
}

void band(std::ostream& t, const Report& r) {
  const double D = diameter_unit(r);
  t << "\nband (" << r.window_label << ", " << r.window_crushes.size() << " crushes):";
  if (!r.band.found) {
    t << " none\n";
    return;
  }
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
}

// Leaves the parenthesis open: the caller adds what it knows of the fit.
void front_fit(std::ostream& t, const Front& fr) {
  t << " dz/dstrain = " << txt(fr.dz_dstrain) << " m (+- " << txt(fr.fit.slope_stderr) << "), r2 = "
    << txt(fr.fit.r2) << ", over strain " << txt(fr.strain_from) << " .. " << txt(fr.strain_to) << " ("
    << fr.fit.n << " crushes";
}

void fronts(std::ostream& t, const Report& r, const AnalyzeOptions& opt) {
  t << "\ncrushing front (fit for strain >= " << txt(r.front_from) << "):";
  if (r.front.ok) {
    front_fit(t, r.front);
    t << ")\n  front velocity " << txt(r.front.dz_dt) << " m/s = " << txt(r.front.ratio_to_platen)
      << " x platen speed\n";
    t << "  Olsson Eq. 3: porosity " << txt(r.front.porosity_before) << " -> " << txt(r.front.porosity_after)
      << " predicts " << txt(r.front.olsson_ratio) << " x platen speed\n";
  } else t << " too few crushes\n";
  for (const auto& [half, platen, h] : half_fronts(r)) {
    t << "  " << half << " half (from the " << platen << " platen):";
    if (h.found) {
      front_fit(t, h.front);
      t << ", " << h.mean_heights.size() << " intervals of " << txt(opt.front_bin) << ")\n    moves "
        << direction(h.front) << "; away from the " << platen << " platen "
        << txt(h.away_dz_dstrain) << " m per strain, " << txt(h.away_dz_dt) << " m/s = "
        << txt(h.away_ratio_to_platen) << " x platen speed\n";
    } else t << " none (crushes in " << h.mean_heights.size() << " strain intervals, 2 needed)\n";
  }
}

void k0_and_snapshots(std::ostream& t, const Report& r) {
  t << "\nK0 (elastic range, " << r.k0.rows << " rows, stress_zz " << mpa(r.k0.stress_from) << " .. "
    << mpa(r.k0.stress_to) << "): " << txt(r.k0.K0) << "\n";
  for (const auto& s : r.snapshots)
    t << "snapshot step " << s.step << ": strain " << txt(s.strain) << ", " << mpa(s.stress_zz) << ", "
      << s.particles << " particles, " << s.fabric.contacts << " contacts, mean fmax "
      << txt(s.forces.mean_fmax) << " N over " << s.forces.grains << " grains outside the end zones\n";
}

}  // namespace

std::string summary_text(const Report& r, const AnalyzeOptions& opt) {
  std::ostringstream t;
  run(t, r);
  first_events(t, r);
  drops(t, r);
  crushed_radius(t, r, opt);
  band(t, r);
  fronts(t, r, opt);
  k0_and_snapshots(t, r);
  return t.str();
}

}  // namespace dem::analysis::report
