// Numbers as text: every digit for the run table (a value read back is the value written), or
// as a user writes it for messages and `dem-sim check`.
#pragma once
#include <iomanip>
#include <sstream>
#include <string>

namespace dem {

inline std::string exact_text(double v) {
  std::ostringstream s;
  s << std::setprecision(17) << v;
  return s.str();
}

inline std::string short_text(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

}  // namespace dem
