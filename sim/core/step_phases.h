// Wall time of each stage of the step, summed over steps: what dem-bench prints to show where a
// step's time goes. Off (no PhaseTimes given) it costs one test per stage.
#pragma once
#include <array>
#include <chrono>

namespace dem {

// The stages of Simulation::step (core/simulation.h), plus the rebuilds a change of the
// particle set makes (sort and neighbour list) apart from the checks that asked for them.
enum class StepPhase { contacts, forces, integrate, checks, changes, rebuild, count };
inline constexpr const char* kStepPhaseNames[] = {"contacts", "forces", "integrate", "checks", "changes", "rebuild"};

struct PhaseTimes {
  std::array<double, static_cast<int>(StepPhase::count)> seconds{};  // [s] per stage
  double total() const {
    double t = 0;
    for (double s : seconds) t += s;
    return t;
  }
};

// Laps a step's stages into `times` (nothing when null).
class PhaseClock {
 public:
  using Clock = std::chrono::steady_clock;
  explicit PhaseClock(PhaseTimes* times) : times_(times) {
    if (times_) last_ = Clock::now();
  }
  // The time since the last lap (or the start) goes to `phase`.
  void lap(StepPhase phase) {
    if (!times_) return;
    const Clock::time_point now = Clock::now();
    times_->seconds[static_cast<int>(phase)] += std::chrono::duration<double>(now - last_).count();
    last_ = now;
  }

 private:
  PhaseTimes* times_;
  Clock::time_point last_;
};

}  // namespace dem
