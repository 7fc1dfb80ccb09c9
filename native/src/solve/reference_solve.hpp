#pragma once
// The constrained solve done plainly: the free unknowns' system A_FF·x_F = b_F − A_FK·x_K,
// assembled and factored from scratch by Eigen's CHOLMOD wrapper at every solve. Slow and plainly
// right, it is the oracle the fast path (a kept factorization, Schur updates on it, sparse
// forward solves on CHOLMOD's supernodes) is tested against, and it can stand in for it
// (SolveParams::backend).
#include "mesh/operators.hpp"

#include <vector>

namespace rilievo {

// Minimizer of ½xᵀAx − bᵀx with x[fixed[k]] = fixed_values[k]; `fixed` ascending and unique.
// Throws std::runtime_error when A_FF is not positive definite.
Eigen::VectorXd reference_constrained_solve(const SparseMatrix& system, const std::vector<int>& fixed,
                                            const Eigen::VectorXd& rhs, const Eigen::VectorXd& fixed_values);

}  // namespace rilievo
