// Which steps become frames: equal strain increments up to the last strain the log reached,
// `--frames N` of them or one every `--every-strain D`. Each frame is the state after every
// event at or below the frame's strain; where a snapshot follows the frame's strain before any
// other record ([output] snapshot_every_strain writes one at the first step past it), the frame
// is that snapshot, so that it shows the positions of its own strain.
#pragma once
#include <cstdint>
#include <vector>

#include "log_reader.h"

namespace dem::replay {

struct Frame {
  int index = 0;           // 1-based
  double strain = 0;       // the frame's nominal strain
  std::int64_t step = 0;   // the recorded step it shows (see above)
};

// A recorded step: a macro row, a snapshot or an event.
struct TimePoint {
  std::int64_t step = 0;
  double strain = 0;
  bool snapshot = false;   // a snapshot (positions) was written at this step
};

// Every recorded step of the log, in step order.
std::vector<TimePoint> timeline(const events::LogReader& log);

// The step that shows strain s: the last recorded step at or below it, or the record right after
// it if that is a snapshot (so that it has its own positions). The frames, and dem-sim export
// --strain, pick their step here. 0 for an empty timeline.
std::int64_t step_at_strain(const std::vector<TimePoint>& timeline, double s);

// More frames than this is no animation, and each is a file or three: refused.
inline constexpr int kMaxFrames = 10000;

std::vector<Frame> frames_by_count(const std::vector<TimePoint>& timeline, int n);
// Throws std::invalid_argument when d would give more than kMaxFrames frames.
std::vector<Frame> frames_every_strain(const std::vector<TimePoint>& timeline, double d);

}  // namespace dem::replay
