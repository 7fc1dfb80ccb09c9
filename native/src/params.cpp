#include <rilievo/mesh.hpp>
#include <rilievo/params.hpp>

#include <cmath>
#include <string>

namespace rilievo {

namespace {

void require(bool ok, const std::string& message) {
  if (!ok) throw InputError(message);
}

}  // namespace

void validate_params(const ReliefParams& p) {
  require(std::isfinite(p.locate.alpha) && p.locate.alpha > 0.0 && p.locate.alpha <= 1.0,
          "alpha must be in (0, 1]");
  require(p.locate.raster_resolution >= 0, "raster resolution must be 0 (automatic) or positive");
  require(std::isfinite(p.back_handles.theta_deg) && p.back_handles.theta_deg >= 0.0 &&
              p.back_handles.theta_deg <= 90.0,
          "theta must be in [0, 90] degrees");
  require(std::isfinite(p.back_handles.vd) && p.back_handles.vd >= 0.0, "vd must be a finite number >= 0");
  require(p.back_handles.grid >= 1 && p.back_handles.grid <= 1000, "grid N must be in [1, 1000]");
  require(std::isfinite(p.attach.t) && p.attach.t >= 0.0 && p.attach.t <= 1.0, "t must be in [0, 1]");
  require(p.attach.groups >= 1 && p.attach.groups <= 10000, "groups m must be in [1, 10000]");
  if (p.connect.epsilon)
    require(std::isfinite(*p.connect.epsilon) && *p.connect.epsilon >= 0.0, "epsilon must be a finite number >= 0");
  if (p.enhance.beta)
    require(std::isfinite(*p.enhance.beta) && *p.enhance.beta >= 0.0 && *p.enhance.beta <= 10.0,
            "beta must be in [0, 10] or auto");
  require(p.enhance.smoothing_iterations >= 0, "smoothing iterations must be >= 0");
  require(std::isfinite(p.enhance.detail_limit) && p.enhance.detail_limit >= 0.0, "detail limit must be >= 0");
  require(p.solve.max_guard_rounds >= 0, "guard rounds must be >= 0");
  require(std::isfinite(p.solve.gradient_weight) && p.solve.gradient_weight >= 0.0, "gradient weight must be >= 0");
  require(std::isfinite(p.solve.memory_limit_bytes) && p.solve.memory_limit_bytes >= 0.0,
          "the memory limit must be a number of bytes >= 0");
}

double resolved_beta(const EnhanceParams& enhance, double alpha) {
  if (enhance.beta) return *enhance.beta;
  return alpha > 0.6 ? 1.0 : 2.0;
}

std::string method_name(Method method) {
  switch (method) {
    case Method::Paper: return "paper";
    case Method::Compress: return "compress";
    case Method::Laplacian: return "laplacian";
    case Method::AttachOnly: return "attach-only";
  }
  return "paper";
}

Method parse_method(const std::string& name) {
  for (const Method m : {Method::Paper, Method::Compress, Method::Laplacian, Method::AttachOnly})
    if (method_name(m) == name) return m;
  throw InputError("unknown method '" + name + "' (paper, compress, laplacian, attach-only)");
}

}  // namespace rilievo
