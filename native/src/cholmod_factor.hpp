#pragma once
// A supernodal Cholesky factorization by CHOLMOD, kept for repeated solves.
#include <Eigen/Core>
#include <Eigen/SparseCore>

#include <memory>

namespace rilievo {

class CholmodFactor {
 public:
  // Factors a symmetric positive definite matrix (its lower triangle is read). Throws
  // std::runtime_error when it is not positive definite or CHOLMOD fails.
  explicit CholmodFactor(const Eigen::SparseMatrix<double>& matrix);
  ~CholmodFactor();
  CholmodFactor(CholmodFactor&&) noexcept;
  CholmodFactor& operator=(CholmodFactor&&) noexcept;

  Eigen::VectorXd solve(const Eigen::VectorXd& rhs) const;
  Eigen::Index size() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rilievo
