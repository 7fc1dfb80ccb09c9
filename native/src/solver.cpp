#include "solver.hpp"

#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <stdexcept>

namespace rilievo {

namespace {

// The system with the rows and columns of `is_fixed` shrunk to a unit diagonal: same pattern,
// so CHOLMOD's analysis of `system` serves; the fixed unknowns are decoupled and read 0.
SparseMatrix decoupled(const SparseMatrix& system, const std::vector<bool>& is_fixed) {
  SparseMatrix matrix = system;
  std::vector<bool> has_diagonal(is_fixed.size(), false);
  for (Eigen::Index c = 0; c < matrix.outerSize(); ++c)
    for (SparseMatrix::InnerIterator it(matrix, c); it; ++it) {
      if (it.row() == c) has_diagonal[c] = true;
      if (is_fixed[it.row()] || is_fixed[c]) it.valueRef() = it.row() == c ? 1.0 : 0.0;
    }
  // A vertex on no face has no entry at all; its unit diagonal still lies in the factor's pattern.
  for (size_t v = 0; v < is_fixed.size(); ++v)
    if (is_fixed[v] && !has_diagonal[v]) matrix.coeffRef(static_cast<Eigen::Index>(v), static_cast<Eigen::Index>(v)) = 1.0;
  return matrix;
}

std::vector<bool> membership(const std::vector<int>& indices, Eigen::Index n) {
  std::vector<bool> member(static_cast<size_t>(n), false);
  for (const int v : indices) member[v] = true;
  return member;
}

}  // namespace

ConstrainedSystem::ConstrainedSystem(const SparseMatrix& system, const CholmodAnalysis& analysis, std::vector<int> fixed)
    : system_(system),
      fixed_(std::move(fixed)),
      is_fixed_(membership(fixed_, system.rows())),
      factor_(analysis, decoupled(system, is_fixed_)),
      column_capacity_(static_cast<size_t>(kept_column_bytes / (8.0 * static_cast<double>(std::max<Eigen::Index>(1, system.rows()))))) {}

std::vector<int> ConstrainedSystem::differing(const std::vector<int>& fixed) const {
  std::vector<int> either;
  std::set_symmetric_difference(fixed_.begin(), fixed_.end(), fixed.begin(), fixed.end(), std::back_inserter(either));
  return either;
}

size_t ConstrainedSystem::difference(const std::vector<int>& fixed) const { return differing(fixed).size(); }

size_t ConstrainedSystem::unsolved_columns(const std::vector<int>& fixed) const {
  const std::vector<int> either = differing(fixed);
  return static_cast<size_t>(std::count_if(either.begin(), either.end(), [&](int v) { return !columns_.count(v); }));
}

Eigen::VectorXd ConstrainedSystem::solve(const Eigen::VectorXd& rhs, const Eigen::VectorXd& fixed_values) const {
  return solve(rhs, fixed_, fixed_values);
}

// With F the factored system's free unknowns, G those it leaves free that are fixed now and R
// those it fixes that are free now: x_F and x_R solve the KKT system
//   [A_FF  B] [x_F]   [b_F − A_FK·x_K]
//   [Bᵀ    D] [ y ] = [s            ]     B = [A_FR  E_Gᵀ],  D = [A_RR 0; 0 0],  y = [x_R; λ],
// with K the unknowns fixed in both and s = [b_R − A_RK·x_K; x_G]. Its Schur complement
// S = D − Bᵀ·A_FF⁻¹·B is |R| + |G| square, and A_FF⁻¹ comes from the kept factor.
Eigen::VectorXd ConstrainedSystem::solve(const Eigen::VectorXd& rhs, const std::vector<int>& fixed,
                                         const Eigen::VectorXd& fixed_values) const {
  const Eigen::Index n = system_.rows();
  if (rhs.size() != n) throw std::invalid_argument("one right-hand side value per unknown is needed");
  if (fixed_values.size() != static_cast<Eigen::Index>(fixed.size()))
    throw std::invalid_argument("one value per fixed unknown is needed");
  std::vector<int> newly_fixed, newly_free;
  std::set_difference(fixed.begin(), fixed.end(), fixed_.begin(), fixed_.end(), std::back_inserter(newly_fixed));
  std::set_difference(fixed_.begin(), fixed_.end(), fixed.begin(), fixed.end(), std::back_inserter(newly_free));

  // b − A·x_K, from the columns of the unknowns fixed in both sets only.
  Eigen::VectorXd value_of = Eigen::VectorXd::Zero(n), reduced = rhs;
  for (size_t k = 0; k < fixed.size(); ++k) {
    const double value = fixed_values[static_cast<Eigen::Index>(k)];
    value_of[fixed[k]] = value;
    if (is_fixed_[fixed[k]] && value != 0.0)
      for (SparseMatrix::InnerIterator it(system_, fixed[k]); it; ++it) reduced[it.row()] -= it.value() * value;
  }

  const Eigen::Index freed = static_cast<Eigen::Index>(newly_free.size());
  const Eigen::Index extra = freed + static_cast<Eigen::Index>(newly_fixed.size());
  const auto unknown = [&](Eigen::Index j) { return j < freed ? newly_free[j] : newly_fixed[j - freed]; };
  // One block solve for the right-hand side and the columns of B not kept from an earlier solve.
  std::vector<Eigen::Index> missing;
  for (Eigen::Index j = 0; j < extra; ++j)
    if (!columns_.count(unknown(j))) missing.push_back(j);
  Eigen::MatrixXd block = Eigen::MatrixXd::Zero(n, static_cast<Eigen::Index>(missing.size()) + 1);
  for (Eigen::Index v = 0; v < n; ++v)
    if (!is_fixed_[v]) block(v, 0) = reduced[v];
  for (size_t k = 0; k < missing.size(); ++k) {
    const Eigen::Index j = missing[k];
    if (j < freed) {
      for (SparseMatrix::InnerIterator it(system_, newly_free[j]); it; ++it)
        if (!is_fixed_[it.row()]) block(it.row(), static_cast<Eigen::Index>(k) + 1) = it.value();
    } else {
      block(newly_fixed[j - freed], static_cast<Eigen::Index>(k) + 1) = 1.0;
    }
  }
  const Eigen::MatrixXd block_solved = factor_.solve(block);
  Eigen::MatrixXd solved(n, extra + 1);  // [A_FF⁻¹(b_F − A_FK·x_K), A_FF⁻¹·B]
  solved.col(0) = block_solved.col(0);
  for (Eigen::Index j = 0, next = 1; j < extra; ++j)
    solved.col(j + 1) = next <= static_cast<Eigen::Index>(missing.size()) && missing[next - 1] == j
                            ? block_solved.col(next++)
                            : columns_.at(unknown(j));
  if (columns_.size() + missing.size() > column_capacity_) columns_.clear();
  for (size_t k = 0; k < missing.size() && columns_.size() < column_capacity_; ++k)
    columns_.emplace(unknown(missing[k]), block_solved.col(static_cast<Eigen::Index>(k) + 1));

  Eigen::VectorXd x = solved.col(0);
  if (extra > 0) {
    // Bᵀ·solved, row by row: B's columns are sparse.
    Eigen::MatrixXd projected(extra, extra + 1);
    for (Eigen::Index j = 0; j < freed; ++j) {
      projected.row(j).setZero();
      for (SparseMatrix::InnerIterator it(system_, newly_free[j]); it; ++it)
        if (!is_fixed_[it.row()]) projected.row(j) += it.value() * solved.row(it.row());
    }
    for (Eigen::Index j = freed; j < extra; ++j) projected.row(j) = solved.row(newly_fixed[j - freed]);

    Eigen::MatrixXd schur = -projected.rightCols(extra);
    Eigen::VectorXd small_rhs(extra);
    for (Eigen::Index j = 0; j < freed; ++j) {
      small_rhs[j] = reduced[newly_free[j]];
      for (SparseMatrix::InnerIterator it(system_, newly_free[j]); it; ++it)
        for (Eigen::Index i = 0; i < freed; ++i)
          if (newly_free[i] == it.row()) schur(i, j) += it.value();
    }
    for (Eigen::Index j = freed; j < extra; ++j) small_rhs[j] = value_of[newly_fixed[j - freed]];
    small_rhs -= projected.col(0);

    // The freed unknowns' rows are of the system's scale, the newly fixed ones' of its inverse's:
    // balanced by the diagonal before the pivoted LU, which is judged by its residual (a rank
    // test would mistake the spread of scales for a rank deficiency).
    Eigen::VectorXd balance(extra);
    for (Eigen::Index j = 0; j < extra; ++j) {
      const double d = std::abs(schur(j, j));
      balance[j] = d > 0.0 && std::isfinite(d) ? 1.0 / std::sqrt(d) : 1.0;
    }
    const Eigen::MatrixXd balanced = balance.asDiagonal() * schur * balance.asDiagonal();
    const Eigen::VectorXd balanced_rhs = balance.cwiseProduct(small_rhs);
    const Eigen::VectorXd z = balanced.fullPivLu().solve(balanced_rhs);
    const double residual = (balanced * z - balanced_rhs).norm();
    if (!z.allFinite() || residual > 1e-6 * (balanced_rhs.norm() + balanced.norm() * z.norm()))
      throw std::runtime_error("the constrained system is not positive definite");
    const Eigen::VectorXd y = balance.cwiseProduct(z);
    x -= solved.rightCols(extra) * y;
    for (Eigen::Index j = 0; j < freed; ++j) x[newly_free[j]] = y[j];
  }
  for (size_t k = 0; k < fixed.size(); ++k) x[fixed[k]] = fixed_values[static_cast<Eigen::Index>(k)];
  return x;
}

Eigen::VectorXd solve_constrained(const SparseMatrix& system, const std::vector<int>& fixed,
                                  const Eigen::VectorXd& rhs, const Eigen::VectorXd& fixed_values) {
  const CholmodAnalysis analysis(system);
  return ConstrainedSystem(system, analysis, fixed).solve(rhs, fixed_values);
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
