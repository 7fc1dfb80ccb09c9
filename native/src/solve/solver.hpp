#pragma once
// Stage 7's linear algebra: a symmetric system with some unknowns fixed (hard constraints),
// factored once by CHOLMOD and re-solved for any right-hand side and fixed values.
#include "solve/cholmod_factor.hpp"
#include "mesh/operators.hpp"

#include <Eigen/LU>

#include <memory>
#include <unordered_map>
#include <vector>

namespace rilievo {

// A symmetric positive definite system A·x = b with some unknowns fixed (hard constraints),
// factored once for one fixed set and solved for any right-hand side, fixed values — and fixed
// set. The factored matrix keeps A's whole pattern (a fixed unknown's row and column shrink to
// its diagonal), so the factorizations of every fixed set share one CHOLMOD analysis. A solve
// with another fixed set goes through a Schur complement on the kept factor: it costs one solve,
// as a solve with the factored set does, plus a sparse forward solve for each unknown fixed or
// freed relative to the factored set, and the answer is the one a factorization of that set
// would give, to rounding.
class ConstrainedSystem {
 public:
  // `fixed` ascending and unique; `system` and `analysis` (made from `system`) must outlive this.
  ConstrainedSystem(const SparseMatrix& system, const CholmodAnalysis& analysis, std::vector<int> fixed);

  // Minimizer of ½xᵀAx − bᵀx with x[fixed[k]] = fixed_values[k], for this system's fixed set or
  // any other (ascending, unique).
  Eigen::VectorXd solve(const Eigen::VectorXd& rhs, const Eigen::VectorXd& fixed_values) const;
  Eigen::VectorXd solve(const Eigen::VectorXd& rhs, const std::vector<int>& fixed,
                        const Eigen::VectorXd& fixed_values) const;

  // How many unknowns are fixed in one of the sets and free in the other: the side of the
  // Schur complement a solve with `fixed` needs.
  size_t difference(const std::vector<int>& fixed) const;
  // How many of those a solve with `fixed` must solve forward: the others are kept from earlier
  // solves (up to entry_capacity_ entries in all), so a second solve with the same difference
  // (another β, α or right-hand side) needs none.
  size_t unsolved_columns(const std::vector<int>& fixed) const;
  const std::vector<int>& fixed() const { return fixed_; }
  // What it keeps: the factor, the forward-solved columns and the last Schur complement.
  double bytes() const;

 private:
  std::vector<int> differing(const std::vector<int>& fixed) const;  // fixed in one set, free in the other

  const SparseMatrix& system_;
  std::vector<int> fixed_;
  std::vector<bool> is_fixed_;
  CholmodFactor factor_;
  // The Schur complement of the last difference solved with, ready for the next solve with it.
  // `unknowns`: the freed ones (the first `freed`), then the newly fixed ones.
  void factor_schur(std::vector<int> unknowns, Eigen::Index freed) const;

  // f = L⁻¹·P·(b_F − A_FK·x_K) of the last solve, and what it was solved from.
  mutable Eigen::VectorXd forwarded_, forwarded_from_;
  // L⁻¹·P·B's column per unknown fixed or freed relative to this system's set (see solve()).
  mutable std::unordered_map<int, std::shared_ptr<const CholmodFactor::SparseColumn>> forward_;
  mutable size_t kept_entries_ = 0;
  static constexpr size_t entry_capacity_ = 16'000'000;  // 256 MB
  struct Schur {
    // The difference it is of, in the order of y: the freed unknowns, then the newly fixed ones
    // (a freed one is fixed in the factored set, a newly fixed one is not: the list says which).
    std::vector<int> unknowns;
    std::vector<std::shared_ptr<const CholmodFactor::SparseColumn>> columns;  // Y = L⁻¹·P·B
    Eigen::MatrixXd gram;                      // Yᵀ·Y
    Eigen::VectorXd balance;
    Eigen::MatrixXd balanced;                  // balance·S·balance
    Eigen::FullPivLU<Eigen::MatrixXd> lu;
  };
  mutable Schur schur_;
};

// One-off: analyses, factors and solves (tests, benchmark).
Eigen::VectorXd solve_constrained(const SparseMatrix& system, const std::vector<int>& fixed,
                                  const Eigen::VectorXd& rhs, const Eigen::VectorXd& fixed_values);

}  // namespace rilievo
