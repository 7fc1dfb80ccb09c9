#include "solve/reference_solve.hpp"

#include <Eigen/CholmodSupport>

#include <stdexcept>

namespace rilievo {

Eigen::VectorXd reference_constrained_solve(const SparseMatrix& system, const std::vector<int>& fixed,
                                            const Eigen::VectorXd& rhs, const Eigen::VectorXd& fixed_values) {
  const Eigen::Index n = system.rows();
  if (rhs.size() != n) throw std::invalid_argument("one right-hand side value per unknown is needed");
  if (fixed_values.size() != static_cast<Eigen::Index>(fixed.size()))
    throw std::invalid_argument("one value per fixed unknown is needed");
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
  std::vector<Eigen::Index> free_index(static_cast<size_t>(n), 0);
  for (size_t k = 0; k < fixed.size(); ++k) {
    x[fixed[k]] = fixed_values[static_cast<Eigen::Index>(k)];
    free_index[fixed[k]] = -1;
  }
  std::vector<int> free;
  for (Eigen::Index v = 0; v < n; ++v)
    if (free_index[v] == 0) free_index[v] = static_cast<Eigen::Index>(free.size()), free.push_back(static_cast<int>(v));
  if (free.empty()) return x;

  // b_F − A_FK·x_K, and A_FF, entry by entry.
  const Eigen::VectorXd moved = rhs - system * x;
  Eigen::VectorXd reduced(static_cast<Eigen::Index>(free.size()));
  std::vector<Eigen::Triplet<double>> entries;
  for (size_t f = 0; f < free.size(); ++f) {
    reduced[static_cast<Eigen::Index>(f)] = moved[free[f]];
    for (SparseMatrix::InnerIterator it(system, free[f]); it; ++it)
      if (free_index[it.row()] >= 0) entries.emplace_back(free_index[it.row()], static_cast<Eigen::Index>(f), it.value());
  }
  SparseMatrix free_system(static_cast<Eigen::Index>(free.size()), static_cast<Eigen::Index>(free.size()));
  free_system.setFromTriplets(entries.begin(), entries.end());

  Eigen::CholmodSupernodalLLT<SparseMatrix, Eigen::Lower> factor(free_system);
  if (factor.info() != Eigen::Success) throw std::runtime_error("the constrained system is not positive definite");
  const Eigen::VectorXd solved = factor.solve(reduced);
  if (factor.info() != Eigen::Success) throw std::runtime_error("CHOLMOD's solve failed");
  for (size_t f = 0; f < free.size(); ++f) x[free[f]] = solved[static_cast<Eigen::Index>(f)];
  return x;
}

}  // namespace rilievo
