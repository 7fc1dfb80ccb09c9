#include <rilievo/report.hpp>

namespace rilievo {

nlohmann::json handles_json(const HandleSets& handles) {
  return {{"back", handles.back}, {"attaching", handles.attaching}, {"connection", handles.connection}};
}

nlohmann::json estimate_json(const RunEstimate& estimate, double memory_limit_bytes) {
  nlohmann::json json = {{"vertices", estimate.vertices},
                         {"peak_bytes", estimate.peak_bytes},
                         {"seconds", estimate.seconds},
                         {"memory_limit_bytes", memory_limit_bytes},
                         {"fits", estimate.peak_bytes <= memory_limit_bytes}};
  if (const std::optional<SolidEstimate>& solid = estimate.solid) {
    nlohmann::json part = {{"undercuts", solid->kept ? "keep" : "fill"},
                           {"peak_bytes", solid->peak_bytes},
                           {"seconds", solid->seconds}};
    if (solid->kept) {
      part.update({{"resolution_mm", solid->resolution_mm}, {"area_mm2", solid->area_mm2}, {"faces_voxelized", solid->faces}});
      // The finest resolution that fits beside the relief, when this one does not.
      const double left = memory_limit_bytes - (estimate.peak_bytes - solid->peak_bytes);
      part["finest_resolution_mm"] = finest_kept_resolution(solid->area_mm2, solid->thin_area_mm2, left);
    } else {
      part["samples"] = solid->samples;
    }
    json["solid"] = part;
  }
  // What the run would be refused with, in its own words.
  try {
    check_memory(estimate, memory_limit_bytes);
  } catch (const InputError& refused) {
    json["refusal"] = refused.what();
  }
  return json;
}

nlohmann::json input_json(const InputSummary& input) {
  return {{"vertices", input.vertices},
        {"faces", input.faces},
        {"parts", input.parts},
        {"welded_vertices", input.welded_vertices},
        {"depth_extent", input.depth_extent},
        {"hygiene",
         {{"unreferenced_vertices", input.hygiene.unreferenced_vertices},
          {"degenerate_faces", input.hygiene.degenerate_faces},
          {"zero_area_faces", input.hygiene.zero_area_faces},
          {"slivers_left_out", input.hygiene.slivers_left_out},
          {"needle_faces", input.hygiene.needle_faces},
          {"non_manifold_edges", input.hygiene.non_manifold_edges},
          {"non_manifold_vertices", input.hygiene.non_manifold_vertices},
          {"inconsistent_edges", input.hygiene.inconsistent_edges},
          {"boundary_edges", input.hygiene.boundary_edges},
          {"holes", input.hygiene.holes}}}};
}

nlohmann::json parameter_json(const ParameterValue& value) {
  struct Json {
    nlohmann::json operator()(std::monostate) const { return nullptr; }
    nlohmann::json operator()(double v) const { return v; }
    nlohmann::json operator()(int v) const { return v; }
    nlohmann::json operator()(bool v) const { return v; }
    nlohmann::json operator()(const std::string& v) const { return v; }
    nlohmann::json operator()(const Eigen::Vector3d& v) const { return {v.x(), v.y(), v.z()}; }
  };
  return std::visit(Json{}, value);
}

nlohmann::json report_json(const Relief& relief) {
  // Every relief parameter by its name in the table, as the run resolved it: β, the hidden depth
  // and ε as used, whether β and the hidden depth were automatic beside them.
  nlohmann::json params;
  const RunParameters run{relief.params, {}};
  for (const Parameter& parameter : parameters())
    if (parameter.scope == ParameterScope::Relief) params[parameter.name] = parameter_json(parameter.get(run));
  params["beta"] = relief.beta;
  params["beta_auto"] = !relief.params.enhance.beta.has_value();
  params["hidden_depth"] = relief.hidden_depth;
  params["hidden_depth_auto"] = !relief.params.enhance.hidden_depth.has_value();
  params["t"] = relief.t;
  params["t_auto"] = !relief.params.attach.t.has_value();
  params["epsilon"] = relief.epsilon;
  params["max_guard_rounds"] = relief.params.solve.max_guard_rounds;

  nlohmann::json seconds = {{"total", relief.total_seconds}};
  nlohmann::json memory = nlohmann::json::object();
  for (const StageTime& stage : relief.seconds) {
    seconds[stage.stage] = stage.seconds;
    memory[stage.stage] = {{"resident_mb", stage.resident_bytes / 1e6}, {"kept_mb", stage.kept_bytes / 1e6}};
  }

  return {
      {"input", input_json(relief.input)},
      {"parts",
       {{"total", relief.parts.total},
        {"attached", relief.parts.attached},
        {"connected", relief.parts.connected},
        {"fallback", relief.parts.fallback},
        {"pieces", relief.parts.pieces},
        {"pieces_seen_from_back", relief.parts.pieces_seen_from_back},
        {"pieces_short", relief.parts.pieces_short}}},
      {"params", params},
      {"frame",
       {{"projection", relief.eye ? "perspective" : "orthographic"},
        {"eye", relief.eye ? nlohmann::json{relief.eye->x(), relief.eye->y(), relief.eye->z()} : nlohmann::json()}}},
      {"handles", handles_json(relief.handles)},
      {"solve",
       {{"anchors", relief.anchors},
        {"guards", relief.guards},
        {"raised", relief.raised},
        {"guard_rounds", relief.guard_rounds},
        {"residual", relief.residual},
        {"compression", relief.compression},
        {"depth_fit_start", relief.depth_fit_start},
        {"depth_solves", relief.depth_solves},
        {"depth_predictions", relief.depth_predictions},
        {"depth_correction", relief.depth_correction},
        {"threads", relief.threads},
        {"factorizations", relief.factored_because.size()},
        {"factored_because", relief.factored_because}}},
      {"quality",
       {{"measured", relief.quality.measured},
        {"mna_deg", relief.quality.mna_deg},
        {"normal_psnr_db", relief.quality.normal_psnr_db},
        {"front_visible_kept", relief.quality.front_visible_kept},
        {"front_cut", relief.quality.front_cut},
        {"depth_ratio", relief.quality.depth_ratio},
        {"cusp_share", relief.quality.cusp_share},
        {"connection_stretch", relief.quality.connection_stretch},
        {"spikes", relief.quality.spikes}}},
      {"seconds", seconds},
      {"memory", memory},
  };
}

}  // namespace rilievo
