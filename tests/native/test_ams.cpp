// The ams baseline: its QP solved to its optimality conditions, on both backends, and as a method
// of the pipeline at compress's height.
#include "stages/ams.hpp"

#include "mesh/operators.hpp"

#include <rilievo/relief.hpp>
#include <rilievo/shapes.hpp>

#include <gtest/gtest.h>

#include <cstdint>

namespace rilievo {
namespace {

struct Problem {
  Mesh mesh;
  SparseMatrix stiffness;
  Eigen::VectorXd mass, depth, compressed;
  std::vector<std::uint8_t> seen;
};

// A figure of three parts seen along +z, its depths from its back, the front half seen.
Problem figure_problem(double alpha) {
  Problem p;
  p.mesh = shapes::figure(3);
  p.stiffness = cotangent_stiffness(p.mesh.vertices, p.mesh.faces);
  p.mass = lumped_mass(p.mesh.vertices, p.mesh.faces);
  p.depth = p.mesh.vertices.col(2).array() - p.mesh.vertices.col(2).minCoeff();
  p.compressed = alpha * p.depth;
  const double middle = 0.5 * p.depth.maxCoeff();
  for (Eigen::Index v = 0; v < p.depth.size(); ++v) p.seen.push_back(p.depth[v] > middle ? 1 : 0);
  return p;
}

AmsRelief fit(const Problem& p, double alpha, SolveBackend backend) {
  AmsParams params;
  params.height = alpha * p.depth.maxCoeff();
  params.backend = backend;
  return appearance_mimicking(p.stiffness, p.mass, p.depth, p.compressed, p.seen, params);
}

// The ams energy rebuilt from its definition: Σ wᵢ²·mᵢ·(L(d − z))ᵢ² with L = M⁻¹K, plus the faint
// pull Σ ρ·mᵢ·(dᵢ − cᵢ)² towards the compressed depths when its ρ is given.
double normal_energy(const Problem& p, const Eigen::VectorXd& d, double pull = 0.0) {
  const Eigen::VectorXd laplacian = (p.stiffness * (d - p.depth)).cwiseQuotient(p.mass);
  double e = 0.0;
  for (Eigen::Index v = 0; v < d.size(); ++v) {
    const double w = p.seen[static_cast<size_t>(v)] ? 1.0 : 0.01;
    e += w * w * p.mass[v] * laplacian[v] * laplacian[v] + pull * p.mass[v] * (d[v] - p.compressed[v]) * (d[v] - p.compressed[v]);
  }
  return e;
}

TEST(Ams, EndsWithinItsBoundsAtTheHeightAndBelowCompresssEnergy) {
  const double alpha = 0.35;
  const Problem p = figure_problem(alpha);
  const AmsRelief ams = fit(p, alpha, SolveBackend::Fast);
  const double h = alpha * p.depth.maxCoeff();
  ASSERT_TRUE(ams.converged) << ams.rounds << " rounds";
  EXPECT_GE(ams.depth.minCoeff(), 0.0);
  EXPECT_LE(ams.depth.maxCoeff(), h);
  // The front presses against the height: the normals want the model's whole depth.
  EXPECT_NEAR(ams.depth.maxCoeff(), h, 1e-6 * h);
  EXPECT_GT(ams.at_plane, 0);
  EXPECT_GT(ams.at_height, 0);
  // Compress's depths are within the same bounds: the optimum's energy cannot be above theirs.
  EXPECT_LT(normal_energy(p, ams.depth), 0.5 * normal_energy(p, p.compressed));
}

TEST(Ams, MeetsTheOptimalityConditionsOfItsBounds) {
  const double alpha = 0.5;
  const Problem p = figure_problem(alpha);
  const AmsRelief ams = fit(p, alpha, SolveBackend::Fast);
  ASSERT_TRUE(ams.converged);
  const double h = alpha * p.depth.maxCoeff();
  // A small step of any one free vertex, or of a held one off its bound, raises the energy: a
  // bound whose multiplier had the wrong sign would let it fall.
  const Eigen::VectorXd& d = ams.depth;
  const double base = normal_energy(p, d, ams.pull);
  int tried = 0;
  for (Eigen::Index v = 0; v < d.size(); v += 37) {
    for (const double step : {-1e-4 * h, 1e-4 * h}) {
      Eigen::VectorXd moved = d;
      moved[v] = std::clamp(d[v] + step, 0.0, h);
      if (moved[v] == d[v]) continue;
      EXPECT_GE(normal_energy(p, moved, ams.pull), base * (1.0 - 1e-9)) << "vertex " << v << " step " << step << " at " << d[v] / h;
      ++tried;
    }
  }
  EXPECT_GT(tried, 20);
}

TEST(Ams, FastAndReferenceBackendsAgree) {
  const double alpha = 0.35;
  const Problem p = figure_problem(alpha);
  const AmsRelief fast = fit(p, alpha, SolveBackend::Fast), reference = fit(p, alpha, SolveBackend::Reference);
  const double h = alpha * p.depth.maxCoeff();
  EXPECT_LT((fast.depth - reference.depth).cwiseAbs().maxCoeff(), 1e-6 * h);
  EXPECT_EQ(fast.bounded, reference.bounded);
}

TEST(Ams, AsAMethodMakesAReliefAtCompresssHeightWithNoHandles) {
  const Mesh mesh = shapes::figure(3);
  ReliefParams params;
  params.locate.alpha = 0.35;
  params.method = Method::Compress;
  const Relief squash = make_relief(mesh, params);
  params.method = Method::Ams;
  const Relief ams = make_relief(mesh, params);
  EXPECT_NEAR(ams.depth.maxCoeff(), squash.depth.maxCoeff(), 1e-6 * squash.depth.maxCoeff());
  EXPECT_GE(ams.depth.minCoeff(), 0.0);
  EXPECT_TRUE(ams.handles.back.empty() && ams.handles.attaching.empty() && ams.handles.connection.empty());
  EXPECT_EQ(ams.vertices.rows(), mesh.vertices.rows());
  EXPECT_GT(ams.guard_rounds, 0);
  // Fitting the normals is what it is for: it looks more like the model than the squash does.
  EXPECT_LT(ams.quality.mna_deg, squash.quality.mna_deg);
  bool has_ams_stage = false;
  for (const StageTime& s : ams.seconds) has_ams_stage |= s.stage == "ams";
  EXPECT_TRUE(has_ams_stage);
}

}  // namespace
}  // namespace rilievo
