#pragma once
// Stage 7's linear algebra: a symmetric system with some unknowns fixed (hard constraints),
// factored once by CHOLMOD and re-solved for any right-hand side and fixed values.
#include "cholmod_factor.hpp"
#include "operators.hpp"

#include <optional>
#include <vector>

namespace rilievo {

class ConstrainedSystem {
 public:
  // `system` is n×n symmetric; `fixed` lists the constrained unknowns (ascending, unique).
  ConstrainedSystem(const SparseMatrix& system, std::vector<int> fixed);

  // Minimizer with x[fixed[k]] = fixed_values[k]: solves A_ff·x_f = b_f − A_fc·x_c.
  Eigen::VectorXd solve(const Eigen::VectorXd& rhs, const Eigen::VectorXd& fixed_values) const;

  const std::vector<int>& fixed() const { return fixed_; }

 private:
  std::vector<int> fixed_;
  std::vector<int> free_;
  SparseMatrix free_fixed_;  // A_fc
  std::optional<CholmodFactor> factor_;
};

// The bi-Laplacian of the paper's eq. 3.7 with L = M⁻¹K, minimizing ‖L·d − M⁻¹·div g‖ in the
// mass norm, plus λ times the first-order energy ‖∇d − g‖²:
// (K·M⁻¹·K + λ·K) · d = K·M⁻¹ · div g + λ · div g.
SparseMatrix bilaplacian(const SparseMatrix& stiffness, const Eigen::VectorXd& mass, double gradient_weight);
Eigen::VectorXd bilaplacian_rhs(const SparseMatrix& stiffness, const Eigen::VectorXd& mass,
                                const Eigen::VectorXd& divergence, double gradient_weight);

}  // namespace rilievo
