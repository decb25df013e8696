// dem-replay's output: per frame, the rebuilt particles (ParaView .vtp with radius, status, id,
// crushed flag and live bonds as lines) and the crush points; a .pvd time series of each; PNG
// frames of band growth (x-y projection and x-z side view, the frame's new crushes highlighted
// over the earlier ones) drawn by gnuplot, and an animated GIF of them.
#pragma once
#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "frames.h"
#include "log_reader.h"
#include "replay_state.h"

namespace dem::replay {

struct ReplayOutputOptions {
  bool png = true, gif = true, vtk = true;
  double box_x = 0, box_y = 0, H0 = 0;  // [m]; 0 = from the data
  // The bottom platen's share of the strain: 0 when only the top platen moves, 0.5 for
  // `platens = "both"` (run.bottom_platen_velocity over run.platen_velocity).
  double bottom_share = 0;
  int gif_delay_cs = 40;                // GIF frame delay [1/100 s]
};

struct FrameSummary {
  Frame frame;
  std::size_t live = 0, intact = 0, fragments = 0, softened = 0, bonds = 0;
  std::size_t crushed_total = 0, new_crushes = 0;
  // The snapshot the positions come from: before frame.step when no snapshot was written at the
  // frame's strain (the particles then stand where they were at that earlier step).
  std::int64_t positions_step = 0;
  double positions_strain = 0;
  bool positions_earlier() const { return positions_step < frame.step; }
};

struct ReplayFiles {
  std::vector<std::string> files;  // relative to the output directory
  std::vector<std::string> notes;  // problems that did not stop the run (e.g. gnuplot missing)
  std::vector<FrameSummary> frames;
};

// `dir` must exist.
ReplayFiles write_replay(const events::LogReader& log, const std::vector<Frame>& frames,
                         const std::string& dir, const ReplayOutputOptions& opt);

// Point data a caller knows beyond the replayed state (dem-sim export: materials from the log,
// velocities from a checkpoint). Keyed by particle id; a null map writes no such array.
struct ExtraPointData {
  const std::map<std::int64_t, std::int64_t>* material = nullptr;  // a live id not in it: material 0
  // [m/s] and [rad/s]; every live id must be in them.
  const std::map<std::int64_t, std::array<double, 3>>* velocity = nullptr;
  const std::map<std::int64_t, std::array<double, 3>>* spin = nullptr;
};

// One frame's particles as VTK XML PolyData (points, radius/status/id/crushed, bonds as lines),
// plus `extra`'s arrays (material, velocity, spin) when given. `origin` opens the comment at the
// top of the file (it must not hold "--", as no XML comment may).
std::string particles_vtp(const ReplayState& s, const std::string& origin = "dem-replay", const ExtraPointData& extra = {});

struct CrushMark {
  double x = 0, y = 0, z = 0, radius = 0, strain = 0;
  std::int64_t step = 0, particle = -1;
  int frame = 0;  // the frame in which it first shows
};
// The crushes up to a frame as VTK XML PolyData; `is_new` = 1 for those of this frame.
std::string crushes_vtp(const std::vector<CrushMark>& crushes, int frame);

}  // namespace dem::replay
