#include "active_set.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace rilievo {

namespace {

// Depth below which a front-visible vertex counts as pulled behind the plane: a ten-thousandth of
// the model's longest side, below what a printer or a mill resolves and a tenth of what the
// quality measures call cut. Closer to the plane a dip is no cut, and not worth a round of its own.
constexpr double guard_depth = -1e-4;

}  // namespace

Attachment attach(FactorizationCache& factorizations, const AttachmentSystem& system, const Eigen::VectorXd& rhs,
                  const Constraints& constraints, const Location& location, int max_rounds) {
  // The rounds start with the front-visible vertices the location put behind the plane pinned:
  // the solve moves handles towards the plane, not away from it, so it would pull nearly all of
  // them behind again, and pinning them from the start saves the factorization a second round
  // would need. The start depends on the mesh and the handles only (the sign of α·d̄ is the sign
  // of d̄), so a re-solve begins where a fresh run does, ends where it does, and the kept
  // factorization of the first round serves it.
  const auto& front = location.visibility.from_front;
  std::vector<bool> is_constrained(front.size(), false);
  for (const int v : constraints.vertices) is_constrained[v] = true;
  Attachment result;
  for (size_t v = 0; v < is_constrained.size(); ++v)
    if (front[v] && location.depth[static_cast<Eigen::Index>(v)] < 0.0 && !is_constrained[v])
      result.guards.push_back(static_cast<int>(v));
  for (;;) {
    std::vector<std::pair<int, double>> order;
    for (size_t k = 0; k < constraints.vertices.size(); ++k)
      order.emplace_back(constraints.vertices[k], constraints.depths[static_cast<Eigen::Index>(k)]);
    for (const int v : result.guards) order.emplace_back(v, 0.0);
    std::sort(order.begin(), order.end());
    result.fixed.clear();
    Eigen::VectorXd fixed_values(static_cast<Eigen::Index>(order.size()));
    for (size_t k = 0; k < order.size(); ++k) {
      result.fixed.push_back(order[k].first);
      fixed_values[static_cast<Eigen::Index>(k)] = order[k].second;
    }
    result.depth = factorizations.solve(rhs, result.fixed, fixed_values);
    if (!result.depth.allFinite()) throw std::runtime_error("the solve produced non-finite depths (degenerate mesh?)");
    std::vector<int> cut;
    for (Eigen::Index v = 0; v < result.depth.size(); ++v)
      if (front[v] && result.depth[v] < guard_depth &&
          !std::binary_search(result.fixed.begin(), result.fixed.end(), static_cast<int>(v)))
        cut.push_back(static_cast<int>(v));
    if (cut.empty() || result.rounds >= max_rounds) break;
    result.guards.insert(result.guards.end(), cut.begin(), cut.end());
    std::sort(result.guards.begin(), result.guards.end());
    result.guards.erase(std::unique(result.guards.begin(), result.guards.end()), result.guards.end());
    ++result.rounds;
  }

  // No silent nonsense: the free rows of the system must hold, relative to ‖b‖ + ‖A‖·‖x‖
  // (infinity norms), which stays meaningful when the targets and the depths are all near 0.
  const Eigen::VectorXd applied = system.matrix * result.depth;
  double worst = 0.0;
  for (Eigen::Index v = 0; v < result.depth.size(); ++v)
    if (!std::binary_search(result.fixed.begin(), result.fixed.end(), static_cast<int>(v)))
      worst = std::max(worst, std::abs(applied[v] - rhs[v]));
  const double scale = rhs.cwiseAbs().maxCoeff() + system.norm * result.depth.cwiseAbs().maxCoeff();
  result.residual = scale > 0.0 ? worst / scale : 0.0;
  if (!(result.residual <= 1e-8))
    throw std::runtime_error("the solve's relative residual is " + std::to_string(result.residual) +
                             ": the system is numerically singular (degenerate faces, or a part held by almost nothing)");
  return result;
}

}  // namespace rilievo
