// Several materials ([[materials]] beside [material]): a grain's material from its packing file's
// column, its density, stiffness and friction from the material, and a contact's from the pair
// (the two balls' stiffness in series, the smaller friction). Closed forms: a head-on collision
// of two materials lasts pi sqrt(m_eff / k) with k in series and ends with restitution 1; a
// sliding oblique collision carries mu = the smaller friction of the two at every step.
#include <omp.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>
#include <string>

#include "core/sphere.h"
#include "log_reader.h"
#include "run/runner.h"
#include "sample/packing.h"
#include "scene/scene.h"
#include "scene/scene_overrides.h"
#include "scene_text.h"

using namespace dem;
namespace fs = std::filesystem;

namespace {
const bool kOneThread = (omp_set_num_threads(1), true);

fs::path scratch(const std::string& name) {
  fs::create_directories(DEM_TEST_SCRATCH);
  return fs::path(DEM_TEST_SCRATCH) / name;
}

// Material 0: quartz-like; material 1 ("steel"): denser, softer springs, less friction.
constexpr double kRho0 = 2650, kKn0 = 4e6, kKs0 = 3e6, kMu0 = 0.9;
constexpr double kRho1 = 7800, kKn1 = 1e6, kKs1 = 2e6, kMu1 = 0.3;

// A 10 x 10 mm box without friction on its walls, no damping, no gravity, the grains of
// `packing` (a packing file's text), dt fixed at `dt`.
std::string scene_text(const fs::path& packing, double duration, double dt) {
  std::ostringstream s;
  s.precision(17);
  s << "[sample]\ngenerator = \"file\"\nfile = \"" << packing.string() << "\"\nbox_x_m = 0.01\nbox_y_m = 0.01\n"
    << "[material]\ndensity_kg_m3 = " << kRho0 << "\nkn_N_m = " << kKn0 << "\nks_N_m = " << kKs0
    << "\nfriction = " << kMu0 << "\n"
    << "[[materials]]\nid = 1\nname = \"steel\"\ndensity_kg_m3 = " << kRho1 << "\nkn_N_m = " << kKn1
    << "\nks_N_m = " << kKs1 << "\nfriction = " << kMu1 << "\n"
    << "[walls]\nkn_N_m = 4e6\nks_N_m = 4e6\nfriction = 0\n"
    << "[run]\nduration_s = " << duration << "\n[timestep]\nfixed_s = " << dt << "\n";
  return s.str();
}

void write(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

}  // namespace

TEST_CASE("[[materials]] entries are read by id, and a packing file's last column picks a grain's", "[materials][scene]") {
  const fs::path pk = scratch("two.txt");
  write(pk, "# H0 0.005\n0.003 0.005 0.0025 0.001 0\n0.007 0.005 0.0025 0.0015 1\n0.005 0.002 0.0025 0.001\n");
  const Scene sc = parse_scene(scene_text(pk, 1e-4, 1e-8), "two.toml");
  REQUIRE(sc.materials.size() == 1);
  CHECK(sc.find_material(0) == &sc.material);
  REQUIRE(sc.find_material(1));
  CHECK(sc.find_material(1)->name == "steel");
  CHECK(sc.find_material(1)->kn == kKn1);
  CHECK(sc.find_material(2) == nullptr);
  CHECK(sc.material_ids() == "0, 1");
  CHECK(sc.material_table() ==
        "0: density 2650 kg/m^3, kn 4e+06 N/m, ks 3e+06 N/m, friction 0.9\n"
        "1 (steel): density 7800 kg/m^3, kn 1e+06 N/m, ks 2e+06 N/m, friction 0.3\n");

  const PreparedRun run = prepare_run(sc);
  const Particles& p = run.sim->world().particles;
  REQUIRE(p.size() == 3);
  for (std::size_t q = 0; q < p.size(); ++q) {
    const MaterialSettings& m = *sc.find_material(p.material[q]);
    INFO("grain " << p.id[q] << " of material " << p.material[q]);
    CHECK(p.material[q] == (p.id[q] == 1 ? 1 : 0));  // the row without the column: 0
    CHECK(p.kn[q] == m.kn);
    CHECK(p.ks[q] == m.ks);
    CHECK(p.friction[q] == m.friction);
    CHECK(p.mass[q] == Approx(m.density * sphere_volume(p.radius[q])).epsilon(1e-15));
  }
  // Without [[materials]], the column may only say 0.
  CHECK_THROWS_WITH(read_packing_file(pk.string(), 0.01, 0.01, 2650.0),
                    Catch::Matchers::Contains("two.txt:3: material 1 is not one of the scene's (0;"));
}

TEST_CASE("two balls of two materials collide head-on for pi sqrt(m_eff / k), k their kn in series, with restitution 1",
          "[materials][contact]") {
  // Ball a (material 0) at x = 4 mm moving +x, ball b (material 1) 10 um beyond touching
  // moving -x; no damping: the normal spring alone acts, overlap (v / w) sin(w (t - t0)).
  const double ra = 1e-3, rb = 1.5e-3, va = 0.1, vb = -0.1, gap = 1e-5;
  const double ma = kRho0 * sphere_volume(ra), mb = kRho1 * sphere_volume(rb);
  const double m_eff = ma * mb / (ma + mb), k = kKn0 * kKn1 / (kKn0 + kKn1);  // 8e5 N/m
  const double omega = std::sqrt(k / m_eff), duration = std::numbers::pi / omega;
  const double v_rel = va - vb, t0 = gap / v_rel, dt = duration / 500;
  const fs::path pk = scratch("head-on.txt");
  std::ostringstream rows;
  rows.precision(17);
  rows << "# H0 0.005\n"
       << 0.004 << " 0.005 0.0025 " << ra << ' ' << va << " 0 0 0 0 0 0\n"
       << 0.004 + ra + rb + gap << " 0.005 0.0025 " << rb << ' ' << vb << " 0 0 0 0 0 1\n";
  write(pk, rows.str());
  PreparedRun run = prepare_run(parse_scene(scene_text(pk, t0 + 2 * duration, dt), "head-on.toml"));
  Simulation& sim = *run.sim;
  const World& w = sim.world();
  const Particles& p = w.particles;
  const std::size_t a = p.material[0] == 0 ? 0 : 1, b = 1 - a;
  REQUIRE(p.material[b] == 1);
  REQUIRE(w.dt == dt);
  const double p0 = ma * va + mb * vb;
  int touching_steps = 0;
  double max_overlap = 0;
  while (w.time < t0 + 2 * duration) {
    sim.step();
    INFO("t = " << w.time);
    REQUIRE(ma * p.v[a][0] + mb * p.v[b][0] == Approx(p0).margin(1e-12 * mb * -vb));  // momentum, every step
    const double overlap = ra + rb - (p.x[b] - p.x[a]).norm();
    if (overlap > 0) {
      ++touching_steps;
      REQUIRE(w.contacts.size() == 1);
      REQUIRE(w.contacts.kn[0] == k);  // the two balls' kn in series, not either one
      REQUIRE(w.contacts.mu[0] == kMu1);
      // The closed form, to the integrator's O(dt^2) and the contact's start between two steps.
      REQUIRE(overlap == Approx(v_rel / omega * std::sin(omega * (w.time - t0))).margin(0.01 * v_rel / omega));
    }
    max_overlap = std::max(max_overlap, overlap);
  }
  CHECK(touching_steps * dt == Approx(duration).margin(2 * dt));
  CHECK(max_overlap == Approx(v_rel / omega).epsilon(1e-3));
  // Restitution 1: the closing speed comes back, reversed (and each ball's, elastic 1-D).
  const double after = p.v[a][0] - p.v[b][0];
  CHECK(-after / v_rel == Approx(1.0).epsilon(1e-4));
  CHECK(p.v[a][0] == Approx(((ma - mb) * va + 2 * mb * vb) / (ma + mb)).epsilon(1e-3));
}

TEST_CASE("a contact of two materials slides at the smaller friction of the two, at every step", "[materials][contact]") {
  // An oblique collision fast enough along y to slide throughout: the shear force is
  // mu Fn at every step with mu = min(0.9, 0.3), and the tangential impulse mu times the normal.
  // Whichever ball is of the rougher material.
  for (const bool rough_first : {true, false}) {
    const double r = 1e-3, vn = 0.05, vt = 0.25, gap = 1e-6;
    const double ma = (rough_first ? kRho0 : kRho1) * sphere_volume(r);
    const double mb = (rough_first ? kRho1 : kRho0) * sphere_volume(r);
    const double m_eff = ma * mb / (ma + mb), k = kKn0 * kKn1 / (kKn0 + kKn1);
    const double contact = std::numbers::pi * std::sqrt(m_eff / k), t0 = gap / (2 * vn);
    // b starts ahead along y by what the two cover until mid-contact: the normal is along x then.
    const double dy = 2 * vt * (t0 + contact / 2);
    const fs::path pk = scratch("slide.txt");
    std::ostringstream rows;
    rows.precision(17);
    rows << "# H0 0.005\n"
         << 0.004 << " 0.005 0.0025 " << r << ' ' << vn << ' ' << vt << " 0 0 0 0 " << (rough_first ? 0 : 1) << "\n"
         << 0.004 + 2 * r + gap << ' ' << 0.005 + dy << " 0.0025 " << r << ' ' << -vn << ' ' << -vt << " 0 0 0 0 "
         << (rough_first ? 1 : 0) << "\n";
    write(pk, rows.str());
    PreparedRun run = prepare_run(parse_scene(scene_text(pk, t0 + 2 * contact, contact / 400), "slide.toml"));
    Simulation& sim = *run.sim;
    const World& w = sim.world();
    const Particles& p = w.particles;
    const std::size_t a = p.x[0][0] < p.x[1][0] ? 0 : 1;  // the one at the lower x
    const Vec3 va0 = p.v[a];
    int sliding_steps = 0;
    while (w.time < t0 + 2 * contact) {
      sim.step();
      if (w.contacts.size() == 0 || !(w.contacts.fn[0] > 0)) continue;
      ++sliding_steps;
      INFO("t = " << w.time << ", rough ball first: " << rough_first);
      REQUIRE(w.contacts.mu[0] == kMu1);
      REQUIRE(w.contacts.fs[0].norm() == Approx(kMu1 * w.contacts.fn[0]).epsilon(1e-12));
    }
    CHECK(sliding_steps > 300);
    // Ball a's momentum change: along x the normal impulse, along y mu times it (the normal
    // turns by +-1e-3 rad about x meanwhile).
    const Vec3 dv = p.v[a] - va0;
    CHECK(-dv[1] / -dv[0] == Approx(kMu1).epsilon(0.01));
  }
}

TEST_CASE("a grain's material survives an interrupted run's resume, and fragments take their parent's", "[materials][resume]") {
  // A small crushing run of two materials (the same properties, so that the physics is that of
  // one): interrupted half way, resumed from its checkpoint; the grains' materials at the end
  // are those of the start, each fragment's its parent's.
  const fs::path pk = scratch("crush-two.txt"), db = scratch("crush-two.db");
  Scene grown = parse_scene(dem::test::grown_sample(5, 120, 0.012, 0.40) + "seating_stress_Pa = 1e9\n" +
                                dem::test::kPaperMaterialAndWalls + "[run]\nduration_s = 1e-3\n",
                            "grow.toml");
  Packing packing = grow_packing(grown);
  for (std::size_t q = 0; q < packing.centre.size(); ++q) packing.material.push_back(q % 3 == 0 ? 1 : 0);
  write_packing_file(pk.string(), packing);
  const std::string text = "[sample]\ngenerator = \"file\"\nfile = \"" + pk.string() +
                           "\"\nbox_x_m = 0.012\nbox_y_m = 0.012\n" + dem::test::kPaperMaterialAndWalls +
                           dem::test::kTwinMaterial + dem::test::kFastFragmentsLoading +
                           "[output]\ncheckpoint_every_steps = 200\n";
  const fs::path scene_file = scratch("crush-two.toml");
  write(scene_file, text);
  PreparedRun run = prepare_run(load_scene(scene_file.string()));
  std::map<std::int64_t, int> start;  // id -> material
  for (std::size_t q = 0; q < run.sim->world().particles.size(); ++q)
    start[run.sim->world().particles.id[q]] = run.sim->world().particles.material[q];
  RunOptions opt;
  opt.out = db.string();
  opt.overwrite = true;
  opt.threads = 1;
  std::int64_t end_steps = 0;
  opt.on_step = [&](const Simulation& s) {
    if (s.world().step == 600) std::raise(SIGINT);  // as Ctrl-C: stops with a checkpoint
  };
  REQUIRE(execute_run(run, opt).status == "stopped: interrupted");
  std::map<std::int64_t, int> end;
  RunOptions again;
  again.on_step = [&](const Simulation& s) {
    const Particles& p = s.world().particles;
    end.clear();
    for (std::size_t q = 0; q < p.size(); ++q) end[p.id[q]] = p.material[q];
    end_steps = s.world().step;
  };
  REQUIRE(resume_run(db.string(), again).ok());
  REQUIRE(end_steps > 600);
  // Every grain at the end is one of the start, of its material, or a fragment of its parent's.
  events::LogReader log(db.string());
  std::map<std::int64_t, std::int64_t> parent;
  for (const auto& e : log.events())
    if (e.kind == events::EventKind::fragment_insert) parent[e.particle] = e.other;
  REQUIRE(parent.size() > 0);  // grains crushed, fragments were inserted
  int fragments_of_1 = 0;
  for (const auto& [id, m] : end) {
    std::int64_t origin = id;
    while (parent.count(origin)) origin = parent.at(origin);
    INFO("particle " << id << " from grain " << origin);
    REQUIRE(start.count(origin));
    CHECK(m == start.at(origin));
    fragments_of_1 += origin != id && m == 1;
  }
  CHECK(fragments_of_1 > 0);
  // The log keeps the material table and the start's grains of material 1.
  CHECK(log.run_value(events::run_key::materials).value_or("") ==
        "0: density 2650 kg/m^3, kn 4e+06 N/m, ks 4e+06 N/m, friction 0.5\n"
        "1 (twin): density 2650 kg/m^3, kn 4e+06 N/m, ks 4e+06 N/m, friction 0.5\n");
  const std::map<std::int64_t, std::int64_t> logged = log.particle_materials();
  std::size_t of_1 = 0;
  for (const auto& [id, m] : start) {
    of_1 += m == 1;
    CHECK((logged.count(id) ? logged.at(id) : 0) == m);
  }
  CHECK(logged.size() == of_1);
  CHECK(of_1 == 40);
}

TEST_CASE("a [[materials]] entry is reached by --set through its id or its name, validated as the file's own key",
          "[materials][scene][set]") {
  const fs::path pk = scratch("set-two.txt");
  write(pk, "# H0 0.005\n0.003 0.005 0.0025 0.001 0\n0.007 0.005 0.0025 0.0015 1\n0.005 0.002 0.0025 0.001 7\n");
  const std::string text = scene_text(pk, 1e-4, 1e-8) +
                           "[[materials]]\nid = 7\ndensity_kg_m3 = 1000\nkn_N_m = 1e6\nks_N_m = 1e6\nfriction = 0.1\n";
  auto with = [&](const std::vector<std::string>& sets) {
    std::vector<SceneOverride> o;
    for (const auto& t : sets) o.push_back(parse_set_option(t, "two.toml"));
    return parse_scene(text, "two.toml", o);
  };
  const Scene sc = with({"materials.1.friction=0.2", "materials.7.kn_N_m=3e6"});
  CHECK(sc.materials.at(1).friction == 0.2);
  CHECK(sc.materials.at(1).kn == kKn1);  // the rest as the file says
  CHECK(sc.materials.at(7).kn == 3e6);
  CHECK(sc.material.friction == kMu0);
  CHECK(with({"materials.steel.density_kg_m3=8000"}).materials.at(1).density == 8000);  // by name
  // The log's resolved scene reads back with the values set, and the grains take them.
  CHECK(parse_scene(sc.text, "two.toml").materials.at(1).friction == 0.2);
  const PreparedRun run = prepare_run(sc);
  const Particles& p = run.sim->world().particles;
  for (std::size_t q = 0; q < p.size(); ++q) {
    INFO("grain " << p.id[q]);
    CHECK(p.friction[q] == (p.id[q] == 1 ? 0.2 : p.id[q] == 2 ? 0.1 : kMu0));
    CHECK(p.kn[q] == (p.id[q] == 1 ? kKn1 : p.id[q] == 2 ? 3e6 : kKn0));
  }

  auto message = [&](const std::vector<std::string>& sets) {
    try {
      with(sets);
    } catch (const SceneError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  // The loader's checks, naming the --set and the entry as a message about the file would.
  CHECK(message({"materials.1.friction=-1"}) ==
        "two.toml --set materials.1.friction=-1: materials[0].friction: must be >= 0, got -1");
  CHECK(message({"materials.7.kn_N_m=soft"}) == "two.toml --set materials.7.kn_N_m=soft: materials[1].kn_N_m: expected a number");
  CHECK(message({"materials.1.fricton=0.2"}) ==
        "two.toml --set materials.1.fricton=0.2: materials[0].fricton: unknown key; did you mean materials[0].friction?");
  // What picks an entry.
  CHECK(message({"materials.3.friction=0.2"}) ==
        "two.toml --set materials.3.friction=0.2: materials.3: no [[materials]] entry has id 3 (the file's: 1 (steel), 7); "
        "an entry is picked by its id or its name, and --set makes none");
  CHECK_THAT(message({"materials.brass.friction=0.2"}), Catch::Matchers::Contains("no [[materials]] entry has the name brass"));
  CHECK(message({"materials.1=0.2"}) ==
        "two.toml --set materials.1=0.2: materials.1 is a whole [[materials]] entry; set one of its keys (e.g. "
        "materials.1.friction=0.3)");
  CHECK(message({"materials.1.id=2"}) ==
        "two.toml --set materials.1.id=2: materials.1.id: an entry's id is what picks it; give the entry its new id in the file");
}

TEST_CASE("[[materials]] fractions give a generated sample's grains their materials, at random, the counts rounded",
          "[materials][sample]") {
  const std::string base = dem::test::grown_sample(3, 200, 0.012, 0.42) + dem::test::kPaperMaterialAndWalls +
                           "[run]\nduration_s = 1e-5\n";
  auto material = [](int id, double kn, const std::string& extra) {
    return "[[materials]]\nid = " + std::to_string(id) + "\ndensity_kg_m3 = 2650\nkn_N_m = " + std::to_string(kn) +
           "\nks_N_m = 4e6\nfriction = 0.5\n" + extra;
  };
  const std::string two = material(1, 2e6, "fraction = 0.25\n") + material(4, 8e6, "fraction = 0.1\n");
  const Scene sc = parse_scene(base + two, "mix.toml");
  const MadeSample made = make_scene_sample(sc);
  const Packing& pk = made.packing;
  REQUIRE(pk.material.size() == 200);
  std::map<int, std::size_t> count;
  double radius_1 = 0, radius_all = 0;
  for (std::size_t q = 0; q < 200; ++q) {
    ++count[pk.material[q]];
    radius_all += pk.radius[q] / 200;
    if (pk.material[q] == 1) radius_1 += pk.radius[q] / 50;
  }
  CHECK(count == std::map<int, std::size_t>{{0, 130}, {1, 50}, {4, 20}});  // 0.25 x 200, 0.1 x 200, the rest
  CHECK(made.materials == "material 0 130 grains, material 1 50 grains, material 4 20 grains");
  CHECK_THAT(made.origin, Catch::Matchers::EndsWith("; [[materials]] fractions: " + made.materials));
  // Chosen whatever their size: the 50 grains' mean radius is the sample's within 3 standard
  // errors of a mean of 50 (radii uniform in 1-2 mm: sd 0.29 mm, so 0.12 mm).
  CHECK(std::abs(radius_1 - radius_all) < 0.12e-3);
  // The geometry is the one-material sample's: the fractions draw from a stream of their own.
  const MadeSample plain = make_scene_sample(parse_scene(base + material(1, 2e6, "") + material(4, 8e6, ""), "mix.toml"));
  CHECK(plain.packing.material.empty());
  CHECK(plain.packing.centre == pk.centre);
  CHECK(plain.packing.radius == pk.radius);
  // The run's grains take their materials' properties.
  const PreparedRun run = prepare_run(sc);
  const Particles& p = run.sim->world().particles;
  std::map<int, std::size_t> in_run;
  for (std::size_t q = 0; q < p.size(); ++q) {
    ++in_run[p.material[q]];
    CHECK(p.kn[q] == (p.material[q] == 1 ? 2e6 : p.material[q] == 4 ? 8e6 : 4e6));
  }
  CHECK(in_run == count);
  // The packing file written for it carries the column, and a scene of file reads it back.
  const fs::path file = scratch("mix.txt");
  write_packing_file(file.string(), pk);
  CHECK(read_packing_file(file.string(), 0.012, 0.012, PackingMaterials{{0, 2650.0}, {1, 2650.0}, {4, 2650.0}}).material ==
        pk.material);
  // --set reaches a fraction.
  std::vector<SceneOverride> half = {parse_set_option("materials.4.fraction=0.5", "mix.toml")};
  const Packing more = make_scene_sample(parse_scene(base + two, "mix.toml", half)).packing;
  CHECK(std::count(more.material.begin(), more.material.end(), 4) == 100);

  auto message = [&](const std::string& text) {
    try {
      parse_scene(text, "mix.toml");
    } catch (const SceneError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  CHECK_THAT(message(base + material(1, 2e6, "fraction = 0.7\n") + material(4, 8e6, "fraction = 0.4\n")),
             Catch::Matchers::Contains("materials[1].fraction: takes the [[materials]] fractions to 1.1, above 1"));
  CHECK_THAT(message(base + material(1, 2e6, "fraction = -0.1\n")), Catch::Matchers::Contains("materials[0].fraction: "));
  const fs::path pkfile = scratch("one-grain.txt");
  write(pkfile, "# H0 0.005\n0.003 0.005 0.0025 0.001\n");
  CHECK_THAT(message("[sample]\ngenerator = \"file\"\nfile = \"" + pkfile.string() + "\"\nbox_x_m = 0.01\nbox_y_m = 0.01\n" +
                     dem::test::kPaperMaterialAndWalls + "[run]\nduration_s = 1e-5\n" + material(1, 2e6, "fraction = 0.5\n")),
             Catch::Matchers::Contains("materials[0].fraction: only for a generated sample (radius_growth, pluviation)"));
}
