// Discrete operators (operators.hpp).
#include "mesh/operators.hpp"
#include "mesh/topology.hpp"
#include "relief_checks.hpp"

#include <rilievo/shapes.hpp>

#include <Eigen/Geometry>

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace rilievo {
namespace {

// Interior vertices of shapes::height_field(cells, ...): not on the square's border.
std::vector<int> interior_of_grid(int cells) {
  std::vector<int> interior;
  const int side = cells + 1;
  for (int j = 1; j < cells; ++j)
    for (int i = 1; i < cells; ++i) interior.push_back(j * side + i);
  return interior;
}

// A tilted plane with its interior vertices jittered within the plane, so the triangulation
// is irregular (and not Delaunay everywhere) but still flat.
Mesh jittered_tilted_plane(int cells) {
  Mesh mesh = shapes::height_field(cells, [](double, double) { return 0.0; });
  std::mt19937 random(7);
  std::uniform_real_distribution<double> jitter(-0.15, 0.15);  // small enough that no face inverts
  const double h = 2.0 / cells;
  for (const int v : interior_of_grid(cells)) {
    mesh.vertices(v, 0) += jitter(random) * h;
    mesh.vertices(v, 1) += jitter(random) * h;
  }
  for (Eigen::Index v = 0; v < mesh.vertices.rows(); ++v)
    mesh.vertices(v, 2) = 0.3 * mesh.vertices(v, 0) - 0.2 * mesh.vertices(v, 1) + 0.1;
  return mesh;
}

Mesh flipped(Mesh mesh) {
  mesh.faces.col(1).swap(mesh.faces.col(2));
  return mesh;
}

std::vector<double> signs_of(const Mesh& mesh) {
  const PartLabels parts = label_parts(static_cast<int>(mesh.vertices.rows()), mesh.faces);
  return outward_face_signs(mesh.vertices, mesh.faces, parts.part, parts.count);
}

TEST(StageOperators, StiffnessIsSymmetricWithZeroRowSums) {
  const Mesh blob = shapes::blob(2);
  const SparseMatrix stiffness = cotangent_stiffness(blob.vertices, blob.faces);
  const SparseMatrix transposed = stiffness.transpose();
  EXPECT_LT((stiffness - transposed).norm(), 1e-12 * stiffness.norm());
  const Eigen::VectorXd ones = Eigen::VectorXd::Ones(blob.vertices.rows());
  EXPECT_LT((stiffness * ones).cwiseAbs().maxCoeff(), 1e-10);
}

TEST(StageOperators, StiffnessHoldsAnEntryPerEdgeAndADiagonalPerVertexOnAFace) {
  Mesh blob = shapes::blob(2);
  const Eigen::Index unused = blob.vertices.rows();
  blob.vertices.conservativeResize(unused + 1, 3);
  blob.vertices.row(unused) << 5.0, 5.0, 5.0;  // on no face
  const SparseMatrix stiffness = cotangent_stiffness(blob.vertices, blob.faces);
  const Adjacency adjacency = vertex_adjacency(static_cast<int>(blob.vertices.rows()), blob.faces);
  EXPECT_EQ(stiffness.nonZeros(), static_cast<Eigen::Index>(adjacency.neighbors.size()) + unused);
  EXPECT_EQ(stiffness.col(unused).nonZeros(), 0);
  for (int v = 0; v < unused; ++v) {
    EXPECT_GT(stiffness.coeff(v, v), 0.0) << "vertex " << v;
    for (const int* w = adjacency.begin(v); w != adjacency.end(v); ++w)
      EXPECT_NE(stiffness.coeff(*w, v), 0.0) << "edge " << v << "-" << *w;
  }
}

TEST(StageOperators, StiffnessIsPositiveSemiDefinite) {
  const Mesh blob = shapes::blob(2);
  const SparseMatrix stiffness = cotangent_stiffness(blob.vertices, blob.faces);
  std::mt19937 random(3);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 10; ++trial) {
    Eigen::VectorXd u(blob.vertices.rows());
    for (Eigen::Index v = 0; v < u.size(); ++v) u[v] = normal(random);
    EXPECT_GT(u.dot(stiffness * u), 0.0);
  }
}

TEST(StageOperators, StiffnessAnnihilatesLinearFunctionsOnAPlane) {
  const int cells = 10;
  const Mesh plane = jittered_tilted_plane(cells);
  const SparseMatrix stiffness = cotangent_stiffness(plane.vertices, plane.faces);
  const Eigen::MatrixXd coordinates = plane.vertices;
  const Eigen::MatrixXd product = stiffness * coordinates;  // u = x, u = y, u = z
  const Eigen::VectorXd constant = stiffness * Eigen::VectorXd::Constant(plane.vertices.rows(), 2.5);
  for (const int v : interior_of_grid(cells)) {
    EXPECT_NEAR(product(v, 0), 0.0, 1e-12) << "vertex " << v;
    EXPECT_NEAR(product(v, 1), 0.0, 1e-12) << "vertex " << v;
    EXPECT_NEAR(product(v, 2), 0.0, 1e-12) << "vertex " << v;
    EXPECT_NEAR(constant[v], 0.0, 1e-12) << "vertex " << v;
  }
  // On the border a linear function carries flux: the check above is not vacuous.
  EXPECT_GT(product.col(0).cwiseAbs().maxCoeff(), 0.1);
}

TEST(StageOperators, LumpedMassSumsToArea) {
  const Mesh plane = jittered_tilted_plane(8);
  const double tilt = std::sqrt(1.0 + 0.3 * 0.3 + 0.2 * 0.2);  // area factor of z = 0.3x − 0.2y
  EXPECT_NEAR(lumped_mass(plane.vertices, plane.faces).sum(), 4.0 * tilt, 1e-12);

  const Mesh blob = shapes::blob(2);
  EXPECT_NEAR(lumped_mass(blob.vertices, blob.faces).sum(), testing::total_area(blob), 1e-12);

  const Mesh sphere = shapes::icosphere(5);
  const Eigen::VectorXd mass = lumped_mass(sphere.vertices, sphere.faces);
  EXPECT_NEAR(mass.sum(), 4.0 * M_PI, 0.01 * 4.0 * M_PI);
  EXPECT_GT(mass.minCoeff(), 0.0);
}

TEST(StageOperators, MeanCurvatureOfUnitSphereIsOne) {
  const Mesh sphere = shapes::icosphere(4);
  const Vertices normals = vertex_normals(sphere.vertices, sphere.faces);
  const Eigen::VectorXd curvature =
      mean_curvature(sphere.vertices, cotangent_stiffness(sphere.vertices, sphere.faces),
                     lumped_mass(sphere.vertices, sphere.faces), normals);
  EXPECT_LT((curvature.array() - 1.0).abs().mean(), 0.05);
  EXPECT_GT(curvature.minCoeff(), 0.0);

  // A sphere of radius 2 has mean curvature 1/2.
  const Vertices bigger = 2.0 * sphere.vertices;
  const Eigen::VectorXd half = mean_curvature(bigger, cotangent_stiffness(bigger, sphere.faces),
                                              lumped_mass(bigger, sphere.faces), normals);
  EXPECT_LT((half.array() - 0.5).abs().mean(), 0.025);
}

TEST(StageOperators, MeanCurvatureSignFollowsNormals) {
  // Seen along inward normals the same sphere is concave.
  const Mesh sphere = shapes::icosphere(3);
  const Vertices inward = -vertex_normals(sphere.vertices, sphere.faces);
  const Eigen::VectorXd curvature =
      mean_curvature(sphere.vertices, cotangent_stiffness(sphere.vertices, sphere.faces),
                     lumped_mass(sphere.vertices, sphere.faces), inward);
  EXPECT_LT(curvature.maxCoeff(), 0.0);
}

// On z = c·(x² + y²), normals +z, the mean curvature with "convex = positive" is
// −c·(2 + 4c²r²)/(1 + 4c²r²)^{3/2}: at the apex −2c.
double paraboloid_mean_curvature(double c, double x, double y) {
  const double q = 4.0 * c * c * (x * x + y * y);
  return -c * (2.0 + q) / std::pow(1.0 + q, 1.5);
}

void expect_paraboloid_curvature(double c) {
  const int cells = 20;
  const Mesh cap = shapes::height_field(cells, [c](double x, double y) { return c * (x * x + y * y); });
  const Vertices normals = vertex_normals(cap.vertices, cap.faces);
  ASSERT_GT(normals.col(2).minCoeff(), 0.0);  // the height field's normals point toward +z
  const Eigen::VectorXd curvature = mean_curvature(
      cap.vertices, cotangent_stiffness(cap.vertices, cap.faces), lumped_mass(cap.vertices, cap.faces), normals);
  double error = 0.0;
  int count = 0;
  for (const int v : interior_of_grid(cells)) {
    const double expected = paraboloid_mean_curvature(c, cap.vertices(v, 0), cap.vertices(v, 1));
    EXPECT_GT(curvature[v] * expected, 0.0) << "vertex " << v << ": sign";
    error += std::abs(curvature[v] - expected) / std::abs(expected);
    ++count;
  }
  EXPECT_LT(error / count, 0.1);
  const int apex = (cells / 2) * (cells + 1) + cells / 2;
  EXPECT_NEAR(curvature[apex], -2.0 * c, 0.1 * std::abs(c));
}

// Bending down away from its +z normals: a convex cap, positive mean curvature.
TEST(StageOperators, MeanCurvatureOfDownwardParaboloidIsPositive) { expect_paraboloid_curvature(-1.0); }

// Bending up toward its normals: a bowl, negative mean curvature.
TEST(StageOperators, MeanCurvatureOfUpwardParaboloidIsNegative) { expect_paraboloid_curvature(1.0); }

TEST(StageOperators, CornerDivergenceOfVertexFunctionIsStiffnessProduct) {
  const Mesh blob = shapes::blob(2);
  Eigen::VectorXd u(blob.vertices.rows());
  for (Eigen::Index v = 0; v < u.size(); ++v)
    u[v] = std::sin(3.0 * blob.vertices(v, 0)) + blob.vertices(v, 1) * blob.vertices(v, 2);
  FaceCorners corners(blob.faces.rows(), 3);
  for (Eigen::Index f = 0; f < blob.faces.rows(); ++f)
    for (int k = 0; k < 3; ++k) corners(f, k) = u[blob.faces(f, k)];
  const Eigen::VectorXd divergence = corner_divergence(blob.vertices, blob.faces, corners);
  const Eigen::VectorXd product = cotangent_stiffness(blob.vertices, blob.faces) * u;
  EXPECT_LT((divergence - product).cwiseAbs().maxCoeff(), 1e-10);
  EXPECT_GT(product.cwiseAbs().maxCoeff(), 1e-3);
}

TEST(StageOperators, CornerDivergenceIgnoresPerFaceOffsets) {
  // A constant added to one face's corners leaves its gradient, hence the divergence, unchanged.
  const Mesh blob = shapes::blob(1);
  FaceCorners corners(blob.faces.rows(), 3);
  for (Eigen::Index f = 0; f < blob.faces.rows(); ++f)
    for (int k = 0; k < 3; ++k) corners(f, k) = blob.vertices(blob.faces(f, k), 0);
  FaceCorners shifted = corners;
  for (Eigen::Index f = 0; f < blob.faces.rows(); ++f) shifted.row(f).array() += 0.1 * static_cast<double>(f % 7);
  EXPECT_LT((corner_divergence(blob.vertices, blob.faces, corners) -
             corner_divergence(blob.vertices, blob.faces, shifted)).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(StageOperators, SphereVertexNormalsPointOutward) {
  const Mesh sphere = shapes::icosphere(3);
  const Vertices normals = vertex_normals(sphere.vertices, sphere.faces);
  for (Eigen::Index v = 0; v < normals.rows(); ++v) {
    EXPECT_NEAR(normals.row(v).norm(), 1.0, 1e-12);
    EXPECT_GT(normals.row(v).dot(sphere.vertices.row(v)), 0.99) << "vertex " << v;
  }
  const Vertices faces = face_normals(sphere.vertices, sphere.faces);
  for (Eigen::Index f = 0; f < faces.rows(); ++f)
    EXPECT_GT(faces.row(f).dot(sphere.vertices.row(sphere.faces(f, 0))), 0.9) << "face " << f;
}

TEST(StageOperators, OutwardFaceSigns) {
  const Mesh sphere = shapes::icosphere(2);
  for (const double s : signs_of(sphere)) EXPECT_EQ(s, 1.0);
  for (const double s : signs_of(flipped(sphere))) EXPECT_EQ(s, -1.0);

  // Far from the origin, and with a part of each kind: the sign is decided per part.
  const Mesh outward = shapes::ellipsoid(2, {1.0, 0.5, 0.8}, {30.0, -20.0, 10.0});
  const Mesh inward = flipped(shapes::ellipsoid(2, {0.4, 0.4, 0.4}, {33.0, -20.0, 10.0}));
  const Mesh both = join_meshes({outward, inward});
  const std::vector<double> signs = signs_of(both);
  for (Eigen::Index f = 0; f < both.faces.rows(); ++f)
    EXPECT_EQ(signs[f], f < outward.faces.rows() ? 1.0 : -1.0) << "face " << f;

  // With the signs applied, normals of the inside-out part point outward again.
  const Vertices normals = vertex_normals(both.vertices, both.faces, signs);
  const Eigen::RowVector3d centre(33.0, -20.0, 10.0);
  for (Eigen::Index v = outward.vertices.rows(); v < both.vertices.rows(); ++v)
    EXPECT_GT(normals.row(v).dot((both.vertices.row(v) - centre).normalized()), 0.99);
}

TEST(StageOperators, OpenFlatPartKeepsItsOrientation) {
  const Mesh plane = shapes::height_field(6, [](double, double) { return 0.0; });
  for (const double s : signs_of(plane)) EXPECT_EQ(s, 1.0);
  for (const double s : signs_of(flipped(plane))) EXPECT_EQ(s, 1.0);
}

TEST(StageOperators, MeanEdgeLengthOfRegularGrid) {
  // Per cell: two sides of length h (each shared by two faces) and one diagonal h·√2.
  const Mesh plane = shapes::height_field(1, [](double, double) { return 0.0; });
  EXPECT_NEAR(mean_edge_length(plane.vertices, plane.faces), (2.0 + 2.0 + 2.0 * std::sqrt(2.0)) / 3.0, 1e-12);
}

}  // namespace
}  // namespace rilievo
namespace rilievo {
namespace {

// The unit cube, each square split along a diagonal chosen so corners see one, two or no
// diagonals: area weights then tilt a corner's normal, corner angles do not.
Mesh unit_cube() {
  Mesh cube;
  cube.vertices.resize(8, 3);
  for (int v = 0; v < 8; ++v) cube.vertices.row(v) << (v & 1), (v >> 1) & 1, (v >> 2) & 1;
  cube.faces.resize(12, 3);
  cube.faces << 0, 2, 1, 1, 2, 3,  // z = 0, outward −z
      4, 5, 6, 5, 7, 6,            // z = 1
      0, 1, 4, 1, 5, 4,            // y = 0
      2, 6, 3, 3, 6, 7,            // y = 1
      0, 4, 2, 2, 4, 6,            // x = 0
      1, 3, 5, 3, 7, 5;            // x = 1
  return cube;
}

TEST(StageOperators, AngleWeightedNormalsOfACubeCornerAreItsDiagonal) {
  const Mesh cube = unit_cube();
  const Vertices normals = angle_weighted_normals(cube.vertices, cube.faces);
  const Vertices by_area = vertex_normals(cube.vertices, cube.faces);
  double area_tilt = 0.0;
  for (int v = 0; v < 8; ++v) {
    const Eigen::Vector3d outward = (Eigen::Vector3d(cube.vertices.row(v)) - Eigen::Vector3d::Constant(0.5)).normalized();
    EXPECT_NEAR(Eigen::Vector3d(normals.row(v)).dot(outward), 1.0, 1e-12) << v;
    area_tilt = std::max(area_tilt, std::acos(std::min(1.0, Eigen::Vector3d(by_area.row(v)).dot(outward))));
  }
  EXPECT_GT(area_tilt, 0.1);  // the triangulation shows through area weights
}

TEST(StageOperators, AngleWeightedNormalsIgnoreFacesWithoutArea) {
  Mesh cube = unit_cube();
  cube.vertices.conservativeResize(9, 3);
  cube.vertices.row(8) << 2, 0, 0;  // on the line through vertices 0 and 1
  cube.faces.conservativeResize(14, 3);
  cube.faces.row(12) << 0, 1, 8;  // corners on a line
  cube.faces.row(13) << 1, 1, 3;  // a repeated corner
  const Vertices normals = angle_weighted_normals(cube.vertices, cube.faces);
  EXPECT_NEAR(normals.row(0).dot(Eigen::RowVector3d(-1, -1, -1).normalized()), 1.0, 1e-12);
  EXPECT_NEAR(normals.row(1).dot(Eigen::RowVector3d(1, -1, -1).normalized()), 1.0, 1e-12);
  EXPECT_EQ(normals.row(8).norm(), 0.0);
}

}  // namespace
}  // namespace rilievo
