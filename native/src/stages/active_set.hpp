#pragma once
// The attachment solve's active set [paper 3.4, method notes]: nothing the viewer sees may end
// behind the plane. The front-visible vertices the location already put behind it start pinned
// onto the plane; when the solve pulls another front-visible vertex behind it, that vertex is
// pinned too and the system solved again, until none is left or the rounds run out. Then, when
// asked, nothing the viewer saw on the model may end hidden: where a face covers such a vertex,
// the two are pinned apart (locate.hpp's depth_order_pins) and the rest solved again.
#include "stages/attachment_system.hpp"
#include "stages/constraints.hpp"
#include "solve/factorization_cache.hpp"
#include "stages/locate.hpp"

#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

namespace rilievo {

struct Attachment {
  Eigen::VectorXd depth;    // every surface vertex's, normalized units
  std::vector<int> fixed;   // ascending: the constraints' vertices, the guards and the raised
  std::vector<int> guards;  // front-visible vertices pinned onto the plane, ascending
  std::vector<std::pair<int, double>> raised;  // depth-order pins and their depths, ascending by vertex
  int rounds = 0;           // solves after the first
  double residual = 0.0;    // of the free rows, relative to ‖b‖ + ‖A‖·‖x‖: checked below 1e-8
};

// What keeping the depth order needs: no vertex of `seen` (seen on the model, by ray casting)
// may end hidden by the surface's faces.
struct DepthOrder {
  const Faces& faces;
  const FaceGrid& grid;  // of the location's x and y and these faces
  const std::vector<std::uint8_t>& seen;
  const std::vector<int>& connection;  // connection handles, ascending: their targets may move
  double mean_edge;                    // the most a depth-order pin raises a vertex
};

struct AttachOptions {
  int max_rounds = 0;
  std::optional<DepthOrder> depth_order;  // none: the cuts alone
};

// From the location's guards, or from where `resume` ended (its guards, pins and rounds).
// Throws std::runtime_error when the depths are not finite or the residual is too large.
Attachment attach(FactorizationCache& factorizations, const AttachmentSystem& system, const Eigen::VectorXd& rhs,
                  const Constraints& constraints, const Location& location, const AttachOptions& options,
                  const Attachment* resume = nullptr);

}  // namespace rilievo
