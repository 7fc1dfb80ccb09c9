#include "solver.hpp"

#include <stdexcept>

namespace rilievo {

ConstrainedSystem::ConstrainedSystem(const SparseMatrix& system, std::vector<int> fixed)
    : fixed_(std::move(fixed)) {
  const Eigen::Index n = system.rows();
  // Each unknown's place: its index among the free ones, or −(its index among the fixed) − 1.
  std::vector<int> slot(n, 0);
  for (size_t k = 0; k < fixed_.size(); ++k) slot[fixed_[k]] = -static_cast<int>(k) - 1;
  for (Eigen::Index v = 0; v < n; ++v) {
    if (slot[v] < 0) continue;
    slot[v] = static_cast<int>(free_.size());
    free_.push_back(static_cast<int>(v));
  }

  std::vector<Eigen::Triplet<double>> free_entries, coupling_entries;
  for (Eigen::Index c = 0; c < system.outerSize(); ++c) {
    for (SparseMatrix::InnerIterator it(system, c); it; ++it) {
      const int row = slot[it.row()], col = slot[c];
      if (row < 0) continue;
      if (col >= 0) free_entries.emplace_back(row, col, it.value());
      else coupling_entries.emplace_back(row, -col - 1, it.value());
    }
  }
  const auto free_count = static_cast<Eigen::Index>(free_.size());
  free_fixed_.resize(free_count, static_cast<Eigen::Index>(fixed_.size()));
  free_fixed_.setFromTriplets(coupling_entries.begin(), coupling_entries.end());
  if (free_count > 0) {
    SparseMatrix free_block(free_count, free_count);
    free_block.setFromTriplets(free_entries.begin(), free_entries.end());
    factor_.emplace(free_block);
  }
}

Eigen::VectorXd ConstrainedSystem::solve(const Eigen::VectorXd& rhs, const Eigen::VectorXd& fixed_values) const {
  if (fixed_values.size() != static_cast<Eigen::Index>(fixed_.size()))
    throw std::invalid_argument("one value per fixed unknown is needed");
  Eigen::VectorXd x(rhs.size());
  for (size_t k = 0; k < fixed_.size(); ++k) x[fixed_[k]] = fixed_values[k];
  if (!factor_) return x;
  Eigen::VectorXd free_rhs(free_.size());
  for (size_t k = 0; k < free_.size(); ++k) free_rhs[k] = rhs[free_[k]];
  free_rhs -= free_fixed_ * fixed_values;
  const Eigen::VectorXd solved = factor_->solve(free_rhs);
  for (size_t k = 0; k < free_.size(); ++k) x[free_[k]] = solved[k];
  return x;
}

SparseMatrix bilaplacian(const SparseMatrix& stiffness, const Eigen::VectorXd& mass, double gradient_weight) {
  // M⁻¹·K by scaling each entry by its row's inverse mass: Eigen's diagonal-times-sparse into a
  // sparse matrix copies row by row, which took most of the time on large meshes.
  SparseMatrix scaled = stiffness;
  for (Eigen::Index c = 0; c < scaled.outerSize(); ++c)
    for (SparseMatrix::InnerIterator it(scaled, c); it; ++it) it.valueRef() /= mass[it.row()];
  return SparseMatrix(stiffness * scaled + gradient_weight * stiffness);
}

Eigen::VectorXd bilaplacian_rhs(const SparseMatrix& stiffness, const Eigen::VectorXd& mass,
                                const Eigen::VectorXd& divergence, double gradient_weight) {
  return stiffness * divergence.cwiseQuotient(mass) + gradient_weight * divergence;
}

}  // namespace rilievo
