// dem-analyze --sweep's headline figures (analysis/sweep_headlines.h) on a planted study: 2 crush
// modes x 2 zipped bond-strength pairs x 3 seeds. The strength pair is the x axis (the shear
// strength drawn, the tensile one tied to it), the mode splits the curves, the seeds are
// grouped; each group's min, median and max are its completed points' own values.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "analysis_scratch.h"
#include "sweep_headlines.h"
#include "text_formats.h"

using namespace dem::analysis;

namespace {

const std::vector<std::string> kKeys = {"bonds.shear_strength_Pa", "bonds.tensile_strength_Pa", "crushing.mode", "seed"};

// Point i of the product (the last key fastest), its peak stress planted: 1e6 * (10 * strength
// pair + 100 * mode + seed), i.e. each value tells where it came from.
std::vector<SweepPointSummary> planted() {
  std::vector<SweepPointSummary> p;
  const char* shear[] = {"2e8", "1e8"};  // not in ascending order: the groups still are
  const char* tensile[] = {"1e8", "5e7"};
  const char* mode[] = {"remove", "soften"};
  int i = 0;
  for (int s = 0; s < 2; ++s)
    for (int m = 0; m < 2; ++m)
      for (int seed = 1; seed <= 3; ++seed, ++i) {
        SweepPointSummary x;
        x.id = std::to_string(1000 + i);  // p000 ...
        x.id[0] = 'p';
        x.values = {shear[s], tensile[s], mode[m], std::to_string(seed)};
        x.scalars["run.status"] = "completed";
        x.scalars["peak.stress_zz_Pa"] = std::to_string(1e6 * (10 * s + 100 * m + seed));
        p.push_back(x);
      }
  p[1].scalars["run.status"] = "stopped: unstable: planted";  // (2e8, remove) keeps seeds 1 and 3
  p[8].scalars.erase("peak.stress_zz_Pa");                    // (1e8, remove) keeps seeds 1 and 2
  return p;
}

}  // namespace

TEST_CASE("headline layout: the numeric axis with most values is x, a zipped key is tied to it, a text key makes series",
          "[analysis][sweep]") {
  const HeadlineLayout l = headline_layout(kKeys, planted());
  REQUIRE(l.has_x);
  CHECK(l.x == 0);
  CHECK(l.x_numeric);
  CHECK(l.tied == std::vector<std::size_t>{1});
  CHECK(l.series == std::vector<std::size_t>{2});
  CHECK(is_replicate_key("seed"));
  CHECK(is_replicate_key("sample.file"));
  CHECK_FALSE(is_replicate_key("crushing.strength_Pa"));
  // Only seeds vary: one group of every point, no x.
  const HeadlineLayout only_seeds = headline_layout({"seed"}, {{"a", {"1"}, {}}, {"b", {"2"}, {}}});
  CHECK_FALSE(only_seeds.has_x);
  CHECK(only_seeds.series.empty());
}

TEST_CASE("headline groups: min, median and max over a setting's completed seeds, in x order per series",
          "[analysis][sweep]") {
  const auto points = planted();
  const auto g = headline_groups(headline_layout(kKeys, points), points, "peak.stress_zz_Pa");
  REQUIRE(g.size() == 4);
  // (series, x) sorted: remove at 1e8, remove at 2e8, soften at 1e8, soften at 2e8.
  struct Want { int series, x_index; std::string shear; double min, median, max; std::size_t n; };
  const Want want[] = {{1, 0, "1e8", 11e6, 11.5e6, 12e6, 2},   // p006 p007 (p008 has no peak)
                       {1, 1, "2e8", 1e6, 2e6, 3e6, 2},        // p000 p002 (p001 stopped)
                       {2, 0, "1e8", 111e6, 112e6, 113e6, 3},  // p009-p011
                       {2, 1, "2e8", 101e6, 102e6, 103e6, 3}};  // p003-p005
  for (std::size_t i = 0; i < 4; ++i) {
    INFO(i);
    CHECK(g[i].series == want[i].series);
    CHECK(g[i].x_index == want[i].x_index);
    CHECK(points[g[i].points[0]].values[0] == want[i].shear);
    CHECK(g[i].points.size() == 3);
    CHECK(g[i].with_value.size() == want[i].n);
    // Exact: every planted value and each mean of two is a double without rounding.
    CHECK(g[i].min == want[i].min);
    CHECK(g[i].median == want[i].median);
    CHECK(g[i].max == want[i].max);
  }
}

TEST_CASE("write_headlines: the CSV behind each figure, one row a group, only the headlines some point has",
          "[analysis][sweep]") {
  const auto points = planted();
  const auto out = dem::test::analysis_scratch("headlines-planted");
  const auto written = write_headlines(kKeys, points, out.string(), false);
  CHECK(written == std::vector<std::string>{"peak.stress_zz_Pa"});
  std::ifstream in(out / "headlines" / "peak.stress_zz_Pa.csv");
  std::vector<std::vector<std::string>> rows;
  for (std::string line; std::getline(in, line);) rows.push_back(dem::text::csv_fields(line));
  REQUIRE(rows.size() == 5);
  CHECK(rows[0] == std::vector<std::string>{"series", "crushing.mode", "bonds.shear_strength_Pa",
                                            "bonds.tensile_strength_Pa", "points", "n", "peak.stress_zz_Pa.min",
                                            "peak.stress_zz_Pa.median", "peak.stress_zz_Pa.max", "ids"});
  CHECK(rows[1] == std::vector<std::string>{"1", "remove", "1e8", "5e7", "3", "2", "11000000", "11500000", "12000000", "p006 p007"});
  CHECK(rows[2] == std::vector<std::string>{"1", "remove", "2e8", "1e8", "3", "2", "1000000", "2000000", "3000000", "p000 p002"});
  CHECK(rows[3][9] == "p009 p010 p011");
  CHECK(rows[4][6] == "101000000");
}
