#include "cholmod_factor.hpp"

#include <cholmod.h>

#include <stdexcept>
#include <string>

namespace rilievo {

namespace {

struct Common {
  cholmod_common common;
  Common() {
    cholmod_l_start(&common);
    common.supernodal = CHOLMOD_SUPERNODAL;
    common.print = 0;
    common.error_handler = nullptr;
  }
  ~Common() { cholmod_l_finish(&common); }
  Common(const Common&) = delete;
  Common& operator=(const Common&) = delete;
};

// The lower triangle as CHOLMOD's compressed columns (symmetric, stype −1); free with
// cholmod_l_free_sparse.
cholmod_sparse* lower_triangle(const Eigen::SparseMatrix<double>& matrix, cholmod_common* common) {
  if (matrix.rows() != matrix.cols()) throw std::invalid_argument("CHOLMOD needs a square matrix");
  const Eigen::SparseMatrix<double> lower = matrix.triangularView<Eigen::Lower>();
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
  return a;
}

}  // namespace

struct CholmodAnalysis::Impl {
  Common common;
  cholmod_factor* symbolic = nullptr;
  Eigen::Index n = 0;
  double flops = 0.0, nonzeros = 0.0;
  ~Impl() {
    if (symbolic) cholmod_l_free_factor(&symbolic, &common.common);
  }
};

CholmodAnalysis::CholmodAnalysis(const Eigen::SparseMatrix<double>& pattern) : impl_(std::make_unique<Impl>()) {
  cholmod_common* common = &impl_->common.common;
  cholmod_sparse* a = lower_triangle(pattern, common);
  impl_->n = pattern.rows();
  impl_->symbolic = cholmod_l_analyze(a, common);
  cholmod_l_free_sparse(&a, common);
  impl_->flops = common->fl;
  impl_->nonzeros = common->lnz;
  if (!impl_->symbolic)
    throw std::runtime_error(common->status == CHOLMOD_OUT_OF_MEMORY ? "CHOLMOD ran out of memory ordering the system"
                                                                     : "CHOLMOD could not order the system");
}

CholmodAnalysis::~CholmodAnalysis() = default;
CholmodAnalysis::CholmodAnalysis(CholmodAnalysis&&) noexcept = default;
CholmodAnalysis& CholmodAnalysis::operator=(CholmodAnalysis&&) noexcept = default;
Eigen::Index CholmodAnalysis::size() const { return impl_->n; }
double CholmodAnalysis::factor_flops() const { return impl_->flops; }
double CholmodAnalysis::factor_nonzeros() const { return impl_->nonzeros; }

struct CholmodFactor::Impl {
  Common common;
  cholmod_factor* factor = nullptr;
  Eigen::Index n = 0;
  ~Impl() {
    if (factor) cholmod_l_free_factor(&factor, &common.common);
  }
};

CholmodFactor::CholmodFactor(const CholmodAnalysis& analysis, const Eigen::SparseMatrix<double>& matrix)
    : impl_(std::make_unique<Impl>()) {
  if (matrix.rows() != analysis.size()) throw std::invalid_argument("the matrix is not the analysed one's size");
  cholmod_common* common = &impl_->common.common;
  impl_->n = matrix.rows();
  impl_->factor = cholmod_l_copy_factor(analysis.impl_->symbolic, common);
  if (!impl_->factor) throw std::runtime_error("CHOLMOD could not allocate the factor (out of memory?)");
  cholmod_sparse* a = lower_triangle(matrix, common);
  const bool factored = cholmod_l_factorize(a, impl_->factor, common);
  cholmod_l_free_sparse(&a, common);
  if (!factored || common->status == CHOLMOD_NOT_POSDEF || impl_->factor->minor < static_cast<size_t>(impl_->n)) {
    const std::string reason = common->status == CHOLMOD_OUT_OF_MEMORY
                                   ? "CHOLMOD ran out of memory factoring the system"
                                   : "the constrained system is not positive definite (a part of the mesh held by "
                                     "no handle, or faces so degenerate that they connect nothing)";
    throw std::runtime_error(reason);
  }
}

CholmodFactor::CholmodFactor(const Eigen::SparseMatrix<double>& matrix)
    : CholmodFactor(CholmodAnalysis(matrix), matrix) {}

CholmodFactor::~CholmodFactor() = default;
CholmodFactor::CholmodFactor(CholmodFactor&&) noexcept = default;
CholmodFactor& CholmodFactor::operator=(CholmodFactor&&) noexcept = default;

Eigen::Index CholmodFactor::size() const { return impl_->n; }

Eigen::MatrixXd CholmodFactor::solve(const Eigen::MatrixXd& rhs) const {
  if (rhs.rows() != impl_->n) throw std::invalid_argument("the right-hand side is not the system's size");
  cholmod_common* common = &impl_->common.common;
  cholmod_dense* b = cholmod_l_allocate_dense(impl_->n, rhs.cols(), impl_->n, CHOLMOD_REAL, common);
  if (!b) throw std::runtime_error("CHOLMOD could not allocate the right-hand side (out of memory?)");
  Eigen::Map<Eigen::MatrixXd>(static_cast<double*>(b->x), impl_->n, rhs.cols()) = rhs;
  cholmod_dense* x = cholmod_l_solve(CHOLMOD_A, impl_->factor, b, common);
  cholmod_l_free_dense(&b, common);
  if (!x) throw std::runtime_error("CHOLMOD's solve failed (out of memory?)");
  Eigen::MatrixXd result = Eigen::Map<const Eigen::MatrixXd>(static_cast<const double*>(x->x), impl_->n, rhs.cols());
  cholmod_l_free_dense(&x, common);
  return result;
}

}  // namespace rilievo
