#include "solve/factorization_cache.hpp"

#include "solve/reference_solve.hpp"

#ifdef _OPENMP
#include <omp.h>
#endif

#include <iterator>
#include <sstream>

namespace rilievo {

OwnCoreOnly::OwnCoreOnly() {
#ifdef _OPENMP
  threads_ = omp_get_max_threads();
  omp_set_num_threads(1);
#endif
}

OwnCoreOnly::~OwnCoreOnly() {
#ifdef _OPENMP
  omp_set_num_threads(threads_);
#endif
}

CholmodAnalysis PendingAnalysis::take() {
  CholmodAnalysis analysis = analysis_.get();
  beside_.reset();
  return analysis;
}

FactorizationCache::FactorizationCache(const SparseMatrix& system, std::optional<PendingAnalysis> analysis)
    : system_(system), pending_(std::move(analysis)) {}

const CholmodAnalysis& FactorizationCache::analysis() {
  if (!analysis_) analysis_.emplace(pending_->take());
  return *analysis_;
}

Eigen::VectorXd FactorizationCache::solve(const Eigen::VectorXd& rhs, const std::vector<int>& fixed,
                                          const Eigen::VectorXd& fixed_values) {
  if (!pending_) {
    ++factorizations_;
    reasons_.push_back("the reference backend factors every solve");
    return reference_constrained_solve(system_, fixed, rhs, fixed_values);
  }
  constexpr size_t kept_factorizations = 3;
  // A solve runs at a quarter to a sixth of the factorization's flop rate, and the sparse forward
  // solve of one unknown of a difference costs about a twentieth of a solve at 100k vertices
  // (measured on the benchmark's meshes): the solve's penalty keeps the choice on the safe side. An update costs one solve, those forward solves and the complement's LU.
  constexpr double solve_rate_penalty = 6.0, forward_share = 0.05;
  const CholmodAnalysis& shared = analysis();
  auto nearest = kept_.end();
  size_t unsolved = 0, distance = 0;
  for (auto kept = kept_.begin(); kept != kept_.end(); ++kept) {
    const size_t u = kept->unsolved_columns(fixed), d = kept->difference(fixed);
    if (nearest == kept_.end() || u < unsolved || (u == unsolved && d < distance)) nearest = kept, unsolved = u, distance = d;
  }
  const double side = static_cast<double>(distance);  // the Schur complement's: its LU costs about 2·d³
  const double update_flops =
      solve_rate_penalty * 4.0 * shared.factor_nonzeros() * (1.0 + forward_share * static_cast<double>(unsolved)) +
      2.0 * side * side * side;
  const bool update_pays = nearest != kept_.end() && (distance == 0 || update_flops < shared.factor_flops());
  if (update_pays) {
    if (nearest != kept_.begin()) kept_.splice(kept_.end(), kept_, nearest);
  } else {
    if (nearest == kept_.end()) {
      reasons_.push_back("none kept (the first, or the links' weights changed the system)");
    } else {
      std::ostringstream reason;
      reason.precision(3);
      reason << "the fixed set differs from the nearest kept one's by " << distance << " vertices (" << unsolved
             << " not solved for yet): an update would cost " << update_flops / shared.factor_flops()
             << " times a factorization";
      reasons_.push_back(reason.str());
    }
    if (kept_.size() == kept_factorizations) kept_.erase(std::next(kept_.begin()));
    kept_.emplace_back(system_, shared, fixed);
    ++factorizations_;
    nearest = std::prev(kept_.end());
  }
  return nearest->solve(rhs, fixed, fixed_values);
}

double FactorizationCache::bytes() const {
  double bytes = analysis_ ? analysis_->bytes() : 0.0;
  for (const ConstrainedSystem& kept : kept_) bytes += kept.bytes();
  return bytes;
}

}  // namespace rilievo
