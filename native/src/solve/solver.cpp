#include "solve/solver.hpp"

#include "base/memory_size.hpp"

#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <stdexcept>
#include <unordered_set>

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
      factor_(analysis, decoupled(system, is_fixed_)) {}

std::vector<int> ConstrainedSystem::differing(const std::vector<int>& fixed) const {
  std::vector<int> either;
  std::set_symmetric_difference(fixed_.begin(), fixed_.end(), fixed.begin(), fixed.end(), std::back_inserter(either));
  return either;
}

size_t ConstrainedSystem::difference(const std::vector<int>& fixed) const { return differing(fixed).size(); }

size_t ConstrainedSystem::unsolved_columns(const std::vector<int>& fixed) const {
  const std::vector<int> either = differing(fixed);
  return static_cast<size_t>(std::count_if(either.begin(), either.end(), [&](int v) { return !forward_.count(v); }));
}

Eigen::VectorXd ConstrainedSystem::solve(const Eigen::VectorXd& rhs, const Eigen::VectorXd& fixed_values) const {
  return solve(rhs, fixed_, fixed_values);
}

// With F the factored system's free unknowns, G those it leaves free that are fixed now and R
// those it fixes that are free now: x_F and x_R solve the KKT system
//   [A_FF  B] [x_F]   [b_F − A_FK·x_K]
//   [Bᵀ    D] [ y ] = [s            ]     B = [A_FR  E_Gᵀ],  D = [A_RR 0; 0 0],  y = [x_R; λ],
// with K the unknowns fixed in both and s = [b_R − A_RK·x_K; x_G]. Its Schur complement
// S = D − Bᵀ·A_FF⁻¹·B is |R| + |G| square. B's columns are sparse, and so are their forward
// solves Y = L⁻¹·P·B on the kept factor (P·A_FF·Pᵀ = L·Lᵀ): Bᵀ·A_FF⁻¹·B = Yᵀ·Y. With
// f = L⁻¹·P·(b_F − A_FK·x_K), y solves S·y = s − Yᵀ·f and x_F = Pᵀ·L⁻ᵀ·(f − Y·y): one forward and
// one backward solve, as many as without the difference, and a sparse forward solve per unknown
// in it (kept for the next solve with it, and S's factorization too).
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
  Eigen::VectorXd free_part = Eigen::VectorXd::Zero(n);
  for (Eigen::Index v = 0; v < n; ++v)
    if (!is_fixed_[v]) free_part[v] = reduced[v];

  // f depends on the right-hand side and the values of the unknowns fixed in both sets only,
  // so the guard rounds of one solve, which fix more unknowns at each round, share it.
  if (free_part.size() != forwarded_from_.size() || free_part != forwarded_from_) {
    forwarded_ = factor_.forward(free_part);
    forwarded_from_ = free_part;
  }
  const Eigen::Index freed = static_cast<Eigen::Index>(newly_free.size());
  const Eigen::Index extra = freed + static_cast<Eigen::Index>(newly_fixed.size());
  if (extra == 0) {
    Eigen::VectorXd x = factor_.backward(forwarded_);
    for (size_t k = 0; k < fixed.size(); ++k) x[fixed[k]] = fixed_values[static_cast<Eigen::Index>(k)];
    return x;
  }

  std::vector<int> unknowns(newly_free);
  unknowns.insert(unknowns.end(), newly_fixed.begin(), newly_fixed.end());
  if (schur_.unknowns != unknowns) factor_schur(std::move(unknowns), freed);

  // Y's columns are sparse: Yᵀ·f and f − Y·y go column by column.
  Eigen::VectorXd forwarded = forwarded_;
  Eigen::VectorXd small_rhs(extra);
  for (Eigen::Index j = 0; j < extra; ++j) {
    double projected = 0.0;  // (Bᵀ·A_FF⁻¹·(b_F − A_FK·x_K))_j
    for (const auto& [row, value] : *schur_.columns[j]) projected += value * forwarded[row];
    small_rhs[j] = (j < freed ? reduced[newly_free[j]] : value_of[newly_fixed[j - freed]]) - projected;
  }
  const Eigen::VectorXd balanced_rhs = schur_.balance.cwiseProduct(small_rhs);
  const Eigen::VectorXd z = schur_.lu.solve(balanced_rhs);
  const double residual = (schur_.balanced * z - balanced_rhs).norm();
  if (!z.allFinite() || residual > 1e-6 * (balanced_rhs.norm() + schur_.balanced.norm() * z.norm()))
    throw std::runtime_error("the constrained system is not positive definite");
  const Eigen::VectorXd y = schur_.balance.cwiseProduct(z);
  for (Eigen::Index j = 0; j < extra; ++j)
    for (const auto& [row, value] : *schur_.columns[j]) forwarded[row] -= value * y[j];
  Eigen::VectorXd x = factor_.backward(forwarded);
  for (Eigen::Index j = 0; j < freed; ++j) x[newly_free[j]] = y[j];
  for (size_t k = 0; k < fixed.size(); ++k) x[fixed[k]] = fixed_values[static_cast<Eigen::Index>(k)];
  return x;
}

void ConstrainedSystem::factor_schur(std::vector<int> unknowns, Eigen::Index freed) const {
  const Eigen::Index n = system_.rows();
  const Eigen::Index extra = static_cast<Eigen::Index>(unknowns.size());

  // Y's columns: those of unknowns an earlier solve has solved forward are kept; for the others
  // B's column, a freed unknown's column of A on the factored system's free rows or a newly
  // fixed one's unit column, is solved forward now.
  std::vector<std::shared_ptr<const CholmodFactor::SparseColumn>> columns(static_cast<size_t>(extra));
  std::vector<CholmodFactor::SparseColumn> missing;
  std::vector<Eigen::Index> missing_slot;
  for (Eigen::Index j = 0; j < extra; ++j) {
    const int u = unknowns[j];
    if (const auto kept = forward_.find(u); kept != forward_.end()) {
      columns[j] = kept->second;
      continue;
    }
    CholmodFactor::SparseColumn column;
    if (j < freed) {
      for (SparseMatrix::InnerIterator it(system_, u); it; ++it)
        if (!is_fixed_[it.row()]) column.emplace_back(it.row(), it.value());
    } else {
      column.emplace_back(u, 1.0);
    }
    missing.push_back(std::move(column));
    missing_slot.push_back(j);
  }
  std::vector<CholmodFactor::SparseColumn> solved = factor_.forward(missing);
  for (size_t k = 0; k < solved.size(); ++k) {
    const Eigen::Index j = missing_slot[k];
    // The cache drops what it holds when full; this difference's columns live on in schur_.
    if (kept_entries_ + solved[k].size() > entry_capacity_) forward_.clear(), kept_entries_ = 0;
    kept_entries_ += solved[k].size();
    columns[j] = std::make_shared<const CholmodFactor::SparseColumn>(std::move(solved[k]));
    forward_[unknowns[j]] = columns[j];
  }

  // Yᵀ·Y: the entries between unknowns of the last difference are kept from it (a guard round
  // adds a few unknowns to the last one's); each new unknown's row is its column, scattered
  // once, against every column.
  std::unordered_map<int, Eigen::Index> earlier;
  for (size_t j = 0; j < schur_.unknowns.size(); ++j) earlier[schur_.unknowns[j]] = static_cast<Eigen::Index>(j);
  std::vector<Eigen::Index> earlier_index(static_cast<size_t>(extra), -1);
  for (Eigen::Index j = 0; j < extra; ++j)
    if (const auto found = earlier.find(unknowns[j]); found != earlier.end()) earlier_index[j] = found->second;
  Eigen::MatrixXd gram(extra, extra);
  Eigen::VectorXd scattered = Eigen::VectorXd::Zero(n);
  for (Eigen::Index j = 0; j < extra; ++j) {
    if (earlier_index[j] >= 0) {
      for (Eigen::Index i = 0; i < extra; ++i)
        if (earlier_index[i] >= 0) gram(i, j) = schur_.gram(earlier_index[i], earlier_index[j]);
      continue;
    }
    for (const auto& [row, value] : *columns[j]) scattered[row] = value;
    for (Eigen::Index i = 0; i < extra; ++i) {
      if (i > j && earlier_index[i] < 0) continue;  // a new unknown after j: its own turn comes
      double dot = 0.0;
      for (const auto& [row, value] : *columns[i]) dot += value * scattered[row];
      gram(i, j) = gram(j, i) = dot;
    }
    for (const auto& [row, value] : *columns[j]) scattered[row] = 0.0;
  }

  Eigen::MatrixXd schur = -gram;
  for (Eigen::Index j = 0; j < freed; ++j)
    for (SparseMatrix::InnerIterator it(system_, unknowns[j]); it; ++it)
      for (Eigen::Index i = 0; i < freed; ++i)
        if (unknowns[i] == it.row()) schur(i, j) += it.value();
  // The freed unknowns' rows are of the system's scale, the newly fixed ones' of its inverse's:
  // balanced by the diagonal before the pivoted LU, which is judged by its residual (a rank
  // test would mistake the spread of scales for a rank deficiency).
  schur_.balance.resize(extra);
  for (Eigen::Index j = 0; j < extra; ++j) {
    const double d = std::abs(schur(j, j));
    schur_.balance[j] = d > 0.0 && std::isfinite(d) ? 1.0 / std::sqrt(d) : 1.0;
  }
  schur_.balanced = schur_.balance.asDiagonal() * schur * schur_.balance.asDiagonal();
  schur_.lu.compute(schur_.balanced);
  schur_.unknowns = std::move(unknowns);
  schur_.columns = std::move(columns);
  schur_.gram = std::move(gram);
}

Eigen::VectorXd solve_constrained(const SparseMatrix& system, const std::vector<int>& fixed,
                                  const Eigen::VectorXd& rhs, const Eigen::VectorXd& fixed_values) {
  const CholmodAnalysis analysis(system);
  return ConstrainedSystem(system, analysis, fixed).solve(rhs, fixed_values);
}

double ConstrainedSystem::bytes() const {
  // A column is shared between the kept ones and the Schur complement's: counted once.
  std::unordered_set<const CholmodFactor::SparseColumn*> columns;
  for (const auto& [unknown, column] : forward_) columns.insert(column.get());
  for (const auto& column : schur_.columns) columns.insert(column.get());
  double bytes = factor_.bytes() + bytes_of(fixed_) + bytes_of(is_fixed_) + bytes_of(forwarded_) +
                 bytes_of(forwarded_from_) + bytes_of(schur_.unknowns) + bytes_of(schur_.gram) +
                 bytes_of(schur_.balance) + bytes_of(schur_.balanced) +
                 sizeof(double) * static_cast<double>(schur_.lu.rows() * schur_.lu.cols()) +  // 0 before any update
                 2.0 * static_cast<double>(schur_.lu.rows()) * sizeof(int);
  for (const CholmodFactor::SparseColumn* column : columns) bytes += bytes_of(*column);
  return bytes;
}

}  // namespace rilievo
