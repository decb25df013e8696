// dem-analyze RUN.db --out DIR: reads only the run log and writes the paper's analyses as
// tables, summaries and plots. The log is read and every result computed before DIR is
// touched, so a bad log or a bad option leaves nothing behind.
#include <CLI/CLI.hpp>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>

#include "analyze.h"
#include "cli_checks.h"
#include "log_reader.h"
#include "replay_state.h"
#include "program.h"
#include "report_files.h"
#include "sweep_summary.h"

int main(int argc, char** argv) {
  using namespace dem::analysis;
  CLI::App app{
      "dem-analyze: stress-strain, stress drops, crush heights and the crushing front, the "
      "compaction band, K0, porosity, fabric and force statistics from a dem-sim run log.\n"
      "Writes summary.json, summary.txt, CSV tables (headers name their units) and PNG + SVG "
      "plots (gnuplot scripts in DIR/gnuplot/). An existing DIR is written into: only the "
      "tool's own files are overwritten, others are left alone.",
      "dem-analyze"};
  std::string log_path, out_dir;
  AnalyzeOptions opt;
  bool no_plots = false, quiet = false;
  double front_to = opt.front.end, to_strain = opt.to_strain;
  using dem::events::within;
  const double inf = std::numeric_limits<double>::infinity();
  // Bins finer than this over a strain of order 0.1 are a million rows of nothing.
  const CLI::Validator strain_bin = within(1e-7, 1);
  std::string sweep_dir;
  auto* log_opt = app.add_option("RUN.db", log_path, "the run log written by dem-sim");
  app.add_option("--sweep", sweep_dir,
                 "a dem-sim sweep folder instead: every point analysed, OUT/summary.csv and summary.db (one row a point: "
                 "its values and every scalar of its summary.json), the stress-strain overlay (docs/SWEEPS.md)")
      ->excludes(log_opt);
  app.add_option("--out", out_dir, "output directory (created if missing)")->required();
  app.add_option("--from-strain", opt.from_strain, "band analysis: only crushes at strain >= this [-]")
      ->check(within(-inf, inf));
  app.add_option("--to-strain", to_strain, "band analysis: only crushes at strain <= this [-]")->check(within(-inf, inf));
  app.add_option("--drop", opt.drop,
                 "band analysis: only the crushes during stress drop N (1 = first; see drops.csv); "
                 "crushed radii: split at drop N instead of the instability (the first drop at least half the largest)")
      ->check(within(1, 1e9));
  app.add_option("--drop-threshold", opt.drop_threshold_rel,
                 "a stress drop must exceed this fraction of the peak stress [-]")
      ->check(within(0, 1))->capture_default_str();
  app.add_option("--drop-threshold-pa", opt.drop_threshold_abs, "... and this absolute size [Pa]")
      ->check(within(0, inf))->capture_default_str();
  app.add_option("--rate-bin", opt.rate_bin, "strain interval of the crush and bond-break rates [-]")
      ->check(strain_bin)->capture_default_str();
  app.add_option("--front-bin", opt.front_bin, "strain interval of the mean crush height [-]")
      ->check(strain_bin)->capture_default_str();
  app.add_option("--front-from", opt.front.start,
                 "fit the crushing front to crushes at strain >= this [-] (default: a third of the run's largest strain)")
      ->check(within(-inf, inf));
  app.add_option("--front-to", front_to, "... and strain <= this [-]")->check(within(-inf, inf));
  app.add_option("--band-edge", opt.band_fraction,
                 "band edges: bins holding at least this fraction of the fullest bin [-]")
      ->check(within(0, 1))->capture_default_str();
  app.add_option("--onset-window", opt.onset_window, "band onset: crushes per window")
      ->check(within(1, 1e6))->capture_default_str();
  app.add_option("--onset-share", opt.onset_share, "band onset: share of a window inside the band [-]")
      ->check(within(0, 1))->capture_default_str();
  app.add_option("--nucleus-crushes", opt.nucleus_count, "nucleus: centroid of this many first band crushes")
      ->check(within(1, 1e6))->capture_default_str();
  app.add_option("--end-zone", opt.end_zone, "force statistics skip this distance at each platen [m]")
      ->check(within(0, inf))->capture_default_str();
  app.add_option("--radius-classes", opt.radius_classes, "radius classes for the mean maximal force")
      ->check(within(1, 1000))->capture_default_str();
  app.add_option("--radius-bin", opt.radius_bin, "bin width of the crushed-radius pdfs [m]")
      ->check(within(1e-9, 1))->capture_default_str();
  app.add_option("--snapshot", opt.snapshot_steps,
                 "snapshot steps for fabric and forces (repeatable; default: the first snapshot and "
                 "those nearest 1/3, 2/3 and 3/3 of the peak stress)");
  app.add_flag("--no-plots", no_plots, "write tables and summaries only");
  app.add_flag("-q,--quiet", quiet, "do not print the summary");
  if (const int status = dem::cli::parse(app, argc, argv); status >= 0) return status;
  opt.to_strain = to_strain;
  opt.front.end = front_to;
  if (log_path.empty() && sweep_dir.empty()) {
    std::cerr << "dem-analyze: RUN.db or --sweep DIR is required\n";
    return 2;
  }
  if (!sweep_dir.empty()) {
    try {
      const int n = analyze_sweep(sweep_dir, out_dir, opt, !no_plots);
      std::cerr << "dem-analyze: " << n << " points summarised in " << out_dir << "/summary.csv and summary.db\n";
      return 0;
    } catch (const std::exception& e) {
      std::cerr << "dem-analyze: " << e.what() << "\n";
      return 2;
    }
  }
  try {
    dem::events::LogReader log(log_path);
    // A damaged file, or events the replay rules cannot apply, are refused: nothing computed
    // from them could be trusted.
    log.check_integrity();
    if (!log.snapshots().empty()) dem::replay::check_events(log);
    // On stderr too, so that --quiet or a redirected summary does not hide it.
    if (log.incomplete())
      std::cerr << "dem-analyze: warning: " << log_path
                << " is from a run that did not finish (status 'running': killed, or still going); "
                   "results cover what was committed\n";
    Report report = analyze(log, opt);
    std::filesystem::create_directories(out_dir);
    WrittenFiles files = write_report(report, opt, out_dir, !no_plots);
    for (const auto& n : files.notes) std::cerr << "dem-analyze: " << n << "\n";
    if (!quiet) {
      std::ifstream in(std::filesystem::path(out_dir) / "summary.txt");
      std::cout << in.rdbuf();
    }
    std::cerr << "dem-analyze: wrote " << files.files.size() << " files to " << out_dir << "\n";
    return files.notes.empty() ? 0 : 1;
  } catch (const std::exception& e) {
    std::cerr << "dem-analyze: " << e.what() << "\n";
    return 2;
  }
}
