// dem-replay --html: the data of the browser viewer (web/) and the page itself. Each frame's
// particles are the replay state at that step (Replayer: snapshots + events). Each particle is
// stored once with the frames it is live in, its radius and status; each base snapshot adds only
// the positions of the particles live in its frames, so scrubbing needs no per-frame copy of
// 75,000 positions; the events (crushes, bond breaks) once with the frame in which they first
// show. Positions, radii and strains are 16-bit codes (docs/VIEWER.md). The band is
// dem-analyze's (analysis/band.h), computed here.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "frames.h"
#include "log_reader.h"

namespace dem::replay {

// Marker kinds of the viewer's events; the page's legend names them.
enum class ViewerEventKind : std::uint8_t { crush = 0, bond_break = 1 };

struct ViewerData {
  std::string meta_json;  // frames, macro curve, band, run facts, buffer layout
  // Little-endian typed arrays by name, as the page decodes them (see web/src/viewer.js).
  std::vector<std::pair<std::string, std::string>> buffers;
  std::size_t crushes = 0, bond_breaks = 0;
  std::size_t grains = 0;            // particles live in any frame
  std::size_t particle_records = 0;  // positions over all base snapshots
  std::size_t keyframes = 0;         // base snapshots: buffers kfK_xyz for K < keyframes
};

// `frames` as frames_by_count/frames_every_strain give them; the page adds the initial state as
// frame 0 in front of them.
ViewerData viewer_data(const events::LogReader& log, const std::vector<Frame>& frames);

// The page's files: index.html and viewer.js (read from `assets_dir`, the bundle the build made
// in web/), data.js (the data as base64 in a classic script: browsers refuse fetch() and module
// scripts on file:// pages) and snapshot-K.js, each base snapshot's grains.
struct ViewerFile {
  std::string name, body;
};
std::vector<ViewerFile> viewer_files(const ViewerData& data, const std::string& assets_dir);

// Writes viewer_files() into DIR (created if missing; nothing when the page is missing). Returns
// the files written, relative to `dir`.
std::vector<std::string> write_html_viewer(const ViewerData& data, const std::string& assets_dir,
                                           const std::string& dir);

}  // namespace dem::replay
