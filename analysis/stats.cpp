// Numerical helpers; see stats.h.
#include "stats.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace dem::analysis {

LinearFit fit_line(const std::vector<double>& x, const std::vector<double>& y) {
  LinearFit f;
  f.n = std::min(x.size(), y.size());
  if (f.n < 3) return f;
  const double n = static_cast<double>(f.n);
  double mx = 0, my = 0;
  for (std::size_t i = 0; i < f.n; ++i) mx += x[i], my += y[i];
  mx /= n, my /= n;
  double sxx = 0, sxy = 0, syy = 0;
  for (std::size_t i = 0; i < f.n; ++i) {
    sxx += (x[i] - mx) * (x[i] - mx);
    sxy += (x[i] - mx) * (y[i] - my);
    syy += (y[i] - my) * (y[i] - my);
  }
  if (sxx <= 0) return f;
  f.slope = sxy / sxx;
  f.intercept = my - f.slope * mx;
  double ss_res = 0;
  for (std::size_t i = 0; i < f.n; ++i) {
    double r = y[i] - (f.intercept + f.slope * x[i]);
    ss_res += r * r;
  }
  f.r2 = syy > 0 ? 1 - ss_res / syy : 1;
  f.slope_stderr = std::sqrt(ss_res / (n - 2) / sxx);
  f.ok = true;
  return f;
}

double Histogram::total() const { return std::accumulate(counts.begin(), counts.end(), 0.0); }

Histogram histogram(const std::vector<double>& values, double lo, double hi, double width) {
  Histogram h;
  h.lo = lo;
  h.width = width;
  if (!(width > 0) || !(hi > lo)) return h;
  const auto nbins = static_cast<std::size_t>(std::ceil((hi - lo) / width - 1e-9));
  h.counts.assign(std::max<std::size_t>(nbins, 1), 0.0);
  for (double v : values) {
    if (!(v >= lo && v <= hi)) continue;
    auto i = static_cast<std::size_t>((v - lo) / width);
    h.counts[std::min(i, h.counts.size() - 1)] += 1;
  }
  return h;
}

Histogram density(const std::vector<double>& values, double lo, double hi, double width) {
  Histogram h = histogram(values, lo, hi, width);
  const double t = h.total();
  if (t > 0)
    for (double& c : h.counts) c /= t * width;
  return h;
}

double interpolate(const std::vector<double>& xs, const std::vector<double>& ys, double x) {
  if (xs.empty() || ys.size() != xs.size()) return std::numeric_limits<double>::quiet_NaN();
  if (x <= xs.front()) return ys.front();
  if (x >= xs.back()) return ys.back();
  auto it = std::upper_bound(xs.begin(), xs.end(), x);
  std::size_t j = static_cast<std::size_t>(it - xs.begin());
  std::size_t i = j - 1;
  double dx = xs[j] - xs[i];
  if (dx <= 0) return ys[j];
  return ys[i] + (ys[j] - ys[i]) * (x - xs[i]) / dx;
}

double mean(const std::vector<double>& v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  return std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

}  // namespace dem::analysis
