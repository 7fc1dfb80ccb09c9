#include "stages/ams.hpp"

#include "solve/cholmod_factor.hpp"
#include "solve/reference_solve.hpp"
#include "stages/attachment_system.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>

namespace rilievo {

AmsRelief appearance_mimicking(const SparseMatrix& stiffness, const Eigen::VectorXd& mass, const Eigen::VectorXd& depth,
                               const Eigen::VectorXd& compressed, const std::vector<std::uint8_t>& seen,
                               const AmsParams& params, const StepFn& step) {
  const Eigen::Index n = depth.size();
  AmsRelief result;
  if (n == 0) return result;
  // K·diag(w²/m)·K is the bi-Laplacian with each vertex's mass divided by its weight squared.
  const double mean_mass = std::max(mass.mean(), 1e-300);
  Eigen::VectorXd weighted_mass(n), pull(n);
  for (Eigen::Index v = 0; v < n; ++v) {
    const double w = seen[static_cast<size_t>(v)] ? 1.0 : params.hidden_weight;
    // A vertex on no face has no mass and no row in K: the pull alone decides it.
    const double m = mass[v] > 0.0 ? mass[v] : mean_mass;
    weighted_mass[v] = m / std::max(w * w, 1e-12);
    pull[v] = m;
  }
  SparseMatrix matrix = bilaplacian(stiffness, weighted_mass, 0.0);
  // Faint enough to leave the normals to the energy (a millionth of its mean diagonal), strong
  // enough to give every piece's shift, which the energy does not see, a unique value.
  const double strength = 1e-6 * matrix.diagonal().cwiseAbs().mean() / mean_mass;
  result.pull = strength;
  SparseMatrix diagonal(n, n);
  diagonal.setIdentity();
  diagonal.diagonal() = strength * pull;
  matrix += diagonal;
  const Eigen::VectorXd rhs = matrix * depth - diagonal * depth + diagonal * compressed;

  // A primal-dual interior point method with Mehrotra's predictor and corrector: each round
  // factors the system plus the bounds' barrier on its diagonal (the pattern's analysis kept) and
  // solves twice with it. Its rounds do not grow with the number of bounds that hold, where an
  // active set's do, and the near-null shifts of floating pieces do not slow it.
  const double h = params.height, scale = matrix.diagonal().cwiseAbs().mean();
  std::optional<CholmodAnalysis> analysis;
  if (params.backend == SolveBackend::Fast) analysis.emplace(matrix);
  // One factorization of a round's system serves both of its solves; the reference backend
  // factors afresh for each.
  struct Factored {
    std::optional<CholmodFactor> factor;
    const SparseMatrix* system = nullptr;
    Eigen::VectorXd solve(const Eigen::VectorXd& b) const {
      Eigen::VectorXd x = factor ? factor->backward(factor->forward(b)) : reference_constrained_solve(*system, {}, b, Eigen::VectorXd());
      if (!x.allFinite()) throw std::runtime_error("the appearance-mimicking solve gave non-finite depths");
      return x;
    }
  };
  // Slacks to the plane (lo = d) and to the height (up = h − d), and their multipliers.
  Eigen::VectorXd d = compressed.cwiseMax(0.05 * h).cwiseMin(0.95 * h);
  Eigen::VectorXd lo = d, up = (h - d.array()).matrix();
  Eigen::VectorXd z_lo = Eigen::VectorXd::Constant(n, scale * h), z_up = z_lo;
  const double dual_tolerance = 1e-9 * (rhs.cwiseAbs().maxCoeff() + scale * h), gap_tolerance = 1e-10 * scale * h * h;
  // The longest step in [0, 1] that keeps x + a·dx positive, short of the boundary by `keep`.
  const auto longest = [](const Eigen::VectorXd& x, const Eigen::VectorXd& dx, double keep) {
    double a = 1.0;
    for (Eigen::Index i = 0; i < x.size(); ++i)
      if (dx[i] < 0.0) a = std::min(a, -keep * x[i] / dx[i]);
    return a;
  };
  const double first_gap = (lo.dot(z_lo) + up.dot(z_up)) / (2.0 * n);
  for (int round = 0;; ++round) {
    const Eigen::VectorXd gradient = matrix * d - rhs;
    const Eigen::VectorXd dual = gradient - z_lo + z_up;
    const double gap = (lo.dot(z_lo) + up.dot(z_up)) / (2.0 * n);
    if (step) step("interior point", std::log(first_gap / std::max(gap, gap_tolerance)) / std::log(first_gap / gap_tolerance));
    if (dual.cwiseAbs().maxCoeff() <= dual_tolerance && gap <= gap_tolerance) {
      result.converged = true;
      break;
    }
    if (round == params.max_rounds) break;
    SparseMatrix system = matrix;
    system.diagonal() += z_lo.cwiseQuotient(lo) + z_up.cwiseQuotient(up);
    // With μ = 0 (the predictor), then centred by σ·μ and corrected by the predictor's second
    // order. Δlo = Δd, Δup = −Δd; Δz = (target − slack·z − z·Δslack − correction)/slack.
    Factored factored{std::nullopt, &system};
    if (analysis) factored.factor.emplace(*analysis, system);
    const Eigen::VectorXd dd_aff = factored.solve(-gradient);
    const Eigen::VectorXd dz_lo_aff = -z_lo - z_lo.cwiseProduct(dd_aff).cwiseQuotient(lo);
    const Eigen::VectorXd dz_up_aff = -z_up + z_up.cwiseProduct(dd_aff).cwiseQuotient(up);
    const double a_primal = std::min(longest(lo, dd_aff, 1.0), longest(up, -dd_aff, 1.0));
    const double a_dual = std::min(longest(z_lo, dz_lo_aff, 1.0), longest(z_up, dz_up_aff, 1.0));
    const double gap_aff = ((lo + a_primal * dd_aff).dot(z_lo + a_dual * dz_lo_aff) +
                            (up - a_primal * dd_aff).dot(z_up + a_dual * dz_up_aff)) / (2.0 * n);
    const double target = std::pow(gap_aff / gap, 3.0) * gap;
    const Eigen::VectorXd corr_lo = (target - dd_aff.cwiseProduct(dz_lo_aff).array()).matrix();
    const Eigen::VectorXd corr_up = (target + dd_aff.cwiseProduct(dz_up_aff).array()).matrix();
    const Eigen::VectorXd dd = factored.solve(-gradient + corr_lo.cwiseQuotient(lo) - corr_up.cwiseQuotient(up));
    const Eigen::VectorXd dz_lo = (corr_lo - z_lo.cwiseProduct(lo) - z_lo.cwiseProduct(dd)).cwiseQuotient(lo);
    const Eigen::VectorXd dz_up = (corr_up - z_up.cwiseProduct(up) + z_up.cwiseProduct(dd)).cwiseQuotient(up);
    const double keep = 0.995;
    const double step_primal = std::min(longest(lo, dd, keep), longest(up, -dd, keep));
    const double step_dual = std::min(longest(z_lo, dz_lo, keep), longest(z_up, dz_up, keep));
    d += step_primal * dd;
    lo += step_primal * dd;
    up -= step_primal * dd;
    z_lo += step_dual * dz_lo;
    z_up += step_dual * dz_up;
    result.rounds = round + 1;
  }
  d = d.cwiseMax(0.0).cwiseMin(h);
  std::vector<int> held;
  // On a bound to a millionth of the height: the interior point ends next to it, not on it.
  for (Eigen::Index v = 0; v < n; ++v)
    if (d[v] <= 1e-6 * h || d[v] >= h - 1e-6 * h) held.push_back(static_cast<int>(v));
  for (const int v : held) (d[v] <= 0.5 * h ? result.at_plane : result.at_height) += 1;
  result.depth = std::move(d);
  result.bounded = std::move(held);
  return result;
}

}  // namespace rilievo
