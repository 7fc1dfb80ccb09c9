// The kept solid's simplification: on a surface built the hard way (whole rows of vertices on one
// line, a flat plateau, a piece of a few faces, a closed piece above), what it gives back is
// checked independently of the checks it makes itself: a manifold, consistently oriented surface
// (CGAL), embedded (CGAL), its border and the small piece as they were, its points the given
// ones, and within the tolerance of the given surface both ways (AABB trees).
#include "print/lean_surface.hpp"
#include "solid_checks.hpp"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>

namespace rilievo {
namespace {

using testing::Kernel;
using Triangles3 = std::vector<Kernel::Triangle_3>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, CGAL::AABB_triangle_primitive<Kernel, Triangles3::const_iterator>>>;

struct Surface {
  std::vector<Eigen::Vector3d> points;
  Triangles faces;
};

// A height field over the square [0, side]² on a grid of `n` squares a side, zero on its edges,
// flat at `plateau` where it would rise higher, each square split along the same diagonal, its
// points moved across by up to `jitter` of a square as the voxels' lattice is (none: whole rows on
// one line); then a tetrahedron and a closed octahedron subdivided `levels` times, both above it.
Surface hard_surface(int n, double side, double plateau, int levels, double jitter) {
  Surface s;
  const auto height = [&](double x, double y) {
    if (x <= 0.0 || y <= 0.0 || x >= side || y >= side) return 0.0;
    const double h = 3.0 * std::sin(M_PI * x / side) * std::sin(M_PI * y / side) * (1.0 + 0.1 * std::sin(3.0 * x) * std::cos(2.0 * y));
    return std::min(h, plateau);
  };
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      const bool edge = i == 0 || j == 0 || i == n || j == n;
      const double x = side * (i + (edge ? 0.0 : jitter * std::sin(12.9898 * i + 78.233 * j))) / n;
      const double y = side * (j + (edge ? 0.0 : jitter * std::cos(39.3468 * i + 11.135 * j))) / n;
      s.points.emplace_back(x, y, height(x, y));
    }
  const auto at = [n](int i, int j) { return j * (n + 1) + i; };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      s.faces.emplace_back(at(i, j), at(i + 1, j), at(i + 1, j + 1));
      s.faces.emplace_back(at(i, j), at(i + 1, j + 1), at(i, j + 1));
    }
  // The tetrahedron, outward.
  const int t = static_cast<int>(s.points.size());
  const Eigen::Vector3d tip(0.2 * side, 0.2 * side, plateau + 1.0);
  s.points.push_back(tip);
  s.points.push_back(tip + Eigen::Vector3d(0.3, 0.0, 0.0));
  s.points.push_back(tip + Eigen::Vector3d(0.0, 0.3, 0.0));
  s.points.push_back(tip + Eigen::Vector3d(0.0, 0.0, 0.3));
  s.faces.emplace_back(t, t + 2, t + 1);
  s.faces.emplace_back(t, t + 1, t + 3);
  s.faces.emplace_back(t, t + 3, t + 2);
  s.faces.emplace_back(t + 1, t + 2, t + 3);
  // The octahedron, subdivided onto its sphere: a closed piece of many faces.
  const Eigen::Vector3d centre(0.6 * side, 0.6 * side, plateau + 2.5);
  const double radius = 1.2;
  std::vector<Eigen::Vector3d> ball = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  Triangles sphere = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  for (int level = 0; level < levels; ++level) {
    std::map<std::pair<int, int>, int> middle;
    const auto mid = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      const auto [found, added] = middle.try_emplace(key, static_cast<int>(ball.size()));
      if (added) ball.push_back((ball[a] + ball[b]).normalized());
      return found->second;
    };
    Triangles finer;
    for (const Eigen::Vector3i& f : sphere) {
      const int ab = mid(f[0], f[1]), bc = mid(f[1], f[2]), ca = mid(f[2], f[0]);
      finer.emplace_back(f[0], ab, ca);
      finer.emplace_back(ab, f[1], bc);
      finer.emplace_back(ca, bc, f[2]);
      finer.emplace_back(ab, bc, ca);
    }
    sphere = finer;
  }
  const int b = static_cast<int>(s.points.size());
  for (const Eigen::Vector3d& p : ball) s.points.push_back(centre + radius * p);
  for (const Eigen::Vector3i& f : sphere) s.faces.emplace_back(b + f[0], b + f[1], b + f[2]);
  return s;
}

Mesh as_mesh(const Surface& s) { return {vertices_from_rows(s.points), faces_from_rows(s.faces)}; }

Triangles3 triangles_of(const Surface& s) {
  Triangles3 triangles;
  const auto point = [&](int v) { return Kernel::Point_3(s.points[v].x(), s.points[v].y(), s.points[v].z()); };
  for (const Eigen::Vector3i& f : s.faces) triangles.emplace_back(point(f[0]), point(f[1]), point(f[2]));
  return triangles;
}

// The directed edges one face runs and none runs back, as pairs of points.
std::set<std::array<double, 6>> border_of(const Surface& s) {
  std::set<std::pair<int, int>> directed;
  for (const Eigen::Vector3i& f : s.faces)
    for (int k = 0; k < 3; ++k) directed.insert({f[k], f[(k + 1) % 3]});
  std::set<std::array<double, 6>> border;
  for (const auto& [a, b] : directed)
    if (!directed.count({b, a}))
      border.insert({s.points[a].x(), s.points[a].y(), s.points[a].z(), s.points[b].x(), s.points[b].y(), s.points[b].z()});
  return border;
}

// Simplified, and checked: `fewest_removed` the share of its faces it must take back at least.
void expect_lean(const Surface& given, double fewest_removed) {
  const double tolerance = 0.025;
  Surface lean = given;
  std::vector<std::pair<std::string, double>> heard;
  const LeanFigures figures = simplify_within(lean.points, lean.faces, tolerance, 0.1, [&](const char* step, double fraction) {
    heard.emplace_back(step, fraction);
  });
  std::cout << "simplified " << figures.faces_before << " faces to " << figures.faces_after << " in " << figures.tiles
            << " tiles (" << figures.tiles_restored << " restored, " << figures.frozen_vertices << " vertices frozen)\n";
  EXPECT_EQ(figures.faces_before, static_cast<long long>(given.faces.size()));
  EXPECT_EQ(figures.faces_after, static_cast<long long>(lean.faces.size()));
  EXPECT_LE(static_cast<double>(lean.faces.size()), (1.0 - fewest_removed) * given.faces.size())
      << "the plateau and the gentle slopes should go";
  ASSERT_FALSE(heard.empty());
  for (size_t k = 1; k < heard.size(); ++k) EXPECT_GE(heard[k].second, heard[k - 1].second) << "its fraction goes back";

  // A manifold, consistently oriented surface whose border is the one given, embedded.
  testing::SurfaceMesh mesh = testing::surface_mesh_of(as_mesh(lean));
  std::vector<std::array<std::size_t, 3>> soup;
  for (const Eigen::Vector3i& f : lean.faces)
    soup.push_back({static_cast<size_t>(f[0]), static_cast<size_t>(f[1]), static_cast<size_t>(f[2])});
  ASSERT_TRUE(CGAL::Polygon_mesh_processing::is_polygon_soup_a_polygon_mesh(soup));
  EXPECT_FALSE(CGAL::Polygon_mesh_processing::does_self_intersect(mesh));
  EXPECT_EQ(border_of(lean), border_of(given));

  // Its points are points given; the tetrahedron is there as it was.
  std::set<std::array<double, 3>> given_points;
  for (const Eigen::Vector3d& p : given.points) given_points.insert({p.x(), p.y(), p.z()});
  for (const Eigen::Vector3d& p : lean.points) ASSERT_TRUE(given_points.count({p.x(), p.y(), p.z()})) << "a point moved";
  const Eigen::Vector3d tip = given.points[(200 + 1) * (200 + 1)];  // the first point after the grid's
  int tetrahedron = 0;
  for (const Eigen::Vector3i& f : lean.faces)
    for (const int v : f)
      if (lean.points[v] == tip) ++tetrahedron;
  EXPECT_EQ(tetrahedron, 3) << "the tetrahedron's tip is not on its three faces";

  // Within the tolerance both ways: every given vertex from the lean surface, and the lean
  // surface's face centres and edge midpoints from the given one.
  const Triangles3 given_triangles = triangles_of(given), lean_triangles = triangles_of(lean);
  Tree to_lean(lean_triangles.begin(), lean_triangles.end()), to_given(given_triangles.begin(), given_triangles.end());
  to_lean.accelerate_distance_queries();
  to_given.accelerate_distance_queries();
  double farthest = 0.0, farthest_back = 0.0;
  for (const Eigen::Vector3d& p : given.points)
    farthest = std::max(farthest, std::sqrt(CGAL::to_double(to_lean.squared_distance(Kernel::Point_3(p.x(), p.y(), p.z())))));
  // The lean faces on a lattice as fine as the grid.
  const double spacing = 10.0 / 200;
  for (const Eigen::Vector3i& f : lean.faces) {
    const Eigen::Vector3d &a = lean.points[f[0]], &b = lean.points[f[1]], &c = lean.points[f[2]];
    const int steps = std::max(1, static_cast<int>(std::ceil(std::max({(b - a).norm(), (c - b).norm(), (a - c).norm()}) / spacing)));
    for (int i = 0; i <= steps; ++i)
      for (int j = 0; i + j <= steps; ++j) {
        const Eigen::Vector3d p = a + (b - a) * i / steps + (c - a) * j / steps;
        farthest_back = std::max(farthest_back, std::sqrt(CGAL::to_double(to_given.squared_distance(Kernel::Point_3(p.x(), p.y(), p.z())))));
      }
  }
  std::cout << "farthest given vertex " << farthest << " mm, farthest lean point " << farthest_back << " mm (tolerance "
            << tolerance << " mm)\n";
  EXPECT_LE(farthest, tolerance * (1.0 + 1e-9));
  EXPECT_LE(farthest_back, tolerance * (1.0 + 1e-9));
}

TEST(LeanSurface, TheVoxelsSurfaceComesBackClosedEmbeddedLeanAndWithinTheTolerance) {
  expect_lean(hard_surface(200, 10.0, 1.5, 4, 1e-3), 0.8);
}

// Rows of vertices exactly on a line, which the voxels' lattice never makes: a collapse onto such a
// line leaves a face of no area that the simplifier cannot see, and a check can. What comes back is
// as sound, if less lean.
TEST(LeanSurface, WholeRowsOnALineComeBackSoundIfLessLean) { expect_lean(hard_surface(200, 10.0, 1.5, 4, 0.0), 0.2); }

TEST(LeanSurface, ItStopsWhenItsStepSaysSo) {
  Surface lean = hard_surface(120, 10.0, 1.5, 2, 1e-3);
  int steps = 0;
  EXPECT_THROW(simplify_within(lean.points, lean.faces, 0.025, 0.1,
                               [&](const char*, double) {
                                 if (++steps == 3) throw Cancelled("while simplifying");
                               }),
               Cancelled);
  EXPECT_EQ(steps, 3) << "it went on after being told to stop";
}

}  // namespace
}  // namespace rilievo
