#include "base/stage.hpp"

#include <algorithm>
#include <map>
#include <memory>

namespace rilievo {

std::string stage_activity(const std::string& stage) {
  static const std::map<std::string, std::string> activities = {
      {"frame", "setting up the relief frame"},
      {"locate", "locating the model"},
      {"handles", "taking the given handles"},
      {"back_handles", "selecting back handles"},
      {"attach", "choosing attaching points"},
      {"connect", "finding connection handles"},
      {"targets", "computing the handles' targets"},
      {"enhance", "enhancing detail"},
      {"solve", "solving the attachment"},
      {"ams", "fitting the normals (ams)"},
      {"quality", "measuring quality"},
      {"plate", "building the printable solid"},
  };
  const auto found = activities.find(stage);
  return found != activities.end() ? found->second : "the stage '" + stage + "'";
}

StepFn stage_steps(const std::string& stage, const ProgressFn& progress) {
  if (!progress) return [](const char*, double) {};
  struct Last {
    std::string step;
    std::chrono::steady_clock::time_point told;
  };
  auto last = std::make_shared<Last>();
  return [stage, progress, last](const char* step, double fraction) {
    const auto now = std::chrono::steady_clock::now();
    if (last->step == step && fraction < 1.0 && now - last->told < std::chrono::milliseconds(100)) return;
    last->step = step;
    last->told = now;
    if (!progress({stage, std::nullopt, std::clamp(fraction, 0.0, 1.0), step}))
      throw Cancelled("while " + stage_activity(stage) + " (" + step + ")");
  };
}

struct StepClock::Times {
  StepFn step;
  std::vector<StageTime> seconds;
  std::string current;
  std::chrono::steady_clock::time_point since;
  void close(std::chrono::steady_clock::time_point now) {
    if (!current.empty()) seconds.push_back({current, std::chrono::duration<double>(now - since).count()});
  }
};

StepClock::StepClock(StepFn step) : times_(std::make_shared<Times>()) { times_->step = std::move(step); }

StepFn StepClock::step() {
  return [times = times_](const char* name, double fraction) {
    if (times->current != name) {
      const auto now = std::chrono::steady_clock::now();
      times->close(now);
      times->current = name;
      times->since = now;
    }
    times->step(name, fraction);
  };
}

std::vector<StageTime> StepClock::finish() {
  times_->close(std::chrono::steady_clock::now());
  times_->current.clear();
  return times_->seconds;
}

StepFn step_range(const StepFn& step, double from, double to) {
  return [step, from, to](const char* name, double fraction) { step(name, from + (to - from) * fraction); };
}

}  // namespace rilievo
