#include "solve/cholmod_factor.hpp"

#include "base/threads.hpp"

#include <cholmod.h>

#include <algorithm>
#include <initializer_list>
#include <new>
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
  if (!a) throw std::bad_alloc();  // CHOLMOD returns nothing only when its allocation fails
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

// The bytes of a factor's arrays, from CHOLMOD's own sizes: the permutation and column counts,
// and a supernodal factor's supernodes, their row indices and values (xsize), or a simplicial
// one's columns (nzmax). A symbolic factor holds no values.
double factor_bytes(const cholmod_factor* factor) {
  const double index = factor->itype == CHOLMOD_LONG ? sizeof(SuiteSparse_long) : sizeof(int);
  const double value = factor->xtype == CHOLMOD_PATTERN ? 0.0 : factor->xtype == CHOLMOD_REAL ? 8.0 : 16.0;
  const double n = static_cast<double>(factor->n);
  double bytes = 2.0 * n * index;  // Perm, ColCount
  if (factor->is_super) {
    bytes += 3.0 * static_cast<double>(factor->nsuper + 1) * index + static_cast<double>(factor->ssize) * index;
    bytes += static_cast<double>(factor->xsize) * value;
  } else if (factor->xtype != CHOLMOD_PATTERN) {
    bytes += static_cast<double>(factor->nzmax) * (index + value) + (4.0 * n + 5.0) * index;  // i, x; p, nz, next, prev
  }
  return bytes;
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
    if (!symbolic && c->status == CHOLMOD_OUT_OF_MEMORY) throw std::bad_alloc();
    if (!symbolic) throw std::runtime_error("CHOLMOD could not order the system");
  }
};

CholmodAnalysis::CholmodAnalysis(const Eigen::SparseMatrix<double>& pattern) : impl_(std::make_unique<Impl>()) {
  impl_->analyse(lower_triangle(pattern, &impl_->common.common));
}

CholmodAnalysis::CholmodAnalysis(const LowerPattern& pattern) : impl_(std::make_unique<Impl>()) {
  cholmod_common* common = &impl_->common.common;
  cholmod_sparse* a = cholmod_l_allocate_sparse(pattern.size, pattern.size, pattern.rows.size(), 1, 1, -1,
                                                CHOLMOD_PATTERN, common);
  if (!a) throw std::bad_alloc();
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
double CholmodAnalysis::bytes() const { return impl_->symbolic ? factor_bytes(impl_->symbolic) : 0.0; }

struct CholmodFactor::Impl {
  Common common;
  cholmod_factor* factor = nullptr;
  Eigen::Index n = 0;
  std::vector<SuiteSparse_long> position;      // of each unknown in the factor's order: P's inverse
  std::vector<SuiteSparse_long> supernode_of;  // of each position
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
  if (!impl_->factor) throw std::bad_alloc();
  cholmod_sparse* a = lower_triangle(matrix, common);
  const bool factored = cholmod_l_factorize(a, impl_->factor, common);
  cholmod_l_free_sparse(&a, common);
  if (common->status == CHOLMOD_OUT_OF_MEMORY) throw std::bad_alloc();
  if (!factored || common->status == CHOLMOD_NOT_POSDEF || impl_->factor->minor < static_cast<size_t>(impl_->n))
    throw std::runtime_error("the constrained system is not positive definite (a part of the mesh held by no handle, "
                             "or faces so degenerate that they connect nothing)");
  const auto* order = static_cast<const SuiteSparse_long*>(impl_->factor->Perm);
  impl_->position.resize(static_cast<size_t>(impl_->n));
  for (Eigen::Index k = 0; k < impl_->n; ++k) impl_->position[order[k]] = k;
  if (impl_->factor->is_super) {
    const auto* first_column = static_cast<const SuiteSparse_long*>(impl_->factor->super);
    impl_->supernode_of.resize(static_cast<size_t>(impl_->n));
    for (size_t s = 0; s < impl_->factor->nsuper; ++s)
      std::fill(impl_->supernode_of.begin() + first_column[s], impl_->supernode_of.begin() + first_column[s + 1],
                static_cast<SuiteSparse_long>(s));
  }
}

CholmodFactor::CholmodFactor(const Eigen::SparseMatrix<double>& matrix)
    : CholmodFactor(CholmodAnalysis(matrix), matrix) {}

double CholmodFactor::bytes() const {
  const double kept = static_cast<double>(impl_->position.size() + impl_->supernode_of.size()) * sizeof(SuiteSparse_long);
  return (impl_->factor ? factor_bytes(impl_->factor) : 0.0) + kept;
}

CholmodFactor::~CholmodFactor() = default;
CholmodFactor::CholmodFactor(CholmodFactor&&) noexcept = default;
CholmodFactor& CholmodFactor::operator=(CholmodFactor&&) noexcept = default;

namespace {

// Runs OpenBLAS on the calling thread alone while it lives (where OpenBLAS is the BLAS). A solve
// with one right-hand side hands OpenBLAS the factor's dense blocks one at a time: bound by
// memory, they gain nothing from its threads, which then spin on the core the next parallel loop
// wants. Factorizations keep the run's threads (threads.hpp).
class SingleThreadedBlas {
 public:
  SingleThreadedBlas() : threads_(blas_threads()) {
    if (threads_ > 0) set_blas_threads(1);
  }
  ~SingleThreadedBlas() {
    if (threads_ > 0) set_blas_threads(threads_);
  }
  SingleThreadedBlas(const SingleThreadedBlas&) = delete;
  SingleThreadedBlas& operator=(const SingleThreadedBlas&) = delete;

 private:
  int threads_ = 0;
};

// CHOLMOD's solve systems (P, L, Lt, Pt) applied in turn to one right-hand side.
Eigen::VectorXd solve_steps(cholmod_factor* factor, cholmod_common* common, const Eigen::VectorXd& rhs,
                            std::initializer_list<int> steps) {
  if (rhs.size() != static_cast<Eigen::Index>(factor->n))
    throw std::invalid_argument("the right-hand side is not the system's size");
  const SingleThreadedBlas one_thread;
  const Eigen::Index n = rhs.size();
  cholmod_dense* current = cholmod_l_allocate_dense(n, 1, n, CHOLMOD_REAL, common);
  if (!current) throw std::bad_alloc();
  Eigen::Map<Eigen::VectorXd>(static_cast<double*>(current->x), n) = rhs;
  for (const int step : steps) {
    cholmod_dense* next = cholmod_l_solve(step, factor, current, common);
    cholmod_l_free_dense(&current, common);
    if (!next) throw std::bad_alloc();  // a solve of a factor fails only when its allocation does
    current = next;
  }
  Eigen::VectorXd result = Eigen::Map<const Eigen::VectorXd>(static_cast<const double*>(current->x), n);
  cholmod_l_free_dense(&current, common);
  return result;
}

}  // namespace

Eigen::VectorXd CholmodFactor::forward(const Eigen::VectorXd& rhs) const {
  return solve_steps(impl_->factor, &impl_->common.common, rhs, {CHOLMOD_P, CHOLMOD_L});
}

Eigen::VectorXd CholmodFactor::backward(const Eigen::VectorXd& forwarded) const {
  return solve_steps(impl_->factor, &impl_->common.common, forwarded, {CHOLMOD_Lt, CHOLMOD_Pt});
}

namespace {

// One thread's sparse forward solves on the supernodal factor. y = L⁻¹·c touches only the
// supernodes on the paths from c's entries to the root of the supernodal elimination tree (the
// rows of a column of L are all ancestors of it), each a dense triangular solve and a dense
// product on CHOLMOD's column-major block. CHOLMOD's own sparse solve (cholmod_solve2 with a
// Bset) needs a simplicial factor, and converting the supernodal one costs more than the solves.
class SupernodalForward {
 public:
  SupernodalForward(const cholmod_factor& factor, const std::vector<SuiteSparse_long>& supernode_of)
      : factor_(factor),
        supernode_of_(supernode_of),
        y_(factor.n, 0.0),
        on_path_(factor.nsuper, 0),
        below_(factor.maxesize) {}

  // `column`'s rows are positions in the factor's order; so are the solution's.
  CholmodFactor::SparseColumn solve(const CholmodFactor::SparseColumn& column) {
    const auto* first_column = static_cast<const SuiteSparse_long*>(factor_.super);
    const auto* pattern_start = static_cast<const SuiteSparse_long*>(factor_.pi);
    const auto* value_start = static_cast<const SuiteSparse_long*>(factor_.px);
    const auto* pattern = static_cast<const SuiteSparse_long*>(factor_.s);
    const auto* values = static_cast<const double*>(factor_.x);
    path_.clear();
    for (const auto& [row, value] : column) {
      y_[row] = value;
      for (SuiteSparse_long s = supernode_of_[row]; s >= 0 && !on_path_[s];) {
        on_path_[s] = 1;
        path_.push_back(s);
        const SuiteSparse_long columns = first_column[s + 1] - first_column[s];
        const SuiteSparse_long rows = pattern_start[s + 1] - pattern_start[s];
        s = rows > columns ? supernode_of_[pattern[pattern_start[s] + columns]] : -1;
      }
    }
    std::sort(path_.begin(), path_.end());  // a parent's number is above its children's
    CholmodFactor::SparseColumn solved;
    for (const SuiteSparse_long s : path_) {
      const SuiteSparse_long k = first_column[s], columns = first_column[s + 1] - k;
      const SuiteSparse_long rows = pattern_start[s + 1] - pattern_start[s], off = rows - columns;
      const Eigen::Map<const Eigen::MatrixXd> block(values + value_start[s], rows, columns);
      Eigen::Map<Eigen::VectorXd> part(y_.data() + k, columns);
      block.topRows(columns).triangularView<Eigen::Lower>().solveInPlace(part);
      if (off > 0) {
        Eigen::Map<Eigen::VectorXd> below(below_.data(), off);
        below.noalias() = block.bottomRows(off) * part;
        const SuiteSparse_long* below_rows = pattern + pattern_start[s] + columns;
        for (SuiteSparse_long r = 0; r < off; ++r) y_[below_rows[r]] -= below_[r];
      }
      for (SuiteSparse_long c = k; c < k + columns; ++c) {
        solved.emplace_back(c, y_[c]);
        y_[c] = 0.0;
      }
      on_path_[s] = 0;
    }
    return solved;
  }

 private:
  const cholmod_factor& factor_;
  const std::vector<SuiteSparse_long>& supernode_of_;
  std::vector<double> y_;  // zero outside a solve
  std::vector<char> on_path_;
  std::vector<SuiteSparse_long> path_;
  std::vector<double> below_;
};

}  // namespace

std::vector<CholmodFactor::SparseColumn> CholmodFactor::forward(const std::vector<SparseColumn>& columns) const {
  if (!impl_->factor->is_super || !impl_->factor->is_ll)
    throw std::logic_error("sparse forward solves need CHOLMOD's supernodal L·Lᵀ factor");
  std::vector<SparseColumn> permuted(columns.size());
  for (size_t j = 0; j < columns.size(); ++j) {
    for (const auto& [row, value] : columns[j]) permuted[j].emplace_back(impl_->position[row], value);
    std::sort(permuted[j].begin(), permuted[j].end());
  }
  std::vector<SparseColumn> solved(columns.size());
  const long count = static_cast<long>(columns.size());
  // The columns are independent of each other: spread over the cores.
#pragma omp parallel if (count > 1)
  {
    SupernodalForward worker(*impl_->factor, impl_->supernode_of);
#pragma omp for schedule(dynamic, 4)
    for (long k = 0; k < count; ++k) solved[k] = worker.solve(permuted[k]);
  }
  return solved;
}

}  // namespace rilievo
