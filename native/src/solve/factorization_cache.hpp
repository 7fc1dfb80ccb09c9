#pragma once
// The solves of one system with many sets of fixed unknowns (a run's guard rounds, a handle
// edit, another α or β), on as few numeric factorizations as pay: a solve whose set differs from
// a kept factorization's by some unknowns goes through the Schur complement on it (solver.hpp)
// when that costs less than factoring anew, by CHOLMOD's own flop counts (no timers: the same
// input always takes the same path). Every factorization shares one analysis of the system's
// pattern, which starts on another thread as soon as the pattern is known.
#include "solve/cholmod_factor.hpp"
#include "mesh/operators.hpp"
#include "solve/solver.hpp"

#include <future>
#include <list>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace rilievo {

// Runs the calling thread's parallel loops on its own core alone while it lives: the stages that
// run beside the system's analysis have time to spare, the analysis on the other core has none.
class OwnCoreOnly {
 public:
  OwnCoreOnly();
  ~OwnCoreOnly();
  OwnCoreOnly(const OwnCoreOnly&) = delete;
  OwnCoreOnly& operator=(const OwnCoreOnly&) = delete;

 private:
  int threads_ = 1;
};

// The analysis of a system's pattern, started on another thread as soon as the pattern can be
// made (ring_pattern gives it from the adjacency, before any value is computed): `make_pattern`
// runs on that thread too. Until the analysis is taken, the calling thread's parallel loops keep
// to its own core.
class PendingAnalysis {
 public:
  template <typename MakePattern>
  explicit PendingAnalysis(MakePattern make_pattern)
      : analysis_(std::async(std::launch::async,
                             [make = std::move(make_pattern)]() mutable { return CholmodAnalysis(make()); })),
        beside_(std::make_unique<OwnCoreOnly>()) {}
  CholmodAnalysis take();  // waits for it; once

 private:
  std::future<CholmodAnalysis> analysis_;
  std::unique_ptr<OwnCoreOnly> beside_;
};

class FactorizationCache {
 public:
  // `system` must outlive the cache; `analysis` is of its pattern. Without one (the reference
  // backend), every solve factors afresh (reference_solve.hpp).
  FactorizationCache(const SparseMatrix& system, std::optional<PendingAnalysis> analysis);

  // x with x[fixed[k]] = fixed_values[k] minimizing ½xᵀAx − bᵀx; `fixed` ascending and unique.
  Eigen::VectorXd solve(const Eigen::VectorXd& rhs, const std::vector<int>& fixed, const Eigen::VectorXd& fixed_values);
  int factorizations() const { return factorizations_; }
  // Why each factorization since forget_reasons() (or the first) was made rather than an update,
  // a line each.
  const std::vector<std::string>& reasons() const { return reasons_; }
  void forget_reasons() { reasons_.clear(); }
  // After the system's values changed (its pattern did not): the analysis still holds.
  void forget_factorizations() { kept_.clear(); }
  // What it keeps: the analysis (once taken) and the kept factorizations with their updates.
  double bytes() const;

 private:
  const CholmodAnalysis& analysis();

  const SparseMatrix& system_;
  std::optional<PendingAnalysis> pending_;
  std::optional<CholmodAnalysis> analysis_;
  // Kept: the first factorization (of the set a run starts from) and the two used last, least
  // recently used first.
  std::list<ConstrainedSystem> kept_;
  int factorizations_ = 0;
  std::vector<std::string> reasons_;
};

}  // namespace rilievo
