#include <rilievo/report.hpp>

namespace rilievo {

nlohmann::json handles_json(const HandleSets& handles) {
  return {{"back", handles.back}, {"attaching", handles.attaching}, {"connection", handles.connection}};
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

nlohmann::json report_json(const Relief& relief) {
  const ReliefParams& p = relief.params;
  nlohmann::json params = {
      {"method", method_name(p.method)},
      {"view", {p.frame.view.x(), p.frame.view.y(), p.frame.view.z()}},
      {"alpha", p.locate.alpha},
      {"beta", relief.beta},
      {"beta_auto", !p.enhance.beta.has_value()},
      {"t", p.attach.t},
      {"theta_deg", p.back_handles.theta_deg},
      {"vd", p.back_handles.vd},
      {"grid", p.back_handles.grid},
      {"groups", p.attach.groups},
      {"epsilon", relief.epsilon},
      {"connect", p.connect.enabled},
      {"smoothing_iterations", p.enhance.smoothing_iterations},
      {"detail_limit", p.enhance.detail_limit},
      {"max_guard_rounds", p.solve.max_guard_rounds},
      {"gradient_weight", p.solve.gradient_weight},
      {"frame", p.output_frame == OutputFrame::Relief ? "relief" : "input"},
  };
  if (p.frame.up) params["up"] = {p.frame.up->x(), p.frame.up->y(), p.frame.up->z()};
  else params["up"] = nullptr;

  nlohmann::json seconds = {{"total", relief.total_seconds}};
  for (const StageTime& stage : relief.seconds) seconds[stage.stage] = stage.seconds;

  return {
      {"input", input_json(relief.input)},
      {"parts",
       {{"total", relief.parts.total},
        {"attached", relief.parts.attached},
        {"connected", relief.parts.connected},
        {"fallback", relief.parts.fallback}}},
      {"params", params},
      {"handles", handles_json(relief.handles)},
      {"solve",
       {{"anchors", relief.anchors},
        {"guards", relief.guards},
        {"guard_rounds", relief.guard_rounds},
        {"residual", relief.residual}}},
      {"quality",
       {{"measured", relief.quality.measured},
        {"mna_deg", relief.quality.mna_deg},
        {"normal_psnr_db", relief.quality.normal_psnr_db},
        {"front_visible_kept", relief.quality.front_visible_kept},
        {"front_cut", relief.quality.front_cut},
        {"depth_ratio", relief.quality.depth_ratio},
        {"cusp_share", relief.quality.cusp_share},
        {"connection_stretch", relief.quality.connection_stretch}}},
      {"seconds", seconds},
  };
}

}  // namespace rilievo
