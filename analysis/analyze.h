// dem-analyze's core: reads a run log through LogReader and computes every result the tool
// reports (Report). Writing the tables, summary and plots is in report_files.h.
#pragma once
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "band.h"
#include "crushed_radius.h"
#include "crushes.h"
#include "elastic.h"
#include "fabric.h"
#include "front.h"
#include "log_reader.h"
#include "stress_drops.h"

namespace dem::analysis {

struct AnalyzeOptions {
  // Window for the crush-location analyses (band, nucleation, growth); --drop N overrides it.
  double from_strain = 0;
  double to_strain = std::numeric_limits<double>::infinity();
  int drop = 0;                     // 1-based index of a stress drop; 0 = use the strain window
                                    // (and split the crushed radii at the instability drop)
  double drop_threshold_rel = 0.02; // a drop must exceed this fraction of the peak stress...
  double drop_threshold_abs = 0;    // ...and this [Pa]
  double rate_bin = 0.001;          // strain interval of the crush and bond-break rates
  double front_bin = 0.0025;        // strain interval of the mean crush height
  FrontOptions front;
  double band_fraction = 0.25;
  std::size_t onset_window = 20;
  double onset_share = 0.8;
  std::size_t nucleus_count = 10;
  double end_zone = 0.009;          // [m] skipped at each platen for force statistics
  std::size_t radius_classes = 5;
  double radius_bin = 1e-4;         // [m] bin width of the crushed-radius pdfs
  double force_pdf_bin = 0.1;
  double k0_lo = 0.1, k0_hi = 0.9;
  std::vector<std::int64_t> snapshot_steps;  // empty: chosen automatically
};

struct RunInfo {
  std::string status, crushing_mode, effects, program_version;
  double H0 = 0, v_platen = 0, mean_diameter = 0, box_x = 0, box_y = 0;
  double v_bottom = 0;            // [m/s] upward speed of the bottom platen (a symmetric test)
  double comminution_radius = 0;  // [m] particles below it no longer crush; 0 = no limit
  bool incomplete = false;

  // The bottom platen's share of the closing speed (0: fixed, 0.5: a symmetric test): by strain
  // e it has risen by bottom_share() H0 e.
  double bottom_share() const { return v_platen > 0 ? v_bottom / v_platen : 0.0; }
};

struct FirstEvent {
  bool found = false;
  std::int64_t step = 0;
  double strain = 0, stress = 0;  // stress_zz [Pa] interpolated from macro at that strain
  double x = 0, y = 0, z = 0;
};

struct RateBin {
  double strain_lo = 0, strain_hi = 0;
  std::size_t crushes = 0, bond_breaks = 0;
};

struct SnapshotStats {
  std::int64_t step = 0;
  double strain = 0, stress_zz = 0, height = 0;
  std::size_t particles = 0;
  Fabric fabric;
  ForceStats forces;
};

struct Report {
  std::string log_path;
  RunInfo info;
  std::vector<std::string> warnings;
  std::vector<events::MacroRow> macro;
  std::vector<CrushPoint> crushes;         // all, in order
  std::vector<double> bond_break_strains;  // in order
  std::size_t bonds_initial = 0;
  std::size_t bond_breaks_before_peak = 0, crushes_before_peak = 0;
  FirstEvent first_crush, first_bond_break;
  FirstEvent tenth_crush;  // the onset of crushing that one outlier grain cannot move
  Peak peak;
  double drop_threshold = 0;               // [Pa]
  std::vector<StressDrop> drops;
  CrushedRadii crushed_radii;              // split at drop --drop N, else at the instability
  std::vector<RateBin> rates;
  double window_from = 0, window_to = 0;   // strain window of the band analysis
  std::string window_label;
  std::vector<CrushPoint> window_crushes;
  Band band;
  std::vector<MeanHeight> mean_heights;
  double front_from = 0;                   // the front fits' start strain (--front-from, resolved)
  Front front;                             // all crushes
  HalfFront front_lower, front_upper;      // the crushes below / above half the current height
  K0Result k0;
  std::vector<SnapshotStats> snapshots;
};

// Throws LogError for a log it cannot read, std::invalid_argument for bad options (e.g. --drop
// past the last drop).
Report analyze(const events::LogReader& log, const AnalyzeOptions& opt);

}  // namespace dem::analysis
