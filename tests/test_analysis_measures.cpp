// The analysis' pure computations recover planted features: a line fit, stress drops, the band
// of a planted layer, the front fit and Eq. 2, K0, contact-normal angles, force statistics, and
// the half fronts' need of two strain intervals.
#include <catch2/catch.hpp>
#include <numbers>

#include "analyze.h"
#include "band.h"
#include "elastic.h"
#include "fabric.h"
#include "front.h"
#include "stats.h"
#include "stress_drops.h"

using namespace dem::analysis;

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
