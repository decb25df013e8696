// dem-bench accuracy: what accuracy costs in time. A scaled-down paper scene (bonded sandstone,
// crushing into fragments, Table 1's values) is run with one setting changed at a time from the
// paper-scene defaults (safety 0.8, platen 0.1 m/s, damping 0.7, skin 0.05 r_min, macro every
// 200 steps, mass scaling on); each run's wall time and its errors against the reference value
// of that setting are tabulated (accuracy.csv) and plotted with gnuplot (accuracy.png: error
// against wall time). Also closed-form impacts: the two-ball impact against the time-step
// safety factor, and a fragment hitting a grain with mass scaling off and on (impact.csv).
// Figures are printed, never asserted.
#pragma once
#include <string>
#include <vector>

namespace dem::bench {

struct AccuracyOptions {
  std::string out_dir = "accuracy-out";
  int grains = 1000;
  double end_strain = 0.05;
  double short_strain = 0.022;      // the mass scaling off/on pair: off is slow past the first crushes
  std::vector<std::string> sweeps;  // names from accuracy_sweep_names()
  bool json = false;
};

std::vector<std::string> accuracy_sweep_names();
int accuracy(const AccuracyOptions& options);

}  // namespace dem::bench
