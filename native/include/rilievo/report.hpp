#pragma once
// The relief's report as JSON: input, params, handles, quality, seconds.
#include <rilievo/parameters.hpp>
#include <rilievo/relief.hpp>
#include <rilievo/resources.hpp>

#include <nlohmann/json.hpp>

namespace rilievo {

nlohmann::json report_json(const Relief& relief);
nlohmann::json input_json(const InputSummary& input);  // the report's "input"
// --dry-run's "estimate": the estimate against the memory a run may use, and when it does not
// fit, "refusal": what the run would be refused with.
nlohmann::json estimate_json(const RunEstimate& estimate, double memory_limit_bytes);
nlohmann::json handles_json(const HandleSets& handles);
nlohmann::json parameter_json(const ParameterValue& value);  // null when unset, [x, y, z] for a direction

}  // namespace rilievo
