// Fuzzes the log reader with arbitrary files: every reader call must return rows or throw
// LogError (a damaged or foreign file), never crash. Seed it with a real log (scripts/fuzz).
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <string>

#include "log_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path = "/tmp/dem-fuzz-log-" + std::to_string(getpid()) + ".db";
  for (const char* s : {"", "-wal", "-shm"}) std::remove((path + s).c_str());
  {
    std::ofstream out(path, std::ios::binary);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    dem::events::LogReader log(path);
    (void)log.run();
    (void)log.incomplete();
    (void)log.macro();
    (void)log.events();
    (void)log.events(std::int64_t{10});
    int n = 0;
    for (const auto& s : log.snapshots()) {
      if (++n > 4) break;
      (void)log.snapshot_particles(s.step);
      (void)log.snapshot_contacts(s.step);
      (void)log.snapshot_bonds(s.step);
    }
    for (const auto& [step, time] : log.checkpoints()) (void)log.checkpoint_state(step);
  } catch (const dem::events::LogError&) {
  }
  return 0;
}
