// The dem-analyze tool on synthetic logs: it writes non-empty plots and tables whose headers name
// their units, every text file of the report exactly as tests/golden/report/ pins it, refuses
// bad logs writing nothing, and draws what a log without a stress drop or without strain has.
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>

#include "analysis_scratch.h"
#include "gnuplot.h"
#include "synthetic_log.h"
#include "tool_run.h"

namespace fs = std::filesystem;
using dem::test::analysis_scratch;
using dem::plot::gnuplot_available;

namespace {

using Run = dem::test::ToolRun;
Run run_tool(const std::string& args) {
  return dem::test::run_tool(DEM_ANALYZE_EXE, args, analysis_scratch("tool-stderr-" + std::to_string(::getpid()) + ".txt"));
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The report's text files under dir (tables, summaries, figure scripts): not the images, whose
// bytes are gnuplot's, nor gnuplot's logs.
std::set<std::string> text_files(const fs::path& dir) {
  std::set<std::string> names;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string ext = e.path().extension().string();
    if (e.is_regular_file() && ext != ".png" && ext != ".svg" && ext != ".log")
      names.insert(fs::relative(e.path(), dir).string());
  }
  return names;
}

// "" when a == b, else the first line where they differ, with its number.
std::string first_difference(const std::string& a, const std::string& b) {
  if (a == b) return "";
  std::istringstream sa(a), sb(b);
  std::string la, lb;
  for (int n = 1;; ++n) {
    const bool more_a = bool(std::getline(sa, la)), more_b = bool(std::getline(sb, lb));
    if (!more_a || !more_b || la != lb)
      return "line " + std::to_string(n) + ": written '" + (more_a ? la : "(end)") + "', pinned '" +
             (more_b ? lb : "(end)") + "'";
  }
}

std::string first_line(const fs::path& p) {
  std::ifstream in(p);
  std::string l;
  std::getline(in, l);
  return l;
}

}  // namespace

TEST_CASE("dem-analyze writes non-empty plots and tables whose headers name units", "[analysis][tool]") {
  dem::testing::PlantedRun p;
  const fs::path log = analysis_scratch("tool.db");
  dem::testing::write_planted_log(log.string(), p);
  const fs::path out = analysis_scratch("tool-out");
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

// After a deliberate change of the report, DEM_UPDATE_GOLDEN=1 rewrites tests/golden/report/
// from this run: review its diff like code.
TEST_CASE("dem-analyze writes the report's tables, summaries and figure scripts exactly as pinned", "[analysis][tool]") {
  dem::testing::PlantedRun p;  // small: a band of 60 crushes, 10 before it
  p.band_crushes = 60;
  p.early_crushes = 10;
  const fs::path log = analysis_scratch("pinned.db");
  dem::testing::write_planted_log(log.string(), p);
  const fs::path out = analysis_scratch("pinned-out");
  const bool plots = gnuplot_available();
  Run r = run_tool(log.string() + " --out " + out.string() + " -q" + (plots ? "" : " --no-plots"));
  INFO(r.err);
  REQUIRE(r.status == 0);
  // The summaries name the log by its path, which is the build tree's.
  auto pinned_text = [&](const std::string& name) {
    std::string text = slurp(out / name);
    const std::string path = log.string();
    for (std::size_t at; (at = text.find(path)) != std::string::npos;) text.replace(at, path.size(), "LOG");
    return text;
  };
  const fs::path golden = fs::path(DEM_SOURCE_DIR) / "tests/golden/report";
  if (std::getenv("DEM_UPDATE_GOLDEN")) {
    REQUIRE(plots);  // the figure scripts are pinned too
    fs::remove_all(golden);
    for (const std::string& name : text_files(out)) {
      fs::create_directories((golden / name).parent_path());
      std::ofstream(golden / name, std::ios::binary) << pinned_text(name);
    }
    WARN("rewrote " << golden.string());
  }
  std::set<std::string> expected = text_files(golden);
  if (!plots) {
    WARN("gnuplot missing: the figure scripts are not checked");
    std::erase_if(expected, [](const std::string& n) { return n.rfind("gnuplot/", 0) == 0; });
  }
  CHECK(text_files(out) == expected);
  for (const std::string& name : expected) {
    INFO(name);
    if (fs::exists(out / name)) CHECK(first_difference(pinned_text(name), slurp(golden / name)) == "");
  }
}

TEST_CASE("dem-analyze rejects bad logs with one message, exit 2, and writes nothing", "[analysis][tool]") {
  dem::test::check_rejects_bad_logs("dem-analyze", run_tool, analysis_scratch);
}

TEST_CASE("dem-analyze draws the crushed radii of a run without a stress drop and exits 0", "[analysis][tool]") {
  dem::testing::PlantedRun p;
  p.drop_end_stress = p.modulus * p.peak_strain;  // flat instead of a drop
  const fs::path log = analysis_scratch("no-drop.db");
  dem::testing::write_planted_log(log.string(), p);
  const fs::path out = analysis_scratch("no-drop-out");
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
  const fs::path log = analysis_scratch("at-rest.db");
  dem::testing::write_planted_log(log.string(), p);
  const fs::path out = analysis_scratch("at-rest-out");
  Run r = run_tool(log.string() + " --out " + out.string() + " -q");
  INFO(r.err);
  CHECK(r.status == 0);
  CHECK(fs::file_size(out / "fabric.png") > 0);
  CHECK_FALSE(fs::exists(out / "stress_strain.png"));
  CHECK(fs::exists(out / "crushed_radius.csv"));  // no crushes: no bins, and no figure
  CHECK_FALSE(fs::exists(out / "crushed_radius.png"));
}
