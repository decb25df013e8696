// A crush as the analyses see it: where and when a grain broke (from events kind='crush').
#pragma once
#include <cstdint>
#include <vector>

namespace dem::analysis {

struct CrushPoint {
  std::int64_t step = 0;
  std::int64_t particle = -1;
  double strain = 0;
  double x = 0, y = 0, z = 0;  // [m], z above the bottom platen
  double radius = 0;           // [m]
  double sigma = 0;            // [Pa] characteristic stress at the crush
  bool fragment = false;       // the particle was inserted by an earlier crush (fragments mode)
};

// The crushes with from <= strain <= to, order kept.
std::vector<CrushPoint> in_strain_window(const std::vector<CrushPoint>& c, double from, double to);

}  // namespace dem::analysis
