#include "cholmod_factor.hpp"

#include <cholmod.h>

#include <stdexcept>
#include <string>

namespace rilievo {

struct CholmodFactor::Impl {
  cholmod_common common;
  cholmod_factor* factor = nullptr;
  Eigen::Index n = 0;

  Impl() {
    cholmod_l_start(&common);
    common.supernodal = CHOLMOD_SUPERNODAL;
    common.print = 0;
    common.error_handler = nullptr;
  }
  ~Impl() {
    if (factor) cholmod_l_free_factor(&factor, &common);
    cholmod_l_finish(&common);
  }
};

CholmodFactor::CholmodFactor(const Eigen::SparseMatrix<double>& matrix) : impl_(std::make_unique<Impl>()) {
  const Eigen::SparseMatrix<double> lower = matrix.triangularView<Eigen::Lower>();
  impl_->n = lower.rows();
  cholmod_common* common = &impl_->common;
  cholmod_sparse* a = cholmod_l_allocate_sparse(lower.rows(), lower.cols(), lower.nonZeros(), 1, 1, -1,
                                                CHOLMOD_REAL, common);
  if (!a) throw std::runtime_error("CHOLMOD could not allocate the system matrix (out of memory?)");
  auto* column_start = static_cast<SuiteSparse_long*>(a->p);
  auto* row_index = static_cast<SuiteSparse_long*>(a->i);
  auto* value = static_cast<double*>(a->x);
  for (Eigen::Index c = 0; c <= lower.cols(); ++c) column_start[c] = lower.outerIndexPtr()[c];
  for (Eigen::Index k = 0; k < lower.nonZeros(); ++k) {
    row_index[k] = lower.innerIndexPtr()[k];
    value[k] = lower.valuePtr()[k];
  }

  impl_->factor = cholmod_l_analyze(a, common);
  const bool factored = impl_->factor && cholmod_l_factorize(a, impl_->factor, common);
  cholmod_l_free_sparse(&a, common);
  if (!factored || common->status == CHOLMOD_NOT_POSDEF ||
      (impl_->factor && impl_->factor->minor < static_cast<size_t>(impl_->n))) {
    const std::string reason = common->status == CHOLMOD_OUT_OF_MEMORY
                                   ? "CHOLMOD ran out of memory factoring the system"
                                   : "the constrained system is not positive definite";
    throw std::runtime_error(reason);
  }
}

CholmodFactor::~CholmodFactor() = default;
CholmodFactor::CholmodFactor(CholmodFactor&&) noexcept = default;
CholmodFactor& CholmodFactor::operator=(CholmodFactor&&) noexcept = default;

Eigen::Index CholmodFactor::size() const { return impl_->n; }

Eigen::VectorXd CholmodFactor::solve(const Eigen::VectorXd& rhs) const {
  cholmod_common* common = &impl_->common;
  cholmod_dense* b = cholmod_l_allocate_dense(impl_->n, 1, impl_->n, CHOLMOD_REAL, common);
  if (!b) throw std::runtime_error("CHOLMOD could not allocate the right-hand side");
  Eigen::Map<Eigen::VectorXd>(static_cast<double*>(b->x), impl_->n) = rhs;
  cholmod_dense* x = cholmod_l_solve(CHOLMOD_A, impl_->factor, b, common);
  cholmod_l_free_dense(&b, common);
  if (!x) throw std::runtime_error("CHOLMOD solve failed");
  Eigen::VectorXd result = Eigen::Map<const Eigen::VectorXd>(static_cast<const double*>(x->x), impl_->n);
  cholmod_l_free_dense(&x, common);
  return result;
}

}  // namespace rilievo
