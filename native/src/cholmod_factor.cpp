#include "cholmod_factor.hpp"

#include <cholmod.h>

#include <algorithm>
#include <initializer_list>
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

  // Orders and analyses `a`, and frees it.
  void analyse(cholmod_sparse* a) {
    cholmod_common* c = &common.common;
    n = static_cast<Eigen::Index>(a->nrow);
    symbolic = cholmod_l_analyze(a, c);
    cholmod_l_free_sparse(&a, c);
    flops = c->fl;
    nonzeros = c->lnz;
    if (!symbolic)
      throw std::runtime_error(c->status == CHOLMOD_OUT_OF_MEMORY ? "CHOLMOD ran out of memory ordering the system"
                                                                  : "CHOLMOD could not order the system");
  }
};

CholmodAnalysis::CholmodAnalysis(const Eigen::SparseMatrix<double>& pattern) : impl_(std::make_unique<Impl>()) {
  impl_->analyse(lower_triangle(pattern, &impl_->common.common));
}

CholmodAnalysis::CholmodAnalysis(const LowerPattern& pattern) : impl_(std::make_unique<Impl>()) {
  cholmod_common* common = &impl_->common.common;
  cholmod_sparse* a = cholmod_l_allocate_sparse(pattern.size, pattern.size, pattern.rows.size(), 1, 1, -1,
                                                CHOLMOD_PATTERN, common);
  if (!a) throw std::runtime_error("CHOLMOD could not allocate the system's pattern (out of memory?)");
  std::copy(pattern.column_start.begin(), pattern.column_start.end(), static_cast<SuiteSparse_long*>(a->p));
  std::copy(pattern.rows.begin(), pattern.rows.end(), static_cast<SuiteSparse_long*>(a->i));
  impl_->analyse(a);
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
  std::vector<SuiteSparse_long> position;  // of each unknown in the factor's order: P's inverse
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
  const auto* order = static_cast<const SuiteSparse_long*>(impl_->factor->Perm);
  impl_->position.resize(static_cast<size_t>(impl_->n));
  for (Eigen::Index k = 0; k < impl_->n; ++k) impl_->position[order[k]] = k;
}

CholmodFactor::CholmodFactor(const Eigen::SparseMatrix<double>& matrix)
    : CholmodFactor(CholmodAnalysis(matrix), matrix) {}

CholmodFactor::~CholmodFactor() = default;
CholmodFactor::CholmodFactor(CholmodFactor&&) noexcept = default;
CholmodFactor& CholmodFactor::operator=(CholmodFactor&&) noexcept = default;

Eigen::Index CholmodFactor::size() const { return impl_->n; }

namespace {

// CHOLMOD's solve systems (A, or P, L, Lt, Pt) applied to every column in turn.
Eigen::MatrixXd solve_steps(cholmod_factor* factor, cholmod_common* common, const Eigen::MatrixXd& rhs,
                            std::initializer_list<int> steps) {
  if (rhs.rows() != static_cast<Eigen::Index>(factor->n))
    throw std::invalid_argument("the right-hand side is not the system's size");
  const Eigen::Index n = rhs.rows(), columns = rhs.cols();
  cholmod_dense* current = cholmod_l_allocate_dense(n, columns, n, CHOLMOD_REAL, common);
  if (!current) throw std::runtime_error("CHOLMOD could not allocate the right-hand side (out of memory?)");
  Eigen::Map<Eigen::MatrixXd>(static_cast<double*>(current->x), n, columns) = rhs;
  for (const int step : steps) {
    cholmod_dense* next = cholmod_l_solve(step, factor, current, common);
    cholmod_l_free_dense(&current, common);
    if (!next) throw std::runtime_error("CHOLMOD's solve failed (out of memory?)");
    current = next;
  }
  Eigen::MatrixXd result = Eigen::Map<const Eigen::MatrixXd>(static_cast<const double*>(current->x), n, columns);
  cholmod_l_free_dense(&current, common);
  return result;
}

}  // namespace

Eigen::MatrixXd CholmodFactor::solve(const Eigen::MatrixXd& rhs) const {
  return solve_steps(impl_->factor, &impl_->common.common, rhs, {CHOLMOD_A});
}

Eigen::VectorXd CholmodFactor::forward(const Eigen::VectorXd& rhs) const {
  return solve_steps(impl_->factor, &impl_->common.common, rhs, {CHOLMOD_P, CHOLMOD_L});
}

Eigen::VectorXd CholmodFactor::backward(const Eigen::VectorXd& forwarded) const {
  return solve_steps(impl_->factor, &impl_->common.common, forwarded, {CHOLMOD_Lt, CHOLMOD_Pt});
}

namespace {

// One thread's sparse forward solves: its own common (where CHOLMOD keeps its workspace),
// right-hand side and results, so that threads share only the factor, which a sparse solve on
// a simplicial factor reads and does not change.
class SparseForward {
 public:
  SparseForward(cholmod_factor* factor, const std::vector<SuiteSparse_long>& position, size_t widest)
      : factor_(factor), position_(position) {
    cholmod_common* common = &common_.common;
    b_ = cholmod_l_zeros(factor->n, 1, CHOLMOD_REAL, common);
    b_rows_ = cholmod_l_allocate_sparse(factor->n, 1, widest, 1, 1, 0, CHOLMOD_PATTERN, common);
  }
  ~SparseForward() {
    cholmod_common* common = &common_.common;
    cholmod_l_free_dense(&b_, common);
    cholmod_l_free_sparse(&b_rows_, common);
    cholmod_l_free_dense(&y_, common);
    cholmod_l_free_dense(&work_y_, common);
    cholmod_l_free_dense(&work_e_, common);
    cholmod_l_free_sparse(&y_rows_, common);
  }
  SparseForward(const SparseForward&) = delete;
  SparseForward& operator=(const SparseForward&) = delete;

  // False when CHOLMOD fails (out of memory): called on a worker thread, it does not throw.
  bool solve(const CholmodFactor::SparseColumn& column, CholmodFactor::SparseColumn* solved) {
    if (!b_ || !b_rows_) return false;
    auto* values = static_cast<double*>(b_->x);
    auto* rows = static_cast<SuiteSparse_long*>(b_rows_->i);
    for (size_t k = 0; k < column.size(); ++k) {
      rows[k] = position_[column[k].first];
      values[rows[k]] = column[k].second;
    }
    static_cast<SuiteSparse_long*>(b_rows_->p)[1] = static_cast<SuiteSparse_long>(column.size());
    const bool ok =
        cholmod_l_solve2(CHOLMOD_L, factor_, b_, b_rows_, &y_, &y_rows_, &work_y_, &work_e_, &common_.common);
    for (size_t k = 0; k < column.size(); ++k) values[rows[k]] = 0.0;
    if (!ok) return false;
    const auto* reached = static_cast<const SuiteSparse_long*>(y_rows_->i);
    const SuiteSparse_long count = static_cast<const SuiteSparse_long*>(y_rows_->p)[1];
    solved->clear();
    solved->reserve(static_cast<size_t>(count));
    for (SuiteSparse_long k = 0; k < count; ++k)
      solved->emplace_back(reached[k], static_cast<const double*>(y_->x)[reached[k]]);
    std::sort(solved->begin(), solved->end());
    return true;
  }

 private:
  cholmod_factor* factor_;
  const std::vector<SuiteSparse_long>& position_;
  Common common_;
  cholmod_dense* b_ = nullptr;
  cholmod_sparse* b_rows_ = nullptr;
  cholmod_dense *y_ = nullptr, *work_y_ = nullptr, *work_e_ = nullptr;
  cholmod_sparse* y_rows_ = nullptr;
};

}  // namespace

std::vector<CholmodFactor::SparseColumn> CholmodFactor::forward(const std::vector<SparseColumn>& columns) const {
  if (columns.empty()) return {};
  // CHOLMOD's sparse solve needs a simplicial factor and converts a supernodal one in place on
  // first use (the values stay those of L·Lᵀ); converting here, once, leaves the threads below
  // a factor they only read. The dense solves work on either kind.
  if (impl_->factor->is_super &&
      !cholmod_l_change_factor(CHOLMOD_REAL, true, false, false, false, impl_->factor, &impl_->common.common))
    throw std::runtime_error("CHOLMOD could not convert the factor for sparse solves (out of memory?)");
  size_t widest = 1;
  for (const SparseColumn& column : columns) widest = std::max(widest, column.size());
  std::vector<SparseColumn> solved(columns.size());
  const long count = static_cast<long>(columns.size());
  bool failed = false;
  // Each column is a few milliseconds' work at 100k unknowns and independent of the others:
  // spread over the cores.
#pragma omp parallel reduction(|| : failed)
  {
    SparseForward worker(impl_->factor, impl_->position, widest);
#pragma omp for schedule(dynamic, 4)
    for (long k = 0; k < count; ++k)
      if (!failed) failed = !worker.solve(columns[k], &solved[k]);
  }
  if (failed) throw std::runtime_error("CHOLMOD's sparse solve failed (out of memory?)");
  return solved;
}

}  // namespace rilievo
