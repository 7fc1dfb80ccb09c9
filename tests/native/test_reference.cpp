// The plain reference backend as the oracle of every fast path: a kept factorization solved with
// another fixed set (Schur updates by sparse forward solves on CHOLMOD's supernodes), the guard
// rounds of a run, and each kind of re-solve, against the same solves each factored afresh.
#include "stages/attachment_system.hpp"
#include "solve/reference_solve.hpp"
#include "solve/solver.hpp"

#include <rilievo/relief.hpp>
#include <rilievo/shapes.hpp>

#include <gtest/gtest.h>

#include <algorithm>

namespace rilievo {
namespace {

ReliefParams on(SolveBackend backend, double alpha = 0.4) {
  ReliefParams params;
  params.solve.backend = backend;
  params.locate.alpha = alpha;
  return params;
}

double gap(const Relief& fast, const Relief& reference) {
  return (fast.depth - reference.depth).cwiseAbs().maxCoeff() / (1.0 + reference.depth.cwiseAbs().maxCoeff());
}

TEST(Reference, AnotherFixedSetOnAKeptFactorMatchesTheReferenceSolve) {
  const Mesh mesh = shapes::blob(3);
  const SparseMatrix stiffness = cotangent_stiffness(mesh.vertices, mesh.faces);
  const SparseMatrix system = bilaplacian(stiffness, lumped_mass(mesh.vertices, mesh.faces), 300.0);
  const Eigen::VectorXd rhs = Eigen::VectorXd::LinSpaced(system.rows(), -1.0, 1.0);
  const std::vector<int> factored = {0, 7, 40, 200, 333};
  const CholmodAnalysis analysis(system);
  const ConstrainedSystem kept(system, analysis, factored);
  // Freed, newly fixed, and both at once: each a Schur complement on the kept factor.
  for (const std::vector<int>& fixed :
       {std::vector<int>{0, 7, 40}, std::vector<int>{0, 7, 40, 200, 333, 401, 500, 601},
        std::vector<int>{7, 12, 40, 333, 500}}) {
    const Eigen::VectorXd values = Eigen::VectorXd::LinSpaced(static_cast<Eigen::Index>(fixed.size()), 0.1, 0.5);
    const Eigen::VectorXd fast = kept.solve(rhs, fixed, values);
    const Eigen::VectorXd plain = reference_constrained_solve(system, fixed, rhs, values);
    EXPECT_GT(kept.difference(fixed), 0u);
    EXPECT_LT((fast - plain).cwiseAbs().maxCoeff(), 1e-8 * (1.0 + plain.cwiseAbs().maxCoeff()));
  }
}

TEST(Reference, AGrowingDifferenceOnAKeptFactorMatchesTheReferenceSolve) {
  // As guard rounds do: each solve fixes a few more unknowns than the last, and the Schur
  // complement grows by their rows alone (its kept columns and Yᵀ·Y serve the next).
  const Mesh mesh = shapes::blob(3);
  const SparseMatrix system =
      bilaplacian(cotangent_stiffness(mesh.vertices, mesh.faces), lumped_mass(mesh.vertices, mesh.faces), 300.0);
  const Eigen::VectorXd rhs = Eigen::VectorXd::LinSpaced(system.rows(), 1.0, -1.0);
  std::vector<int> fixed = {3, 50, 120, 250, 400};
  const CholmodAnalysis analysis(system);
  const ConstrainedSystem kept(system, analysis, fixed);
  for (const std::vector<int>& pinned : {std::vector<int>{10, 11, 12}, std::vector<int>{300, 301}, std::vector<int>{13, 600}}) {
    fixed.insert(fixed.end(), pinned.begin(), pinned.end());
    std::sort(fixed.begin(), fixed.end());
    const Eigen::VectorXd values = Eigen::VectorXd::Constant(static_cast<Eigen::Index>(fixed.size()), 0.2);
    const Eigen::VectorXd plain = reference_constrained_solve(system, fixed, rhs, values);
    EXPECT_LT((kept.solve(rhs, fixed, values) - plain).cwiseAbs().maxCoeff(), 1e-8 * (1.0 + plain.cwiseAbs().maxCoeff()));
  }
}

TEST(Reference, RunsWithGuardRoundsAgreeWithTheReferenceBackend) {
  // The blob's run with every face compressed alike pins front-visible vertices over more than
  // one round, and pins vertices apart to keep the depth order.
  const Mesh mesh = shapes::blob(4);
  ReliefParams fast_params = on(SolveBackend::Fast, 0.2), reference_params = on(SolveBackend::Reference, 0.2);
  fast_params.enhance.hidden_depth = reference_params.enhance.hidden_depth = 1.0;
  ReliefSolver fast_solver(mesh, fast_params);
  const Relief& fast = fast_solver.relief();
  const Relief reference = make_relief(mesh, reference_params);
  EXPECT_GT(fast.guard_rounds, 1) << "one round or none: the active set was not exercised";
  EXPECT_FALSE(fast.raised.empty()) << "no depth-order pin: its rounds were not exercised";
  EXPECT_EQ(fast.guards, reference.guards);
  EXPECT_EQ(fast.raised, reference.raised);
  EXPECT_EQ(fast.guard_rounds, reference.guard_rounds);
  EXPECT_LT(gap(fast, reference), 1e-8);

  // At the automatic hidden depth of a model of one part, what is hidden flattened, the same.
  const Relief shared = make_relief(mesh, on(SolveBackend::Fast, 0.2));
  const Relief shared_reference = make_relief(mesh, on(SolveBackend::Reference, 0.2));
  EXPECT_EQ(shared.hidden_depth, one_part_hidden_depth);
  EXPECT_EQ(shared.guards, shared_reference.guards);
  EXPECT_LT(gap(shared, shared_reference), 1e-8);
}

TEST(Reference, TheIntrinsicLaplacianAgreesWithTheReferenceBackendToo) {
  // The intrinsic system's pattern holds edges no face has: the fast path's analysis, made from
  // the adjacency before any value, must span them.
  const Mesh mesh = shapes::skeleton(2);
  ReliefParams fast_params = on(SolveBackend::Fast), reference_params = on(SolveBackend::Reference);
  fast_params.solve.laplacian = reference_params.solve.laplacian = LaplacianKind::Intrinsic;
  ReliefSolver fast(mesh, fast_params);
  ReliefSolver reference(mesh, reference_params);
  EXPECT_LT(gap(fast.relief(), reference.relief()), 1e-8);
  EXPECT_LT(gap(fast.resolve_alpha(0.25, std::nullopt), reference.resolve_alpha(0.25, std::nullopt)), 1e-8);
  const Relief cotangent = make_relief(mesh, on(SolveBackend::Fast));
  EXPECT_GT(gap(fast.relief(), cotangent), 1e-6) << "the option changed nothing: the skeleton has flips to make";
}

TEST(Reference, EveryKindOfReSolveAgreesWithTheReferenceBackend) {
  const Mesh mesh = shapes::skeleton(2);
  ReliefSolver fast(mesh, on(SolveBackend::Fast));
  ReliefSolver reference(mesh, on(SolveBackend::Reference));
  EXPECT_LT(gap(fast.relief(), reference.relief()), 1e-8);

  EXPECT_LT(gap(fast.resolve_beta(3.0), reference.resolve_beta(3.0)), 1e-8);
  EXPECT_LT(gap(fast.resolve_alpha(0.25, std::nullopt), reference.resolve_alpha(0.25, std::nullopt)), 1e-8);

  // A handle edit, as an artist makes one: an attaching point removed, a back handle added.
  HandleSets edited = fast.relief().handles;
  edited.attaching.pop_back();
  edited.back.push_back(static_cast<int>(mesh.vertices.rows()) / 3);
  const int factored = fast.factorizations();
  const Relief& fast_edited = fast.resolve_handles(edited);
  EXPECT_EQ(fast.factorizations(), factored) << "the edit did not go through the kept factorization";
  EXPECT_LT(gap(fast_edited, reference.resolve_handles(edited)), 1e-8);
  // The reference factors every solve afresh: as many as the fast path's solves.
  EXPECT_GT(reference.factorizations(), fast.factorizations());
}

}  // namespace
}  // namespace rilievo
