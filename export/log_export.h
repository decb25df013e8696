// dem-sim export: the state at one step of a run, rebuilt from its log alone (replay's state_at:
// the latest snapshot at or before the step plus the events after it), written as a packing file
// a scene's [sample] loads (a restart into another scene), a LAMMPS dump (LAMMPS, LIGGGHTS,
// OVITO) or a VTK PolyData file (ParaView). A folder of its own because it needs both replay (the
// state) and sim (the packing format, whose one writer is sim's); only the dem-sim command links
// it, so neither the solver library nor replay depends on the other.
#pragma once
#include <CLI/CLI.hpp>
#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "log_reader.h"
#include "replay_state.h"
#include "sample/packing.h"

namespace dem::log_export {

enum class Format { packing, lammps_dump, vtp };
inline const std::vector<std::string> kFormatNames = {"packing", "lammps-dump", "vtp"};  // as --format takes them
std::optional<Format> format_named(const std::string& name);

// A step or strain the log cannot show (beyond the run): the message names the option.
struct ChoiceError : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

// Which step: --step N, --strain E, or neither (the last step the log recorded).
struct StepChoice {
  std::optional<std::int64_t> step;
  std::optional<double> strain;
};

struct ExportedState {
  std::int64_t requested = 0;   // the step asked for (--strain: the recorded step that shows it)
  // The state's own step: the last one at or before `requested` with a snapshot or an event.
  // Nothing changes who is live between it and `requested`, so the file says this step.
  std::int64_t step = 0;
  double strain = 0, time = 0;  // of `step` [-], [s]
  events::SnapshotInfo positions;  // the snapshot the positions come from (its step <= step)
  std::size_t events_applied = 0;  // events after that snapshot, up to `step`
  std::int64_t last_step = 0;      // the last step the log recorded
  double box_x = 0, box_y = 0;     // [m] run.box_x, run.box_y (or the grains' extent, if absent)
  replay::ReplayState state;       // state.step == step; particles in id order
  // Material id of the live particles not of material 0 (particle_materials, a fragment its
  // parent's); empty for a one-material run.
  std::map<std::int64_t, std::int64_t> material;
  std::string materials;  // run.materials: the material table, one line per material
  // Velocities [m/s] and spins [rad/s] of every live grain, by id, when the log holds them for
  // `step` (add_velocities: a checkpoint at it; snapshots hold none); else empty, and
  // `no_velocities` says why.
  std::map<std::int64_t, std::array<double, 3>> velocity, spin;
  std::string no_velocities;
  std::int64_t material_of(std::int64_t id) const {
    const auto m = material.find(id);
    return m == material.end() ? 0 : m->second;
  }
  bool positions_earlier() const { return positions.step < step; }
};

// Throws ChoiceError for a step or strain beyond the run, LogError for a log replay cannot read.
ExportedState export_state(const events::LogReader& log, const StepChoice& choice);

// Fills s.velocity and s.spin from the checkpoint at s.step, if there is one and the positions
// are of that step too (a checkpoint and a snapshot at one step hold the same positions; the
// velocities are the solver's, central differences' half step before: t - dt/2). Else, or if the
// checkpoint does not read (another build's format), leaves them empty with the reason.
void add_velocities(const events::LogReader& log, ExportedState& s);

// The live grains in id order, at rest (snapshots hold no velocities), with their materials
// (when any is not 0), H0 the platen height of the positions' snapshot.
Packing to_packing(const ExportedState& s);
// ITEM: TIMESTEP / NUMBER OF ATOMS / BOX BOUNDS ff ff ff / ATOMS id type x y z radius status
// log_id; SI units; id = the log's particle id + 1 (LAMMPS ids start at 1), type = material + 1.
std::string lammps_dump(const ExportedState& s);
// replay's particles file: points with radius, status, id, crushed and material arrays (and
// velocity and spin when s has them), bonds as lines.
std::string vtp(const ExportedState& s);

// Writes `out` whole or not at all: into OUT.partial.<pid> beside it, renamed to OUT only once
// complete (a packing is read back first, as a scene would load it). Throws std::runtime_error
// (SceneError for the packing) with the reason; the partial file is removed.
void write_export(const ExportedState& s, Format format, const std::string& out, const std::string& log_path);

// The `dem-sim export` subcommand: its options, and running it (prints what it wrote on stdout,
// notes and errors on stderr; returns the exit status: 0 written, 2 anything else, nothing written).
struct ExportOptions {
  std::string log, out, format, step;
  double strain = -1;
  bool force = false;
};
CLI::App* add_export_command(CLI::App& app, ExportOptions& options);
int run_export_command(const ExportOptions& options);

}  // namespace dem::log_export
