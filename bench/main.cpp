// dem-bench: speed and memory figures, printed (never asserted). Compare ratios measured in
// one run: these machines are shared and noisy.
//   dem-bench throughput [--packing start.txt] [--grains N] [--steps S] [--threads T] [--json]
#include <omp.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>

#include "bench_scene.h"
#include "run/runner.h"

namespace {

// Bytes held by the solver's arrays per particle (capacity, so what is really allocated).
template <class T>
std::size_t bytes(const std::vector<T>& v) { return v.capacity() * sizeof(T); }

double solver_bytes(const dem::World& w) {
  const dem::Particles& p = w.particles;
  std::size_t b = bytes(p.x) + bytes(p.v) + bytes(p.w) + bytes(p.f) + bytes(p.torque) + bytes(p.radius) +
                  bytes(p.mass) + bytes(p.inv_mass) + bytes(p.inv_inertia) + bytes(p.kn) + bytes(p.ks) +
                  bytes(p.friction) + bytes(p.id) + bytes(p.material) + bytes(p.status);
  const dem::ContactList& c = w.contacts;
  b += bytes(c.i) + bytes(c.j) + bytes(c.kn) + bytes(c.ks) + bytes(c.mu) + bytes(c.fs) + bytes(c.slip_work) +
       bytes(c.fn) + bytes(c.f) + bytes(c.nxfs) + bytes(c.half_overlap) + bytes(c.first) + bytes(c.entry);
  const dem::WallContactList& wc = w.wall_contacts;
  b += bytes(wc.particle) + bytes(wc.wall) + bytes(wc.kn) + bytes(wc.ks) + bytes(wc.mu) + bytes(wc.fs) +
       bytes(wc.slip_work) + bytes(wc.fn) + bytes(wc.f) + bytes(wc.t);
  return static_cast<double>(b) / static_cast<double>(p.size());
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

int throughput(const std::string& packing, int grains, long steps, int threads, bool json) {
  omp_set_num_threads(threads);
  dem::Scene scene = dem::bench::paper_compression(packing, grains);
  dem::PreparedRun run = dem::prepare_run(scene);
  dem::Simulation& sim = *run.sim;
  const std::size_t n = sim.world().particles.size();
  for (int k = 0; k < 200; ++k) sim.step();  // warm caches and the first rebuilds
  const int builds0 = sim.neighbour_builds();
  const double strain0 = dem::axial_strain(sim.world(), run.box);
  const auto t0 = std::chrono::steady_clock::now();
  for (long k = 0; k < steps; ++k) sim.step();
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double strain = dem::axial_strain(sim.world(), run.box) - strain0;
  const double pss = static_cast<double>(n) * static_cast<double>(steps) / secs;
  const dem::events::MacroRow m = dem::measure_macro(sim.world(), run.box, sim.effects());
  if (json) {
    std::printf("{\"bench\":\"throughput\",\"particles\":%zu,\"steps\":%ld,\"threads\":%d,"
                "\"particle_steps_per_s\":%.4g,\"wall_s\":%.4g,\"wall_s_per_0.001_strain\":%.4g,"
                "\"bytes_per_particle\":%.0f,\"rss_kib\":%ld,\"rebuilds\":%d,\"dt\":%.4g,"
                "\"stress_zz_Pa\":%.6g,\"strain\":%.6g}\n",
                n, steps, threads, pss, secs, secs / (strain / 0.001), solver_bytes(sim.world()), rss_kib(),
                sim.neighbour_builds() - builds0, sim.world().dt, m.stress_zz, m.strain);
  } else {
    std::printf("throughput: %zu particles, %ld steps, %d thread(s), dt %.3g s\n", n, steps, threads, sim.world().dt);
    std::printf("  particle-steps/s        %.4g\n", pss);
    std::printf("  wall s per 0.001 strain %.4g\n", secs / (strain / 0.001));
    std::printf("  bytes per particle      %.0f (solver arrays), RSS %ld KiB\n", solver_bytes(sim.world()), rss_kib());
    std::printf("  neighbour rebuilds      %d, Verlet pairs %zu, wall pairs %zu\n", sim.neighbour_builds() - builds0,
                sim.world().contacts.size(), sim.world().wall_contacts.size());
    std::printf("  at strain %.5f: stress_zz %.4g Pa, stress_xx %.4g Pa, contacts %lld\n", m.strain, m.stress_zz,
                m.stress_xx, static_cast<long long>(m.contacts));
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"dem-bench: speed, memory and accuracy figures of the solver"};
  app.require_subcommand(1);
  std::string packing;
  int grains = 8943, threads = omp_get_num_procs();
  long steps = 5000;
  bool json = false;
  CLI::App* tp = app.add_subcommand("throughput", "particle-steps per second on the paper's compression");
  tp->add_option("--packing", packing, "start packing, text 'x y z r' with '# H0' (e.g. shared/bench/peers/start.txt)");
  tp->add_option("--grains", grains, "grains to grow when no packing is given");
  tp->add_option("--steps", steps, "timed steps");
  tp->add_option("--threads", threads, "OpenMP threads");
  tp->add_flag("--json", json, "one JSON object per run");
  CLI11_PARSE(app, argc, argv);
  try {
    if (tp->parsed()) return throughput(packing, grains, steps, threads, json);
  } catch (const std::exception& e) {
    std::cerr << "dem-bench: " << e.what() << "\n";
    return 2;
  }
  return 0;
}
