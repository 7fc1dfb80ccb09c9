#include <rilievo/mesh.hpp>
#include <rilievo/parameters.hpp>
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
  check_parameters({p, {}}, ParameterScope::Relief);
  // The settings the table does not offer, which tests and the fuzzer may still set.
  require(p.locate.raster_resolution >= 0, "raster resolution must be 0 (automatic) or positive");
  require(p.solve.max_guard_rounds >= 0, "guard rounds must be >= 0");
}

double resolved_beta(const EnhanceParams& enhance, double alpha) {
  if (enhance.beta) return *enhance.beta;
  return alpha > 0.6 ? 1.0 : 2.0;
}

double resolved_hidden_depth(const EnhanceParams& enhance, int parts) {
  if (enhance.hidden_depth) return *enhance.hidden_depth;
  return parts > 1 ? 1.0 : one_part_hidden_depth;
}

std::string method_name(Method method) {
  switch (method) {
    case Method::Paper: return "paper";
    case Method::Compress: return "compress";
    case Method::Laplacian: return "laplacian";
    case Method::AttachOnly: return "attach-only";
    case Method::Ams: return "ams";
  }
  return "paper";
}

}  // namespace rilievo
