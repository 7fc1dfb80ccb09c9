#include "stages/active_set.hpp"

#include "measure/quality.hpp"
#include "mesh/topology.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>

namespace rilievo {

namespace {

// Depth below which a front-visible vertex counts as pulled behind the plane: a ten-thousandth of
// the model's longest side, below what a printer or a mill resolves and a tenth of what the
// quality measures call cut. Closer to the plane a dip is no cut, and not worth a round of its own.
constexpr double guard_depth = -1e-4;

// Pins that move a linked vertex move every vertex linked to it (transitively) by as much, the
// largest move asked of any of them, or the pins would tear touching parts apart.
std::vector<std::pair<int, double>> shifted_with_links(const std::vector<std::pair<int, double>>& pins,
                                                       const AttachmentSystem& system, const Eigen::VectorXd& depth,
                                                       const std::vector<int>& locked) {
  if (system.links.empty()) return pins;
  DisjointSets linked(static_cast<int>(depth.size()));
  for (size_t k = 0; k < system.links.size(); ++k)
    if (system.link_weight[k] > 0.0) linked.join(system.links[k].first, system.links[k].second);
  std::map<int, double> shift;  // per cluster root: the move of largest size asked
  for (const auto& [v, pinned] : pins) {
    const double move = pinned - depth[v];
    const auto [slot, inserted] = shift.try_emplace(linked.root(v), move);
    if (!inserted && std::abs(move) > std::abs(slot->second)) slot->second = move;
  }
  std::map<int, double> shifted(pins.begin(), pins.end());
  for (size_t k = 0; k < system.links.size(); ++k) {
    if (!(system.link_weight[k] > 0.0)) continue;
    for (const int v : {system.links[k].first, system.links[k].second}) {
      const auto cluster = shift.find(linked.root(v));
      if (cluster != shift.end() && !std::binary_search(locked.begin(), locked.end(), v))
        shifted[v] = depth[v] + cluster->second;
    }
  }
  return {shifted.begin(), shifted.end()};
}

// The vertices no depth-order round may move: the constraints (but the connection handles, whose
// targets are interpolated) and the guards.
std::vector<int> locked_vertices(const Constraints& constraints, const std::vector<int>& connection,
                                 const std::vector<int>& guards) {
  std::vector<int> locked;
  for (const int v : constraints.vertices)
    if (!std::binary_search(connection.begin(), connection.end(), v)) locked.push_back(v);
  locked.insert(locked.end(), guards.begin(), guards.end());
  return sorted_unique(std::move(locked));
}

// The free rows of the system must hold, relative to ‖b‖ + ‖A‖·‖x‖ (infinity norms), which stays
// meaningful when the targets and the depths are all near 0.
double relative_residual(const AttachmentSystem& system, const Eigen::VectorXd& rhs, const Attachment& result) {
  const Eigen::VectorXd applied = system.matrix * result.depth;
  double worst = 0.0;
  for (Eigen::Index v = 0; v < result.depth.size(); ++v)
    if (!std::binary_search(result.fixed.begin(), result.fixed.end(), static_cast<int>(v)))
      worst = std::max(worst, std::abs(applied[v] - rhs[v]));
  const double scale = rhs.cwiseAbs().maxCoeff() + system.norm * result.depth.cwiseAbs().maxCoeff();
  return scale > 0.0 ? worst / scale : 0.0;
}

}  // namespace

Attachment attach(FactorizationCache& factorizations, const AttachmentSystem& system, const Eigen::VectorXd& rhs,
                  const Constraints& constraints, const Location& location, const AttachOptions& options,
                  const Attachment* resume) {
  // The rounds start with the front-visible vertices the location put behind the plane pinned:
  // the solve moves handles towards the plane, not away from it, so it would pull nearly all of
  // them behind again, and pinning them from the start saves the factorization a second round
  // would need. The start depends on the mesh and the handles only (the sign of α·d̄ is the sign
  // of d̄), so a re-solve begins where a fresh run does, ends where it does, and the kept
  // factorization of the first round serves it.
  const auto& front = location.visibility.from_front;
  // The depths with the constraints, the guards and the raised pinned (a depth-order pin
  // overrides a connection handle's target).
  const auto solve_pinned = [&](Attachment& pinned) {
    std::map<int, double> targets;
    for (size_t k = 0; k < constraints.vertices.size(); ++k)
      targets.emplace(constraints.vertices[k], constraints.depths[static_cast<Eigen::Index>(k)]);
    for (const int v : pinned.guards) targets.emplace(v, 0.0);
    for (const auto& [v, depth] : pinned.raised) targets[v] = depth;
    pinned.fixed.clear();
    Eigen::VectorXd fixed_values(static_cast<Eigen::Index>(targets.size()));
    for (const auto& [v, depth] : targets) {
      fixed_values[static_cast<Eigen::Index>(pinned.fixed.size())] = depth;
      pinned.fixed.push_back(v);
    }
    pinned.depth = factorizations.solve(rhs, pinned.fixed, fixed_values);
    if (!pinned.depth.allFinite()) throw std::runtime_error("the solve produced non-finite depths (degenerate mesh?)");
  };
  Attachment result;
  if (resume) {
    result = *resume;  // solved already, with these pins
  } else {
    std::vector<bool> is_constrained(front.size(), false);
    for (const int v : constraints.vertices) is_constrained[v] = true;
    for (size_t v = 0; v < is_constrained.size(); ++v)
      if (front[v] && location.depth[static_cast<Eigen::Index>(v)] < 0.0 && !is_constrained[v])
        result.guards.push_back(static_cast<int>(v));
    solve_pinned(result);
  }
  struct Iterate {
    int hidden;
    Attachment attachment;
  };
  std::optional<Iterate> best;  // of the depth-order rounds: the one that hides the fewest
  const auto back_to_best = [&] {  // its depths, pins and guards, with the rounds all counted
    const int rounds = result.rounds;
    result = std::move(best->attachment);
    result.rounds = rounds;
  };
  for (;; solve_pinned(result)) {
    std::vector<int> cut;
    for (Eigen::Index v = 0; v < result.depth.size(); ++v)
      if (front[v] && result.depth[v] < guard_depth &&
          !std::binary_search(result.fixed.begin(), result.fixed.end(), static_cast<int>(v)))
        cut.push_back(static_cast<int>(v));
    if (!cut.empty()) {
      if (result.rounds >= options.max_rounds) {
        // Out of rounds with something cut (a depth-order pin's neighbours pulled behind the
        // plane): the best of the depth-order rounds, each of which had nothing cut, if there is one.
        if (best) back_to_best();
        break;
      }
      result.guards.insert(result.guards.end(), cut.begin(), cut.end());
      result.guards = sorted_unique(std::move(result.guards));
      ++result.rounds;
      continue;
    }
    if (!options.depth_order) break;
    const DepthOrder& order = *options.depth_order;
    // Nothing behind the plane: then nothing the viewer saw may be hidden either. Where a face
    // now covers such a vertex, the face is pinned below it (or the vertex above it), and the
    // rest solved again — as long as fewer stay hidden each time; else the best one is kept.
    Vertices current = location.positions;
    current.col(2) = result.depth;
    const std::vector<int> locked = locked_vertices(constraints, order.connection, result.guards);
    const DepthOrderPins wanted = depth_order_pins(current, order.faces, order.grid, order.seen, locked, ray_offset,
                                                   0.5 * ray_offset, order.mean_edge, order.connection);
    if (wanted.hidden == 0) break;
    if (best && wanted.hidden >= best->hidden) {
      back_to_best();
      break;
    }
    best = Iterate{wanted.hidden, result};
    if (result.rounds >= options.max_rounds || wanted.pins.empty()) break;
    std::map<int, double> pinned(result.raised.begin(), result.raised.end());
    // A pin never sends what the viewer sees behind the plane: a seen vertex linked to a lowered
    // one is shifted with it only as far as the plane.
    for (const auto& [v, depth] : shifted_with_links(wanted.pins, system, result.depth, locked))
      pinned[v] = front[v] ? std::max(depth, 0.0) : depth;
    result.raised.assign(pinned.begin(), pinned.end());
    ++result.rounds;
  }

  result.residual = relative_residual(system, rhs, result);
  if (!(result.residual <= 1e-8))
    throw std::runtime_error("the solve's relative residual is " + std::to_string(result.residual) +
                             ": the system is numerically singular (degenerate faces, or a part held by almost nothing)");
  return result;
}

}  // namespace rilievo
