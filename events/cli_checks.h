// Option checks shared by the tools (dem-sim, dem-analyze, dem-replay, dem-bench). CLI11's own
// Range and PositiveNumber let NaN through (every comparison with it is false), and a size_t
// option takes "-5" as a number near 2^64: both become tables of nothing or huge allocations.
#pragma once
#include <CLI/CLI.hpp>
#include <cmath>
#include <sstream>
#include <string>

namespace dem::events {

// A number in [lo, hi] (an integer option is checked the same way, before conversion). Without
// an upper bound (hi = inf) the message says "must be at least lo", not "in [lo, 1.8e308]".
inline CLI::Validator within(double lo, double hi) {
  std::ostringstream range;
  if (std::isinf(hi) && !std::isinf(lo)) range << "at least " << lo;
  else range << "in [" << lo << ", " << hi << "]";
  const std::string desc = range.str();
  return CLI::Validator(
      [lo, hi, desc](std::string& text) -> std::string {
        double v = 0;
        std::size_t used = 0;
        try {
          v = std::stod(text, &used);
        } catch (const std::exception&) {
          used = 0;
        }
        if (used == 0 || used != text.size()) return "not a number: " + text;
        if (!(v >= lo && v <= hi)) return "must be " + desc + ", got " + text;
        return std::string();
      },
      desc);
}

}  // namespace dem::events
