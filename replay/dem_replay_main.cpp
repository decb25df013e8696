// dem-replay RUN.db --out DIR: rebuilds the sample frame by frame from the log alone (snapshots
// plus events) and writes PNG frames and a GIF of band growth and a ParaView time series;
// --html DIR writes the browser viewer of the same frames, --serve serves it on 127.0.0.1. The log is opened and the frames
// chosen before DIR is touched, so a bad log leaves nothing.
#include <CLI/CLI.hpp>
#include <cmath>
#include <filesystem>
#include <iostream>

#include "cli_checks.h"
#include "frames.h"
#include "html_viewer.h"
#include "log_reader.h"
#include "program.h"
#include "replay_writer.h"
#include "viewer_server.h"

namespace run_key = dem::events::run_key;

int main(int argc, char** argv) {
  using namespace dem::replay;
  CLI::App app{
      "dem-replay: rebuilds a dem-sim run frame by frame from its log (snapshots + events).\n"
      "Writes frames/frame_NNNN.png (x-y and x-z views of the crushes, this frame's in red), "
      "band_growth.gif, particles.pvd + crushes.pvd (ParaView time series of vtk/*.vtp, time = "
      "axial strain), frames.csv and crush_frames.csv; with --html DIR a 3-D viewer to open in a browser "
      "(DIR/index.html, no network or server needed); with --serve the same page served on 127.0.0.1 "
      "until Ctrl-C. An existing DIR is written into: only the "
      "tool's own files are overwritten, others are left alone.",
      "dem-replay"};
  std::string log_path, out_dir, html_dir;
  int nframes = 0, port = 8021;
  double every = 0;
  bool no_png = false, no_gif = false, no_vtk = false;
  app.add_option("RUN.db", log_path, "the run log written by dem-sim")->required();
  auto* out = app.add_option("--out", out_dir, "output directory of the frames, GIF and ParaView files (created if missing)");
  auto* html = app.add_option("--html", html_dir, "output directory of the browser viewer (created if missing)");
  bool serve_flag = false;
  auto* serve = app.add_flag("--serve", serve_flag, "serve the browser viewer on http://127.0.0.1:PORT/ until Ctrl-C (nothing written)");
  app.add_option("--port", port, "the port of --serve (default 8021; 0: any free one)")
      ->check(dem::events::within(0, 65535))
      ->needs(serve);
  auto* fr = app.add_option("--frames", nframes, "this many frames at equal strain steps (default 24; the viewer's 200)")
                 ->check(dem::events::within(1, kMaxFrames));
  app.add_option("--every-strain", every, "one frame every this much axial strain [-]")
      ->check(dem::events::within(1e-12, 1))
      ->excludes(fr);
  app.add_flag("--no-png", no_png, "no PNG frames");
  app.add_flag("--no-gif", no_gif, "no animated GIF");
  app.add_flag("--no-vtk", no_vtk, "no ParaView files");
  app.callback([&] {
    if (out->count() + html->count() + serve->count() == 0) throw CLI::RequiredError("--out, --html or --serve");
  });
  if (const int status = dem::cli::parse(app, argc, argv); status >= 0) return status;
  try {
    dem::events::LogReader log(log_path);
    log.check_integrity();
    check_events(log);  // also refuses a log without snapshots
    auto t = timeline(log);
    auto frames_for = [&](int default_count) {
      std::vector<Frame> f = every > 0 ? frames_every_strain(t, every) : frames_by_count(t, nframes > 0 ? nframes : default_count);
      if (f.empty()) throw dem::events::LogError(log_path + ": nothing to replay (no strain recorded)");
      return f;
    };
    // Both before any output, so that a log with nothing to replay leaves no directory behind.
    std::vector<Frame> frames = out->count() ? frames_for(24) : std::vector<Frame>{};
    const bool viewer = html->count() || serve->count();
    std::vector<Frame> html_frames = viewer ? frames_for(200) : std::vector<Frame>{};
    if (log.incomplete())
      std::cerr << "dem-replay: note: " << log_path << " is from a run that did not finish; replaying what was committed\n";
    int status = 0;
    if (out->count()) {
      ReplayOutputOptions opt;
      opt.png = !no_png, opt.gif = !no_gif, opt.vtk = !no_vtk;
      // 0: unknown, taken from the grains.
      opt.box_x = log.run_number(run_key::box_x).value_or(0), opt.box_y = log.run_number(run_key::box_y).value_or(0);
      opt.H0 = log.run_number(run_key::H0).value_or(0);
      // The platens close at run.platen_velocity together, the bottom one rising at its share.
      if (const double v = log.run_number(run_key::platen_velocity).value_or(0); v > 0)
        opt.bottom_share = log.run_number(run_key::bottom_platen_velocity).value_or(0) / v;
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
      if (!files.notes.empty()) status = 1;
    }
    if (viewer) {
      const ViewerData data = viewer_data(log, html_frames);
      const std::string what = "viewer of " + std::to_string(html_frames.size() + 1) + " frames (" +
                               std::to_string(data.crushes) + " crushes, " + std::to_string(data.bond_breaks) + " bond breaks)";
      if (html->count()) {
        write_html_viewer(data, DEM_WEB_ASSETS_DIR, html_dir);
        std::cerr << "dem-replay: " << what << " written to " << (std::filesystem::path(html_dir) / "index.html").string() << "\n";
      }
      if (serve->count()) {
        serve_viewer(viewer_files(data, DEM_WEB_ASSETS_DIR), port, [&](int bound) {
          std::cerr << "dem-replay: " << what << " at http://127.0.0.1:" << bound << "/ (Ctrl-C stops)" << std::endl;
        });
        std::cerr << "dem-replay: stopped\n";
      }
    }
    return status;
  } catch (const std::exception& e) {
    std::cerr << "dem-replay: " << e.what() << "\n";
    return 2;
  }
}
