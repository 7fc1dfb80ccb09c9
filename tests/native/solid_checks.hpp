#pragma once
// What a slicer needs of a solid, checked with CGAL: closed, manifold, outward, no
// self-intersections, positive volume.
#include <rilievo/mesh.hpp>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/measure.h>
#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Surface_mesh.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <vector>

namespace rilievo::testing {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using SurfaceMesh = CGAL::Surface_mesh<Kernel::Point_3>;

inline SurfaceMesh surface_mesh_of(const Mesh& mesh) {
  std::vector<Kernel::Point_3> points;
  for (Eigen::Index v = 0; v < mesh.vertices.rows(); ++v)
    points.emplace_back(mesh.vertices(v, 0), mesh.vertices(v, 1), mesh.vertices(v, 2));
  std::vector<std::array<std::size_t, 3>> triangles;
  for (Eigen::Index f = 0; f < mesh.faces.rows(); ++f)
    triangles.push_back({static_cast<size_t>(mesh.faces(f, 0)), static_cast<size_t>(mesh.faces(f, 1)),
                         static_cast<size_t>(mesh.faces(f, 2))});
  SurfaceMesh surface;
  CGAL::Polygon_mesh_processing::polygon_soup_to_polygon_mesh(points, triangles, surface);
  return surface;
}

inline void expect_printable_solid(const Mesh& solid) {
  namespace PMP = CGAL::Polygon_mesh_processing;
  ASSERT_GT(solid.faces.rows(), 0);
  std::vector<std::array<std::size_t, 3>> triangles;
  for (Eigen::Index f = 0; f < solid.faces.rows(); ++f)
    triangles.push_back({static_cast<size_t>(solid.faces(f, 0)), static_cast<size_t>(solid.faces(f, 1)),
                         static_cast<size_t>(solid.faces(f, 2))});
  // A soup that is not a manifold polygon mesh (an edge with three faces, a pinched vertex, a
  // flipped face) is refused here.
  ASSERT_TRUE(PMP::is_polygon_soup_a_polygon_mesh(triangles)) << "not a manifold, consistently oriented surface";
  std::vector<bool> used(static_cast<size_t>(solid.vertices.rows()), false);
  for (const auto& t : triangles)
    for (const std::size_t v : t) used[v] = true;
  EXPECT_EQ(std::count(used.begin(), used.end(), false), 0) << "vertices of no face (Blender calls them non-manifold)";
  const SurfaceMesh mesh = surface_mesh_of(solid);
  EXPECT_TRUE(CGAL::is_closed(mesh)) << "the solid has a hole";
  EXPECT_TRUE(PMP::is_outward_oriented(mesh));
  EXPECT_FALSE(PMP::does_self_intersect(mesh)) << "the solid intersects itself";
  EXPECT_GT(PMP::volume(mesh), 0.0);
}

}  // namespace rilievo::testing
