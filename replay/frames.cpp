// Frame selection; see frames.h.
#include "frames.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace dem::replay {

std::vector<std::pair<std::int64_t, double>> timeline(const events::LogReader& log) {
  std::vector<std::pair<std::int64_t, double>> t;
  for (const auto& m : log.macro()) t.emplace_back(m.step, m.strain);
  for (const auto& s : log.snapshots()) t.emplace_back(s.step, s.strain);
  for (const auto& e : log.events()) t.emplace_back(e.step, e.strain);
  std::sort(t.begin(), t.end());
  t.erase(std::unique(t.begin(), t.end(), [](auto& a, auto& b) { return a.first == b.first; }), t.end());
  return t;
}

namespace {
std::int64_t step_at_strain(const std::vector<std::pair<std::int64_t, double>>& t, double s) {
  std::int64_t step = t.front().first;
  const double tol = 1e-12 * std::max(1.0, std::abs(s));
  for (const auto& [st, e] : t) {
    if (e > s + tol) break;  // strain grows with step: the platen only moves in
    step = st;
  }
  return step;
}
std::vector<Frame> at_strains(const std::vector<std::pair<std::int64_t, double>>& t, const std::vector<double>& s) {
  std::vector<Frame> f;
  for (std::size_t i = 0; i < s.size(); ++i) f.push_back(Frame{static_cast<int>(i) + 1, s[i], step_at_strain(t, s[i])});
  return f;
}
double max_strain(const std::vector<std::pair<std::int64_t, double>>& t) {
  double m = 0;
  for (const auto& p : t) m = std::max(m, p.second);
  return m;
}
}  // namespace

std::vector<Frame> frames_by_count(const std::vector<std::pair<std::int64_t, double>>& t, int n) {
  if (t.empty() || n < 1) return {};
  const double smax = max_strain(t);
  std::vector<double> s;
  for (int k = 1; k <= n; ++k) s.push_back(smax * k / n);
  return at_strains(t, s);
}

std::vector<Frame> frames_every_strain(const std::vector<std::pair<std::int64_t, double>>& t, double d) {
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
  if (s.empty() || s.back() < smax * (1 - 1e-12)) s.push_back(smax);  // the last frame shows the end
  return at_strains(t, s);
}

}  // namespace dem::replay
