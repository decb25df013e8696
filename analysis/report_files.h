// Writes a Report as files: summary.json, summary.txt, CSV tables (headers name their units),
// and gnuplot figures as PNG and SVG (scripts kept in gnuplot/). Only the tool's own file
// names are written; other files in the directory are left alone.
#pragma once
#include <string>
#include <vector>

#include "analyze.h"

namespace dem::analysis {

struct WrittenFiles {
  std::vector<std::string> files;  // relative to the output directory
  std::vector<std::string> notes;  // e.g. "gnuplot not found: no plots"
  bool plots_drawn = false;
};

// `dir` must exist. Throws std::runtime_error naming the file on a write failure.
WrittenFiles write_report(const Report& r, const AnalyzeOptions& opt, const std::string& dir,
                          bool plots);

}  // namespace dem::analysis
