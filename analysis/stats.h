// Small numerical helpers shared by the analyses: least-squares line, histograms and pdfs,
// linear interpolation on a monotone table. Pure functions, no I/O.
#pragma once
#include <cstddef>
#include <vector>

namespace dem::analysis {

struct LinearFit {
  double slope = 0, intercept = 0;
  double slope_stderr = 0;  // standard error of the slope
  double r2 = 0;
  std::size_t n = 0;
  bool ok = false;          // false with fewer than 3 points or no spread in x
};
LinearFit fit_line(const std::vector<double>& x, const std::vector<double>& y);

// Equal bins [lo + i*width, lo + (i+1)*width); values outside [lo, hi] are dropped, a value
// exactly at hi goes into the last bin.
struct Histogram {
  double lo = 0, width = 1;
  std::vector<double> counts;
  double bin_lo(std::size_t i) const { return lo + width * static_cast<double>(i); }
  double bin_hi(std::size_t i) const { return bin_lo(i) + width; }
  double bin_mid(std::size_t i) const { return bin_lo(i) + 0.5 * width; }
  double total() const;
};
Histogram histogram(const std::vector<double>& values, double lo, double hi, double width);

// The histogram scaled to a probability density (integral 1 over the counted values).
Histogram density(const std::vector<double>& values, double lo, double hi, double width);

// y(x) by linear interpolation in a table with ascending xs, clamped at the ends; NaN if empty.
double interpolate(const std::vector<double>& xs, const std::vector<double>& ys, double x);

double mean(const std::vector<double>& v);  // NaN if empty

}  // namespace dem::analysis
