// gnuplot runner; see gnuplot.h.
#include "gnuplot.h"

#include <cstdlib>

namespace dem::plot {
namespace {

std::string shell_quote(const std::string& s) {  // for /bin/sh
  std::string q = "'";
  for (char c : s) {
    if (c == '\'') q += "'\\''";
    else q += c;
  }
  return q + "'";
}

}  // namespace

bool gnuplot_available() {
  static const bool ok = std::system("gnuplot --version >/dev/null 2>&1") == 0;
  return ok;
}

std::string gnuplot_two_terminals(const std::string& name, const std::string& body, int width,
                                  int height) {
  const std::string w = std::to_string(width), h = std::to_string(height);
  std::string s = "# Draws " + name + ".png and " + name + ".svg; run from the output directory.\n";
  s += "set datafile separator ','\n";
  s += "set terminal pngcairo noenhanced size " + w + "," + h + " font 'Sans,11'\n";
  s += "set output '" + name + ".png'\n" + body + "\nunset output\nreset\n";
  s += "set datafile separator ','\n";
  s += "set terminal svg noenhanced size " + w + "," + h + " font 'Sans,11' background '#ffffff'\n";
  s += "set output '" + name + ".svg'\n" + body + "\nunset output\n";
  return s;
}

bool run_gnuplot(const std::string& dir, const std::string& script, const std::string& log) {
  std::string cmd = "cd " + shell_quote(dir) + " && gnuplot " + shell_quote(script) + " >" +
                    shell_quote(log) + " 2>&1";
  return std::system(cmd.c_str()) == 0;
}

}  // namespace dem::plot
