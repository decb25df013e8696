// dem-analyze --sweep DIR --out OUT: a study's results in one table. Every point of
// DIR/manifest.csv with a log is analysed as dem-analyze would (OUT/points/<id>/), and
// OUT/summary.csv and OUT/summary.db (table `points`) get one row per point: its id, the varied
// values, its status and every scalar of its summary.json (nested keys joined by dots); the
// figure stress_strain_overlay.png/.svg draws every point's curve coloured by the first varied
// key, and OUT/headlines/ each headline number against the varied parameter (sweep_headlines.h).
#pragma once
#include <string>

#include "analyze.h"

namespace dem::analysis {

// Returns the number of points summarised; throws std::runtime_error for a DIR that is no sweep.
int analyze_sweep(const std::string& dir, const std::string& out, const AnalyzeOptions& opt, bool plots);

}  // namespace dem::analysis
