// What the rooms of the report writer share (report_tables, report_json, report_text,
// report_figures; report_files.cpp calls them in turn): the number formats, the output folder
// and the named sets that several files list in the same order.
#pragma once
#include <array>
#include <string>
#include <utility>
#include <vector>

#include "analyze.h"

namespace dem::analysis::report {

std::string num(double v);  // tables, JSON and figure scripts: 10 significant digits, "nan"
std::string lbl(double v);  // text on a figure: 4 significant digits, "n/a"
std::string txt(double v);  // summary.txt: 6 significant digits, "n/a"

// The output directory: writes a file (making its folders) and lists what was written, in order.
class Folder {
 public:
  explicit Folder(std::string dir) : dir_(std::move(dir)) {}
  // Throws std::runtime_error naming the file on a write failure.
  void write(const std::string& name, const std::string& text);
  const std::string& dir() const { return dir_; }
  std::vector<std::string> written;  // relative to dir

 private:
  std::string dir_;
};

// The crushed-radius sets in the order of their columns in crushed_radius.csv.
struct NamedRadiusSet {
  const char* name;
  const RadiusSet& set;
};
std::array<NamedRadiusSet, 3> radius_sets(const CrushedRadii& c);

// The fronts of the two halves in the order of their summary entries, with the platen each
// grows from.
struct NamedHalfFront {
  const char* half;    // "lower" or "upper": summary.json front_HALF, crush_mean_height_HALF.csv
  const char* platen;
  const HalfFront& front;
};
std::array<NamedHalfFront, 2> half_fronts(const Report& r);

const char* direction(const Front& f);  // "up" or "down"

// The drop the crushed radii are split at, in words.
std::string split_label(const CrushedRadii& c, const AnalyzeOptions& opt);

// The mean diameter, or 1 m when the log has none, for heights in diameters.
double diameter_unit(const Report& r);

// The rooms, in the order write_report calls them.
void write_tables(const Report& r, Folder& f);
std::string summary_json(const Report& r, const AnalyzeOptions& opt);
std::string summary_text(const Report& r, const AnalyzeOptions& opt);

struct Figure {
  std::string name;  // NAME.png, NAME.svg, gnuplot/NAME.gp
  std::string body;  // the gnuplot commands drawing it, once per terminal
};
// The figures the report has data for (gnuplot stops on a plot with no points).
std::vector<Figure> figure_scripts(const Report& r, const AnalyzeOptions& opt);

}  // namespace dem::analysis::report
