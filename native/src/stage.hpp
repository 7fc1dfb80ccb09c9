#pragma once
// A stage of a run: the caller hears it start and end (and may stop the run there), it is timed,
// and whatever escapes it is named by what it was doing (errors.hpp).
#include <rilievo/relief.hpp>

#include <chrono>
#include <string>
#include <vector>

namespace rilievo {

// What a stage does, as messages say it: "solving the attachment" for "solve".
std::string stage_activity(const std::string& stage);

// Tells `progress` that `stage` starts, runs `work`, appends its wall time to `seconds` and tells
// `progress` it ended. Throws Cancelled when `progress` returns false at either boundary; what
// escapes `work` comes out named by the stage (rethrow_named), `needed_bytes` the run's estimate.
template <typename Work>
void run_stage(const std::string& stage, const ProgressFn& progress, double needed_bytes,
               std::vector<StageTime>& seconds, Work&& work) {
  if (progress && !progress({stage, std::nullopt})) throw Cancelled("before " + stage_activity(stage));
  const auto begin = std::chrono::steady_clock::now();
  try {
    work();
  } catch (...) {
    rethrow_named(stage_activity(stage), needed_bytes);
  }
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  seconds.push_back({stage, elapsed});
  if (progress && !progress({stage, elapsed})) throw Cancelled("after " + stage_activity(stage));
}

}  // namespace rilievo
