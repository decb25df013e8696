// dem-bench: speed and memory figures, printed (never asserted). Compare ratios measured in
// one run: these machines are shared and noisy.
//   dem-bench throughput [--packing start.txt] [--steps S] [--threads 1 2] [--rounds R] [--variant ...]
//                        [--sort on off] [--json]
//   dem-bench scaling [--sizes 10000 100000 1000000] [--steps S] [--threads 1 2] [--json]
//   dem-bench rebuild [--packing start.txt] [--rebuilds N] [--threads 1 2] [--json]
//   dem-bench accuracy [--out DIR] [--grains N] [--end-strain E] [--short-strain E] [--sweep NAME...]
//                      [--threads T] [--json]
#include <omp.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <limits>
#include <string>

#include <unistd.h>

#include <algorithm>
#include <vector>

#include "accuracy.h"
#include "cores.h"
#include "effects/bonds/parallel_bonds.h"
#include "core/effect_settings.h"
#include "cli_checks.h"
#include "program.h"
#include "bench_scene.h"
#include "integrate/time_step.h"
#include "neighbour/verlet_builder.h"
#include "run/runner.h"

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();  // an option with no upper bound

// Bytes the solver's arrays hold (capacity: what is really allocated), counted through the
// lists the checkpoints use (visit_state), so a new array is counted without touching this.
struct ByteCount {
  double bytes = 0;
  template <class T>
  void operator()(const std::vector<T>& v) { bytes += static_cast<double>(v.capacity() * sizeof(T)); }
  template <class T>
  void operator()(const T&) {}  // counters and scalars
};

// Per particle: the world (particles, both contact lists, walls) and the Verlet reference
// positions.
double solver_bytes(const dem::Simulation& sim) {
  ByteCount count;
  visit_state(count, sim.world());
  count(sim.reference_positions());
  return count.bytes / static_cast<double>(sim.world().particles.size());
}

long rss_kib() {
  std::ifstream in("/proc/self/status");
  std::string key;
  while (in >> key) {
    if (key == "VmRSS:") {
      long v;
      in >> v;
      return v;
    }
    std::getline(in, key);
  }
  return -1;
}

struct Figures {
  std::size_t particles = 0;
  double pss = 0, secs = 0, s_per_strain = 0, bytes = 0;
  long rss = 0;
  int rebuilds = 0;
  std::size_t pairs = 0, bonds = 0;
  dem::events::MacroRow macro;
  double dt = 0;
  dem::PhaseTimes phases;  // the timed steps' wall time by stage of the step
};

// Times `steps` steps of a prepared run after 200 warm-up steps.
Figures time_run(dem::PreparedRun& run, long steps) {
  dem::Simulation& sim = *run.sim;
  Figures f;
  f.particles = sim.world().particles.size();
  for (int k = 0; k < 200; ++k) sim.step();  // warm caches and the first rebuilds
  const int builds0 = sim.neighbour_builds();
  const double strain0 = dem::axial_strain(sim.world(), run.box);
  sim.time_phases(&f.phases);
  const auto t0 = std::chrono::steady_clock::now();
  for (long k = 0; k < steps; ++k) sim.step();
  f.secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  sim.time_phases(nullptr);
  const double strain = dem::axial_strain(sim.world(), run.box) - strain0;
  f.pss = static_cast<double>(f.particles) * static_cast<double>(steps) / f.secs;
  f.s_per_strain = f.secs / (strain / 0.001);
  f.bytes = solver_bytes(sim);
  for (const dem::Effect* e : sim.effects())  // the bonds' list and index, when on
    if (const auto* bonds = dynamic_cast<const dem::ParallelBonds*>(e)) {
      f.bonds = bonds->bonds().size();
      f.bytes += bonds->memory_bytes() / static_cast<double>(f.particles);
    }
  f.rss = rss_kib();
  f.rebuilds = sim.neighbour_builds() - builds0;
  f.pairs = sim.world().contacts.size();
  f.macro = dem::measure_macro(sim.world(), run.box, sim.effects());
  f.dt = sim.world().dt;
  return f;
}

// The stages' shares of the timed steps, e.g. "contacts 61 %, forces 0 %, ...", or as JSON.
std::string phase_text(const dem::PhaseTimes& t, bool json) {
  std::string out;
  char buf[64];
  for (int k = 0; k < static_cast<int>(dem::StepPhase::count); ++k) {
    if (json)
      std::snprintf(buf, sizeof buf, "%s\"%s\":%.4g", k ? "," : "", dem::kStepPhaseNames[k], t.seconds[k]);
    else
      std::snprintf(buf, sizeof buf, "%s%s %.0f %%", k ? ", " : "", dem::kStepPhaseNames[k],
                    100 * t.seconds[k] / t.total());
    out += buf;
  }
  return json ? "{" + out + "}" : out;
}

void print(const char* bench, const std::string& variant, int threads, long steps, const Figures& f, bool json) {
  if (json) {
    std::printf("{\"bench\":\"%s\",\"variant\":\"%s\",\"particles\":%zu,\"steps\":%ld,\"threads\":%d,"
                "\"particle_steps_per_s\":%.4g,\"wall_s\":%.4g,\"wall_s_per_0.001_strain\":%.4g,"
                "\"bytes_per_particle\":%.0f,\"rss_kib\":%ld,\"rebuilds\":%d,\"pairs\":%zu,\"bonds\":%zu,"
                "\"dt\":%.4g,\"stress_zz_Pa\":%.6g,\"strain\":%.6g,\"phase_s\":%s}\n",
                bench, variant.c_str(), f.particles, steps, threads, f.pss, f.secs, f.s_per_strain, f.bytes,
                f.rss, f.rebuilds, f.pairs, f.bonds, f.dt, f.macro.stress_zz, f.macro.strain,
                phase_text(f.phases, true).c_str());
  } else {
    std::printf("%s %-9s %8zu grains %2d thread(s) %6ld steps: %.4g particle-steps/s, %.4g ns/particle-step, "
                "%.3g s per 0.001 strain, %.0f B/grain, RSS %ld KiB, %d rebuilds, %.2f pairs/grain, "
                "%.2f bonds/grain, stress_zz %.4g Pa; step time: %s\n",
                bench, variant.c_str(), f.particles, threads, steps, f.pss, 1e9 / f.pss, f.s_per_strain, f.bytes,
                f.rss, f.rebuilds, double(f.pairs) / double(f.particles), double(f.bonds) / double(f.particles),
                f.macro.stress_zz, phase_text(f.phases, false).c_str());
  }
  std::fflush(stdout);
}

double median(std::vector<double> x) {
  std::sort(x.begin(), x.end());
  const std::size_t n = x.size();
  return n % 2 ? x[n / 2] : 0.5 * (x[n / 2 - 1] + x[n / 2]);
}

// After several rounds: the median rate of each thread count, and the median over rounds of each
// count's rate over the first count's in the same round (the two ran back to back).
void print_rounds(const std::string& variant, const std::vector<int>& threads,
                  const std::vector<std::vector<double>>& pss, bool json) {
  for (std::size_t t = 0; t < threads.size(); ++t) {
    std::vector<double> ratio;
    for (std::size_t r = 0; r < pss[t].size(); ++r) ratio.push_back(pss[t][r] / pss[0][r]);
    const auto [lo, hi] = std::minmax_element(ratio.begin(), ratio.end());
    if (json)
      std::printf("{\"bench\":\"throughput-rounds\",\"variant\":\"%s\",\"threads\":%d,\"rounds\":%zu,"
                  "\"median_particle_steps_per_s\":%.4g,\"median_ratio_to_%d_threads\":%.4g,"
                  "\"min_ratio\":%.4g,\"max_ratio\":%.4g}\n",
                  variant.c_str(), threads[t], ratio.size(), median(pss[t]), threads[0], median(ratio), *lo, *hi);
    else
      std::printf("throughput %-9s %2d thread(s) over %zu rounds: median %.4g particle-steps/s; "
                  "over %d thread(s) in the same round: median %.3f (min %.3f, max %.3f)\n",
                  variant.c_str(), threads[t], ratio.size(), median(pss[t]), threads[0], median(ratio), *lo, *hi);
  }
  std::fflush(stdout);
}

// One variant, every thread count `rounds` times in turn; then, with rounds > 1, the medians
// (ratios from runs back to back). `sort` "off" keeps the packing file's order ([neighbour]
// spatial_sort; the variant's name gets "-unsorted").
void throughput_variant(const std::string& packing, int grains, long steps, const std::vector<int>& threads,
                        const std::string& variant, const std::string& sort, int rounds, bool json) {
  const std::string name = sort == "on" ? variant : variant + "-unsorted";
  std::vector<std::vector<double>> pss(threads.size());
  for (int round = 0; round < rounds; ++round)
    for (std::size_t t = 0; t < threads.size(); ++t) {
      omp_set_num_threads(threads[t]);
      dem::Scene scene = dem::bench::paper_variant(variant, packing, grains);
      scene.spatial_sort = sort == "on";
      dem::PreparedRun run;
      try {
        run = dem::prepare_run(scene);
      } catch (const dem::EffectNotBuilt& e) {  // only an effect compiled out skips a variant
        std::printf("throughput %-9s skipped: %s\n", variant.c_str(), e.what());
        return;
      } catch (const dem::SceneError& e) {  // the bench's own scene refused: say with which options
        throw std::runtime_error("throughput --variant " + variant + " with " +
                                 (packing.empty() ? "--grains " + std::to_string(grains) + " grown in the paper's 60 x 60 mm base"
                                                  : "--packing " + packing) +
                                 ": " + e.what());
      }
      const Figures f = time_run(run, steps);
      pss[t].push_back(f.pss);
      print("throughput", name, threads[t], steps, f, json);
    }
  if (rounds > 1) print_rounds(name, threads, pss, json);
}

int throughput(const std::string& packing, int grains, long steps, const std::vector<int>& threads,
               const std::vector<std::string>& variants, const std::vector<std::string>& sorts, int rounds,
               bool json) {
  for (const std::string& v : variants)
    for (const std::string& sort : sorts) throughput_variant(packing, grains, steps, threads, v, sort, rounds, json);
  return 0;
}

// O(N): the unbonded (and bonded) compression on jittered lattices of growing size.
int scaling(const std::vector<long>& sizes, long steps, const std::vector<int>& threads,
            const std::vector<std::string>& variants, bool json) {
  for (long n : sizes) {
    const std::string path = "/tmp/dem-bench-lattice-" + std::to_string(n) + "-" + std::to_string(getpid()) + ".txt";
    const double side = dem::bench::write_lattice_packing(path, n);
    for (const std::string& v : variants)
      for (int t : threads) {
        omp_set_num_threads(t);
        dem::BondSettings lattice_bonds = dem::bench::paper_bonds();
        lattice_bonds.install_gap = 0.1e-3;  // bond lattice neighbours: about 3 bonds per grain
        lattice_bonds.unbonded_end_zone = 0;
        dem::Scene scene = dem::bench::paper_variant(v, path, 0, lattice_bonds);
        scene.sample.box_x = scene.sample.box_y = side;
        dem::PreparedRun run;
        try {
          run = dem::prepare_run(scene);
        } catch (const dem::EffectNotBuilt& e) {
          std::printf("scaling %-9s skipped: %s\n", v.c_str(), e.what());
          continue;
        }
        // Fewer steps for bigger samples: about 2e8 particle-steps at most.
        const long s = std::max(20L, std::min(steps, 200'000'000L / n));
        print("scaling", v, t, s, time_run(run, s), json);
      }
    std::remove(path.c_str());
  }
  return 0;
}

// The neighbour rebuild alone, as a step pays it: the Verlet lists (pair search, histories
// carried, per-particle index, wall pairs, springs) and the time-step estimate that follows,
// timed `rebuilds` times on a copy of the bonded compression's world after 200 steps. A crush or
// a fast grain makes a run rebuild often (scene 1 at the default skin: every 12 steps), so this is
// a cost per step.
int rebuild_bench(const std::string& packing, int grains, int rebuilds, const std::vector<int>& threads, bool json) {
  for (int t : threads) {
    omp_set_num_threads(t);
    dem::PreparedRun run = dem::prepare_run(dem::bench::paper_variant("bonded", packing, grains));
    dem::Simulation& sim = *run.sim;
    for (int k = 0; k < 200; ++k) sim.step();  // touching pairs with a history to carry
    dem::World w = sim.world();
    dem::VerletBuilder builder(sim.settings().skin);
    builder.rebuild(w.particles, w.walls, w.contacts, w.wall_contacts);  // warm
    using clock = std::chrono::steady_clock;
    const auto t0 = clock::now();
    for (int k = 0; k < rebuilds; ++k) builder.rebuild(w.particles, w.walls, w.contacts, w.wall_contacts);
    const auto t1 = clock::now();
    double critical = 0;
    for (int k = 0; k < rebuilds; ++k) critical = dem::estimate_time_step(w, sim.effects()).critical;
    const auto t2 = clock::now();
    const double lists_ms = 1e3 * std::chrono::duration<double>(t1 - t0).count() / rebuilds;
    const double step_ms = 1e3 * std::chrono::duration<double>(t2 - t1).count() / rebuilds;
    const std::size_t np = w.particles.size(), pairs = w.contacts.size();
    if (json)
      std::printf("{\"bench\":\"rebuild\",\"particles\":%zu,\"threads\":%d,\"rebuilds\":%d,\"lists_ms\":%.4g,"
                  "\"time_step_ms\":%.4g,\"pairs\":%zu,\"wall_pairs\":%zu,\"critical_dt\":%.6g}\n",
                  np, t, rebuilds, lists_ms, step_ms, pairs, w.wall_contacts.size(), critical);
    else
      std::printf("rebuild %8zu grains %2d thread(s) %5d rebuilds: %.3f ms a rebuild (lists %.3f, time step %.3f), "
                  "%.1f ns a grain; %.2f pairs/grain, %zu wall pairs, critical dt %.4g s\n",
                  np, t, rebuilds, lists_ms + step_ms, lists_ms, step_ms, 1e6 * (lists_ms + step_ms) / double(np),
                  double(pairs) / double(np), w.wall_contacts.size(), critical);
    std::fflush(stdout);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"dem-bench: speed, memory and accuracy figures of the solver", "dem-bench"};
  app.require_subcommand(1);
  std::string packing;
  int grains = 8943;
  std::vector<int> threads{1, 2};
  std::vector<std::string> variants{"unbonded", "bonded", "fragments"};
  std::vector<std::string> sorts{"on"};
  std::vector<long> sizes{10'000, 100'000, 1'000'000};
  long steps = 5000;
  int rounds = 1;
  bool json = false;
  // The sample of throughput and rebuild: a packing file, or grains grown in the paper's box.
  const auto sample_options = [&](CLI::App* sub, const std::string& example) {
    sub->add_option("--packing", packing, "start packing, text 'x y z r' with '# H0' (e.g. " + example + ")");
    sub->add_option("--grains", grains, "grains to grow when no packing is given")->check(dem::events::within(1, kInf));
  };
  CLI::App* tp = app.add_subcommand("throughput", "particle-steps per second on the paper's compression");
  sample_options(tp, "samples/peers-start.txt");
  tp->add_option("--steps", steps, "timed steps")->check(dem::events::within(1, kInf));
  tp->add_option("--threads", threads, "OpenMP thread counts, e.g. --threads 1 2");
  tp->add_option("--variant", variants, "unbonded, bonded, fragments (bonded + crushing into fragments)");
  tp->add_option("--rounds", rounds, "run every thread count this many times, in turn, and print medians")
      ->check(dem::events::within(1, kInf));
  tp->add_option("--sort", sorts, "spatial sort of the particles: on, off, or both (on off)")
      ->check(CLI::IsMember({"on", "off"}));
  tp->add_flag("--json", json, "one JSON object per run");
  CLI::App* sc = app.add_subcommand("scaling", "time per particle-step and memory per grain against N");
  sc->add_option("--sizes", sizes, "grain counts (jittered lattices)");
  sc->add_option("--steps", steps, "timed steps (fewer for large N: at most 2e8 particle-steps)")
      ->check(dem::events::within(1, kInf));
  sc->add_option("--threads", threads, "OpenMP thread counts");
  sc->add_option("--variant", variants, "unbonded, bonded");
  sc->add_flag("--json", json, "one JSON object per run");
  int rebuilds = 200;
  CLI::App* rb = app.add_subcommand("rebuild", "time of one neighbour rebuild and its time-step estimate");
  sample_options(rb, "samples/paper/pluviated-s1.txt");
  rb->add_option("--rebuilds", rebuilds, "rebuilds timed")->check(dem::events::within(1, kInf));
  rb->add_option("--threads", threads, "OpenMP thread counts");
  rb->add_flag("--json", json, "one JSON object per thread count");
  CLI::App* co = app.add_subcommand("cores", "what a second thread adds here: SIMD arithmetic, dependent loads, memory");
  co->add_flag("--json", json, "one JSON object per loop");
  CLI::App* ac = app.add_subcommand("accuracy", "error against the finest setting versus wall time");
  dem::bench::AccuracyOptions acc;
  acc.sweeps = dem::bench::accuracy_sweep_names();
  ac->add_option("--out", acc.out_dir, "folder for the tables (CSV), the plot and the runs' logs");
  ac->add_option("--grains", acc.grains, "grains of the scaled-down bonded sandstone");
  ac->add_option("--end-strain", acc.end_strain, "axial strain each run ends at");
  ac->add_option("--short-strain", acc.short_strain, "end strain of the mass scaling off/on pair");
  ac->add_option("--sweep", acc.sweeps, "parameters to sweep (default all)")
      ->check(CLI::IsMember(dem::bench::accuracy_sweep_names()));
  ac->add_option("--threads", threads, "OpenMP threads (first value)");
  ac->add_flag("--json", json, "one JSON object per setting");
  if (const int status = dem::cli::parse(app, argc, argv); status >= 0) return status;
  try {
    if (tp->parsed()) return throughput(packing, grains, steps, threads, variants, sorts, rounds, json);
    if (sc->parsed()) {
      if (sc->count("--variant") == 0) variants = {"unbonded", "bonded"};
      return scaling(sizes, steps, threads, variants, json);
    }
    if (rb->parsed()) return rebuild_bench(packing, grains, rebuilds, threads, json);
    if (co->parsed()) return dem::bench::cores(json);
    if (ac->parsed()) {
      omp_set_num_threads(threads.front());
      acc.json = json;
      return dem::bench::accuracy(acc);
    }
  } catch (const std::exception& e) {
    std::cerr << "dem-bench: " << e.what() << "\n";
    return 2;
  }
  return 0;
}
