// A study's headline numbers against its varied parameter (dem-analyze --sweep, part of
// sweep_summary): for each of a few summary.json scalars a DEM researcher reads first (first-crush
// and peak stress, crush count, band width, ...), the points are grouped by their parameter
// values, the seed and sample axes left out, so that a group is one parameter setting over its
// seeds or samples; each group gives the median and the min-max of its completed points' values.
// OUT/headlines/<key>.csv holds the groups, OUT/headlines/<key>.png/.svg draws them (median with
// the min-max as a band), the gnuplot script in OUT/gnuplot/.
#pragma once
#include <cstddef>
#include <map>
#include <string>
#include <vector>

namespace dem::analysis {

// One point of the study as the summary has it.
struct SweepPointSummary {
  std::string id;
  std::vector<std::string> values;            // one per varied key, as in the manifest
  std::map<std::string, std::string> scalars;  // its summary.json's scalars (nested keys joined by dots)
};

// How the varied keys are used. x: the parameter axis with the most values (a numeric one
// before a text one; the first in the manifest's order on a tie), "" when only seeds and samples
// vary; tied: parameter keys that take one value per x value (a zip group with x: they go with x,
// they do not split it); series: the other parameter keys, one curve per combination of theirs.
struct HeadlineLayout {
  std::size_t x = 0;  // index into keys; meaningless when !has_x
  bool has_x = false;
  bool x_numeric = false;
  std::vector<std::size_t> tied, series;
};

// The keys whose values are replicates of one setting, not parameters: the seed and the sample.
bool is_replicate_key(const std::string& key);

HeadlineLayout headline_layout(const std::vector<std::string>& keys, const std::vector<SweepPointSummary>& points);

// One group: the points that share every parameter value.
struct HeadlineGroup {
  int series = 1;                      // 1.., numbered in the order the combinations first appear
  int x_index = 0;                     // 0.., the x value's place (numeric: ascending, text: first seen)
  std::vector<std::size_t> points;     // every point of the group (indices into the points)
  std::vector<std::size_t> with_value;  // those completed with a numeric value for the key
  double min = 0, median = 0, max = 0;  // over with_value; meaningless when it is empty
};

// The groups, sorted by series then x, for one summary key; the median of an even count is the
// mean of the two middle values. Only completed points (run.status) count.
std::vector<HeadlineGroup> headline_groups(const HeadlineLayout& layout, const std::vector<SweepPointSummary>& points,
                                           const std::string& key);

// A summary.json scalar drawn against the parameter: its key, what the figure calls it, and the
// unit it is drawn in (the CSV keeps summary.json's own SI value).
struct Headline {
  const char* key;
  const char* label;
  const char* unit;
  double scale;  // SI value * scale = the drawn value
};
const std::vector<Headline>& headlines();

// Writes OUT/headlines/<key>.csv (and the figure when plots and gnuplot is there) for every
// headline some point has a value of; returns their keys.
std::vector<std::string> write_headlines(const std::vector<std::string>& keys, const std::vector<SweepPointSummary>& points,
                                         const std::string& out, bool plots);

}  // namespace dem::analysis
