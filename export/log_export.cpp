// dem-sim export; see log_export.h.
#include "log_export.h"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "cli_checks.h"
#include "core/simulation.h"
#include "frames.h"
#include "replay_writer.h"

namespace dem::log_export {

namespace fs = std::filesystem;

std::optional<Format> format_named(const std::string& name) {
  if (name == "packing") return Format::packing;
  if (name == "lammps-dump") return Format::lammps_dump;
  if (name == "vtp") return Format::vtp;
  return std::nullopt;
}

namespace {

// The shortest text that reads back as v (0.015, not 0.014999999999999999), or `digits` digits.
std::string num(double v, int digits = 0) {
  char b[40];
  if (digits == 0) return std::string(b, std::to_chars(b, b + sizeof b, v).ptr);
  std::snprintf(b, sizeof b, "%.*g", digits, v);
  return b;
}

// A box size from the run table; nullopt when it is missing or not a positive number.
std::optional<double> run_length(const events::LogReader& log, const std::string& key) {
  const std::optional<double> v = log.run_number(key);
  return v && *v > 0 ? v : std::nullopt;
}

}  // namespace

ExportedState export_state(const events::LogReader& log, const StepChoice& choice) {
  const std::vector<events::SnapshotInfo> snaps = log.snapshots();
  if (snaps.empty())
    throw events::LogError(log.path() + ": no snapshots; the state at a step is rebuilt from a snapshot and the events after it");
  const std::vector<replay::TimePoint> t = replay::timeline(log);
  ExportedState x;
  x.last_step = t.back().step;  // not empty: there is a snapshot
  double max_strain = 0;
  for (const auto& p : t) max_strain = std::max(max_strain, p.strain);
  const std::string end = "its log ends at step " + std::to_string(x.last_step) + " (strain " + num(max_strain, 6) + ")";
  if (choice.strain) {
    const double e = *choice.strain;
    if (e > max_strain + 1e-12 * std::max(1.0, max_strain))
      throw ChoiceError("--strain " + num(e, 6) + " is beyond the run: " + end);
    x.requested = replay::step_at_strain(t, e);
  } else if (choice.step) {
    x.requested = *choice.step;
    if (x.requested > x.last_step)
      throw ChoiceError("--step " + std::to_string(x.requested) + " is beyond the run: " + end);
    if (x.requested < snaps.front().step)
      throw ChoiceError("--step " + std::to_string(x.requested) + " is before the log's first snapshot (step " +
                        std::to_string(snaps.front().step) + "), where the rebuilt states begin");
  } else {
    x.requested = x.last_step;
  }

  try {
    x.state = replay::state_at(log, x.requested);
  } catch (const events::LogError& e) {
    throw events::LogError(log.path() + ": " + e.what());
  }
  for (const auto& s : snaps)
    if (s.step == x.state.base_snapshot) x.positions = s;
  // The state's own step: the base snapshot's, or that of the last event applied after it.
  x.step = x.positions.step, x.strain = x.positions.strain, x.time = x.positions.time;
  for (const auto& e : log.events(x.requested)) {
    if (e.step <= x.positions.step) continue;
    ++x.events_applied;
    if (e.step >= x.step) x.step = e.step, x.strain = e.strain, x.time = e.time;
  }
  x.state.step = x.step;  // no event lies between it and the step asked for

  // Materials: the start's grains from particle_materials, each fragment its parent's (events
  // in id order: a parent is inserted, or of the start, before its fragments).
  x.materials = log.run_value(events::run_key::materials).value_or("");
  std::map<std::int64_t, std::int64_t> material = log.particle_materials();
  if (!material.empty()) {
    for (const auto& e : log.events(x.requested))
      if (e.kind == events::EventKind::fragment_insert)
        if (const auto parent = material.find(e.other); parent != material.end()) material[e.particle] = parent->second;
    for (const auto& [id, m] : material)
      if (x.state.particles.count(id)) x.material[id] = m;
  }

  // The box: the run's, or (a log without the keys) the grains' extent.
  double ext_x = 0, ext_y = 0;
  for (const auto& [id, p] : x.state.particles) ext_x = std::max(ext_x, p.x + p.radius), ext_y = std::max(ext_y, p.y + p.radius);
  x.box_x = run_length(log, events::run_key::box_x).value_or(ext_x);
  x.box_y = run_length(log, events::run_key::box_y).value_or(ext_y);
  if (!(x.positions.height > 0)) {
    double top = 0;
    for (const auto& [id, p] : x.state.particles) top = std::max(top, p.z + p.radius);
    x.positions.height = top;
  }
  return x;
}

void add_velocities(const events::LogReader& log, ExportedState& s) {
  s.velocity.clear(), s.spin.clear();
  const std::string where = "the log holds velocities only in checkpoints ([output] checkpoint_every_steps, the start "
                            "and the end)";
  if (s.positions_earlier()) {
    s.no_velocities = "the positions are of an earlier step; " + where;
    return;
  }
  const std::optional<std::string> blob = log.checkpoint_state(s.step);
  if (!blob) {
    s.no_velocities = where + ", none at step " + std::to_string(s.step);
    return;
  }
  try {
    const auto saved = Simulation::read_state_world(*blob);
    const Particles& p = saved.second.particles;
    std::map<std::int64_t, std::array<double, 3>> v, w;
    for (std::size_t q = 0; q < p.size(); ++q)
      if (s.state.particles.count(p.id[q]))
        v[p.id[q]] = {p.v[q].x(), p.v[q].y(), p.v[q].z()}, w[p.id[q]] = {p.w[q].x(), p.w[q].y(), p.w[q].z()};
    // Replay and the solver agree on who is live at a step both saw; a log where they do not is
    // one to say so about, not to half-fill an array from.
    if (v.size() != s.state.particles.size()) {
      s.no_velocities = "the checkpoint at step " + std::to_string(s.step) + " holds " + std::to_string(v.size()) + " of the " +
                        std::to_string(s.state.particles.size()) + " live grains";
      return;
    }
    s.velocity = std::move(v), s.spin = std::move(w);
  } catch (const std::exception& e) {
    s.no_velocities = "the checkpoint at step " + std::to_string(s.step) + " does not read: " + e.what();
  }
}

Packing to_packing(const ExportedState& s) {
  Packing pk;
  pk.height = s.positions.height;
  for (const auto& [id, p] : s.state.particles) {
    pk.centre.emplace_back(p.x, p.y, p.z);
    pk.radius.push_back(p.radius);
    if (!s.material.empty()) pk.material.push_back(static_cast<MaterialId>(s.material_of(id)));
  }
  return pk;
}

std::string lammps_dump(const ExportedState& s) {
  std::ostringstream o;
  o << "ITEM: TIMESTEP\n"
    << s.step << "\nITEM: NUMBER OF ATOMS\n"
    << s.state.particles.size() << "\nITEM: BOX BOUNDS ff ff ff\n"
    << "0 " << num(s.box_x) << "\n0 " << num(s.box_y) << "\n0 " << num(s.positions.height) << "\n"
    << "ITEM: ATOMS id type x y z radius status log_id\n";
  for (const auto& [id, p] : s.state.particles)
    o << id + 1 << ' ' << s.material_of(id) + 1 << ' ' << num(p.x) << ' ' << num(p.y) << ' ' << num(p.z) << ' ' << num(p.radius) << ' '
      << static_cast<int>(p.status) << ' ' << id << '\n';
  return o.str();
}

std::string vtp(const ExportedState& s) {
  replay::ExtraPointData extra;
  extra.material = &s.material;
  if (!s.velocity.empty()) extra.velocity = &s.velocity, extra.spin = &s.spin;
  return replay::particles_vtp(s.state,
                               "dem-sim export (positions of the snapshot at step " + std::to_string(s.positions.step) +
                                   (s.velocity.empty() ? "; no velocities in this file"
                                                       : "; velocity and spin of the checkpoint there, at t - dt/2") +
                                   ")",
                               extra);
}

namespace {

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  if (!out) throw std::runtime_error(p.string() + ": cannot write");
  out << text;
  out.close();
  if (!out) throw std::runtime_error(p.string() + ": could not be written to the end (is the disk full?)");
}

// One line of a packing's comments: no line breaks from a file name.
std::string one_line(std::string s) {
  std::replace(s.begin(), s.end(), '\n', ' ');
  std::replace(s.begin(), s.end(), '\r', ' ');
  return s;
}

void write_packing(const ExportedState& s, const fs::path& tmp, const std::string& log_path) {
  const Packing pk = to_packing(s);
  std::vector<std::int64_t> ids;
  for (const auto& [id, p] : s.state.particles) ids.push_back(id);
  std::vector<std::string> notes = {
      one_line("dem-sim export of " + fs::path(log_path).filename().string() + " at step " + std::to_string(s.step) +
               " (strain " + num(s.strain, 9) + ", time " + num(s.time, 9) + " s), box " + num(s.box_x, 9) + " x " +
               num(s.box_y, 9) + " m"),
      "positions of the snapshot at step " + std::to_string(s.positions.step) +
          (s.positions_earlier() ? ", with the " + std::to_string(s.events_applied) + " events after it applied" : ""),
      "the live grains in id order (# id: the log's particle id), at rest: the log holds no velocities;",
      "status (fragment, softened) and bonds are not carried over: a scene that loads this starts every grain intact"};
  if (!pk.material.empty()) {
    std::string table = s.materials;
    while (!table.empty() && table.back() == '\n') table.pop_back();
    for (std::size_t at = table.find('\n'); at != std::string::npos; at = table.find('\n', at))
      table.replace(at, 1, "; ");
    notes.push_back(one_line("the last column is the grain's material id; the run's materials: " + table));
  }
  write_packing_file(tmp.string(), pk, notes, ids);
  // As a scene would load it: a file that would not load is not left behind.
  const Packing back = read_packing_file(tmp.string(), s.box_x, s.box_y);
  if (back.centre.size() != pk.centre.size())
    throw SceneError(tmp.string() + ": read back " + std::to_string(back.centre.size()) + " grains of " +
                     std::to_string(pk.centre.size()));
}

}  // namespace

void write_export(const ExportedState& s, Format format, const std::string& out, const std::string& log_path) {
  const fs::path target(out);
  const fs::path tmp = target.string() + ".partial." + std::to_string(getpid());
  try {
    switch (format) {
      case Format::packing: write_packing(s, tmp, log_path); break;
      case Format::lammps_dump: write_text(tmp, lammps_dump(s)); break;
      case Format::vtp: write_text(tmp, vtp(s)); break;
    }
    fs::rename(tmp, target);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
}

CLI::App* add_export_command(CLI::App& app, ExportOptions& o) {
  CLI::App* cmd = app.add_subcommand(
      "export", "write the state at one step, rebuilt from a run's log, as a packing file, a LAMMPS dump or a VTK file");
  cmd->add_option("log", o.log, "the run log (SQLite)")->required();
  cmd->add_option("--format", o.format,
                  "packing (this project's text format: a scene's [sample] generator = \"file\"), lammps-dump "
                  "(LAMMPS, LIGGGHTS, OVITO) or vtp (ParaView)")
      ->required()
      ->check(CLI::IsMember(kFormatNames));
  cmd->add_option("--out", o.out, "the file to write (written whole or not at all)")->required();
  CLI::Validator step_number(
      [](std::string& text) -> std::string {
        if (text == "last") return std::string();
        const bool digits = !text.empty() && text.size() < 19 &&
                            std::all_of(text.begin(), text.end(), [](unsigned char c) { return std::isdigit(c); });
        return digits ? std::string() : "expected a step number (0 or more) or 'last', got " + text;
      },
      "STEP|last");
  auto* step = cmd->add_option("--step", o.step,
                               "the step, or 'last' (the default): the state at the last snapshot or event at or "
                               "before it")
                   ->check(step_number);
  cmd->add_option("--strain", o.strain,
                  "instead of --step: the state at the last recorded step at or below this axial strain [-]")
      ->check(events::within(0, 1))
      ->excludes(step);
  cmd->add_flag("--force", o.force, "overwrite an existing file");
  return cmd;
}

int run_export_command(const ExportOptions& o) {
  try {
    const Format format = *format_named(o.format);  // CLI11 checked it
    StepChoice choice;
    if (o.strain >= 0) choice.strain = o.strain;
    else if (!o.step.empty() && o.step != "last") choice.step = std::stoll(o.step);
    events::LogReader log(o.log);
    // The target before the work: refused without --force, never a folder, a device or the log.
    const fs::path out(o.out);
    std::error_code ec;
    if (fs::exists(out, ec)) {
      if (fs::equivalent(out, o.log, ec)) throw ChoiceError("--out " + o.out + " is the log itself");
      if (!o.force) throw ChoiceError("--out " + o.out + " already exists; pass --force to overwrite it");
      if (!fs::is_regular_file(out)) throw ChoiceError("--out " + o.out + " is not a regular file; --force replaces only one");
    }
    const fs::path dir = out.parent_path().empty() ? fs::path(".") : out.parent_path();
    if (!fs::is_directory(dir, ec)) throw ChoiceError("--out " + o.out + ": the folder " + dir.string() + " does not exist");
    log.check_integrity();
    if (log.incomplete())
      std::cerr << "dem-sim: note: " << o.log << " is from a run that did not finish; exporting from what was committed\n";
    ExportedState x = export_state(log, choice);
    if (format == Format::vtp) add_velocities(log, x);
    write_export(x, format, o.out, o.log);

    std::cout << "written: " << o.out << " (" << o.format << ", " << x.state.particles.size() << " particles";
    if (!x.state.bonds.empty())
      std::cout << (format == Format::vtp ? ", " : "; its ") << x.state.bonds.size()
                << (format == Format::vtp ? " live bonds as lines" : " live bonds are not in this format");
    std::cout << ")\n"
              << "step: " << x.step << " (strain " << num(x.strain, 6) << ", time " << num(x.time, 6) << " s)";
    if (choice.strain) std::cout << ", the recorded step that shows strain " << num(*choice.strain, 6);
    if (x.requested != x.step)
      std::cout << ", the last snapshot or event at or before step " << x.requested;
    std::cout << "\npositions: of the snapshot at step " << x.positions.step << " (strain " << num(x.positions.strain, 6)
              << ")";
    if (x.positions_earlier()) std::cout << ", with the " << x.events_applied << " events after it applied";
    std::cout << "\n";
    if (format == Format::vtp)
      std::cout << "velocities: " << (x.velocity.empty() ? "none in the file (" + x.no_velocities + ")"
                                                        : "of the checkpoint at step " + std::to_string(x.step) +
                                                              " (central differences: at t - dt/2)")
                << "\n";
    if (x.positions_earlier())
      std::cerr << "dem-sim: note: the grains stand where they were at step " << x.positions.step
                << ", the latest snapshot at or before step " << x.step
                << " (the events after it decide who is live and place the fragments); [output] "
                   "snapshot_every_steps or snapshot_every_strain in the scene writes more snapshots\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "dem-sim: " << e.what() << "\n";
    return 2;
  }
}

}  // namespace dem::log_export
