// Which steps become frames: equal strain increments up to the last strain the log reached,
// `--frames N` of them or one every `--every-strain D`. Each frame is the state after every
// event at or below the frame's strain.
#pragma once
#include <cstdint>
#include <utility>
#include <vector>

#include "log_reader.h"

namespace dem::replay {

struct Frame {
  int index = 0;           // 1-based
  double strain = 0;       // the frame's nominal strain
  std::int64_t step = 0;   // the last recorded step at or below that strain
};

// (step, strain) of every macro row, snapshot and event, in step order.
std::vector<std::pair<std::int64_t, double>> timeline(const events::LogReader& log);

// More frames than this is no animation, and each is a file or three: refused.
inline constexpr int kMaxFrames = 10000;

std::vector<Frame> frames_by_count(const std::vector<std::pair<std::int64_t, double>>& timeline, int n);
// Throws std::invalid_argument when d would give more than kMaxFrames frames.
std::vector<Frame> frames_every_strain(const std::vector<std::pair<std::int64_t, double>>& timeline,
                                       double d);

}  // namespace dem::replay
