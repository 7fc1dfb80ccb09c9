#pragma once
// Supernodal Cholesky by CHOLMOD. The ordering and symbolic analysis of a sparsity pattern are
// kept apart from the numeric factorization, because on the bi-Laplacian the analysis (METIS
// nested dissection) costs about as much as the factorization itself: every matrix with the same
// pattern (every set of fixed unknowns, see solver.hpp) shares one analysis.
#include <Eigen/Core>
#include <Eigen/SparseCore>

#include <memory>
#include <utility>
#include <vector>

namespace rilievo {

// The lower triangle of a symmetric matrix's pattern by columns: column c's rows (c and below,
// ascending) are rows[column_start[c] .. column_start[c + 1]).
struct LowerPattern {
  Eigen::Index size = 0;
  std::vector<Eigen::Index> column_start{0};
  std::vector<Eigen::Index> rows;
};

class CholmodAnalysis {
 public:
  // Orders and analyses the pattern of a symmetric matrix (its lower triangle is read).
  explicit CholmodAnalysis(const Eigen::SparseMatrix<double>& pattern);
  // The same from the pattern alone, with no values to copy.
  explicit CholmodAnalysis(const LowerPattern& pattern);
  ~CholmodAnalysis();
  CholmodAnalysis(CholmodAnalysis&&) noexcept;
  CholmodAnalysis& operator=(CholmodAnalysis&&) noexcept;

  Eigen::Index size() const;
  double factor_flops() const;     // of one numeric factorization
  double factor_nonzeros() const;  // in L: a solve reads each twice
  double bytes() const;            // what the symbolic factor holds (CHOLMOD's own arrays)

 private:
  friend class CholmodFactor;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class CholmodFactor {
 public:
  // Factors a symmetric positive definite matrix (its lower triangle is read) whose pattern is
  // the analysed one or part of it. Throws std::runtime_error when it is not positive definite
  // or CHOLMOD fails.
  CholmodFactor(const CholmodAnalysis& analysis, const Eigen::SparseMatrix<double>& matrix);
  // Analyses and factors in one go.
  explicit CholmodFactor(const Eigen::SparseMatrix<double>& matrix);
  ~CholmodFactor();
  CholmodFactor(CholmodFactor&&) noexcept;
  CholmodFactor& operator=(CholmodFactor&&) noexcept;

  // A solve in its two halves, for one right-hand side: forward gives L⁻¹·P·b, backward
  // Pᵀ·L⁻ᵀ·f, and backward(forward(b)) = A⁻¹·b.
  Eigen::VectorXd forward(const Eigen::VectorXd& rhs) const;
  Eigen::VectorXd backward(const Eigen::VectorXd& forwarded) const;

  // (row, value) pairs, rows ascending.
  using SparseColumn = std::vector<std::pair<Eigen::Index, double>>;
  // y = L⁻¹·P·b for each sparse b, where P·A·Pᵀ = L·Lᵀ: each touches only the rows its entries
  // reach in the elimination tree (a few thousand at 100k unknowns, not all of them), and
  // bᵀ·A⁻¹·c = y_b·y_c is all a Schur complement needs of them. The rows of y are positions in
  // the factor's order (those of forward()'s result). The columns are solved side by side on
  // the cores.
  std::vector<SparseColumn> forward(const std::vector<SparseColumn>& columns) const;

  double bytes() const;  // what the factor holds: CHOLMOD's arrays, and the order kept beside them

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rilievo
