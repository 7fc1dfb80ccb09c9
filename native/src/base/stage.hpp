#pragma once
// A stage of a run: the caller hears it start and end (and may stop the run there), it is timed,
// and whatever escapes it is named by what it was doing (errors.hpp).
#include <rilievo/relief.hpp>
#include <rilievo/resources.hpp>

#include <algorithm>
#include <chrono>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace rilievo {

// What a stage does, as messages say it: "solving the attachment" for "solve".
std::string stage_activity(const std::string& stage);

// What a long stage calls on its way: `step` ("meshing") and how far through the stage it is,
// 0 to 1. Throws Cancelled when the run is to stop. Called on the stage's own thread only.
using StepFn = std::function<void(const char* step, double fraction)>;

// The StepFn that tells `progress` of `stage`'s steps: each new step, the end of each, and
// otherwise at most ten times a second. Without `progress`, it does nothing.
StepFn stage_steps(const std::string& stage, const ProgressFn& progress);

// Times a stage's steps as they pass through it: each step's wall time, from when it was first
// told to when the next was (the last's, to `finish`), for the report.
class StepClock {
 public:
  explicit StepClock(StepFn step);
  // Tells the clock's step, timing each new step name.
  StepFn step();
  std::vector<StageTime> finish();

 private:
  struct Times;
  std::shared_ptr<Times> times_;
};

// A part of a stage as a StepFn of its own: its fractions 0 to 1 are the stage's `from` to `to`.
StepFn step_range(const StepFn& step, double from, double to);

// Tells `progress` that `stage` starts, runs `work`, adds its wall time and what it left resident
// to `seconds` (to the stage's entry where it ran before in the run, else as a new one) and tells
// `progress` it ended.
// Throws Cancelled when `progress` returns false at either boundary; what escapes `work` comes out
// named by the stage (rethrow_named), `needed_bytes` the run's estimate.
template <typename Work>
void run_stage(const std::string& stage, const ProgressFn& progress, double needed_bytes,
               std::vector<StageTime>& seconds, Work&& work) {
  if (progress && !progress({stage, std::nullopt, std::nullopt, {}})) throw Cancelled("before " + stage_activity(stage));
  const auto begin = std::chrono::steady_clock::now();
  const double resident_before = resident_memory_bytes();
  try {
    work();
  } catch (...) {
    rethrow_named(stage_activity(stage), needed_bytes);
  }
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  const double resident = resident_memory_bytes();
  const auto same = std::find_if(seconds.begin(), seconds.end(), [&](const StageTime& s) { return s.stage == stage; });
  if (same != seconds.end()) {
    same->seconds += elapsed;
    same->resident_bytes = resident;
    same->kept_bytes += resident - resident_before;
  } else {
    seconds.push_back({stage, elapsed, resident, resident - resident_before});
  }
  if (progress && !progress({stage, elapsed, std::nullopt, {}})) throw Cancelled("after " + stage_activity(stage));
}

}  // namespace rilievo
