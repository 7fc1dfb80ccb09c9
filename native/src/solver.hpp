#pragma once
// Stage 7's linear algebra: a symmetric system with some unknowns fixed (hard constraints),
// factored once by CHOLMOD and re-solved for any right-hand side and fixed values.
#include "cholmod_factor.hpp"
#include "operators.hpp"

#include <unordered_map>
#include <vector>

namespace rilievo {

// A symmetric positive definite system A·x = b with some unknowns fixed (hard constraints),
// factored once for one fixed set and solved for any right-hand side, fixed values — and fixed
// set. The factored matrix keeps A's whole pattern (a fixed unknown's row and column shrink to
// its diagonal), so the factorizations of every fixed set share one CHOLMOD analysis. A solve
// with another fixed set goes through a Schur complement on the kept factor: each unknown fixed
// or freed relative to the factored set costs one more column of a block solve, and the answer
// is the one a factorization of that set would give, to rounding.
class ConstrainedSystem {
 public:
  // `fixed` ascending and unique; `system` and `analysis` (made from `system`) must outlive this.
  ConstrainedSystem(const SparseMatrix& system, const CholmodAnalysis& analysis, std::vector<int> fixed);

  // Minimizer of ½xᵀAx − bᵀx with x[fixed[k]] = fixed_values[k], for this system's fixed set or
  // any other (ascending, unique).
  Eigen::VectorXd solve(const Eigen::VectorXd& rhs, const Eigen::VectorXd& fixed_values) const;
  Eigen::VectorXd solve(const Eigen::VectorXd& rhs, const std::vector<int>& fixed,
                        const Eigen::VectorXd& fixed_values) const;

  // How many unknowns are fixed in one of the sets and free in the other: the extra columns a
  // solve with `fixed` costs.
  size_t difference(const std::vector<int>& fixed) const;
  // How many of those columns a solve with `fixed` must solve for: the others are kept from
  // earlier solves (up to kept_column_bytes of them), so a second solve with the same
  // difference (another β, α or right-hand side) costs one column.
  size_t unsolved_columns(const std::vector<int>& fixed) const;
  const std::vector<int>& fixed() const { return fixed_; }

  static constexpr double kept_column_bytes = 256e6;

 private:
  std::vector<int> differing(const std::vector<int>& fixed) const;  // fixed in one set, free in the other

  const SparseMatrix& system_;
  std::vector<int> fixed_;
  std::vector<bool> is_fixed_;
  CholmodFactor factor_;
  // A_FF⁻¹·B's column per unknown fixed or freed relative to this system's set (see solve()).
  mutable std::unordered_map<int, Eigen::VectorXd> columns_;
  size_t column_capacity_;
};

// One-off: analyses, factors and solves (tests, benchmark).
Eigen::VectorXd solve_constrained(const SparseMatrix& system, const std::vector<int>& fixed,
                                  const Eigen::VectorXd& rhs, const Eigen::VectorXd& fixed_values);

// The bi-Laplacian of the paper's eq. 3.7 with L = M⁻¹K, minimizing ‖L·d − M⁻¹·div g‖ in the
// mass norm, plus λ times the first-order energy ‖∇d − g‖²:
// (K·M⁻¹·K + λ·K) · d = K·M⁻¹ · div g + λ · div g.
SparseMatrix bilaplacian(const SparseMatrix& stiffness, const Eigen::VectorXd& mass, double gradient_weight);
Eigen::VectorXd bilaplacian_rhs(const SparseMatrix& stiffness, const Eigen::VectorXd& mass,
                                const Eigen::VectorXd& divergence, double gradient_weight);

}  // namespace rilievo
