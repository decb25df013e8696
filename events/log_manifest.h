// The run log's shape, declared once (as rr's trace schema and Box2D's recording manifest):
// each table's columns with their SQL declaration, unit and meaning, and each run key with who
// writes it and what it means. The DDL, the INSERTs, the SELECTs, the run-key constants and
// docs/SCHEMA.md's tables (checked by tests/test_log_schema.cpp) all follow from these lists.
#pragma once
#include <span>
#include <string_view>

#include "event_kinds.h"

namespace dem::events {

// Bump on any incompatible change; readers refuse other versions. Adding a table is not one:
// `checkpoints` came within version 1, and readers take a missing table as empty.
inline constexpr int kSchemaVersion = 1;

struct Column {
  std::string_view name;
  std::string_view sql;      // the declaration after the name in the DDL: "REAL", "INTEGER NOT NULL"
  std::string_view unit;     // SI unit; "" for none
  std::string_view meaning;  // docs/SCHEMA.md's text (markdown)
};

struct Table {
  std::string_view name;
  std::span<const Column> columns;  // the order of the DDL, of every INSERT and every SELECT
  std::string_view key;             // a primary key of several columns, "PRIMARY KEY(step, id)"; "" if none
  bool without_rowid;
  bool added_within_version;        // may be missing from a version-1 log: readers take it as empty
};

// One list per table: X(name, SQL declaration, unit, meaning). Each gives the table's Column
// array (kEventsColumns, ...) and an enum of its column positions (col::event::step, ...) that
// the writer binds and the reader reads by (DEM_LOG_TABLE_COLUMNS below).
#define DEM_LOG_RUN_COLUMNS(X)                                     \
  X(key, "TEXT PRIMARY KEY", "", "one of the run keys below")      \
  X(value, "TEXT", "", "its value, as text")

inline constexpr std::string_view kWhere = "where: grain centre (crush, insert, remove, soften) or bond centre";
#define DEM_LOG_EVENTS_COLUMNS(X)                                                                                \
  X(id, "INTEGER PRIMARY KEY", "", "INTEGER PRIMARY KEY; increasing in order of occurrence")                     \
  X(step, "INTEGER NOT NULL", "", "time step at which it happened")                                              \
  X(time, "REAL", "s", "simulated time")                                                                        \
  X(strain, "REAL", "", "axial strain at that moment")                                                          \
  X(kind, "TEXT NOT NULL", "",                                                                                   \
    "`crush`, `bond_break`, `fragment_insert`, `particle_remove`, `stiffness_reduce`")                          \
  X(particle, "INTEGER", "",                                                                                     \
    "the particle id (for a bond: the lower id of its two grains; for a fragment: the new id)")                  \
  X(other, "INTEGER", "", "bond: the higher id; fragment: the parent id; −1 when none")                          \
  X(x, "REAL", "m", kWhere)                                                                                     \
  X(y, "REAL", "m", kWhere)                                                                                     \
  X(z, "REAL", "m", kWhere)                                                                                     \
  X(radius, "REAL", "m", "the particle's radius (bond: the bond radius)")                                       \
  X(value, "REAL", "per kind",                                                                                   \
    "crush: characteristic stress σ_ch = F_max / D² [Pa]; bond_break: the stress that broke it [Pa]; "          \
    "stiffness_reduce: what the ball kn, ks were divided by (the soften factor f, or 2f - 1 with "              \
    "`soften_divides = \"contact\"`)")                                                                            \
  X(force, "REAL", "N",                                                                                          \
    "crush: F_max, the largest normal contact force on the grain; bond_break: the bond's normal force")         \
  X(mass, "REAL", "kg", "crush, particle_remove, fragment_insert: the particle's mass")                          \
  X(mode, "TEXT", "",                                                                                            \
    "bond_break: `tension`, `shear`, `compression`, or `soften` (deleted by a soften crush); crush: `remove`, "  \
    "`fragments` or `soften`; NULL otherwise")

inline constexpr std::string_view kSideStress = "mean of the two x (resp. y) side walls' force / wall area";
#define DEM_LOG_MACRO_COLUMNS(X)                                                  \
  X(step, "INTEGER PRIMARY KEY", "", "PRIMARY KEY")                               \
  X(time, "REAL", "s", "simulated time")                                         \
  X(strain, "REAL", "", "axial strain")                                          \
  X(stress_zz, "REAL", "Pa", "top platen force / platen area")                   \
  X(stress_xx, "REAL", "Pa", kSideStress)                                        \
  X(stress_yy, "REAL", "Pa", kSideStress)                                        \
  X(porosity, "REAL", "", "void volume / box volume between the platens")       \
  X(particles, "INTEGER", "", "live particles")                                  \
  X(contacts, "INTEGER", "", "touching grain–grain contacts")                    \
  X(bonds, "INTEGER", "", "live parallel bonds")                                 \
  X(kinetic_energy, "REAL", "J", "translational + rotational")                   \
  X(stress_zz_bottom, "REAL", "Pa", "bottom platen force / platen area")         \
  X(coordination, "REAL", "", "2 · contacts / particles")                        \
  X(height, "REAL", "m", "platen separation H")                                  \
  X(dt, "REAL", "s", "time step in force")

#define DEM_LOG_SNAPSHOTS_COLUMNS(X)                   \
  X(step, "INTEGER PRIMARY KEY", "", "PRIMARY KEY")    \
  X(time, "REAL", "s", "simulated time")              \
  X(strain, "REAL", "", "axial strain")               \
  X(height, "REAL", "m", "platen separation H")       \
  X(particles, "INTEGER", "", "live particles")

inline constexpr std::string_view kCentre = "centre";
#define DEM_LOG_SNAPSHOT_PARTICLES_COLUMNS(X)                                                              \
  X(step, "INTEGER NOT NULL", "", "the snapshot's step")                                                   \
  X(id, "INTEGER NOT NULL", "", "particle id")                                                             \
  X(x, "REAL", "m", kCentre)                                                                               \
  X(y, "REAL", "m", kCentre)                                                                               \
  X(z, "REAL", "m", kCentre)                                                                               \
  X(radius, "REAL", "m", "radius")                                                                         \
  X(status, "INTEGER", "", "0 = intact, 1 = fragment, 2 = softened")                                       \
  X(fmax, "REAL", "N",                                                                                     \
    "the largest normal contact force on it at that step (walls included), for the force statistics "     \
    "(paper Fig. 9)")

inline constexpr std::string_view kPairIds = "the two grains' ids, `a < b`";
#define DEM_LOG_SNAPSHOT_CONTACTS_COLUMNS(X)                                \
  X(step, "INTEGER NOT NULL", "", "the snapshot's step")                    \
  X(a, "INTEGER NOT NULL", "", kPairIds)                                    \
  X(b, "INTEGER NOT NULL", "", kPairIds)                                    \
  X(fn, "REAL", "N", "its normal force (positive in compression)")

#define DEM_LOG_SNAPSHOT_BONDS_COLUMNS(X)                \
  X(step, "INTEGER NOT NULL", "", "the snapshot's step") \
  X(a, "INTEGER NOT NULL", "", kPairIds)                 \
  X(b, "INTEGER NOT NULL", "", kPairIds)

#define DEM_LOG_CHECKPOINTS_COLUMNS(X)                                          \
  X(step, "INTEGER PRIMARY KEY", "", "the step after which it was saved")       \
  X(time, "REAL", "s", "simulated time")                                       \
  X(state, "BLOB NOT NULL", "", "the solver's complete state (layout below)")

#define DEM_LOG_PARTICLE_MATERIALS_COLUMNS(X)                                                          \
  X(id, "INTEGER PRIMARY KEY", "", "the id of a grain of the start whose material is not 0")           \
  X(material, "INTEGER NOT NULL", "",                                                                 \
    "its material id (`run.materials`); a grain not listed is of material 0, a fragment of its parent's")

// Each table's Column array and its column positions: the index in the array, in its SELECT,
// and (plus one) its INSERT parameter ?N.
#define DEM_LOG_COLUMN_ROW(name, sql, unit, meaning) Column{#name, sql, unit, meaning},
#define DEM_LOG_COLUMN_ENUM(name, sql, unit, meaning) name,
#define DEM_LOG_TABLE_COLUMNS(array, positions, COLUMNS)             \
  inline constexpr Column array[] = {COLUMNS(DEM_LOG_COLUMN_ROW)}; \
  namespace col::positions {                                        \
  enum : int { COLUMNS(DEM_LOG_COLUMN_ENUM) };                      \
  }
DEM_LOG_TABLE_COLUMNS(kRunColumns, run, DEM_LOG_RUN_COLUMNS)
DEM_LOG_TABLE_COLUMNS(kEventsColumns, event, DEM_LOG_EVENTS_COLUMNS)
DEM_LOG_TABLE_COLUMNS(kMacroColumns, macro, DEM_LOG_MACRO_COLUMNS)
DEM_LOG_TABLE_COLUMNS(kSnapshotsColumns, snapshot, DEM_LOG_SNAPSHOTS_COLUMNS)
DEM_LOG_TABLE_COLUMNS(kSnapshotParticlesColumns, snapshot_particle, DEM_LOG_SNAPSHOT_PARTICLES_COLUMNS)
DEM_LOG_TABLE_COLUMNS(kSnapshotContactsColumns, snapshot_contact, DEM_LOG_SNAPSHOT_CONTACTS_COLUMNS)
DEM_LOG_TABLE_COLUMNS(kSnapshotBondsColumns, snapshot_bond, DEM_LOG_SNAPSHOT_BONDS_COLUMNS)
DEM_LOG_TABLE_COLUMNS(kCheckpointsColumns, checkpoint, DEM_LOG_CHECKPOINTS_COLUMNS)
DEM_LOG_TABLE_COLUMNS(kParticleMaterialsColumns, particle_material, DEM_LOG_PARTICLE_MATERIALS_COLUMNS)

// The tables, in the order the DDL creates them.
inline constexpr Table kRunTable{"run", kRunColumns, "", false, false};
inline constexpr Table kEventsTable{"events", kEventsColumns, "", false, false};
inline constexpr Table kMacroTable{"macro", kMacroColumns, "", false, false};
inline constexpr Table kSnapshotsTable{"snapshots", kSnapshotsColumns, "", false, false};
inline constexpr Table kSnapshotParticlesTable{"snapshot_particles", kSnapshotParticlesColumns,
                                               "PRIMARY KEY(step, id)", true, false};
inline constexpr Table kSnapshotContactsTable{"snapshot_contacts", kSnapshotContactsColumns,
                                              "PRIMARY KEY(step, a, b)", true, false};
inline constexpr Table kSnapshotBondsTable{"snapshot_bonds", kSnapshotBondsColumns, "PRIMARY KEY(step, a, b)",
                                           true, false};
inline constexpr Table kCheckpointsTable{"checkpoints", kCheckpointsColumns, "", false, true};
inline constexpr Table kParticleMaterialsTable{"particle_materials", kParticleMaterialsColumns, "", false, true};
inline constexpr const Table* kTables[] = {&kRunTable,          &kEventsTable,           &kMacroTable,
                                           &kSnapshotsTable,    &kSnapshotParticlesTable, &kSnapshotContactsTable,
                                           &kSnapshotBondsTable, &kCheckpointsTable,     &kParticleMaterialsTable};

struct Index {
  std::string_view name;
  const Table* table;
  std::string_view columns;  // "kind, step"
};
inline constexpr Index kIndexes[] = {{"events_kind_step", &kEventsTable, "kind, step"}};

// The run table's keys, in docs/SCHEMA.md's order: X(name, written by, meaning). Each gives a
// constant run_key::name ("name") for the code that writes or reads it, and a row of kRunKeys.
// Who writes: "log" (LogWriter, when it creates the log), "start"/"end" (dem-sim run, at the
// start or the end of the run; in parentheses the effect or setting a fact belongs to),
// "resume" (dem-sim resume).
#define DEM_LOG_RUN_KEYS(X)                                                                                      \
  X(schema_version, "log", "integer, the log layout version (1)")                                                \
  X(status, "log, end, resume", "`running` (in progress or killed), `completed`, or `stopped: <reason>`")        \
  X(program_version, "start",                                                                                     \
    "dem-sim version and the commit it was built from, e.g. `0.1.0 (ec0ae6f4ccf9)` (`-dirty`: with uncommitted " \
    "changes); `--version` prints the same")                                                                      \
  X(scene, "start", "the scene file's TOML text, as run")                                                         \
  X(scene_path, "start", "the path the scene file was read from, as given (resume's messages name it)")           \
  X(seed, "start", "random seed (integer)")                                                                       \
  X(threads, "start", "threads used")                                                                             \
  X(ranks, "start", "MPI ranks the run was split across (`mpirun -np`); absent: one process")                     \
  X(effects, "start",                                                                                             \
    "comma-separated list of the active effects, e.g. `contacts,damping,loading,bonds,crushing(fragments)`")      \
  X(sample, "start",                                                                                              \
    "how the sample was made: `packing file <path>`, or the generator with its grains, porosity or column "     \
    "and seed")                                                                                                   \
  X(particles_initial, "start", "grains at the start")                                                            \
  X(materials, "start",                                                                                           \
    "the material table, a line per material: `id (name): density <kg/m^3> kg/m^3, kn <N/m> N/m, ks <N/m> N/m, " \
    "friction <->`; 0 is `[material]`, the others `[[materials]]` (grains: `particle_materials`)")                \
  X(dt, "start", "nominal time step [s] (the step in force at any time is `macro.dt`)")                          \
  X(dt_reason, "start",                                                                                           \
    "why: the critical step and the particle that sets it (its mass and stiffness sums), as `dem-sim check` "    \
    "prints it")                                                                                                  \
  X(box_x, "start", "lateral box size [m]")                                                                       \
  X(box_y, "start", "lateral box size [m]")                                                                       \
  X(H0, "start", "initial platen separation [m]")                                                                 \
  X(platen_velocity, "start", "speed of the top platen relative to the bottom one [m/s]")                        \
  X(bottom_platen_velocity, "start",                                                                              \
    "upward speed of the bottom platen [m/s]: 0, or half platen_velocity when both platens move "                 \
    "(loading.platens = \"both\")")                                                                               \
  X(mean_diameter, "start", "mean grain diameter of the initial sample [m]")                                      \
  X(checkpoint_every_steps, "start", "interval of the checkpoints (0: none)")                                     \
  X(started_at, "start", "wall-clock time (ISO 8601)")                                                            \
  X(bonds_installed, "start (bonds)", "parallel bonds installed at the start (absent when bonds are off)")        \
  X(bonds_per_grain, "start (bonds)", "`bonds_installed` / all grains")                                           \
  X(bonded_zone_grains, "start (bonds)", "grains outside the unbonded end zones")                                 \
  X(bonds_per_bonded_zone_grain, "start (bonds)",                                                                 \
    "`bonds_installed` / `bonded_zone_grains` (the paper's \"2.9 bonds per grain\")")                            \
  X(bonds_install_gap_m, "start (bonds)",                                                                         \
    "the install gap used [m]: `[bonds] install_gap_m`, or the one `target_bonds` needed")                       \
  X(bonds_install_gap_per_mean_radius, "start (bonds)", "that gap over the mean grain radius")                    \
  X(bondable_pairs_within, "start (bonds)",                                                                       \
    "pairs outside the end zones within gaps of 0, 0.25, 0.5, 1, 2, 5, 10 % of the mean radius, as `gap/mean " \
    "radius: pairs, ...`")                                                                                       \
  X(crushing_mode, "start (crushing)", "`remove`, `fragments` or `soften` (absent when crushing is off)")        \
  X(crushing_strength_Pa, "start (crushing)", "`[crushing] strength_Pa`: σ_crush or the Weibull scale [Pa]")     \
  X(crushing_strength_law, "start (crushing)", "`uniform` or `weibull`")                                          \
  X(crushing_weibull_modulus, "start (crushing)", "the Weibull modulus (Weibull only)")                           \
  X(crushing_weibull_reference_diameter_m, "start (crushing)", "the Weibull reference diameter [m] (Weibull only)") \
  X(crushing_soften_factor, "start (crushing)", "what kn, ks are divided by (soften only)")                       \
  X(crushing_soften_divides, "start (crushing)", "ball or contact: which stiffness the factor divides (soften only)") \
  X(crushing_soften_bonds, "start (crushing)", "delete or keep: the softened grain's bonds (soften only)")          \
  X(crushing_comminution_radius_m, "start (crushing)", "grains of a smaller radius never break [m]")             \
  X(crushing_no_crush_end_zone_m, "start (crushing)", "depth of the end zones where grains never crush [m]")     \
  X(crushing_end_zone_grains, "start (crushing)", "grains in those zones")                                        \
  X(steps, "end", "the last step of the run")                                                                     \
  X(neighbour_builds, "end",                                                                                      \
    "Verlet list builds over the run (one whenever a particle gets half the skin from where the list was "      \
    "built, and at a change of the particle set that is not a local update); a count near `steps` means the "  \
    "skin is small for the particles' speeds")                                                                                          \
  X(neighbour_local_updates, "end",                                                                               \
    "Verlet list updates around crushed grains instead of a build (neighbour.local_updates), over the run")       \
  X(crushing_crushes, "end (crushing)", "crushes over the run")                                                   \
  X(crushing_fragments_inserted, "end (crushing)", "fragments inserted")                                          \
  X(crushing_dust_mass_kg, "end (crushing)", "mass that left as dust [kg]")                                       \
  X(crushing_dust_volume_m3, "end (crushing)", "solid volume of the dust [m³]")                                   \
  X(mass_scaled_particles, "end (mass scaling)",                                                                  \
    "particles whose inertial mass is above their true mass at the end (`[timestep] mass_scaling`)")            \
  X(mass_scaling_added_fraction, "end (mass scaling)",                                                            \
    "the inertial mass added, over the true mass of all particles, at the end")                                  \
  X(mpi_bytes_per_step, "end (MPI)",                                                                              \
    "bytes all ranks sent a step, over the run: ghosts, wall forces, reductions, migrations and the "             \
    "log's gathers")                                                                                              \
  X(mpi_messages_per_step, "end (MPI)",                                                                           \
    "messages (point to point, and each collective once) a rank took part in a step, the busiest "                \
    "rank's")                                                                                                     \
  X(mpi_migrations, "end (MPI)", "grains that changed rank at neighbour rebuilds, over the run")                  \
  X(mpi_grains_per_rank, "end (MPI)",                                                                             \
    "owned grains of the emptiest and the fullest rank, and ghosts of the rank with most, at the end: "           \
    "`min-max, ghosts`")                                                                                          \
  X(mpi_rebalances, "end (MPI)",                                                                                  \
    "times the cuts between the ranks' slabs moved to even out their grain counts, over the run")                \
  X(wall_seconds, "end", "wall-clock seconds the run took (this session's part of it, after a resume)")           \
  X(ended_at, "end", "wall-clock time (ISO 8601)")                                                                \
  X(resumes, "resume", "how often `dem-sim resume` continued it (absent: never)")                                 \
  X(resumed_from_step, "resume", "the checkpoint the last resume started from")                                   \
  X(resumed_at, "resume", "wall-clock time of the last resume")                                                   \
  X(resumed_threads, "resume", "threads of the last resume, when not the run's own `threads`")                    \
  X(resumed_ranks, "resume", "MPI ranks of the last resume, when not the run's own `ranks` (absent: one process)")

struct RunKey {
  std::string_view name;
  std::string_view written_by;
  std::string_view meaning;
};
#define DEM_LOG_RUN_KEY_ROW(name, by, meaning) RunKey{#name, by, meaning},
inline constexpr RunKey kRunKeys[] = {DEM_LOG_RUN_KEYS(DEM_LOG_RUN_KEY_ROW)};

constexpr bool is_run_key(std::string_view name) {
  for (const RunKey& k : kRunKeys)
    if (k.name == name) return true;
  return false;
}

// run_key::H0 is "H0": writers and readers name a key only through these.
namespace run_key {
#define DEM_LOG_RUN_KEY_NAME(name, by, meaning) inline constexpr char name[] = #name;
DEM_LOG_RUN_KEYS(DEM_LOG_RUN_KEY_NAME)
#undef DEM_LOG_RUN_KEY_NAME
}  // namespace run_key

#undef DEM_LOG_RUN_KEY_ROW
#undef DEM_LOG_RUN_KEYS
#undef DEM_LOG_COLUMN_ROW
#undef DEM_LOG_COLUMN_ENUM
#undef DEM_LOG_TABLE_COLUMNS
#undef DEM_LOG_RUN_COLUMNS
#undef DEM_LOG_EVENTS_COLUMNS
#undef DEM_LOG_MACRO_COLUMNS
#undef DEM_LOG_SNAPSHOTS_COLUMNS
#undef DEM_LOG_SNAPSHOT_PARTICLES_COLUMNS
#undef DEM_LOG_SNAPSHOT_CONTACTS_COLUMNS
#undef DEM_LOG_SNAPSHOT_BONDS_COLUMNS
#undef DEM_LOG_CHECKPOINTS_COLUMNS
#undef DEM_LOG_PARTICLE_MATERIALS_COLUMNS

}  // namespace dem::events
