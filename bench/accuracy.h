// dem-bench accuracy: what accuracy costs in time. A scaled-down paper scene (bonded sandstone,
// crushing into fragments, a few hundred to a few thousand grains) is run with one setting
// changed at a time from the paper-scene defaults; each run's wall time and its errors against
// the finest value of that setting are tabulated (accuracy.csv), and plotted with gnuplot
// (accuracy.png: error against wall time). Also the closed-form two-ball impact against the
// time-step safety factor. Figures are printed, never asserted.
#pragma once
#include <string>

namespace dem::bench {
int accuracy(const std::string& out_dir, int grains, bool json);
}
