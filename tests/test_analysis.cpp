// dem-analyze: the pure computations recover planted features, and the tool run on synthetic
// logs writes non-empty plots and unit-labelled tables, and refuses bad logs writing nothing.
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>

#include "tool_run.h"
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>

#include "analyze.h"
#include "band.h"
#include "elastic.h"
#include "fabric.h"
#include "front.h"
#include "gnuplot.h"
#include "log_reader.h"
#include "stats.h"
#include "stress_drops.h"
#include "synthetic_log.h"

namespace fs = std::filesystem;
using namespace dem::analysis;
using dem::plot::gnuplot_available;


namespace {

fs::path scratch(const std::string& name) {
  fs::path p = fs::path(DEM_TEST_SCRATCH) / name;
  fs::create_directories(p.parent_path());
  fs::remove_all(p);
  for (const char* s : {"-wal", "-shm"}) fs::remove(p.string() + s);
  return p;
}

using Run = dem::test::ToolRun;
Run run_tool(const std::string& args) {
  return dem::test::run_tool(DEM_ANALYZE_EXE, args, scratch("tool-stderr-" + std::to_string(::getpid()) + ".txt"));
}

std::string first_line(const fs::path& p) {
  std::ifstream in(p);
  std::string l;
  std::getline(in, l);
  return l;
}

}  // namespace

TEST_CASE("a least-squares line through exact points has their slope and r2 = 1", "[analysis]") {
  std::vector<double> x{0, 1, 2, 3}, y{1, 3, 5, 7};
  LinearFit f = fit_line(x, y);
  REQUIRE(f.ok);
  CHECK(f.slope == Approx(2));
  CHECK(f.intercept == Approx(1));
  CHECK(f.r2 == Approx(1));
}

TEST_CASE("stress drops: wiggles below the threshold are ignored, a large drop is found", "[analysis]") {
  std::vector<double> s, sig;
  for (int i = 0; i <= 100; ++i) {
    double e = i * 0.001;
    double v = e <= 0.05 ? 1e9 * e : (e <= 0.06 ? 5e7 - 2e9 * (e - 0.05) : 3e7 + 5e8 * (e - 0.06));
    v += (i % 2 ? 1e5 : -1e5);  // +-0.1 MPa noise
    s.push_back(e), sig.push_back(v);
  }
  auto drops = find_drops(s, sig, 1e6);
  REQUIRE(drops.size() == 1);
  CHECK(drops[0].strain_start == Approx(0.05).margin(0.0015));
  CHECK(drops[0].strain_end == Approx(0.06).margin(0.0015));
  CHECK(drops[0].size() == Approx(2e7).margin(5e5));
  std::vector<double> crush{0.049, 0.051, 0.055, 0.0599, 0.07};
  count_crushes(drops, crush);
  CHECK(drops[0].crushes >= 3);
  CHECK(find_peak(s, sig).stress == Approx(5e7).margin(2e5));
  CHECK(largest_drop({}) == 0);
  std::vector<StressDrop> three(3);
  for (std::size_t i = 0; i < 3; ++i) three[i].stress_start = 5e6, three[i].stress_end = (i == 1 ? 1e6 : 4e6);
  CHECK(largest_drop(three) == 2);  // 1-based, like --drop
  // The instability: the first drop at least half the largest (2 MPa here, then 4 MPa).
  three[0].stress_end = 3e6;
  CHECK(instability_drop(three) == 1);
  three[0].stress_end = 4.5e6;  // 0.5 MPa: less than half of 4 MPa
  CHECK(instability_drop(three) == 2);
  CHECK(instability_drop({}) == 0);
}

TEST_CASE("the band of a planted uniform layer is found within one diameter", "[analysis]") {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<CrushPoint> c;
  for (int i = 0; i < 40; ++i) c.push_back(CrushPoint{i, i, 0.01 * u(rng), u(rng) * 0.06, u(rng) * 0.06, 0.072 * u(rng)});
  for (int i = 0; i < 500; ++i)
    c.push_back(CrushPoint{100 + i, 100 + i, 0.05 + 1e-4 * i, 0.03 + 0.001 * u(rng), 0.03, 0.030 + 0.012 * u(rng)});
  BandOptions o;
  o.bin = 0.003;
  o.z_top = 0.072;
  Band b = find_band(c, o);
  REQUIRE(b.found);
  CHECK(b.centre == Approx(0.036).margin(0.0015));
  CHECK(b.width == Approx(0.012).margin(0.003));
  CHECK(b.share > 0.9);
  REQUIRE(b.onset_found);
  CHECK(b.onset_strain == Approx(0.05).margin(0.002));
  CHECK(b.share_after_onset == Approx(1.0));
  CHECK(b.nucleus_x == Approx(0.0305).margin(0.001));
  // The paper's measure from point B (the onset) on: every crush within the 5 D slab around the
  // centre, and 99 % of 500 crushes uniform in a 12 mm layer in a slab no wider than the layer
  // and hardly narrower (dropping the 5 outermost of 500 uniform points: about 0.12 mm).
  CHECK(b.share_after_onset_5d == Approx(1.0));
  CHECK(b.width99_after_onset <= 0.012);
  CHECK(b.width99_after_onset > 0.95 * 0.012);
}

TEST_CASE("the front fit returns the planted dz/dstrain and converts it with Eq. 2", "[analysis]") {
  std::vector<CrushPoint> c;
  for (int i = 0; i < 100; ++i) {
    double s = 0.05 + 0.0005 * i;
    c.push_back(CrushPoint{i, i, s, 0, 0, 0.01 + 0.8 * (s - 0.05)});
  }
  c.push_back(CrushPoint{0, 0, 0.01, 0, 0, 0.07});  // before the fit window: ignored
  Front f = fit_front(c, FrontOptions{0.05}, 0.07, 0.1, {0, 0.2}, {0.45, 0.25});
  REQUIRE(f.ok);
  CHECK(f.dz_dstrain == Approx(0.8));
  CHECK(f.dz_dt == Approx(0.8 * 0.1 / 0.07));
  CHECK(f.ratio_to_platen == Approx(0.8 / 0.07));
  CHECK(olsson_ratio(0.433, 0.408) == Approx(23.68).margin(0.01));  // the paper's Eq. 3: 24
  auto mh = mean_height_per_interval(c, 0.01);
  CHECK(mh.size() == 6);
}

TEST_CASE("K0 is the lateral over axial stress before the first break", "[analysis]") {
  std::vector<double> s, zz, xx, yy;
  for (int i = 0; i <= 50; ++i) {
    double e = 0.001 * i;
    s.push_back(e), zz.push_back(1e8 * e);
    double k = e < 0.03 ? 0.15 : 0.5;  // after the break the ratio changes; it must not count
    xx.push_back(k * 1e8 * e), yy.push_back(k * 1e8 * e);
  }
  K0Result k = k0_elastic(s, zz, xx, yy, 0.03);
  REQUIRE(k.ok);
  CHECK(k.K0 == Approx(0.15));
  CHECK(k.rows > 10);
}

TEST_CASE("contact normals point upwards with phi from vertical and theta from +x", "[analysis]") {
  using dem::events::SnapshotContact;
  using dem::events::SnapshotParticle;
  std::vector<SnapshotParticle> p = {{1, 0, 0, 0, 1e-3}, {2, 0, 0, 1, 1e-3}, {3, 1, 0, 0, 1e-3},
                                     {4, 0, -1, -1, 1e-3}};
  std::vector<SnapshotContact> c = {{1, 2, 1}, {1, 3, 1}, {1, 4, 1}, {1, 99, 1}};
  auto n = contact_normals(p, c);
  REQUIRE(n.size() == 3);  // the contact with an unknown id is skipped
  CHECK(n[0].phi_deg == Approx(0).margin(1e-9));
  CHECK(n[1].phi_deg == Approx(90));
  CHECK(n[1].theta_deg == Approx(0).margin(1e-9));
  CHECK(n[2].phi_deg == Approx(45));   // (0,-1,-1) flipped to (0,1,1)
  CHECK(n[2].theta_deg == Approx(90));
  Fabric f = fabric(n);
  double integral = 0;
  for (double d : f.phi_pdf.counts) integral += d * f.phi_pdf.width;
  CHECK(integral == Approx(1));
}

TEST_CASE("force statistics: pdf integrates to 1, end zones are skipped, linear in radius", "[analysis]") {
  std::vector<dem::events::SnapshotParticle> p;
  for (int i = 0; i < 200; ++i) {
    dem::events::SnapshotParticle q;
    q.id = i;
    q.z = 0.001 + 0.07 * i / 200.0;
    q.radius = 0.001 + 0.00025 * (i % 5);  // one radius per class
    q.fmax = (q.z < 0.009 ? 1e6 : 100.0 * q.radius / 0.001);  // end-zone forces would spoil it
    p.push_back(q);
  }
  ForceStats s = force_stats(p, 0.009, 0.072 - 0.009, 5, 0.1);
  CHECK(s.grains < 200);
  CHECK(s.mean_fmax < 1000);
  double integral = 0;
  for (double d : s.pdf.counts) integral += d * s.pdf.width;
  CHECK(integral == Approx(1));
  REQUIRE(s.by_radius.size() == 5);
  CHECK(s.by_radius.back().mean_fmax_over_mean > s.by_radius.front().mean_fmax_over_mean);
  // linear: the class mean over the class's radius is the same in every class
  for (std::size_t k = 0; k < 5; ++k)
    CHECK(s.by_radius[k].mean_fmax_over_mean / (0.001 + 0.00025 * k) ==
          Approx(s.by_radius[0].mean_fmax_over_mean / 0.001));
}

TEST_CASE("analyze recovers a planted band, drop, first crush and K0 from a log", "[analysis]") {
  dem::testing::PlantedRun p;
  p.seed = GENERATE(5u, 6u, 7u, 8u);
  const fs::path log = scratch("band" + std::to_string(p.seed) + ".db");
  auto crushes = dem::testing::write_planted_log(log.string(), p);
  dem::events::LogReader reader(log.string());
  Report r = analyze(reader, AnalyzeOptions{});
  CHECK(r.warnings.empty());
  REQUIRE(r.first_crush.found);
  CHECK(r.first_crush.strain == Approx(0.03));
  CHECK(r.first_crush.stress == Approx(p.stress(0.03)).epsilon(1e-6));
  REQUIRE(r.peak.ok);
  CHECK(r.peak.stress == Approx(p.modulus * p.peak_strain).epsilon(0.01));
  REQUIRE(r.drops.size() == 1);
  CHECK(r.drops[0].strain_start == Approx(p.peak_strain).margin(0.0006));
  CHECK(r.drops[0].strain_end == Approx(p.drop_end_strain).margin(0.0006));
  std::size_t planted_in_drop = 0;
  for (const auto& e : crushes) planted_in_drop += e.strain >= r.drops[0].strain_start && e.strain <= r.drops[0].strain_end;
  CHECK(r.drops[0].crushes == planted_in_drop);
  CHECK(planted_in_drop > 20);
  REQUIRE(r.k0.ok);
  CHECK(r.k0.K0 == Approx(p.K0).epsilon(1e-9));
  // the band: centre within half a diameter, width within one diameter
  REQUIRE(r.band.found);
  CHECK(r.band.centre == Approx(p.band_centre).margin(0.5 * p.D));
  CHECK(r.band.width == Approx(p.band_width).margin(p.D));
  CHECK(r.band.share > 0.9);
  REQUIRE(r.band.onset_found);
  CHECK(r.band.onset_strain == Approx(p.band_from).margin(0.005));
  CHECK(r.band.share_after_onset > 0.97);
  CHECK(r.band.nucleus_x == Approx(p.nucleus_x).margin(0.003));
  CHECK(r.band.nucleus_y == Approx(p.nucleus_y).margin(0.003));
  // growth order: later band crushes lie further from the nucleus on average
  REQUIRE(r.band.growth.size() > 100);
  double early = 0, late = 0;
  for (std::size_t i = 0; i < 50; ++i) early += r.band.growth[i].r_xy, late += r.band.growth[r.band.growth.size() - 1 - i].r_xy;
  CHECK(late > 2 * early);
  CHECK(r.bond_breaks_before_peak == 0);
  CHECK(r.bond_break_strains.size() == 1);
}

TEST_CASE("analyze --drop 1 restricts the band to the crushes of that drop", "[analysis]") {
  dem::testing::PlantedRun p;
  const fs::path log = scratch("band-drop.db");
  dem::testing::write_planted_log(log.string(), p);
  dem::events::LogReader reader(log.string());
  AnalyzeOptions o;
  o.drop = 1;
  Report r = analyze(reader, o);
  CHECK(r.window_crushes.size() == r.drops[0].crushes);
  o.drop = 2;
  CHECK_THROWS_AS(analyze(reader, o), std::invalid_argument);
}

TEST_CASE("crushed radii: planted crushes land in their set and bin, each pdf integrates to 1", "[analysis]") {
  // Grains before the drop (peak 0.06 -> 0.065), grains and fragments during it, fragments after.
  dem::testing::PlantedRun p;
  p.band = false;
  auto plant = [&](int n, double from, double every, double radius, bool fragment) {
    for (int i = 0; i < n; ++i) p.planted_crushes.push_back({from + every * i, radius, fragment});
  };
  plant(5, 0.030, 0.005, 1.45e-3, false);
  plant(4, 0.061, 0.001, 0.65e-3, true);
  plant(3, 0.0615, 0.001, 1.85e-3, false);
  plant(11, 0.070, 0.004, 0.35e-3, true);
  const bool has_drop = GENERATE(true, false);
  if (!has_drop) p.drop_end_stress = p.modulus * p.peak_strain;  // flat instead of a drop
  const fs::path log = scratch("radii.db");
  dem::testing::write_planted_log(log.string(), p);
  dem::events::LogReader reader(log.string());
  const CrushedRadii c = analyze(reader, AnalyzeOptions{}).crushed_radii;
  for (const RadiusSet* s : {&c.before, &c.during, &c.after}) {
    REQUIRE(s->pdf.counts.size() == 19);  // 0.1 mm bins up to the largest radius, 1.85 mm
    double integral = 0;
    for (double d : s->pdf.counts) integral += d * s->pdf.width;
    if (s->crushes > 0) CHECK(integral == Approx(1).epsilon(0).margin(1e-9));
  }
  if (!has_drop) {
    CHECK(c.drop == 0);
    CHECK(c.before.crushes == 23);  // no drop has come: every crush is before it
    CHECK(c.during.crushes + c.after.crushes == 0);
    CHECK(c.before.fragments == 15);
    return;
  }
  CHECK(c.drop == 1);
  CHECK(c.before.crushes == 5);
  CHECK(c.during.crushes == 7);
  CHECK(c.after.crushes == 11);
  CHECK(c.before.fragments == 0);
  CHECK(c.during.fragments == 4);
  CHECK(c.after.fragments == 11);
  CHECK(c.before.mean_radius == Approx(1.45e-3));
  CHECK(c.during.mean_radius == Approx((4 * 0.65e-3 + 3 * 1.85e-3) / 7));
  CHECK(c.after.mean_radius == Approx(0.35e-3));
  CHECK(c.after.pdf.bin_lo(3) == Approx(0.3e-3));  // 0.35 mm is in bin 3, [0.3, 0.4) mm
  CHECK(c.after.counts.counts[3] == 11);
  CHECK(c.after.pdf.counts[3] == Approx(1 / 1e-4));
  CHECK(c.before.counts.counts[14] == 5);
  CHECK(c.during.counts.counts[6] == 4);
  CHECK(c.during.counts.counts[18] == 3);
  CHECK(c.during.pdf.counts[6] == Approx(4.0 / 7 / 1e-4));
}

TEST_CASE("analyze recovers a planted crushing front and Olsson's prediction", "[analysis]") {
  dem::testing::PlantedRun p;
  p.band = false;
  p.front = true;
  const fs::path log = scratch("front.db");
  dem::testing::write_planted_log(log.string(), p);
  dem::events::LogReader reader(log.string());
  Report r = analyze(reader, AnalyzeOptions{});
  REQUIRE(r.front.ok);
  CHECK(r.front.dz_dstrain == Approx(p.front_slope).epsilon(0.03));
  CHECK(r.front.dz_dt == Approx(p.front_slope * p.v / p.H0).epsilon(0.03));
  CHECK(r.front.ratio_to_platen == Approx(p.front_slope / p.H0).epsilon(0.03));
  const double before = p.porosity(r.front.strain_from), after = p.porosity(r.front.strain_to);
  CHECK(r.front.porosity_before == Approx(before).epsilon(1e-6));
  CHECK(r.front.olsson_ratio == Approx((1 - after) / (before - after)).epsilon(1e-4));
}

TEST_CASE("analyze fits the front rising from the bottom and the one descending from the top apart", "[analysis]") {
  // The upper front ends at 35 mm, between H/2 (32.4 mm at strain 0.1) and H0/2 (36 mm): the
  // split must be at half the current height.
  dem::testing::PlantedRun p;
  p.band = false;
  p.front = true;
  p.front_slope = 0.2;  // 10 -> 20 mm over strain 0.05 .. 0.1
  p.upper_front = true;
  p.upper_front_slope = -0.5;  // 60 -> 35 mm
  const fs::path log = scratch("two-fronts.db");
  dem::testing::write_planted_log(log.string(), p);
  dem::events::LogReader reader(log.string());
  Report r = analyze(reader, AnalyzeOptions{});
  const HalfFront& lower = r.front_lower;
  const HalfFront& upper = r.front_upper;
  REQUIRE(lower.found);
  REQUIRE(upper.found);
  CHECK(lower.front.fit.n == std::size_t(p.front_crushes));  // each planted crush in its own half
  CHECK(upper.front.fit.n == std::size_t(p.front_crushes));
  CHECK(lower.mean_heights.size() == 20);  // strain 0.05 .. 0.1 in intervals of 0.0025
  CHECK(upper.mean_heights.size() == 20);
  // +-2 mm noise on 600 crushes: the slopes' standard error is about 0.003 m
  CHECK(lower.front.dz_dstrain == Approx(p.front_slope).margin(0.01));
  CHECK(upper.front.dz_dstrain == Approx(p.upper_front_slope).margin(0.01));
  CHECK(lower.front.fit.r2 > 0.8);
  CHECK(upper.front.fit.r2 > 0.8);
  // away from its platen: the lower front as it moves, the upper one relative to the top platen
  CHECK(lower.away_dz_dstrain == lower.front.dz_dstrain);
  CHECK(upper.away_dz_dstrain == Approx(-p.H0 - p.upper_front_slope).margin(0.01));
  CHECK(upper.away_ratio_to_platen == Approx(upper.away_dz_dstrain / p.H0));
  CHECK(upper.away_dz_dt == Approx(upper.away_dz_dstrain * p.v / p.H0));
  CHECK(lower.front.ratio_to_platen == Approx(lower.front.dz_dstrain / p.H0));
}

TEST_CASE("a half front needs crushes in two strain intervals", "[analysis]") {
  std::vector<CrushPoint> c;  // the lower half only, within one interval of 0.0025
  for (int i = 0; i < 10; ++i) c.push_back(CrushPoint{i, i, 0.0501 + 0.0002 * i, 0, 0, 0.01 + 0.0001 * i});
  REQUIRE(fit_front(c, FrontOptions{0.05}, 0.07, 0.1, {}, {}).ok);  // a line fits, but over one interval
  const HalfFront lower = fit_half_front(c, Half::lower, FrontOptions{0.05}, 0.0025, 0.07, 0.1, {}, {});
  CHECK_FALSE(lower.found);
  CHECK(lower.mean_heights.size() == 1);
  CHECK_FALSE(fit_half_front(c, Half::upper, FrontOptions{0.05}, 0.0025, 0.07, 0.1, {}, {}).found);
  c.push_back(CrushPoint{10, 10, 0.0526, 0, 0, 0.012});
  CHECK(fit_half_front(c, Half::lower, FrontOptions{0.05}, 0.0025, 0.07, 0.1, {}, {}).found);
}

TEST_CASE("dem-analyze writes non-empty plots and tables whose headers name units", "[analysis][tool]") {
  dem::testing::PlantedRun p;
  const fs::path log = scratch("tool.db");
  dem::testing::write_planted_log(log.string(), p);
  const fs::path out = scratch("tool-out");
  fs::create_directories(out);
  { std::ofstream(out / "notes.txt") << "mine"; }  // someone else's file in the directory
  Run r = run_tool(log.string() + " --out " + out.string() + " -q");
  INFO(r.err);
  REQUIRE(r.status == 0);
  CHECK(fs::exists(out / "notes.txt"));
  for (const char* f : {"summary.json", "summary.txt", "stress_strain.csv", "rates.csv", "drops.csv",
                        "crushes.csv", "crush_mean_height.csv", "crush_mean_height_lower.csv",
                        "crush_mean_height_upper.csv", "band_histogram.csv", "band_growth.csv",
                        "crushed_radius.csv", "fabric_phi_step0.csv", "force_pdf_step0.csv", "force_by_radius_step0.csv"}) {
    INFO(f);
    CHECK(fs::file_size(out / f) > 0);
  }
  CHECK(first_line(out / "stress_strain.csv").find("stress_zz_Pa") != std::string::npos);
  CHECK(first_line(out / "crushes.csv").find("z_m") != std::string::npos);
  CHECK(first_line(out / "drops.csv").find("drop_Pa") != std::string::npos);
  CHECK(first_line(out / "crushed_radius.csv").find("pdf_after_per_m") != std::string::npos);
  CHECK(first_line(out / "fabric_phi_step0.csv").find("phi_mid_deg") != std::string::npos);
  if (!gnuplot_available()) {
    WARN("gnuplot missing: plots not checked");
    return;
  }
  for (const char* f : {"stress_strain", "crush_heights", "band_histogram", "band_growth_xy", "porosity",
                        "k0", "crushed_radius", "fabric", "force_pdf", "force_by_radius"})
    for (const char* ext : {".png", ".svg"}) {
      INFO(std::string(f) + ext);
      REQUIRE(fs::exists(out / (std::string(f) + ext)));
      CHECK(fs::file_size(out / (std::string(f) + ext)) > 1000);
    }
  std::ifstream svg(out / "stress_strain.svg");
  std::string text((std::istreambuf_iterator<char>(svg)), {});
  CHECK(text.find("[MPa]") != std::string::npos);  // the axis states its unit
}

TEST_CASE("dem-analyze rejects bad logs with one message, exit 2, and writes nothing", "[analysis][tool]") {
  dem::test::check_rejects_bad_logs("dem-analyze", run_tool, scratch);
}

TEST_CASE("dem-analyze draws the crushed radii of a run without a stress drop and exits 0", "[analysis][tool]") {
  dem::testing::PlantedRun p;
  p.drop_end_stress = p.modulus * p.peak_strain;  // flat instead of a drop
  const fs::path log = scratch("no-drop.db");
  dem::testing::write_planted_log(log.string(), p);
  const fs::path out = scratch("no-drop-out");
  Run r = run_tool(log.string() + " --out " + out.string() + " -q");
  INFO(r.err);
  CHECK(r.status == 0);
  if (gnuplot_available()) CHECK(fs::file_size(out / "crushed_radius.png") > 1000);
}

TEST_CASE("dem-analyze on a sample at rest (no strain) draws the snapshot figures and exits 0", "[analysis][tool]") {
  // A log like scenes/paper/0-sample-fabric.toml's: macro rows at strain 0 and a snapshot with
  // contacts. The figures against strain would have an empty range: they are not drawn.
  dem::testing::PlantedRun p;
  p.max_strain = 0;
  p.band = false;
  const fs::path log = scratch("at-rest.db");
  dem::testing::write_planted_log(log.string(), p);
  const fs::path out = scratch("at-rest-out");
  Run r = run_tool(log.string() + " --out " + out.string() + " -q");
  INFO(r.err);
  CHECK(r.status == 0);
  CHECK(fs::file_size(out / "fabric.png") > 0);
  CHECK_FALSE(fs::exists(out / "stress_strain.png"));
  CHECK(fs::exists(out / "crushed_radius.csv"));  // no crushes: no bins, and no figure
  CHECK_FALSE(fs::exists(out / "crushed_radius.png"));
}
