// Frame selection; see frames.h.
#include "frames.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace dem::replay {

std::vector<TimePoint> timeline(const events::LogReader& log) {
  std::vector<TimePoint> t;
  for (const auto& m : log.macro()) t.push_back({m.step, m.strain, false});
  for (const auto& s : log.snapshots()) t.push_back({s.step, s.strain, true});
  for (const auto& e : log.events()) t.push_back({e.step, e.strain, false});
  // By step, the snapshot first among equal steps, so that the one kept says so.
  std::sort(t.begin(), t.end(), [](const TimePoint& a, const TimePoint& b) {
    return a.step != b.step ? a.step < b.step : a.snapshot > b.snapshot;
  });
  t.erase(std::unique(t.begin(), t.end(), [](const TimePoint& a, const TimePoint& b) { return a.step == b.step; }),
          t.end());
  return t;
}

std::int64_t step_at_strain(const std::vector<TimePoint>& t, double s) {
  if (t.empty()) return 0;
  const double tol = 1e-12 * std::max(1.0, std::abs(s));
  std::size_t k = 0;
  while (k + 1 < t.size() && t[k + 1].strain <= s + tol) ++k;  // strain grows with step
  if (k + 1 < t.size() && t[k].strain < s - tol && t[k + 1].snapshot) ++k;
  return t[k].step;
}

namespace {
std::vector<Frame> at_strains(const std::vector<TimePoint>& t, const std::vector<double>& s) {
  std::vector<Frame> f;
  for (std::size_t i = 0; i < s.size(); ++i) f.push_back(Frame{static_cast<int>(i) + 1, s[i], step_at_strain(t, s[i])});
  return f;
}
double max_strain(const std::vector<TimePoint>& t) {
  double m = 0;
  for (const auto& p : t) m = std::max(m, p.strain);
  return m;
}
}  // namespace

std::vector<Frame> frames_by_count(const std::vector<TimePoint>& t, int n) {
  if (t.empty() || n < 1) return {};
  const double smax = max_strain(t);
  std::vector<double> s;
  for (int k = 1; k <= n; ++k) s.push_back(smax * k / n);
  return at_strains(t, s);
}

std::vector<Frame> frames_every_strain(const std::vector<TimePoint>& t, double d) {
  if (t.empty() || !(d > 0)) return {};
  const double smax = max_strain(t);
  if (smax / d > kMaxFrames) {
    std::ostringstream m;
    m << "--every-strain " << d << " gives " << smax / d << " frames up to the strain " << smax
      << " the log reached; at most " << kMaxFrames;
    throw std::invalid_argument(m.str());
  }
  std::vector<double> s;
  for (int k = 1; k * d <= smax * (1 + 1e-12); ++k) s.push_back(k * d);
  // The last frame shows the end, unless the last multiple of d is already there (a run ends
  // a step past its end strain).
  if (s.empty() || s.back() < smax - 0.01 * d) s.push_back(smax);
  return at_strains(t, s);
}

}  // namespace dem::replay
