#pragma once
// Invariants every relief must satisfy, shared by the end-to-end tests.
#include <rilievo/relief.hpp>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

namespace rilievo::testing {

// The area of the mesh's faces, summed.
inline double total_area(const Mesh& mesh) {
  double area = 0.0;
  for (Eigen::Index f = 0; f < mesh.faces.rows(); ++f) {
    const Eigen::Vector3d a = mesh.vertices.row(mesh.faces(f, 0)), b = mesh.vertices.row(mesh.faces(f, 1)),
                          c = mesh.vertices.row(mesh.faces(f, 2));
    area += 0.5 * (b - a).cross(c - a).norm();
  }
  return area;
}

inline double bounding_diagonal(const Vertices& vertices) {
  return (vertices.colwise().maxCoeff() - vertices.colwise().minCoeff()).norm();
}

// The relief (in the relief frame) against its input: same vertex count, every attaching point
// on the plane, nothing the viewer saw cut behind it, and x, y as the frame puts them.
inline void expect_relief_invariants(const Mesh& input, const Relief& relief) {
  ASSERT_EQ(relief.vertices.rows(), input.vertices.rows());
  ASSERT_TRUE(relief.vertices.allFinite());
  const double diagonal = bounding_diagonal(relief.vertices);
  for (const int v : relief.handles.attaching) EXPECT_LE(std::abs(relief.vertices(v, 2)), 1e-6 * diagonal) << v;
  EXPECT_EQ(relief.quality.front_cut, 0.0);

  // x and y are the input's, rotated into the frame (the default view is along −z, up +y, so
  // the rotation is the identity and only the bounding-box centre moves).
  const Eigen::RowVector3d centre =
      0.5 * (input.vertices.colwise().minCoeff() + input.vertices.colwise().maxCoeff());
  const Eigen::Vector3d view = relief.params.frame.view;
  if (view.isApprox(Eigen::Vector3d(0, 0, -1)) && !relief.params.frame.up && !relief.eye) {
    const double scale = bounding_diagonal(input.vertices);
    for (Eigen::Index v = 0; v < input.vertices.rows(); ++v) {
      EXPECT_NEAR(relief.vertices(v, 0), input.vertices(v, 0) - centre.x(), 1e-9 * scale);
      EXPECT_NEAR(relief.vertices(v, 1), input.vertices(v, 1) - centre.y(), 1e-9 * scale);
    }
  }
  EXPECT_EQ(relief.depth.size(), input.vertices.rows());
  EXPECT_TRUE(relief.depth.isApprox(relief.vertices.col(2)));
}

// A re-solve against a fresh run of the same parameters and handles: its depth fit starts from
// the last compression, not from α, so it ends within the search's 1 % tolerance of the fresh
// run's compression (an end each side of it: 2 %) and, after the scaling, at the same height.
inline void expect_like_a_fresh_run(const Mesh& input, const Relief& resolved, const Relief& fresh) {
  ASSERT_EQ(resolved.depth.size(), input.vertices.rows());
  EXPECT_EQ(resolved.handles.back, fresh.handles.back);
  EXPECT_EQ(resolved.handles.attaching, fresh.handles.attaching);
  const double height = fresh.depth.maxCoeff();
  EXPECT_NEAR(resolved.depth.maxCoeff(), height, 1e-9 * height);
  EXPECT_NEAR(resolved.compression, fresh.compression, 0.02 * fresh.compression);
  EXPECT_LT((resolved.depth - fresh.depth).cwiseAbs().maxCoeff(), 0.02 * height);
}

}  // namespace rilievo::testing
