#include <rilievo/shapes.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <array>
#include <map>
#include <utility>

namespace rilievo::shapes {

namespace {

// Bumps of several sizes on the unit sphere, shared by both blobs.
double blob_radius(const Eigen::Vector3d& p) {
  return 1.0 + 0.18 * std::sin(2.0 * p.x() + 1.0) * std::cos(3.0 * p.y()) +
         0.05 * std::sin(9.0 * p.x()) * std::sin(8.0 * p.y()) * std::cos(7.0 * p.z()) +
         0.015 * std::sin(31.0 * p.x() + 17.0 * p.y() + 11.0 * p.z());
}

}  // namespace


Mesh icosphere(int subdivisions) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Eigen::Vector3d> points = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                                         {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  for (auto& p : points) p.normalize();
  std::vector<Eigen::Vector3i> triangles = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                            {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                            {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                            {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int level = 0; level < subdivisions; ++level) {
    std::map<std::pair<int, int>, int> midpoint;
    const auto middle = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      const auto found = midpoint.find(key);
      if (found != midpoint.end()) return found->second;
      points.push_back((points[a] + points[b]).normalized());
      return midpoint[key] = static_cast<int>(points.size()) - 1;
    };
    std::vector<Eigen::Vector3i> finer;
    finer.reserve(triangles.size() * 4);
    for (const auto& tri : triangles) {
      const int ab = middle(tri[0], tri[1]), bc = middle(tri[1], tri[2]), ca = middle(tri[2], tri[0]);
      finer.push_back({tri[0], ab, ca});
      finer.push_back({tri[1], bc, ab});
      finer.push_back({tri[2], ca, bc});
      finer.push_back({ab, bc, ca});
    }
    triangles.swap(finer);
  }
  return {vertices_from_rows(points), faces_from_rows(triangles)};
}

Mesh height_field(int cells, const std::function<double(double, double)>& height) {
  Mesh mesh;
  const int side = cells + 1;
  mesh.vertices.resize(side * side, 3);
  for (int j = 0; j < side; ++j)
    for (int i = 0; i < side; ++i) {
      const double x = -1.0 + 2.0 * i / cells, y = -1.0 + 2.0 * j / cells;
      mesh.vertices.row(j * side + i) << x, y, height(x, y);
    }
  mesh.faces.resize(2 * cells * cells, 3);
  int f = 0;
  for (int j = 0; j < cells; ++j)
    for (int i = 0; i < cells; ++i) {
      const int a = j * side + i, b = a + 1, c = a + side, d = c + 1;
      mesh.faces.row(f++) << a, b, d;
      mesh.faces.row(f++) << a, d, c;
    }
  return mesh;
}

Mesh blob(int subdivisions) {
  Mesh mesh = icosphere(subdivisions);
  for (Eigen::Index v = 0; v < mesh.vertices.rows(); ++v) {
    const Eigen::Vector3d p = mesh.vertices.row(v);
    mesh.vertices.row(v) = blob_radius(p) * p;
  }
  return mesh;
}

Mesh ring(int segments, double ring_y, double ring_z, double tube) {
  const int around = std::max(3, segments), section = std::max(3, segments / 4);
  Mesh mesh;
  mesh.vertices.resize(around * section, 3);
  mesh.faces.resize(2 * around * section, 3);
  for (int i = 0; i < around; ++i) {
    const double u = 2.0 * M_PI * i / around;
    const Eigen::Vector3d centre(0.0, ring_y * std::cos(u), ring_z * std::sin(u));
    const Eigen::Vector3d tangent = Eigen::Vector3d(0.0, -ring_y * std::sin(u), ring_z * std::cos(u)).normalized();
    const Eigen::Vector3d side = Eigen::Vector3d::UnitX();
    const Eigen::Vector3d outward = tangent.cross(side);
    for (int j = 0; j < section; ++j) {
      const double w = 2.0 * M_PI * j / section;
      mesh.vertices.row(i * section + j) = centre + tube * (std::cos(w) * outward + std::sin(w) * side);
    }
  }
  int f = 0;
  for (int i = 0; i < around; ++i)
    for (int j = 0; j < section; ++j) {
      const int a = i * section + j, b = ((i + 1) % around) * section + j;
      const int c = ((i + 1) % around) * section + (j + 1) % section, d = i * section + (j + 1) % section;
      mesh.faces.row(f++) << a, b, c;
      mesh.faces.row(f++) << a, c, d;
    }
  return mesh;
}

Mesh blob_with_vertices(int vertices) {
  const int m = std::max(2, static_cast<int>(std::lround(std::sqrt(std::max(vertices - 2, 24) / 6.0))));
  std::map<std::array<int, 3>, int> index;  // lattice point on the cube's surface -> vertex
  std::vector<Eigen::Vector3d> points;
  const auto vertex = [&](std::array<int, 3> lattice) {
    const auto [slot, inserted] = index.try_emplace(lattice, static_cast<int>(points.size()));
    if (inserted) {
      const Eigen::Vector3d on_cube = Eigen::Vector3d(lattice[0], lattice[1], lattice[2]) * (2.0 / m) -
                                      Eigen::Vector3d::Ones();
      const Eigen::Vector3d direction = on_cube.normalized();
      points.push_back(blob_radius(direction) * direction);
    }
    return slot->second;
  };
  std::vector<Eigen::Vector3i> triangles;
  for (int axis = 0; axis < 3; ++axis)
    for (const int side : {0, m}) {
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      for (int i = 0; i < m; ++i)
        for (int j = 0; j < m; ++j) {
          std::array<int, 3> corner[4];
          for (int k = 0; k < 4; ++k) {
            corner[k][axis] = side;
            corner[k][u] = i + (k == 1 || k == 2);
            corner[k][v] = j + (k >= 2);
          }
          const int a = vertex(corner[0]), b = vertex(corner[1]), c = vertex(corner[2]), d = vertex(corner[3]);
          // Outward winding: (u, v, axis) is right-handed, so the side at 0 turns the other way.
          if (side == m) {
            triangles.push_back({a, b, c});
            triangles.push_back({a, c, d});
          } else {
            triangles.push_back({a, c, b});
            triangles.push_back({a, d, c});
          }
        }
    }
  return {vertices_from_rows(points), faces_from_rows(triangles)};
}

Mesh ellipsoid(int subdivisions, const Eigen::Vector3d& radii, const Eigen::Vector3d& centre) {
  Mesh mesh = icosphere(subdivisions);
  mesh.vertices = (mesh.vertices * radii.asDiagonal()).rowwise() + centre.transpose();
  return mesh;
}

Mesh figure(int subdivisions) {
  const int k = subdivisions;
  return join_meshes({
      ellipsoid(k, {0.45, 0.7, 0.3}, {0.0, 0.0, 0.0}),       // body
      ellipsoid(k, {0.3, 0.32, 0.28}, {0.0, 0.98, 0.02}),    // head, resting on the body
      ellipsoid(k, {0.12, 0.55, 0.12}, {-0.55, 0.05, 0.1}),  // arms, against the body's sides
      ellipsoid(k, {0.12, 0.55, 0.12}, {0.55, 0.05, 0.1}),
      ellipsoid(k, {0.15, 0.6, 0.15}, {-0.22, -1.2, 0.0}),   // legs, under the body
      ellipsoid(k, {0.15, 0.6, 0.15}, {0.22, -1.2, 0.0}),
      ellipsoid(k, {0.06, 0.06, 0.05}, {-0.1, 1.05, 0.28}),  // eyes, set into the head
      ellipsoid(k, {0.06, 0.06, 0.05}, {0.1, 1.05, 0.28}),
  });
}

Mesh skeleton(int subdivisions) {
  std::vector<Mesh> bones;
  const int k = subdivisions;
  for (int i = 0; i < 8; ++i)  // spine: vertebrae stacked along x, touching
    bones.push_back(ellipsoid(k, {0.13, 0.1, 0.1}, {-0.9 + 0.25 * i, 0.5, 0.0}));
  for (int i = 0; i < 6; ++i)  // ribs hanging from the spine
    bones.push_back(ellipsoid(k, {0.04, 0.3, 0.06}, {-0.6 + 0.22 * i, 0.12, 0.05 * std::sin(i)}));
  for (const double x : {-0.8, -0.55, 0.55, 0.8}) {  // legs: two bones each, end to end
    bones.push_back(ellipsoid(k, {0.05, 0.28, 0.05}, {x, 0.15, -0.12}));
    bones.push_back(ellipsoid(k, {0.045, 0.28, 0.045}, {x, -0.38, -0.12}));
  }
  bones.push_back(ellipsoid(k, {0.22, 0.14, 0.12}, {1.22, 0.62, 0.0}));  // skull at the spine's end
  return join_meshes(bones);
}

}  // namespace rilievo::shapes
