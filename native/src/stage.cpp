#include "stage.hpp"

#include <map>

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
      {"quality", "measuring quality"},
      {"plate", "building the printable solid"},
  };
  const auto found = activities.find(stage);
  return found != activities.end() ? found->second : "the stage '" + stage + "'";
}

}  // namespace rilievo
