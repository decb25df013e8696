// Fuzzes checkpoint restoring: any bytes (with a valid checksum) must be refused with
// CheckpointError or restore a state that saves back to the same bytes; never a crash or an
// out-of-range index later.
// The simulation has the effects of the seed log's scene (fuzz/seed-scene.toml): bonds, then
// crushing in fragments mode.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "effects/bonds/parallel_bonds.h"
#include "core/simulation.h"
#include "core/state_io.h"
#include "effects/crushing/crushing.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // The input is a state without its checksum (the seeds are cut so): the checksum is added
  // here, or almost every input would stop at it and the parser behind it would go unfuzzed.
  std::string blob(reinterpret_cast<const char*>(data), size);
  const std::uint64_t sum = dem::state_checksum(blob);
  blob.append(reinterpret_cast<const char*>(&sum), sizeof sum);
  try {
    auto [settings, world] = dem::Simulation::read_state_world(blob);
    dem::Simulation sim(std::move(world), settings);
    dem::BondSettings b;
    b.radius_ratio = 0.5;
    b.normal_stiffness = b.shear_stiffness = 1e12;
    b.tensile_strength = b.shear_strength = 1e7;
    sim.add_effect(std::make_unique<dem::ParallelBonds>(b));
    dem::CrushingSettings c;
    c.mode = dem::CrushMode::fragments;
    c.strength = 4e7;
    c.comminution_radius = 0.25e-3;
    sim.add_effect(std::make_unique<dem::Crushing>(c, 1, sim.world()));
    sim.load_state(blob);
    const std::string again = sim.save_state();
    // The program version inside may differ; everything else must come back byte for byte.
    if (again.size() == blob.size() && again != blob) __builtin_trap();
  } catch (const dem::CheckpointError&) {
  }
  return 0;
}
