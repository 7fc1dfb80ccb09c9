#pragma once
// The attachment solve's active set [paper 3.4, method notes]: nothing the viewer sees may end
// behind the plane. The front-visible vertices the location already put behind it start pinned
// onto the plane; when the solve pulls another front-visible vertex behind it, that vertex is
// pinned too and the system solved again, until none is left or the rounds run out.
#include "attachment_system.hpp"
#include "constraints.hpp"
#include "factorization_cache.hpp"
#include "locate.hpp"

#include <vector>

namespace rilievo {

struct Attachment {
  Eigen::VectorXd depth;    // every surface vertex's, normalized units
  std::vector<int> fixed;   // ascending: the constraints' vertices and the guards
  std::vector<int> guards;  // front-visible vertices pinned onto the plane, ascending
  int rounds = 0;           // solves after the first
  double residual = 0.0;    // of the free rows, relative to ‖b‖ + ‖A‖·‖x‖: checked below 1e-8
};

// Throws std::runtime_error when the depths are not finite or the residual is too large.
Attachment attach(FactorizationCache& factorizations, const AttachmentSystem& system, const Eigen::VectorXd& rhs,
                  const Constraints& constraints, const Location& location, int max_rounds);

}  // namespace rilievo
