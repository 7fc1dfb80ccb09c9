#pragma once
// The relief's report as JSON: input, params, handles, quality, seconds.
#include <rilievo/relief.hpp>

#include <nlohmann/json.hpp>

namespace rilievo {

nlohmann::json report_json(const Relief& relief);
nlohmann::json input_json(const InputSummary& input);  // the report's "input"
nlohmann::json handles_json(const HandleSets& handles);

}  // namespace rilievo
