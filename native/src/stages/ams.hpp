#pragma once
// The `ams` baseline: appearance-mimicking surfaces (Schüller, Panozzo & Sorkine-Hornung 2014) for
// an orthographic view. Their energy Σᵢ wᵢ²·Aᵢ·‖(L·X′)ᵢ − (λᵢ/λᵢ°)·(L·X°)ᵢ‖² holds each vertex's
// mean-curvature normal, the vertices moving along the viewing rays only; with the eye at
// infinity the depth ratio λᵢ/λᵢ° is 1 and the rays' x and y stay, so only the depth's Laplacian
// is left: minimize Σᵢ wᵢ²·Aᵢ·(L·(d − z))ᵢ² over the depths d, with L = M⁻¹K, subject to the
// per-vertex bounds 0 ≤ dᵢ ≤ h (the background plane and the relief's height). wᵢ is 1 where the
// viewer sees the vertex and the hidden weight elsewhere (their "more weight to visible
// vertices"). Its null space, a constant per piece (the paper's scale μ per group, which a view
// from infinity turns into a shift), is fixed by a faint pull towards the compressed depth.
// Solved as one convex QP by an interior point method on CHOLMOD factorizations of one analysed
// pattern, where the paper ran a general QP solver.
#include "base/stage.hpp"
#include "solve/factorization_cache.hpp"
#include "mesh/operators.hpp"

#include <rilievo/params.hpp>

#include <cstdint>
#include <vector>

namespace rilievo {

struct AmsParams {
  double height = 0.0;         // the bound dᵢ ≤ h, normalized units
  double hidden_weight = 0.01; // wᵢ of the vertices the viewer does not see
  int max_rounds = 100;        // interior-point rounds before it stops where it is (clamped to the bounds)
  SolveBackend backend = SolveBackend::Fast;
};

struct AmsRelief {
  Eigen::VectorXd depth;      // per vertex, in [0, height]
  std::vector<int> bounded;   // ascending: the vertices on a bound (within a millionth of the height)
  int at_plane = 0, at_height = 0;
  double pull = 0.0;          // ρ of the pull Σᵢ ρ·mᵢ·(dᵢ − cᵢ)² towards the compressed depths c
  int rounds = 0;             // interior-point rounds, a factorization each
  bool converged = false;     // false: the rounds ran out first
};

// `stiffness` K and `mass` M's diagonal of the surface, `depth` the model's z in the relief frame
// (the plane at 0, the viewer towards +z), `compressed` the depths the null space is pulled
// towards, `seen` per vertex from the front. `step` hears each round, how near the optimum it is
// as the fraction (and may stop it: Cancelled). Throws std::runtime_error when a solve is not finite.
AmsRelief appearance_mimicking(const SparseMatrix& stiffness, const Eigen::VectorXd& mass, const Eigen::VectorXd& depth,
                               const Eigen::VectorXd& compressed, const std::vector<std::uint8_t>& seen,
                               const AmsParams& params, const StepFn& step = {});

}  // namespace rilievo
