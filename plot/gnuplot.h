// Running gnuplot: the project draws every plot with it (pngcairo, svg and gif terminals) from
// a script and CSV files written next to the figures, so a figure can be restyled and redrawn
// by hand with `gnuplot gnuplot/NAME.gp` inside the output directory.
#pragma once
#include <string>

namespace dem::plot {

// Asked once per process.
bool gnuplot_available();

// A script drawing `body` twice, to NAME.png and NAME.svg (paths relative to the output dir).
std::string gnuplot_two_terminals(const std::string& name, const std::string& body,
                                  int width = 900, int height = 650);

// Runs `gnuplot script` with `dir` as working directory; its output goes to log (relative to
// dir). True on exit status 0.
bool run_gnuplot(const std::string& dir, const std::string& script, const std::string& log);

}  // namespace dem::plot
