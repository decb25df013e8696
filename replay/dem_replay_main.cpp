// dem-replay RUN.db --out DIR: rebuilds the sample frame by frame from the log alone (snapshots
// plus events) and writes PNG frames and a GIF of band growth and a ParaView time series. The
// log is opened and the frames chosen before DIR is touched, so a bad log leaves nothing.
#include <CLI/CLI.hpp>
#include <cmath>
#include <filesystem>
#include <iostream>

#include "cli_checks.h"
#include "frames.h"
#include "log_reader.h"
#include "program.h"
#include "replay_writer.h"

namespace {
double run_number(const dem::events::LogReader& log, const std::string& key) {
  auto v = log.run_value(key);
  if (!v) return 0;
  try {
    return std::stod(*v);
  } catch (const std::exception&) {
    return 0;
  }
}
}  // namespace

int main(int argc, char** argv) {
  using namespace dem::replay;
  CLI::App app{
      "dem-replay: rebuilds a dem-sim run frame by frame from its log (snapshots + events).\n"
      "Writes frames/frame_NNNN.png (x-y and x-z views of the crushes, this frame's in red), "
      "band_growth.gif, particles.pvd + crushes.pvd (ParaView time series of vtk/*.vtp, time = "
      "axial strain), frames.csv and crush_frames.csv. An existing DIR is written into: only the "
      "tool's own files are overwritten, others are left alone.",
      "dem-replay"};
  std::string log_path, out_dir;
  int nframes = 0;
  double every = 0;
  bool no_png = false, no_gif = false, no_vtk = false;
  app.add_option("RUN.db", log_path, "the run log written by dem-sim")->required();
  app.add_option("--out", out_dir, "output directory (created if missing)")->required();
  auto* fr = app.add_option("--frames", nframes, "this many frames at equal strain steps (default 24)")
                 ->check(dem::events::within(1, kMaxFrames));
  app.add_option("--every-strain", every, "one frame every this much axial strain [-]")
      ->check(dem::events::within(1e-12, 1))
      ->excludes(fr);
  app.add_flag("--no-png", no_png, "no PNG frames");
  app.add_flag("--no-gif", no_gif, "no animated GIF");
  app.add_flag("--no-vtk", no_vtk, "no ParaView files");
  if (const int status = dem::cli::parse(app, argc, argv); status >= 0) return status;
  try {
    dem::events::LogReader log(log_path);
    log.check_integrity();
    check_events(log);  // also refuses a log without snapshots
    auto t = timeline(log);
    std::vector<Frame> frames = every > 0 ? frames_every_strain(t, every) : frames_by_count(t, nframes > 0 ? nframes : 24);
    if (frames.empty()) throw dem::events::LogError(log_path + ": nothing to replay (no strain recorded)");
    if (log.incomplete())
      std::cerr << "dem-replay: note: " << log_path << " is from a run that did not finish; replaying what was committed\n";
    ReplayOutputOptions opt;
    opt.png = !no_png, opt.gif = !no_gif, opt.vtk = !no_vtk;
    opt.box_x = run_number(log, "box_x"), opt.box_y = run_number(log, "box_y"), opt.H0 = run_number(log, "H0");
    std::filesystem::create_directories(out_dir);
    ReplayFiles files = write_replay(log, frames, out_dir, opt);
    for (const auto& n : files.notes) std::cerr << "dem-replay: " << n << "\n";
    std::size_t earlier = 0;
    for (const auto& f : files.frames) earlier += f.positions_earlier();
    if (earlier > 0) {
      std::cerr << "dem-replay: note: " << earlier << " of " << files.frames.size()
                << " frames show particle positions from an earlier step (the latest snapshot before them):";
      for (const auto& f : files.frames)
        if (f.positions_earlier())
          std::cerr << " " << f.frame.index << " (strain " << f.frame.strain << ": step " << f.positions_step << ")";
      std::cerr << "; [output] snapshot_every_strain in the scene writes a snapshot at each frame's strain\n";
    }
    std::cerr << "dem-replay: " << frames.size() << " frames, wrote " << files.files.size() << " files to "
              << out_dir << "\n";
    return files.notes.empty() ? 0 : 1;
  } catch (const std::exception& e) {
    std::cerr << "dem-replay: " << e.what() << "\n";
    return 2;
  }
}
