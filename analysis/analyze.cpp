// Gathers a log into a Report; each computation is a pure function elsewhere in analysis/.
#include "analyze.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <stdexcept>
#include <unordered_set>

namespace dem::analysis {
namespace {

namespace run_key = events::run_key;

std::string fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

}  // namespace

Report analyze(const events::LogReader& log, const AnalyzeOptions& opt) {
  Report r;
  r.log_path = log.path();
  RunInfo& info = r.info;
  info.status = log.run_value(run_key::status).value_or("");
  info.incomplete = log.incomplete();
  info.crushing_mode = log.run_value(run_key::crushing_mode).value_or("");
  info.effects = log.run_value(run_key::effects).value_or("");
  info.program_version = log.run_value(run_key::program_version).value_or("");
  if (info.incomplete) r.warnings.push_back("the run did not finish (status 'running'): results cover what was committed");

  r.macro = log.macro();
  const std::vector<events::SnapshotInfo> snaps = log.snapshots();
  std::vector<events::SnapshotParticle> first_particles;
  if (!snaps.empty()) first_particles = log.snapshot_particles(snaps.front().step);

  // Run facts, with estimates when the solver did not record them.
  if (auto v = log.run_number(run_key::H0)) info.H0 = *v;
  else if (!r.macro.empty() && r.macro.front().height > 0) {
    info.H0 = r.macro.front().height / (1 - r.macro.front().strain);
    r.warnings.push_back("run.H0 missing: estimated from the first macro row as " + fmt(info.H0) + " m");
  } else if (!snaps.empty() && snaps.front().height > 0) {
    info.H0 = snaps.front().height;
    r.warnings.push_back("run.H0 missing: taken from the first snapshot as " + fmt(info.H0) + " m");
  }
  if (auto v = log.run_number(run_key::platen_velocity)) info.v_platen = *v;
  else if (r.macro.size() >= 2 && r.macro.back().time > r.macro.front().time && info.H0 > 0) {
    info.v_platen = (r.macro.back().strain - r.macro.front().strain) * info.H0 /
                    (r.macro.back().time - r.macro.front().time);
    r.warnings.push_back("run.platen_velocity missing: estimated from macro as " + fmt(info.v_platen) + " m/s");
  }
  if (auto v = log.run_number(run_key::mean_diameter)) info.mean_diameter = *v;
  else if (!first_particles.empty()) {
    double s = 0;
    for (const auto& p : first_particles) s += 2 * p.radius;
    info.mean_diameter = s / static_cast<double>(first_particles.size());
    r.warnings.push_back("run.mean_diameter missing: taken from the first snapshot as " + fmt(info.mean_diameter) + " m");
  }
  if (auto v = log.run_number(run_key::box_x)) info.box_x = *v;
  if (auto v = log.run_number(run_key::box_y)) info.box_y = *v;
  if (auto v = log.run_number(run_key::crushing_comminution_radius_m)) info.comminution_radius = *v;
  if (auto v = log.run_number(run_key::bottom_platen_velocity)) info.v_bottom = *v;
  // Heights are above the bottom platen, wherever it has risen to (a symmetric test).
  const double bottom_share = info.bottom_share();
  const auto above_bottom = [&](double z, double at_strain) { return z - bottom_share * info.H0 * at_strain; };

  // Events. A fragment's insertion comes before its crush, so its id is known by then.
  std::unordered_set<std::int64_t> fragment_ids;
  for (const events::Event& e : log.events()) {
    if (e.kind == events::EventKind::crush)
      r.crushes.push_back(CrushPoint{e.step, e.particle, e.strain, e.x, e.y, above_bottom(e.z, e.strain), e.radius,
                                     e.value, fragment_ids.count(e.particle) > 0});
    else if (e.kind == events::EventKind::fragment_insert) fragment_ids.insert(e.particle);
    else if (e.kind == events::EventKind::bond_break) {
      r.bond_break_strains.push_back(e.strain);
      if (!r.first_bond_break.found)
        r.first_bond_break = FirstEvent{true, e.step, e.strain, 0, e.x, e.y, above_bottom(e.z, e.strain)};
    }
  }
  if (info.mean_diameter <= 0 && !r.crushes.empty()) {
    double s = 0;
    for (const auto& c : r.crushes) s += 2 * c.radius;
    info.mean_diameter = s / static_cast<double>(r.crushes.size());
    r.warnings.push_back("mean diameter unknown: taken from the crushed grains as " + fmt(info.mean_diameter) + " m");
  }

  std::vector<double> strain, szz, sxx, syy, por;
  for (const auto& m : r.macro) {
    strain.push_back(m.strain), szz.push_back(m.stress_zz), sxx.push_back(m.stress_xx);
    syy.push_back(m.stress_yy), por.push_back(m.porosity);
  }
  if (r.macro.empty()) r.warnings.push_back("the log has no macro rows: no stress-strain results");
  if (!r.crushes.empty()) {
    const auto& c = r.crushes.front();
    r.first_crush = FirstEvent{true, c.step, c.strain, interpolate(strain, szz, c.strain), c.x, c.y, c.z};
  }
  if (r.crushes.size() >= 10) {
    const auto& c = r.crushes[9];
    r.tenth_crush = FirstEvent{true, c.step, c.strain, interpolate(strain, szz, c.strain), c.x, c.y, c.z};
  }
  if (r.first_bond_break.found)
    r.first_bond_break.stress = interpolate(strain, szz, r.first_bond_break.strain);
  if (!snaps.empty()) r.bonds_initial = log.snapshot_bonds(snaps.front().step).size();
  else if (!r.macro.empty()) r.bonds_initial = static_cast<std::size_t>(r.macro.front().bonds);

  // Peak and drops.
  r.peak = find_peak(strain, szz);
  r.drop_threshold = std::max(opt.drop_threshold_rel * (r.peak.ok ? r.peak.stress : 0), opt.drop_threshold_abs);
  r.drops = find_drops(strain, szz, r.drop_threshold);
  std::vector<double> crush_strains;
  for (const auto& c : r.crushes) crush_strains.push_back(c.strain);
  count_crushes(r.drops, crush_strains);
  if (r.peak.ok) {
    const std::int64_t peak_step = r.macro[r.peak.index].step;
    for (const auto& c : r.crushes) r.crushes_before_peak += c.step < peak_step;
    std::size_t k = 0;
    for (const events::Event& e : log.events(peak_step - 1))
      k += e.kind == events::EventKind::bond_break;
    r.bond_breaks_before_peak = k;
  }

  // Rates per strain interval, from strain 0 to the last strain seen.
  double smax = strain.empty() ? 0 : *std::max_element(strain.begin(), strain.end());
  for (double s : crush_strains) smax = std::max(smax, s);
  for (double s : r.bond_break_strains) smax = std::max(smax, s);
  if (opt.rate_bin > 0 && smax > 0) {
    const auto n = static_cast<std::size_t>(std::floor(smax / opt.rate_bin)) + 1;
    r.rates.resize(n);
    for (std::size_t i = 0; i < n; ++i)
      r.rates[i].strain_lo = opt.rate_bin * static_cast<double>(i), r.rates[i].strain_hi = r.rates[i].strain_lo + opt.rate_bin;
    auto bin = [&](double s) { return std::min(n - 1, static_cast<std::size_t>(std::max(0.0, s) / opt.rate_bin)); };
    for (double s : crush_strains) r.rates[bin(s)].crushes++;
    for (double s : r.bond_break_strains) r.rates[bin(s)].bond_breaks++;
  }

  // The strain window of the band analysis.
  if (opt.drop > 0) {
    if (static_cast<std::size_t>(opt.drop) > r.drops.size())
      throw std::invalid_argument("--drop " + std::to_string(opt.drop) + ": the log has " +
                                  std::to_string(r.drops.size()) + " stress drop(s) above " +
                                  fmt(r.drop_threshold) + " Pa");
    const StressDrop& d = r.drops[static_cast<std::size_t>(opt.drop - 1)];
    r.window_from = d.strain_start, r.window_to = d.strain_end;
    r.window_label = "stress drop " + std::to_string(opt.drop);
  } else {
    r.window_from = opt.from_strain, r.window_to = opt.to_strain;
    r.window_label = (opt.from_strain > 0 || std::isfinite(opt.to_strain)) ? "strain window" : "all crushes";
  }
  r.window_crushes = in_strain_window(r.crushes, r.window_from, r.window_to);
  r.crushed_radii = crushed_radii(r.crushes, r.drops,
                                  opt.drop > 0 ? static_cast<std::size_t>(opt.drop) : instability_drop(r.drops),
                                  opt.radius_bin);
  BandOptions bo;
  bo.bin = info.mean_diameter > 0 ? info.mean_diameter : 0.003;
  bo.z_top = info.H0 > 0 ? info.H0 : 0;
  bo.fraction = opt.band_fraction;
  bo.onset_window = opt.onset_window;
  bo.onset_share = opt.onset_share;
  bo.nucleus_count = opt.nucleus_count;
  r.band = find_band(r.window_crushes, bo);

  // Front and K0.
  r.mean_heights = mean_height_per_interval(r.crushes, opt.front_bin);
  FrontOptions fo = opt.front;
  if (std::isnan(fo.start)) fo.start = smax / 3;
  r.front_from = fo.start;
  r.front = fit_front(r.crushes, fo, info.H0, info.v_platen, strain, por);
  r.front_lower = fit_half_front(r.crushes, Half::lower, fo, opt.front_bin, info.H0, info.v_platen, strain, por);
  r.front_upper = fit_half_front(r.crushes, Half::upper, fo, opt.front_bin, info.H0, info.v_platen, strain, por);
  double first_break = std::numeric_limits<double>::infinity();
  if (r.first_crush.found) first_break = r.first_crush.strain;
  if (r.first_bond_break.found) first_break = std::min(first_break, r.first_bond_break.strain);
  r.k0 = k0_elastic(strain, szz, sxx, syy, first_break, opt.k0_lo, opt.k0_hi);

  // Snapshots: the first (initial fabric) and, unless named, those nearest 1/3, 2/3 and 3/3 of
  // the peak stress before the peak (the paper's three stress levels of Fig. 9).
  std::set<std::int64_t> chosen;
  auto stress_at = [&](const events::SnapshotInfo& s) { return interpolate(strain, szz, s.strain); };
  if (!opt.snapshot_steps.empty()) {
    for (std::int64_t st : opt.snapshot_steps) {
      bool have = std::any_of(snaps.begin(), snaps.end(), [&](const auto& s) { return s.step == st; });
      if (!have) throw std::invalid_argument("--snapshot " + std::to_string(st) + ": the log has no snapshot at that step");
      chosen.insert(st);
    }
  } else if (!snaps.empty()) {
    chosen.insert(snaps.front().step);
    if (r.peak.ok) {
      const std::int64_t peak_step = r.macro[r.peak.index].step;
      for (double frac : {1.0 / 3, 2.0 / 3, 1.0}) {
        const events::SnapshotInfo* best = nullptr;
        double best_d = 0;
        for (const auto& s : snaps) {
          if (s.step > peak_step) break;
          double d = std::abs(stress_at(s) - frac * r.peak.stress);
          if (!best || d < best_d) best = &s, best_d = d;
        }
        if (best) chosen.insert(best->step);
      }
    } else {
      chosen.insert(snaps.back().step);
    }
  }
  for (const auto& s : snaps) {
    if (!chosen.count(s.step)) continue;
    SnapshotStats st;
    st.step = s.step;
    st.strain = s.strain;
    st.stress_zz = strain.empty() ? 0 : stress_at(s);
    st.height = s.height > 0 ? s.height : info.H0 * (1 - s.strain);
    auto ps = s.step == snaps.front().step ? first_particles : log.snapshot_particles(s.step);
    st.particles = ps.size();
    st.fabric = fabric(contact_normals(ps, log.snapshot_contacts(s.step)));
    const double bottom = bottom_share * info.H0 * s.strain;  // the bottom platen's z
    st.forces = force_stats(ps, bottom + opt.end_zone, bottom + st.height - opt.end_zone, opt.radius_classes,
                            opt.force_pdf_bin);
    r.snapshots.push_back(std::move(st));
  }
  if (snaps.empty()) r.warnings.push_back("the log has no snapshots: no fabric or force statistics");
  return r;
}

}  // namespace dem::analysis
