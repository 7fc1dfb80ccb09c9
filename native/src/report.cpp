#include <rilievo/report.hpp>

namespace rilievo {

nlohmann::json handles_json(const HandleSets& handles) {
  return {{"back", handles.back}, {"attaching", handles.attaching}, {"connection", handles.connection}};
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
      {"input",
       {{"vertices", relief.input.vertices},
        {"faces", relief.input.faces},
        {"parts", relief.input.parts},
        {"welded_vertices", relief.input.welded_vertices},
        {"depth_extent", relief.input.depth_extent}}},
      {"parts",
       {{"total", relief.parts.total},
        {"attached", relief.parts.attached},
        {"connected", relief.parts.connected},
        {"fallback", relief.parts.fallback}}},
      {"params", params},
      {"handles", handles_json(relief.handles)},
      {"solve", {{"anchors", relief.anchors}, {"guards", relief.guards}, {"guard_rounds", relief.guard_rounds}}},
      {"quality",
       {{"mna_deg", relief.quality.mna_deg},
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
