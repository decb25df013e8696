// dem-bench accuracy (see accuracy.h). Metrics per run, from the solver's own state each step:
//   peak     - the largest top-platen stress [Pa] (sampled at the macro interval)
//   crush1   - the axial strain at the first crush
//   centre   - mean height of the crushes after the peak, as a fraction of the platen height
//   width    - 2 standard deviations of those heights [m]
//   front    - d(mean crush height)/d(strain) over the crushes after the first [m]
//   energy   - |kinetic + strain + friction + damping - boundary| / boundary at the first crush
//              (the bonds' stored energy is not in the budget: compare against the reference)
#include "accuracy.h"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <vector>

#include "bench_scene.h"
#include "core/simulation.h"
#include "measure/measurements.h"
#include "run/runner.h"
#include "walls/walls.h"

namespace dem::bench {

namespace {

struct Setting {
  double safety = 0.8, platen = 0.1, damping = 0.7, skin_frac = 0.05;
  int macro_every = 200;
};

struct Result {
  double wall = 0, peak = 0, crush1 = NAN, centre = NAN, width = NAN, front = NAN, energy = NAN;
  long steps = 0, crushes = 0;
};

Scene small_sandstone(int grains, const Setting& s) {
  Scene sc = paper_compression("", grains);
  sc.seed = 3;
  // Box base scaled with the grain count (the paper: 8943 grains on 60 x 60 mm).
  sc.sample.box_x = sc.sample.box_y = 0.06 * std::cbrt(grains / 8943.0);
  sc.sample.porosity = 0.42;
  sc.timestep.fixed.reset();
  sc.timestep.safety_factor = s.safety;
  sc.loading = LoadingSettings{s.platen, 0.06};
  sc.local_damping = s.damping;
  sc.bonds = paper_bonds();
  sc.bonds->unbonded_end_zone = 3e-3;  // scaled down with the sample (paper: 9 mm of 72 mm)
  sc.crushing = paper_crushing(CrushMode::fragments);
  sc.crushing->no_crush_end_zone = 3e-3;
  sc.skin = s.skin_frac * 1e-3;  // fraction of the smallest initial radius (1 mm)
  return sc;
}

Result run_one(int grains, const Setting& s, double reference_macro_every) {
  PreparedRun run = prepare_run(small_sandstone(grains, s));
  Simulation& sim = *run.sim;
  World& w = sim.world();
  const double end_time = 0.06 * run.box.h0 / s.platen;
  const double area = run.box.lx * run.box.ly;
  Result r;
  struct Crush { double strain, z; };
  std::vector<Crush> crushes;
  double peak_strain = 0;
  const auto t0 = std::chrono::steady_clock::now();
  (void)reference_macro_every;
  while (w.time < end_time) {
    sim.step();
    ++r.steps;
    const double strain = axial_strain(w, run.box);
    for (const events::Event& e : sim.take_events())
      if (e.kind == events::EventKind::crush) {
        if (crushes.empty()) {
          r.crush1 = strain;
          const EnergyBudget b = energy_budget(w);
          r.energy = std::abs(b.balance()) / std::max(b.boundary, 1e-30);
        }
        crushes.push_back({strain, e.z});
      }
    if (w.step % s.macro_every == 0) {
      const double szz = w.wall_force[BoxWalls::top][2] / area;
      if (szz > r.peak) r.peak = szz, peak_strain = strain;
    }
  }
  r.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.crushes = static_cast<long>(crushes.size());
  std::vector<double> z;
  for (const Crush& c : crushes)
    if (c.strain >= peak_strain) z.push_back(c.z);
  if (z.size() >= 2) {
    double m = 0, v = 0;
    for (double q : z) m += q;
    m /= static_cast<double>(z.size());
    for (double q : z) v += (q - m) * (q - m);
    r.centre = m / platen_height(w);
    r.width = 2 * std::sqrt(v / static_cast<double>(z.size() - 1));
  }
  if (crushes.size() >= 3) {  // least-squares slope of crush height against strain
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    const double n = static_cast<double>(crushes.size());
    for (const Crush& c : crushes) sx += c.strain, sy += c.z, sxx += c.strain * c.strain, sxy += c.strain * c.z;
    const double den = n * sxx - sx * sx;
    if (den > 0) r.front = (n * sxy - sx * sy) / den;
  }
  return r;
}

double rel(double a, double ref) { return std::isfinite(a) && std::isfinite(ref) && ref != 0 ? std::abs(a / ref - 1) : NAN; }
double dif(double a, double ref) { return std::isfinite(a) && std::isfinite(ref) ? std::abs(a - ref) : NAN; }

// Two equal balls head-on, undamped (VERIFICATION.md): contact time pi sqrt(m*/k), e = 1.
void impact_sweep(std::FILE* csv, bool json) {
  for (double safety : {0.05, 0.1, 0.2, 0.4, 0.8, 1.0}) {
    const double r0 = 0.01, kb = 1e8, v = 10.0, rho = 2800;
    World w;
    for (int k = 0; k < 2; ++k) {
      ParticleSpec p;
      p.position = Vec3(0, 0, k * (2 * r0 + 1e-4));
      p.velocity = Vec3(0, 0, k ? -v : v);
      p.radius = r0;
      p.density = rho;
      p.kn = p.ks = kb;
      p.friction = 0.5;
      w.particles.add(p);
    }
    SolverSettings ss;
    ss.skin = 2e-4;
    ss.dt_safety = safety;
    Simulation sim(std::move(w), ss);
    sim.initialise();
    World& ww = sim.world();
    const double m = ww.particles.mass[0];
    const double tc = std::numbers::pi * std::sqrt((m / 2) / (kb / 2));
    double t_on = -1, t_off = -1, fmax = 0;
    const auto t0 = std::chrono::steady_clock::now();
    for (int k = 0; k < 10'000'000 && t_off < 0; ++k) {
      const double before = ww.time;
      sim.step();
      const bool on = !ww.contacts.fn.empty() && ww.contacts.fn[0] > 0;
      if (on) fmax = std::max(fmax, ww.contacts.fn[0]);
      if (on && t_on < 0) t_on = before;
      if (!on && t_on >= 0) t_off = before;
    }
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double e = std::abs((ww.particles.v[1][2] - ww.particles.v[0][2]) / (2 * v));
    const double f_exact = 2 * v * std::sqrt((m / 2) * (kb / 2));
    const double e_tc = std::abs((t_off - t_on) / tc - 1), e_e = std::abs(e - 1), e_f = std::abs(fmax / f_exact - 1);
    std::fprintf(csv, "impact,safety,%g,%.4g,%ld,,,,,,,%.4g,%.4g,%.4g\n", safety, wall, static_cast<long>(ww.step), e_tc,
                 e_e, e_f);
    if (json)
      std::printf("{\"case\":\"impact\",\"safety\":%g,\"steps\":%ld,\"contact_time_err\":%.3g,\"restitution_err\":%.3g,"
                  "\"peak_force_err\":%.3g}\n", safety, static_cast<long>(ww.step), e_tc, e_e, e_f);
    else
      std::printf("impact    safety %-5g %8ld steps  contact time err %.2e  restitution err %.2e  peak force err %.2e\n",
                  safety, static_cast<long>(ww.step), e_tc, e_e, e_f);
  }
}

}  // namespace

int accuracy(const std::string& out_dir, int grains, bool json) {
  std::filesystem::create_directories(out_dir);
  const std::string csv_path = out_dir + "/accuracy.csv";
  std::FILE* csv = std::fopen(csv_path.c_str(), "w");
  std::fprintf(csv, "case,parameter,value,wall_s,steps,crushes,peak_err,crush1_err,centre_err,width_err,front_err,"
                    "energy_or_contact_time_err,restitution_err,peak_force_err\n");
  impact_sweep(csv, json);

  struct Sweep {
    const char* name;
    std::vector<double> values;  // the first is the reference (finest)
    void (*set)(Setting&, double);
  };
  const std::vector<Sweep> sweeps = {
      {"safety", {0.2, 0.4, 0.8, 1.0}, [](Setting& s, double v) { s.safety = v; }},
      {"platen_m_s", {0.025, 0.05, 0.1, 0.2}, [](Setting& s, double v) { s.platen = v; }},
      {"damping", {0.7, 0.5, 0.3, 0.9}, [](Setting& s, double v) { s.damping = v; }},  // ref: the paper's
      {"skin_r_min", {0.02, 0.05, 0.2, 0.5}, [](Setting& s, double v) { s.skin_frac = v; }},
      {"macro_steps", {10, 50, 200, 1000}, [](Setting& s, double v) { s.macro_every = static_cast<int>(v); }},
  };
  for (const Sweep& sw : sweeps) {
    Result ref;
    for (std::size_t k = 0; k < sw.values.size(); ++k) {
      Setting s;
      sw.set(s, sw.values[k]);
      const Result r = run_one(grains, s, 0);
      if (k == 0) ref = r;
      const double e_peak = rel(r.peak, ref.peak), e_c1 = dif(r.crush1, ref.crush1), e_cen = dif(r.centre, ref.centre),
                   e_w = rel(r.width, ref.width), e_fr = rel(r.front, ref.front), e_en = r.energy;
      std::fprintf(csv, "sandstone,%s,%g,%.4g,%ld,%ld,%.4g,%.4g,%.4g,%.4g,%.4g,%.4g,,\n", sw.name, sw.values[k], r.wall,
                   r.steps, r.crushes, e_peak, e_c1, e_cen, e_w, e_fr, e_en);
      std::fflush(csv);
      if (json)
        std::printf("{\"case\":\"sandstone\",\"parameter\":\"%s\",\"value\":%g,\"wall_s\":%.4g,\"steps\":%ld,"
                    "\"crushes\":%ld,\"peak_Pa\":%.5g,\"peak_err\":%.3g,\"crush1_strain\":%.5g,\"crush1_err\":%.3g,"
                    "\"centre_err\":%.3g,\"width_err\":%.3g,\"front_err\":%.3g,\"energy_residual\":%.3g}\n",
                    sw.name, sw.values[k], r.wall, r.steps, r.crushes, r.peak, e_peak, r.crush1, e_c1, e_cen, e_w,
                    e_fr, e_en);
      else
        std::printf("sandstone %-11s %-6g %7.1f s %8ld steps %5ld crushes  peak %.4g MPa (err %.2e)  crush1 %.4f "
                    "(err %.1e)  centre err %.2e  width err %.2e  front err %.2e  energy residual %.2e\n",
                    sw.name, sw.values[k], r.wall, r.steps, r.crushes, r.peak / 1e6, e_peak, r.crush1, e_c1, e_cen,
                    e_w, e_fr, e_en);
      std::fflush(stdout);
    }
  }
  std::fclose(csv);
  // Accuracy against cost: peak-stress error against wall time, one line per swept parameter.
  const std::string gp = out_dir + "/accuracy.gp";
  std::ofstream g(gp);
  g << "set datafile separator ','\nset terminal pngcairo size 900,600\nset output '" << out_dir
    << "/accuracy.png'\nset logscale xy\nset xlabel 'wall time [s]'\nset ylabel 'relative error of the peak stress'\n"
    << "set title 'dem-bench accuracy: " << grains << "-grain bonded sandstone with fragments'\nset key outside\n"
    << "plot for [p in 'safety platen_m_s damping skin_r_min macro_steps'] '" << csv_path
    << "' using (stringcolumn(2) eq p && $7 > 0 ? $4 : 1/0):7 with linespoints title p\n";
  g.close();
  if (std::system(("gnuplot " + gp + " 2>/dev/null").c_str()) != 0)
    std::fprintf(stderr, "dem-bench: gnuplot failed; the table is in %s\n", csv_path.c_str());
  std::printf("table %s, plot %s/accuracy.png\n", csv_path.c_str(), out_dir.c_str());
  return 0;
}

}  // namespace dem::bench
