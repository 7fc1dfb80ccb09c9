// Stage 5 (parts, connection handles, fallback anchors) and stage 7's linear algebra
// (parts.hpp, topology.hpp, solver.hpp, cholmod_factor.hpp).
#include "solve/cholmod_factor.hpp"
#include "mesh/operators.hpp"
#include "stages/parts.hpp"
#include "stages/attachment_system.hpp"
#include "solve/solver.hpp"
#include "mesh/topology.hpp"

#include <rilievo/shapes.hpp>

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <stdexcept>
#include <vector>

namespace rilievo {
namespace {

PartLabels parts_of(const Mesh& mesh) {
  return label_parts(static_cast<int>(mesh.vertices.rows()), mesh.faces);
}

// Every vertex within epsilon of a vertex of another part, by brute force.
std::vector<int> close_to_other_parts(const Vertices& positions, const PartLabels& parts, double epsilon) {
  std::vector<int> close;
  for (Eigen::Index v = 0; v < positions.rows(); ++v) {
    if (parts.part[v] < 0) continue;
    for (Eigen::Index w = 0; w < positions.rows(); ++w) {
      if (parts.part[w] < 0 || parts.part[w] == parts.part[v]) continue;
      if ((positions.row(v) - positions.row(w)).norm() <= epsilon) {
        close.push_back(static_cast<int>(v));
        break;
      }
    }
  }
  return close;
}

TEST(StageParts, FigureHasEightParts) {
  const int subdivisions = 2;
  const Mesh figure = shapes::figure(subdivisions);
  const PartLabels parts = parts_of(figure);
  EXPECT_EQ(parts.count, 8);
  // Each generated ellipsoid is one block of vertices and one part.
  const int block = 10 * (1 << (2 * subdivisions)) + 2;
  ASSERT_EQ(figure.vertices.rows(), 8 * block);
  std::set<int> labels;
  for (int p = 0; p < 8; ++p) {
    const int label = parts.part[p * block];
    labels.insert(label);
    for (int v = p * block; v < (p + 1) * block; ++v) ASSERT_EQ(parts.part[v], label) << "vertex " << v;
  }
  EXPECT_EQ(labels, (std::set<int>{0, 1, 2, 3, 4, 5, 6, 7}));
}

TEST(StageParts, UnreferencedVerticesBelongToNoPart) {
  Mesh mesh = shapes::icosphere(1);
  const Eigen::Index n = mesh.vertices.rows();
  mesh.vertices.conservativeResize(n + 2, 3);
  mesh.vertices.row(n) << 5.0, 0.0, 0.0;      // on no face
  mesh.vertices.row(n + 1) << 6.0, 0.0, 0.0;  // only on a face collapsed onto it
  mesh.faces.conservativeResize(mesh.faces.rows() + 1, 3);
  mesh.faces.row(mesh.faces.rows() - 1) << static_cast<int>(n + 1), static_cast<int>(n + 1), static_cast<int>(n + 1);
  const PartLabels parts = parts_of(mesh);
  EXPECT_EQ(parts.count, 1);
  EXPECT_EQ(parts.part[n], -1);
  EXPECT_EQ(parts.part[n + 1], -1);
  for (Eigen::Index v = 0; v < n; ++v) EXPECT_EQ(parts.part[v], 0);
}

// Two unit spheres touching at the origin: icospheres have vertices at (±1, 0, 0).
struct TouchingSpheres {
  Mesh mesh;
  Eigen::Index first = 0;  // vertices of the first sphere
};

TouchingSpheres touching_spheres(double gap) {
  TouchingSpheres scene;
  const Mesh left = shapes::ellipsoid(3, Eigen::Vector3d::Ones(), {-1.0, 0.0, 0.0});
  const Mesh right = shapes::ellipsoid(3, Eigen::Vector3d::Ones(), {1.0 + gap, 0.0, 0.0});
  scene.first = left.vertices.rows();
  scene.mesh = join_meshes({left, right});
  return scene;
}

// The connection handles of the pairs, and a check that each partner is the nearest vertex
// of another part within ε.
std::vector<int> handles_of(const std::vector<std::pair<int, int>>& pairs, const Vertices& positions,
                            const PartLabels& parts, double epsilon) {
  std::vector<int> handles;
  for (const auto& [v, w] : pairs) {
    EXPECT_NE(parts.part[v], parts.part[w]);
    const double distance = (positions.row(v) - positions.row(w)).norm();
    EXPECT_LE(distance, epsilon);
    for (Eigen::Index u = 0; u < positions.rows(); ++u)
      if (parts.part[u] != parts.part[v]) EXPECT_GE((positions.row(v) - positions.row(u)).norm(), distance - 1e-15);
    handles.push_back(v);
  }
  return handles;
}

TEST(StageParts, ConnectionHandlesOnlyNearTheContact) {
  const TouchingSpheres scene = touching_spheres(0.0);
  const Vertices& positions = scene.mesh.vertices;
  ASSERT_LT(positions.rowwise().norm().minCoeff(), 1e-12);  // the contact is a vertex of both
  const PartLabels parts = parts_of(scene.mesh);
  ASSERT_EQ(parts.count, 2);
  const double epsilon = mean_edge_length(positions, scene.mesh.faces);
  const std::vector<int> handles = handles_of(connection_handles(positions, parts, epsilon), positions, parts, epsilon);

  // A point of one sphere at angle φ from the contact lies sqrt(5 − 4 cos φ) − 1 from the other
  // sphere, which is at most ε only for cos φ ≥ (5 − (1 + ε)²) / 4: a cap of chord 2·sin(φ/2).
  const double reach = 2.0 * std::sin(0.5 * std::acos((5.0 - (1.0 + epsilon) * (1.0 + epsilon)) / 4.0));
  int on_first = 0, on_second = 0;
  for (const int v : handles) {
    EXPECT_LE(positions.row(v).norm(), reach + 1e-12) << "vertex " << v;
    (v < scene.first ? on_first : on_second)++;
  }
  EXPECT_GT(on_first, 0);
  EXPECT_GT(on_second, 0);
  EXPECT_TRUE(std::is_sorted(handles.begin(), handles.end()));
  EXPECT_EQ(handles, close_to_other_parts(positions, parts, epsilon));
}

TEST(StageParts, NoConnectionHandlesWhenApartByMoreThanEpsilon) {
  const double epsilon = mean_edge_length(touching_spheres(0.0).mesh.vertices, touching_spheres(0.0).mesh.faces);
  const TouchingSpheres scene = touching_spheres(1.01 * epsilon);
  EXPECT_TRUE(connection_handles(scene.mesh.vertices, parts_of(scene.mesh), epsilon).empty());
}

TEST(StageParts, ConnectionHandlesMatchBruteForceOnFigure) {
  // Pairs straddle voxel faces here too: the search must look into neighbouring voxels.
  const Mesh figure = shapes::figure(2);
  const PartLabels parts = parts_of(figure);
  for (const double scale : {0.5, 1.0, 2.0}) {
    const double epsilon = scale * mean_edge_length(figure.vertices, figure.faces);
    const std::vector<int> handles =
        handles_of(connection_handles(figure.vertices, parts, epsilon), figure.vertices, parts, epsilon);
    EXPECT_FALSE(handles.empty());
    EXPECT_EQ(handles, close_to_other_parts(figure.vertices, parts, epsilon)) << "epsilon " << epsilon;
  }
}

TEST(StageParts, OnePartHasNoConnectionHandles) {
  const Mesh sphere = shapes::icosphere(2);
  EXPECT_TRUE(connection_handles(sphere.vertices, parts_of(sphere), 0.5).empty());
}

TEST(StageParts, InterpolationReproducesConstants) {
  const Mesh blob = shapes::blob(2);  // 162 vertices: every index below is one of them
  const std::vector<int> sources = {0, 5, 17, 30, 41}, targets = {1, 2, 3, 60, 70, 5};
  const Eigen::VectorXd constant = Eigen::VectorXd::Constant(5, -0.375);
  const Eigen::VectorXd movement = interpolate_movements(blob.vertices, targets, sources, constant);
  for (Eigen::Index k = 0; k < movement.size(); ++k) EXPECT_NEAR(movement[k], -0.375, 1e-15);
}

TEST(StageParts, InterpolationIsAWeightedMean) {
  const Mesh blob = shapes::blob(2);  // 162 vertices: every index below is one of them
  const std::vector<int> sources = {0, 5, 17, 30, 41}, targets = {1, 2, 3, 60, 70};
  const Eigen::VectorXd values = (Eigen::VectorXd(5) << 0.1, -0.4, 0.7, 0.2, -0.05).finished();
  const Eigen::VectorXd movement = interpolate_movements(blob.vertices, targets, sources, values);
  for (Eigen::Index k = 0; k < movement.size(); ++k) {
    EXPECT_GT(movement[k], values.minCoeff());
    EXPECT_LT(movement[k], values.maxCoeff());
  }
  // Between two sources the weights are the inverse distances, normalized.
  Vertices line(3, 3);
  line << 0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.5, 0.0, 0.0;
  const Eigen::VectorXd two = (Eigen::VectorXd(2) << 1.0, 4.0).finished();
  // Weights 1/0.5 and 1/1.5, i.e. 3/4 and 1/4.
  EXPECT_NEAR(interpolate_movements(line, {2}, {0, 1}, two)[0], 0.75 * 1.0 + 0.25 * 4.0, 1e-15);
}

TEST(StageParts, InterpolationAtASourceTakesItsMovement) {
  const Mesh blob = shapes::blob(1);
  const std::vector<int> sources = {0, 5, 17};
  const Eigen::VectorXd values = (Eigen::VectorXd(3) << 0.1, -0.4, 0.7).finished();
  const Eigen::VectorXd movement = interpolate_movements(blob.vertices, {17, 5, 0}, sources, values);
  EXPECT_EQ(movement[0], 0.7);
  EXPECT_EQ(movement[1], -0.4);
  EXPECT_EQ(movement[2], 0.1);
}

TEST(StageParts, InterpolationWithoutSourcesIsZero) {
  const Mesh blob = shapes::blob(1);
  const Eigen::VectorXd movement = interpolate_movements(blob.vertices, {1, 2}, {}, Eigen::VectorXd());
  ASSERT_EQ(movement.size(), 2);
  EXPECT_EQ(movement.cwiseAbs().maxCoeff(), 0.0);
}

TEST(StageParts, FallbackAnchorsOnePerUnreachedPart) {
  Mesh figure = shapes::figure(1);
  const Eigen::Index n = figure.vertices.rows();
  figure.vertices.conservativeResize(n + 1, 3);
  figure.vertices.row(n) << 0.0, 0.0, -50.0;  // on no face, and deeper than anything
  const PartLabels parts = parts_of(figure);
  ASSERT_EQ(parts.count, 8);

  std::vector<bool> constrained(figure.vertices.rows(), false);
  std::set<int> reached;
  for (Eigen::Index v = 0; v < n; ++v)
    if ((parts.part[v] == 0 || parts.part[v] == 5) && v % 9 == 0) {
      constrained[v] = true;
      reached.insert(parts.part[v]);
    }
  ASSERT_EQ(reached, (std::set<int>{0, 5}));
  const std::vector<int> anchors = fallback_anchors(figure.vertices, parts, constrained);
  EXPECT_EQ(anchors.size(), 6u);
  EXPECT_TRUE(std::is_sorted(anchors.begin(), anchors.end()));
  std::set<int> anchored;
  for (const int a : anchors) {
    ASSERT_GE(parts.part[a], 0) << "a vertex of no part was anchored";
    EXPECT_FALSE(reached.count(parts.part[a]));
    EXPECT_TRUE(anchored.insert(parts.part[a]).second) << "two anchors in part " << parts.part[a];
    // The part's deepest vertex.
    for (Eigen::Index v = 0; v < n; ++v)
      if (parts.part[v] == parts.part[a]) {
        EXPECT_LE(figure.vertices(a, 2), figure.vertices(v, 2));
      }
  }

  std::fill(constrained.begin(), constrained.end(), true);
  EXPECT_TRUE(fallback_anchors(figure.vertices, parts, constrained).empty());
}

// A flat square, (cells + 1)² vertices, with a linear function on it.
double plane_function(double x, double y) { return 0.25 - 0.8 * x + 0.45 * y; }

struct FlatSystem {
  Mesh mesh;
  SparseMatrix system;
  std::vector<int> fixed;
};

// Bi-Laplacian on the flat square with the outer `rings` rings of vertices fixed.
FlatSystem flat_bilaplacian(int cells, int rings) {
  FlatSystem flat;
  flat.mesh = shapes::height_field(cells, [](double, double) { return 0.0; });
  // Both terms, so the reproduction below holds for the system the pipeline solves.
  flat.system = bilaplacian(cotangent_stiffness(flat.mesh.vertices, flat.mesh.faces),
                            lumped_mass(flat.mesh.vertices, flat.mesh.faces), 300.0);
  const int side = cells + 1;
  for (int j = 0; j < side; ++j)
    for (int i = 0; i < side; ++i)
      if (std::min({i, j, cells - i, cells - j}) < rings) flat.fixed.push_back(j * side + i);
  return flat;
}

Eigen::VectorXd values_at(const Mesh& mesh, const std::vector<int>& vertices) {
  Eigen::VectorXd values(static_cast<Eigen::Index>(vertices.size()));
  for (size_t k = 0; k < vertices.size(); ++k)
    values[static_cast<Eigen::Index>(k)] = plane_function(mesh.vertices(vertices[k], 0), mesh.vertices(vertices[k], 1));
  return values;
}

TEST(StageSolver, BilaplacianIsSymmetric) {
  const FlatSystem flat = flat_bilaplacian(8, 1);
  const SparseMatrix transposed = flat.system.transpose();
  EXPECT_LT((flat.system - transposed).norm(), 1e-12 * flat.system.norm());
}

TEST(StageSolver, BilaplacianIsTheProductItNames) {
  // Its blocks of columns are assembled apart: their seams must not show.
  const Mesh blob = shapes::blob(3);
  const SparseMatrix stiffness = cotangent_stiffness(blob.vertices, blob.faces);
  const Eigen::VectorXd mass = lumped_mass(blob.vertices, blob.faces);
  const double weight = 300.0;
  const SparseMatrix expected =
      SparseMatrix(stiffness * mass.cwiseInverse().asDiagonal() * stiffness) + weight * stiffness;
  const SparseMatrix system = bilaplacian(stiffness, mass, weight);
  EXPECT_EQ(system.nonZeros(), expected.nonZeros());
  EXPECT_LT((system - expected).norm(), 1e-12 * expected.norm());
}

TEST(StageSolver, RingPatternsAreTheSystemsPatterns) {
  // The analysis orders the ring pattern and factors the system: their entries must be the same.
  Mesh blob = shapes::blob(3);
  const Eigen::Index unused = blob.vertices.rows();
  blob.vertices.conservativeResize(unused + 1, 3);
  blob.vertices.row(unused) << 4.0, 0.0, 0.0;  // on no face: no entry in either
  const Adjacency adjacency = vertex_adjacency(static_cast<int>(blob.vertices.rows()), blob.faces);
  const SparseMatrix stiffness = cotangent_stiffness(blob.vertices, blob.faces);
  const SparseMatrix system = bilaplacian(stiffness, lumped_mass(blob.vertices, blob.faces), 300.0);
  for (const auto& [rings, matrix] : {std::pair{1, &stiffness}, std::pair{2, &system}}) {
    const LowerPattern pattern = ring_pattern(adjacency, rings);
    const SparseMatrix lower = matrix->triangularView<Eigen::Lower>();
    ASSERT_EQ(pattern.size, lower.cols());
    EXPECT_TRUE(std::equal(lower.outerIndexPtr(), lower.outerIndexPtr() + lower.cols() + 1,
                           pattern.column_start.begin(), pattern.column_start.end()))
        << rings << " rings";
    EXPECT_TRUE(std::equal(lower.innerIndexPtr(), lower.innerIndexPtr() + lower.nonZeros(), pattern.rows.begin(),
                           pattern.rows.end()))
        << rings << " rings";
    // And CHOLMOD orders it as it orders the matrix.
    const CholmodAnalysis of_pattern(pattern), of_matrix(*matrix);
    EXPECT_EQ(of_pattern.factor_nonzeros(), of_matrix.factor_nonzeros()) << rings << " rings";
    EXPECT_EQ(of_pattern.factor_flops(), of_matrix.factor_flops()) << rings << " rings";
  }
}

TEST(StageSolver, BilaplacianReproducesLinearFunction) {
  // A fourth-order problem needs two boundary rings (value and slope) to pin a linear
  // function down: every free vertex's neighbours are then interior, where K·u = 0.
  const FlatSystem flat = flat_bilaplacian(10, 2);
  const Eigen::VectorXd x = solve_constrained(flat.system, flat.fixed, Eigen::VectorXd::Zero(flat.mesh.vertices.rows()),
                                              values_at(flat.mesh, flat.fixed));
  for (Eigen::Index v = 0; v < x.size(); ++v)
    EXPECT_NEAR(x[v], plane_function(flat.mesh.vertices(v, 0), flat.mesh.vertices(v, 1)), 1e-9) << "vertex " << v;
}

TEST(StageSolver, SolveHonoursFixedValuesAndFreeRows) {
  const FlatSystem flat = flat_bilaplacian(10, 1);
  const CholmodAnalysis analysis(flat.system);
  const ConstrainedSystem system(flat.system, analysis, flat.fixed);
  EXPECT_EQ(system.fixed(), flat.fixed);
  std::mt19937 random(5);
  std::normal_distribution<double> normal;
  Eigen::VectorXd rhs(flat.mesh.vertices.rows()), fixed_values(static_cast<Eigen::Index>(flat.fixed.size()));
  for (Eigen::Index v = 0; v < rhs.size(); ++v) rhs[v] = normal(random);
  for (Eigen::Index k = 0; k < fixed_values.size(); ++k) fixed_values[k] = normal(random);
  const Eigen::VectorXd x = system.solve(rhs, fixed_values);
  for (size_t k = 0; k < flat.fixed.size(); ++k) EXPECT_EQ(x[flat.fixed[k]], fixed_values[static_cast<Eigen::Index>(k)]);
  // Free rows of A·x = b hold; fixed rows need not.
  const Eigen::VectorXd residual = flat.system * x - rhs;
  const double scale = rhs.cwiseAbs().maxCoeff() + (flat.system * x).cwiseAbs().maxCoeff();
  for (Eigen::Index v = 0; v < x.size(); ++v)
    if (!std::binary_search(flat.fixed.begin(), flat.fixed.end(), static_cast<int>(v))) {
      EXPECT_NEAR(residual[v], 0.0, 1e-9 * scale) << "vertex " << v;
    }
}

TEST(StageSolver, ResolveMatchesFreshSystem) {
  const FlatSystem flat = flat_bilaplacian(10, 1);
  const Eigen::Index n = flat.mesh.vertices.rows();
  const Eigen::Index m = static_cast<Eigen::Index>(flat.fixed.size());
  Eigen::VectorXd rhs_a(n), rhs_b(n);
  for (Eigen::Index v = 0; v < n; ++v) {
    rhs_a[v] = std::sin(0.3 * v);
    rhs_b[v] = std::cos(0.7 * v) - 0.2;
  }
  const Eigen::VectorXd fixed_a = Eigen::VectorXd::LinSpaced(m, -1.0, 1.0);
  const Eigen::VectorXd fixed_b = Eigen::VectorXd::LinSpaced(m, 0.5, 0.2);

  const CholmodAnalysis analysis(flat.system);
  const ConstrainedSystem reused(flat.system, analysis, flat.fixed);
  const Eigen::VectorXd first = reused.solve(rhs_a, fixed_a);
  const Eigen::VectorXd second = reused.solve(rhs_b, fixed_b);
  const Eigen::VectorXd fresh = solve_constrained(flat.system, flat.fixed, rhs_b, fixed_b);
  EXPECT_LT((second - fresh).cwiseAbs().maxCoeff(), 1e-12 * (1.0 + fresh.cwiseAbs().maxCoeff()));
  EXPECT_GT((first - second).cwiseAbs().maxCoeff(), 1e-3);  // the two right-hand sides do differ
  // And solving the first again still gives the first answer.
  EXPECT_LT((reused.solve(rhs_a, fixed_a) - first).cwiseAbs().maxCoeff(), 1e-14 * (1.0 + first.cwiseAbs().maxCoeff()));
}

TEST(StageSolver, AnotherFixedSetOnTheKeptFactorMatchesItsOwnFactorization) {
  // The outer ring fixed and factored; then solved with 12 of those freed and 15 interior
  // unknowns fixed instead, through the Schur complement: it must be what factoring that set gives.
  const FlatSystem flat = flat_bilaplacian(14, 1);
  const Eigen::Index n = flat.mesh.vertices.rows();
  const CholmodAnalysis analysis(flat.system);
  const ConstrainedSystem kept(flat.system, analysis, flat.fixed);
  std::vector<int> other(flat.fixed.begin() + 12, flat.fixed.end());
  for (int v = 0; v < n && other.size() < flat.fixed.size() + 3; ++v)
    if (!std::binary_search(flat.fixed.begin(), flat.fixed.end(), v) && v % 7 == 3) other.push_back(v);
  std::sort(other.begin(), other.end());
  EXPECT_EQ(kept.difference(other), 12u + 15u);

  Eigen::VectorXd rhs(n);
  for (Eigen::Index v = 0; v < n; ++v) rhs[v] = std::sin(0.37 * v) + 0.1;
  const Eigen::VectorXd values = Eigen::VectorXd::LinSpaced(static_cast<Eigen::Index>(other.size()), -0.5, 1.5);
  const Eigen::VectorXd updated = kept.solve(rhs, other, values);
  const Eigen::VectorXd fresh = solve_constrained(flat.system, other, rhs, values);
  EXPECT_LT((updated - fresh).cwiseAbs().maxCoeff(), 1e-10 * fresh.cwiseAbs().maxCoeff());
  // Not the kept set's answer: the difference matters.
  const Eigen::VectorXd own = kept.solve(rhs, values_at(flat.mesh, flat.fixed));
  EXPECT_GT((updated - own).cwiseAbs().maxCoeff(), 1e-3 * fresh.cwiseAbs().maxCoeff());
}

TEST(StageSolver, KeptColumnsServeTheNextSolveWithTheSameDifference) {
  // After one solve with another fixed set, its unknowns' forward solves are kept: a second one
  // with new values and a new right-hand side needs none solved again, and still gives a
  // factorization's answer; one more fixed unknown needs one more.
  const FlatSystem flat = flat_bilaplacian(12, 1);
  const Eigen::Index n = flat.mesh.vertices.rows();
  const CholmodAnalysis analysis(flat.system);
  const ConstrainedSystem kept(flat.system, analysis, flat.fixed);
  std::vector<int> other(flat.fixed.begin() + 5, flat.fixed.end());
  for (int v = 0; v < n && other.size() < flat.fixed.size() + 4; ++v)
    if (!std::binary_search(flat.fixed.begin(), flat.fixed.end(), v) && v % 5 == 2) other.push_back(v);
  std::sort(other.begin(), other.end());
  ASSERT_EQ(kept.unsolved_columns(other), 5u + 9u);

  const auto rhs_with = [&](double phase) {
    Eigen::VectorXd rhs(n);
    for (Eigen::Index v = 0; v < n; ++v) rhs[v] = std::sin(0.29 * v + phase);
    return rhs;
  };
  const Eigen::Index m = static_cast<Eigen::Index>(other.size());
  kept.solve(rhs_with(0.0), other, Eigen::VectorXd::LinSpaced(m, 0.0, 1.0));
  EXPECT_EQ(kept.unsolved_columns(other), 0u);
  const Eigen::VectorXd values = Eigen::VectorXd::LinSpaced(m, 1.0, -0.5);
  const Eigen::VectorXd again = kept.solve(rhs_with(1.3), other, values);
  const Eigen::VectorXd fresh = solve_constrained(flat.system, other, rhs_with(1.3), values);
  EXPECT_LT((again - fresh).cwiseAbs().maxCoeff(), 1e-10 * fresh.cwiseAbs().maxCoeff());

  std::vector<int> one_more = other;
  for (int v = 0; v < n; ++v)
    if (!std::binary_search(other.begin(), other.end(), v) && !std::binary_search(flat.fixed.begin(), flat.fixed.end(), v)) {
      one_more.insert(std::upper_bound(one_more.begin(), one_more.end(), v), v);
      break;
    }
  EXPECT_EQ(kept.unsolved_columns(one_more), 1u);
  // As a guard round does: the Schur complement grows by the new unknown, its other entries kept.
  const Eigen::VectorXd grown_values = Eigen::VectorXd::LinSpaced(m + 1, -0.2, 0.7);
  const Eigen::VectorXd grown = kept.solve(rhs_with(1.3), one_more, grown_values);
  const Eigen::VectorXd grown_fresh = solve_constrained(flat.system, one_more, rhs_with(1.3), grown_values);
  EXPECT_LT((grown - grown_fresh).cwiseAbs().maxCoeff(), 1e-10 * grown_fresh.cwiseAbs().maxCoeff());
  // And shrinks again: fewer unknowns than the last difference, all of them known.
  const Eigen::VectorXd back = kept.solve(rhs_with(0.4), other, values);
  const Eigen::VectorXd back_fresh = solve_constrained(flat.system, other, rhs_with(0.4), values);
  EXPECT_LT((back - back_fresh).cwiseAbs().maxCoeff(), 1e-10 * back_fresh.cwiseAbs().maxCoeff());
}

TEST(StageSolver, FreeingEveryConstraintIsRefused) {
  // The bi-Laplacian alone leaves constants and linear functions free: nothing fixed is singular.
  const FlatSystem flat = flat_bilaplacian(6, 1);
  const CholmodAnalysis analysis(flat.system);
  const ConstrainedSystem kept(flat.system, analysis, flat.fixed);
  const Eigen::VectorXd rhs = Eigen::VectorXd::Ones(flat.mesh.vertices.rows());
  EXPECT_THROW(kept.solve(rhs, {}, Eigen::VectorXd()), std::runtime_error);
}

TEST(StageSolver, AllFixedNeedsNoFactor) {
  const FlatSystem flat = flat_bilaplacian(3, 10);
  ASSERT_EQ(flat.fixed.size(), static_cast<size_t>(flat.mesh.vertices.rows()));
  const CholmodAnalysis analysis(flat.system);
  const ConstrainedSystem system(flat.system, analysis, flat.fixed);
  const Eigen::VectorXd values = values_at(flat.mesh, flat.fixed);
  const Eigen::VectorXd x = system.solve(Eigen::VectorXd::Zero(values.size()), values);
  EXPECT_EQ(x, values);
}

TEST(StageSolver, WrongNumberOfFixedValuesIsRejected) {
  const FlatSystem flat = flat_bilaplacian(4, 1);
  const CholmodAnalysis analysis(flat.system);
  const ConstrainedSystem system(flat.system, analysis, flat.fixed);
  EXPECT_THROW(system.solve(Eigen::VectorXd::Zero(flat.mesh.vertices.rows()), Eigen::VectorXd::Zero(1)),
               std::invalid_argument);
}

SparseMatrix sparse(const Eigen::MatrixXd& dense) { return dense.sparseView(); }

TEST(StageCholmod, SolvesPositiveDefiniteSystem) {
  Eigen::MatrixXd a(3, 3);
  a << 4.0, 1.0, 0.5,
       1.0, 3.0, -0.2,
       0.5, -0.2, 2.0;
  const Eigen::Vector3d b(1.0, -2.0, 0.5);
  const CholmodFactor factor(sparse(a));
  const Eigen::VectorXd x = factor.backward(factor.forward(b));
  EXPECT_LT((a * x - b).norm(), 1e-12);
}

TEST(StageCholmod, SparseForwardSolvesMatchTheDenseOne) {
  // On a bi-Laplacian large enough for many supernodes: a unit column, a column of A, and one
  // with entries far apart in the factor's order, each solved alone and among others.
  const FlatSystem flat = flat_bilaplacian(30, 1);
  const Eigen::Index n = flat.system.rows();
  SparseMatrix identity(n, n);
  identity.setIdentity();
  const CholmodFactor factor(SparseMatrix(flat.system + identity));  // positive definite
  std::vector<CholmodFactor::SparseColumn> columns(3);
  columns[0] = {{n / 2, 1.0}};
  for (SparseMatrix::InnerIterator it(flat.system, n / 3); it; ++it) columns[1].emplace_back(it.row(), it.value());
  columns[2] = {{0, 0.5}, {n / 4, -2.0}, {n - 1, 1.5}};
  const std::vector<CholmodFactor::SparseColumn> together = factor.forward(columns);
  ASSERT_EQ(together.size(), columns.size());
  for (size_t j = 0; j < columns.size(); ++j) {
    Eigen::VectorXd b = Eigen::VectorXd::Zero(n);
    for (const auto& [row, value] : columns[j]) b[row] = value;
    const Eigen::VectorXd dense = factor.forward(b);
    Eigen::VectorXd from_sparse = Eigen::VectorXd::Zero(n);
    for (const auto& [row, value] : together[j]) from_sparse[row] = value;
    EXPECT_LT((from_sparse - dense).cwiseAbs().maxCoeff(), 1e-12 * dense.cwiseAbs().maxCoeff()) << "column " << j;
    EXPECT_LT(together[j].size(), static_cast<size_t>(n)) << "column " << j << " reached every row";
    const std::vector<CholmodFactor::SparseColumn> alone = factor.forward({columns[j]});
    EXPECT_EQ(alone[0], together[j]) << "column " << j;
  }
}

TEST(StageCholmod, IndefiniteMatrixThrows) {
  Eigen::MatrixXd a(2, 2);
  a << 1.0, 2.0,
       2.0, 1.0;  // eigenvalues 3 and −1
  EXPECT_THROW(CholmodFactor{sparse(a)}, std::runtime_error);
  EXPECT_THROW(CholmodFactor{sparse(Eigen::Vector3d(1.0, -1.0, 1.0).asDiagonal().toDenseMatrix())},
               std::runtime_error);
}

}  // namespace
}  // namespace rilievo
