// dem-viewer-bench-log OUT.db [GRAINS]: writes a synthetic fragments-mode log of the size the
// viewer must handle (default 58,000 grains on a jittered lattice, 2,485 crushes into 8
// fragments each: 75,395 live particles at the end, 11 snapshots), in seconds and without the
// solver, for measuring the page's load and scrub rate (scripts/viewer-bench). Most crushes lie
// in a band at z = 20 mm, so dem-analyze finds one.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <random>
#include <string>
#include <vector>

#include "log_writer.h"

int main(int argc, char** argv) {
  using namespace dem::events;
  if (argc < 2 || argc > 3) {
    std::cerr << "usage: dem-viewer-bench-log OUT.db [GRAINS]\n";
    return 2;
  }
  const int grains = argc == 3 ? std::stoi(argv[2]) : 58000;
  const double d = 1.5e-3;  // [m] lattice spacing
  const int nx = 40, ny = 40, nz = (grains + nx * ny - 1) / (nx * ny);
  const double box = nx * d, H0 = nz * d, v = 0.1, max_strain = 0.10;
  const int crushes = grains * 3 / 70;
  auto step_of = [](double strain) { return static_cast<std::int64_t>(std::llround(strain * 1e6)); };
  try {
    auto w = LogWriter::create(argv[1], true);
    auto n = [](double x) { char b[32]; std::snprintf(b, sizeof b, "%.17g", x); return std::string(b); };
    w->set_run("H0", n(H0)), w->set_run("box_x", n(box)), w->set_run("box_y", n(box));
    w->set_run("platen_velocity", n(v)), w->set_run("mean_diameter", n(1.3e-3));
    w->set_run("crushing_mode", "fragments"), w->set_run("effects", "crushing,damping,platen");

    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(0, 1);
    struct P { std::int64_t id; double x, y, z, r; ParticleStatus status; bool live; };
    std::vector<P> ps;
    for (int k = 0; k < nz; ++k)
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx && static_cast<int>(ps.size()) < grains; ++i)
          ps.push_back(P{static_cast<std::int64_t>(ps.size()), (i + 0.5 + 0.1 * (u(rng) - 0.5)) * d,
                         (j + 0.5 + 0.1 * (u(rng) - 0.5)) * d, (k + 0.5) * d, (0.40 + 0.08 * u(rng)) * d,
                         ParticleStatus::intact, true});
    const std::size_t originals = ps.size();

    auto snapshot = [&](double strain) {
      std::vector<SnapshotParticle> sp;
      for (const P& p : ps)
        if (p.live) sp.push_back(SnapshotParticle{p.id, p.x, p.y, p.z * (1 - strain), p.r, p.status, 0});
      w->add_snapshot(SnapshotInfo{step_of(strain), strain * H0 / v, strain, H0 * (1 - strain),
                                   static_cast<std::int64_t>(sp.size())}, sp, {}, {});
    };
    for (double s = 0; s <= max_strain + 1e-12; s += 0.0005) {
      MacroRow m;
      m.step = step_of(s), m.time = s * H0 / v, m.strain = s, m.height = H0 * (1 - s);
      m.stress_zz = s < 0.06 ? 3e8 * s : 18e6 - 6e7 * (s - 0.06) + 3e6 * std::sin(400 * s);
      m.stress_zz_bottom = m.stress_zz, m.stress_xx = m.stress_yy = 0.3 * m.stress_zz;
      m.porosity = 0.4 - 0.5 * s;
      w->add_macro(m);
    }
    snapshot(0);
    double next_snapshot = 0.01;
    for (int c = 0; c < crushes; ++c) {
      const double s = 0.03 + (max_strain - 0.03) * (c + 0.5) / crushes;
      while (s > next_snapshot) snapshot(next_snapshot), next_snapshot += 0.01;
      // a live original grain, in the band for 85 % of the crushes
      const bool band = u(rng) < 0.85;
      const double zt = band ? 0.020 + 0.006 * (u(rng) - 0.5) : H0 * u(rng);
      std::size_t k;
      do {
        const int i = static_cast<int>(nx * u(rng)), j = static_cast<int>(ny * u(rng));
        const int kz = std::min(nz - 1, static_cast<int>(zt / d));
        k = static_cast<std::size_t>((kz * ny + j) * nx + i);
      } while (k >= originals || !ps[k].live);
      ps[k].live = false;
      const P parent = ps[k];
      Event e;
      e.step = step_of(s), e.time = s * H0 / v, e.strain = s, e.particle = parent.id;
      e.x = parent.x, e.y = parent.y, e.z = parent.z * (1 - s), e.radius = parent.r, e.value = 4e7;
      e.kind = EventKind::crush, e.mode = "fragments";
      w->add_event(e);
      e.kind = EventKind::particle_remove, e.mode.clear();
      w->add_event(e);
      for (int f = 0; f < 8; ++f) {
        const double h = 0.5 * parent.r;
        P q{static_cast<std::int64_t>(ps.size()), parent.x + (f & 1 ? h : -h), parent.y + (f & 2 ? h : -h),
            parent.z + (f & 4 ? h : -h), h, ParticleStatus::fragment, true};
        ps.push_back(q);
        Event fi = e;
        fi.kind = EventKind::fragment_insert, fi.particle = q.id, fi.other = parent.id;
        fi.x = q.x, fi.y = q.y, fi.z = q.z * (1 - s), fi.radius = q.r;
        w->add_event(fi);
      }
    }
    while (next_snapshot <= max_strain + 1e-9) snapshot(next_snapshot), next_snapshot += 0.01;
    w->set_run("status", "completed");
    w->commit();
    w->finish();
    std::size_t live = 0;
    for (const P& p : ps) live += p.live;
    std::cout << argv[1] << ": " << originals << " grains, " << crushes << " crushes, " << live
              << " live particles at the end\n";
  } catch (const std::exception& e) {
    std::cerr << "dem-viewer-bench-log: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
