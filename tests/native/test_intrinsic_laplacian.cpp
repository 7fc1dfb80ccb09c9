// The intrinsic Delaunay Laplacian (laplacian.hpp): what the cover and the flips must keep. Its
// values against Sharp & Crane's own implementation are in tests/python/test_laplacian_oracle.py.
#include <rilievo/errors.hpp>
#include <rilievo/laplacian.hpp>
#include <rilievo/shapes.hpp>

#include "measure/quality.hpp"
#include "mesh/operators.hpp"
#include "relief_checks.hpp"

#include <rilievo/relief.hpp>

#include <Eigen/Geometry>
#include <Eigen/Eigenvalues>

#include <gtest/gtest.h>

#include <limits>
#include <random>

namespace rilievo {
namespace {

// The largest off-diagonal entry: a negative weight shows as a positive entry.
double largest_off_diagonal(const SparseMatrix& stiffness) {
  double largest = -1e300;
  for (Eigen::Index c = 0; c < stiffness.outerSize(); ++c)
    for (SparseMatrix::InnerIterator entry(stiffness, c); entry; ++entry)
      if (entry.row() != entry.col()) largest = std::max(largest, entry.value());
  return largest;
}

// A flat grid whose interior vertices are pushed far along x: needles and obtuse triangles, so
// the cotangent Laplacian has negative weights.
Mesh sheared_grid(int cells) {
  Mesh mesh = shapes::height_field(cells, [](double x, double y) { return 0.2 * x * y; });
  std::mt19937 random(11);
  std::uniform_real_distribution<double> shove(-0.45, 0.45);
  const double h = 2.0 / cells;
  for (int j = 1; j < cells; ++j)
    for (int i = 1; i < cells; ++i) mesh.vertices(j * (cells + 1) + i, 0) += shove(random) * h;
  return mesh;
}

TEST(IntrinsicLaplacian, OnADelaunayMeshItIsTheCotangentLaplacian) {
  // A tilted grid of right triangles: every edge Delaunay (the diagonals' weights are 0 to
  // rounding, within the flip tolerance), so nothing flips.
  const Mesh grid = shapes::height_field(12, [](double x, double) { return 0.3 * x; });
  const Laplacian laplacian = intrinsic_laplacian(grid.vertices, grid.faces);
  const SparseMatrix cotangent = cotangent_stiffness(grid.vertices, grid.faces);
  EXPECT_EQ(laplacian.flips, 0);
  EXPECT_LT((laplacian.stiffness - cotangent).norm(), 1e-9 * cotangent.norm());
  EXPECT_LT((laplacian.mass - lumped_mass(grid.vertices, grid.faces)).cwiseAbs().maxCoeff(), 1e-9 * laplacian.mass.maxCoeff());
}

TEST(IntrinsicLaplacian, NeedlesGetNonNegativeWeightsOnTheSameVertices) {
  const Mesh grid = sheared_grid(16);
  const SparseMatrix cotangent = cotangent_stiffness(grid.vertices, grid.faces);
  ASSERT_GT(largest_off_diagonal(cotangent), 1e-3) << "the grid should have negative cotangent weights";
  const Laplacian laplacian = intrinsic_laplacian(grid.vertices, grid.faces);
  EXPECT_GT(laplacian.flips, 0);
  EXPECT_EQ(laplacian.stiffness.rows(), grid.vertices.rows());
  EXPECT_LE(largest_off_diagonal(laplacian.stiffness), 1e-6);
  const SparseMatrix transposed = laplacian.stiffness.transpose();
  EXPECT_LT((laplacian.stiffness - transposed).norm(), 1e-12 * laplacian.stiffness.norm());
  const Eigen::VectorXd ones = Eigen::VectorXd::Ones(grid.vertices.rows());
  EXPECT_LT((laplacian.stiffness * ones).cwiseAbs().maxCoeff(), 1e-10 * laplacian.stiffness.norm());
  // Flips keep the area: the mass is the surface's, up to the mollification.
  EXPECT_NEAR(laplacian.mass.sum(), testing::total_area(grid), 1e-4 * testing::total_area(grid));
}

TEST(IntrinsicLaplacian, ANonManifoldFanIsPositiveSemiDefiniteWithOneNullVectorPerPiece) {
  // Four faces on one edge, and a second piece apart: the cover is closed, so its only null
  // vectors are the constants on each piece.
  Mesh mesh;
  mesh.vertices.resize(9, 3);
  mesh.vertices << 0, 0, 0, 1, 0, 0, 0.5, 1, 0, 0.5, -1, 0.1, 0.5, 0.2, 1, 0.5, 0.1, -1, 5, 0, 0, 6, 0, 0, 5, 1, 0;
  mesh.faces.resize(5, 3);
  mesh.faces << 0, 1, 2, 1, 0, 3, 0, 1, 4, 0, 1, 5, 6, 7, 8;
  const Laplacian laplacian = intrinsic_laplacian(mesh.vertices, mesh.faces);
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> spectrum(Eigen::MatrixXd(laplacian.stiffness));
  const Eigen::VectorXd values = spectrum.eigenvalues();
  EXPECT_GT(values.minCoeff(), -1e-12);
  EXPECT_EQ((values.array().abs() < 1e-10).count(), 2);
}

TEST(IntrinsicLaplacian, FacesOnOneVertexTwiceAndUnusedVerticesAreHarmless) {
  Mesh blob = shapes::blob(1);
  const Eigen::Index unused = blob.vertices.rows();
  blob.vertices.conservativeResize(unused + 1, 3);
  blob.vertices.row(unused) << 5.0, 5.0, 5.0;
  blob.faces.conservativeResize(blob.faces.rows() + 1, 3);
  blob.faces.row(blob.faces.rows() - 1) << 0, 0, 1;
  const Laplacian laplacian = intrinsic_laplacian(blob.vertices, blob.faces);
  EXPECT_TRUE(laplacian.stiffness.toDense().allFinite());
  EXPECT_EQ(laplacian.stiffness.col(unused).nonZeros(), 0);
  EXPECT_GT(laplacian.mass[unused], 0.0);
  EXPECT_LE(laplacian.mass[unused], laplacian.mass.head(unused).minCoeff());
}

TEST(IntrinsicLaplacian, BadInputIsRefused) {
  const Mesh blob = shapes::blob(1);
  EXPECT_THROW(intrinsic_laplacian(blob.vertices, blob.faces, 0.0), InputError);
  Faces out_of_range = blob.faces;
  out_of_range(0, 0) = static_cast<int>(blob.vertices.rows());
  EXPECT_THROW(intrinsic_laplacian(blob.vertices, out_of_range), InputError);
  Vertices not_finite = blob.vertices;
  not_finite(0, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(intrinsic_laplacian(not_finite, blob.faces), InputError);
}

TEST(IntrinsicLaplacian, AReliefMadeWithItKeepsTheInvariants) {
  const Mesh grid = sheared_grid(24);
  ReliefParams params;
  params.frame.view = {0, 0, -1};
  params.solve.laplacian = LaplacianKind::Intrinsic;
  const Relief relief = make_relief(grid, params);
  testing::expect_relief_invariants(grid, relief);
  EXPECT_EQ(relief.params.solve.laplacian, LaplacianKind::Intrinsic);
  EXPECT_EQ(relief.quality.spikes, 0);
}

TEST(Spikes, AVertexPulledOutOfItsSurfaceIsCountedAndAFlatOneIsNot) {
  const Mesh grid = shapes::height_field(10, [](double x, double y) { return 0.1 * x * y; });
  const Adjacency neighbours = vertex_adjacency(static_cast<int>(grid.vertices.rows()), grid.faces);
  EXPECT_EQ(count_spikes(grid.vertices, grid.vertices, neighbours), 0);
  Vertices squashed = grid.vertices;
  squashed.col(2) *= 0.3;
  EXPECT_EQ(count_spikes(squashed, grid.vertices, neighbours), 0);
  const double edge = mean_edge_length(grid.vertices, grid.faces);  // the grid's edges are all about this long
  Vertices pulled = grid.vertices;
  pulled(5 * 11 + 5, 2) += 4.0 * edge;  // a bump, not a spike
  EXPECT_EQ(count_spikes(pulled, grid.vertices, neighbours), 0);
  pulled(5 * 11 + 5, 2) += 4.0 * edge;
  EXPECT_EQ(count_spikes(pulled, grid.vertices, neighbours), 1);
}

}  // namespace
}  // namespace rilievo
