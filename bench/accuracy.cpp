// dem-bench accuracy (see accuracy.h). Every sandstone run is a real run: prepare_run and
// execute_run write its log (so the macro interval costs what it costs in dem-sim), and the
// log is read back by dem-analyze's own code (analysis/analyze.h). Metrics per run:
//   peak     - the largest stress_zz in the macro table [Pa] (so it depends on the macro interval)
//   crush1   - the axial strain at the first crush
//   centre   - the band's centre (analysis/band.h, all crushes) [m]
//   width    - the band's width [m]; both errors are given in mean grain diameters
//   front    - front speed / platen speed (analysis/front.h), fitted to the crushes after the peak
//   energy   - |kinetic + strain + friction + damping + bonds - boundary| / boundary, at the last
//              200-step sample before the first crush (crushing takes energy out of the budget)
#include "accuracy.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <vector>

#include "analyze.h"
#include "bench_scene.h"
#include "core/simulation.h"
#include "measure/measurements.h"
#include "run/runner.h"
#include "sample/packing.h"

namespace dem::bench {

namespace {

// One point of the sweep: the paper-scene defaults, mass scaling on (the fragments scenes).
struct Setting {
  double safety = 0.8, platen = 0.1, damping = 0.7, skin_frac = 0.05;
  int macro_every = 200;
  bool mass_scaling = true;
  double end_strain = 0;
  bool operator==(const Setting&) const = default;
};

struct Result {
  std::string status;
  double wall = 0, peak = NAN, crush1 = NAN, centre = NAN, width = NAN, front = NAN, energy = NAN;
  double mean_diameter = NAN, strain = NAN;  // strain: reached (less than asked if it stopped)
  long steps = 0, crushes = 0;
};

// The scaled-down sample: grown once, shared by every run so that only the setting differs.
struct Sample {
  std::string file;
  double box = 0;    // [m] side of the square base
  double r_min = 0;  // [m] smallest grain radius
};

Scene small_sandstone(const Sample& sample, const Setting& s) {
  Scene sc = paper_compression(sample.file, 0);
  sc.seed = 3;
  sc.sample.box_x = sc.sample.box_y = sample.box;
  sc.timestep.fixed.reset();
  sc.timestep.safety_factor = s.safety;
  sc.timestep.mass_scaling = s.mass_scaling;
  sc.loading = LoadingSettings{s.platen, s.end_strain};
  sc.local_damping = s.damping;
  // End zones scaled with the sample (the paper: 9 mm of a 60 mm base).
  const double end_zone = 9e-3 * sample.box / 0.06;
  BondSettings bonds = paper_bonds();
  bonds.install_gap = 1e-4;  // as scenes/paper/
  bonds.unbonded_end_zone = end_zone;
  CrushingSettings crushing = paper_crushing(CrushMode::fragments);
  crushing.no_crush_end_zone = end_zone;
  sc.effects = {std::make_shared<BondSettings>(bonds), std::make_shared<CrushingSettings>(crushing)};
  sc.skin = s.skin_frac * sample.r_min;
  sc.output.macro_every_steps = s.macro_every;
  sc.output.snapshot_every_steps = 20000;  // as scenes/paper/
  return sc;
}

Sample grow_sample(const std::string& out_dir, int grains) {
  Scene sc = paper_compression("", grains);
  sc.seed = 3;
  // Base scaled with the grain count (the paper: 8943 grains on 60 x 60 mm).
  sc.sample.box_x = sc.sample.box_y = 0.06 * std::cbrt(grains / 8943.0);
  Sample s{out_dir + "/sample.txt", sc.sample.box_x, sc.sample.radius_min};
  write_packing_file(s.file, grow_packing(sc));
  return s;
}

double energy_residual(const Simulation& sim) {
  EnergyBudget b = energy_budget(sim.world());
  double stored = 0;
  for (const Effect* e : sim.effects()) stored += e->stored_energy(sim.world());
  return std::abs(b.balance() + stored) / std::max(b.boundary, 1e-30);
}

Result run_one(const Sample& sample, const Setting& s, const std::string& log) {
  PreparedRun run = prepare_run(small_sandstone(sample, s));
  const std::size_t grains = run.sim->world().particles.size();
  Result r;
  RunOptions opt;
  opt.out = log;
  opt.overwrite = true;
  opt.on_step = [&](const Simulation& sim) {  // a crush changes the particle count
    if (sim.world().step % 200 == 0 && sim.world().particles.size() == grains) r.energy = energy_residual(sim);
  };
  const RunOutcome out = execute_run(run, opt);
  r.status = out.status;
  r.wall = out.wall_seconds;
  r.steps = static_cast<long>(out.steps);

  const events::LogReader reader(log);
  const analysis::Report rep = analysis::analyze(reader, analysis::AnalyzeOptions{});
  r.crushes = static_cast<long>(rep.crushes.size());
  r.mean_diameter = rep.info.mean_diameter;
  if (!rep.macro.empty()) r.strain = rep.macro.back().strain;
  if (rep.peak.ok) r.peak = rep.peak.stress;
  if (rep.first_crush.found) r.crush1 = rep.first_crush.strain;
  if (rep.band.found) r.centre = rep.band.centre, r.width = rep.band.width;
  analysis::FrontOptions fo;
  fo.start = rep.peak.strain;
  const analysis::Front f = analysis::fit_front(rep.crushes, fo, rep.info.H0, rep.info.v_platen, {}, {});
  if (f.ok) r.front = f.ratio_to_platen;
  return r;
}

double rel(double a, double ref) { return std::isfinite(a) && std::isfinite(ref) && ref != 0 ? std::abs(a / ref - 1) : NAN; }
double dif(double a, double ref) { return std::isfinite(a) && std::isfinite(ref) ? std::abs(a - ref) : NAN; }

// The closed-form impacts, undamped, no friction in play (docs/reference/VERIFICATION.md). A head-on pair of
// spheres of masses m1, m2 on springs kn1, kn2 in series: contact time pi sqrt(m*/k), speeds
// after by momentum and energy (e = 1), peak force v_rel sqrt(m* k).
struct Impact {
  const char* name;
  double setting;
  double r2_over_r1;   // the second ball's radius
  bool added_later;    // the second ball appears after the start (a fragment)
  bool mass_scaling;
  double safety;
};

void impact(const Impact& c, std::FILE* csv, bool json) {
  const double r1 = 0.01, kb = 1e8, v = 10.0, rho = 2800, r2 = c.r2_over_r1 * r1, gap = 1e-4;
  auto ball = [&](double r, double z, double vz) {
    ParticleSpec p;
    p.position = Vec3(0, 0, z);
    p.velocity = Vec3(0, 0, vz);
    p.radius = r;
    p.density = rho;
    p.kn = p.ks = kb;
    p.friction = 0.5;
    return p;
  };
  World w;
  w.particles.add(ball(r1, 0, 0));  // at rest; the second ball comes down on it at v
  if (!c.added_later) w.particles.add(ball(r2, r1 + r2 + gap, -v));
  SolverSettings ss;
  ss.skin = 2e-4;
  ss.dt_safety = c.safety;
  ss.mass_scaling = c.mass_scaling;
  Simulation sim(std::move(w), ss);
  sim.initialise();
  World& ww = sim.world();
  if (c.added_later) {
    ww.particles.add(ball(r2, r1 + r2 + gap, -v));
    sim.particles_changed({});
  }
  const double m1 = ww.particles.mass[0], m2 = ww.particles.mass[1], ms = m1 * m2 / (m1 + m2);
  const double k = kb / 2;  // the two balls' springs in series
  const double tc = std::numbers::pi * std::sqrt(ms / k), v1 = 2 * m2 * v / (m1 + m2), f_exact = v * std::sqrt(ms * k);
  long in_contact = 0;
  double fmax = 0;
  for (long s = 0; s < 10'000'000; ++s) {
    sim.step();
    const bool on = !ww.contacts.fn.empty() && ww.contacts.fn[0] > 0;
    if (on) ++in_contact, fmax = std::max(fmax, ww.contacts.fn[0]);
    if (!on && in_contact > 0) break;
  }
  // The struck ball's speed after: the momentum the contact passed on (e = 1 for equal balls).
  const double e_tc = std::abs(in_contact * ww.dt / tc - 1), e_v = std::abs(-ww.particles.v[0][2] / v1 - 1),
               e_f = std::abs(fmax / f_exact - 1);
  std::fprintf(csv, "%s,%g,%ld,%.4g,%.4g,%.4g\n", c.name, c.setting, in_contact, e_tc, e_v, e_f);
  if (json)
    std::printf("{\"case\":\"impact %s\",\"value\":%g,\"steps_in_contact\":%ld,\"contact_time_err\":%.3g,"
                "\"struck_speed_err\":%.3g,\"peak_force_err\":%.3g}\n", c.name, c.setting, in_contact, e_tc, e_v, e_f);
  else
    std::printf("impact %-13s %-5g %5ld steps in contact  contact time err %.2e  struck ball speed err %.2e  "
                "peak force err %.2e\n", c.name, c.setting, in_contact, e_tc, e_v, e_f);
}

void impacts(const std::string& out_dir, bool json) {
  std::FILE* csv = std::fopen((out_dir + "/impact.csv").c_str(), "w");
  std::fprintf(csv, "case,value,steps_in_contact,contact_time_err,struck_speed_err,peak_force_err\n");
  for (double safety : {0.05, 0.1, 0.2, 0.4, 0.8, 1.0}) impact({"safety", safety, 1.0, false, false, safety}, csv, json);
  // A fragment of R/3 (1/27 of the mass) appears after the start and hits a resting grain: with
  // mass scaling it is given the grain's inertia, so the closed form for the true masses is missed.
  for (bool ms : {false, true}) impact({"mass_scaling", ms ? 1.0 : 0.0, 1.0 / 3, true, ms, 0.8}, csv, json);
  std::fclose(csv);
}

std::string now_and_load() {
  char when[64];
  const std::time_t t = std::time(nullptr);
  std::strftime(when, sizeof when, "%Y-%m-%d %H:%M UTC", std::gmtime(&t));
  std::ifstream in("/proc/loadavg");
  std::string l1, l5, l15;
  in >> l1 >> l5 >> l15;
  return std::string(when) + ", load average " + l1 + " " + l5 + " " + l15;
}

// One parameter swept around the base Setting; the first value is the reference (the finest,
// the slowest platen, the paper's damping, mass scaling off, the default skin: the skin changes
// no force, only when lists are rebuilt). short_run: to --short-strain.
struct Sweep {
  const char* name;
  std::vector<double> values;
  void (*set)(Setting&, double);
  bool short_run = false;
};

const std::vector<Sweep>& sweeps() {
  static const std::vector<Sweep> all = {
      {"safety", {0.2, 0.4, 0.8, 1.0}, [](Setting& s, double v) { s.safety = v; }},
      {"mass_scaling", {0, 1}, [](Setting& s, double v) { s.mass_scaling = v != 0; }, true},
      {"macro_steps", {10, 50, 200, 1000}, [](Setting& s, double v) { s.macro_every = static_cast<int>(v); }},
      {"skin_r_min", {0.05, 0.02, 0.2, 0.5}, [](Setting& s, double v) { s.skin_frac = v; }},
      {"damping", {0.7, 0.3, 0.5, 0.9}, [](Setting& s, double v) { s.damping = v; }},
      {"platen_m_s", {0.025, 0.05, 0.1, 0.2}, [](Setting& s, double v) { s.platen = v; }},
  };
  return all;
}

}  // namespace

std::vector<std::string> accuracy_sweep_names() {
  std::vector<std::string> n;
  for (const Sweep& s : sweeps()) n.emplace_back(s.name);
  return n;
}

int accuracy(const AccuracyOptions& o) {
  std::filesystem::create_directories(o.out_dir + "/runs");
  std::printf("dem-bench accuracy: %s\n", now_and_load().c_str());
  impacts(o.out_dir, o.json);

  const Sample sample = grow_sample(o.out_dir, o.grains);
  const std::string csv_path = o.out_dir + "/accuracy.csv";
  std::FILE* csv = std::fopen(csv_path.c_str(), "w");
  std::fprintf(csv, "parameter,value,end_strain,strain_reached,status,wall_s,steps,crushes,peak_Pa,peak_err,crush1_strain,crush1_err,"
                    "centre_m,centre_err_D,width_m,width_err_D,front_ratio,front_err,energy_residual\n");
  // The base setting recurs in every sweep: run each distinct setting once.
  std::vector<std::pair<Setting, Result>> done;
  auto result_of = [&](const Setting& s) -> const Result& {
    for (const auto& [k, r] : done)
      if (k == s) return r;
    const std::string log = o.out_dir + "/runs/run" + std::to_string(done.size()) + ".db";
    done.emplace_back(s, run_one(sample, s, log));
    return done.back().second;
  };
  for (const Sweep& sw : sweeps()) {
    if (std::find(o.sweeps.begin(), o.sweeps.end(), sw.name) == o.sweeps.end()) continue;
    Result ref;
    for (std::size_t k = 0; k < sw.values.size(); ++k) {
      Setting s;
      s.end_strain = sw.short_run ? o.short_strain : o.end_strain;
      sw.set(s, sw.values[k]);
      const Result r = result_of(s);
      if (k == 0) ref = r;
      const double D = ref.mean_diameter;
      const double e_peak = rel(r.peak, ref.peak), e_c1 = dif(r.crush1, ref.crush1),
                   e_cen = dif(r.centre, ref.centre) / D, e_w = dif(r.width, ref.width) / D,
                   e_fr = rel(r.front, ref.front);
      std::fprintf(csv, "%s,%g,%g,%.4g,\"%s\",%.4g,%ld,%ld,%.6g,%.4g,%.6g,%.4g,%.5g,%.4g,%.5g,%.4g,%.4g,%.4g,%.4g\n", sw.name,
                   sw.values[k], s.end_strain, r.strain, r.status.c_str(), r.wall, r.steps, r.crushes, r.peak, e_peak,
                   r.crush1, e_c1, r.centre, e_cen, r.width, e_w, r.front, e_fr, r.energy);
      std::fflush(csv);
      if (o.json)
        std::printf("{\"parameter\":\"%s\",\"value\":%g,\"end_strain\":%g,\"strain_reached\":%.4g,\"status\":\"%s\",\"wall_s\":%.4g,"
                    "\"steps\":%ld,\"crushes\":%ld,\"peak_Pa\":%.6g,\"peak_err\":%.3g,\"crush1_strain\":%.6g,"
                    "\"crush1_err\":%.3g,\"centre_err_D\":%.3g,\"width_err_D\":%.3g,\"front_ratio\":%.4g,"
                    "\"front_err\":%.3g,\"energy_residual\":%.3g}\n",
                    sw.name, sw.values[k], s.end_strain, r.strain, r.status.c_str(), r.wall, r.steps, r.crushes, r.peak,
                    e_peak, r.crush1, e_c1, e_cen, e_w, r.front, e_fr, r.energy);
      else
        std::printf("%-12s %-6g to %-5g (reached %.4f) %-9s %7.1f s %8ld steps %5ld crushes  peak %.4g MPa (err %.2e)  crush1 %.4f "
                    "(err %.1e)  centre %.1f mm (err %.2f D)  width %.1f mm (err %.2f D)  front %.3g x platen "
                    "(err %.2e)  energy residual %.2e\n",
                    sw.name, sw.values[k], s.end_strain, r.strain, r.status.c_str(), r.wall, r.steps, r.crushes, r.peak / 1e6,
                    e_peak, r.crush1, e_c1, r.centre * 1e3, e_cen, r.width * 1e3, e_w, r.front, e_fr, r.energy);
      std::fflush(stdout);
    }
  }
  std::fclose(csv);
  std::printf("dem-bench accuracy: done %s\n", now_and_load().c_str());

  // Accuracy against cost: one panel per metric, one line per swept parameter; the reference
  // rows (error 0) fall off the log scale.
  const std::string gp = o.out_dir + "/accuracy.gp";
  std::ofstream g(gp);
  g << "set datafile separator ','\nset terminal pngcairo size 1200,900\nset output '" << o.out_dir
    << "/accuracy.png'\nset logscale xy\nset xlabel 'wall time [s]'\nset key bottom right font ',8'\n"
    << "set multiplot layout 2,2 title 'dem-bench accuracy: " << o.grains
    << "-grain bonded sandstone, fragments; error against the reference of each sweep'\n"
    << "params = 'safety mass_scaling macro_steps skin_r_min damping platen_m_s'\n";
  const std::pair<int, const char*> panels[] = {{10, "peak stress, relative"},
                                                {12, "first-crush strain, absolute"},
                                                {16, "band width, mean diameters"},
                                                {18, "front speed / platen, relative"}};
  for (const auto& [col, label] : panels)
    g << "set ylabel '" << label << "'\nplot for [p in params] '" << csv_path << "' using (stringcolumn(1) eq p && $"
      << col << " > 0 ? $6 : 1/0):" << col << " with linespoints title p noenhanced\n";
  g << "unset multiplot\n";
  g.close();
  if (std::system(("gnuplot " + gp + " 2>/dev/null").c_str()) != 0)
    std::fprintf(stderr, "dem-bench: gnuplot failed; the table is in %s\n", csv_path.c_str());
  std::printf("tables %s/impact.csv, %s; plot %s/accuracy.png\n", o.out_dir.c_str(), csv_path.c_str(),
              o.out_dir.c_str());
  return 0;
}

}  // namespace dem::bench
