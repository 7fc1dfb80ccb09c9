#include "mesh/hygiene.hpp"

#include "mesh/topology.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <numeric>
#include <unordered_map>

namespace rilievo {

MeshHygiene inspect_mesh(const Mesh& input, const Mesh& welded) {
  MeshHygiene hygiene;
  std::vector<bool> referenced(static_cast<size_t>(input.vertices.rows()), false);
  for (Eigen::Index f = 0; f < input.faces.rows(); ++f)
    for (int k = 0; k < 3; ++k) referenced[input.faces(f, k)] = true;
  hygiene.unreferenced_vertices = static_cast<int>(std::count(referenced.begin(), referenced.end(), false));
  hygiene.degenerate_faces = static_cast<int>(input.faces.rows() - welded.faces.rows());

  const Vertices& v = welded.vertices;
  const Faces& faces = welded.faces;
  const double diagonal = (v.colwise().maxCoeff() - v.colwise().minCoeff()).norm();
  const double tiny_area = 1e-14 * diagonal * diagonal;
  const double needle = std::sin(M_PI / 180.0);
  for (Eigen::Index f = 0; f < faces.rows(); ++f) {
    const Eigen::Vector3d a = v.row(faces(f, 0)), b = v.row(faces(f, 1)), c = v.row(faces(f, 2));
    const double twice_area = (b - a).cross(c - a).norm();
    if (twice_area <= 2.0 * tiny_area) {
      ++hygiene.zero_area_faces;
      continue;
    }
    // sin of the smallest angle: 2·area over the product of its two sides, the longest ones.
    std::array<double, 3> side{(b - c).norm(), (c - a).norm(), (a - b).norm()};
    std::sort(side.begin(), side.end());
    if (twice_area / (side[1] * side[2]) < needle) ++hygiene.needle_faces;
  }

  // Edges: how many faces use each, and in which direction.
  struct EdgeUse {
    int faces = 0;
    int forward = 0;  // times run from the smaller vertex to the larger
  };
  std::unordered_map<long long, EdgeUse> edges;
  edges.reserve(static_cast<size_t>(faces.rows()) * 2);
  const long long stride = v.rows();
  for (Eigen::Index f = 0; f < faces.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = faces(f, k), b = faces(f, (k + 1) % 3);
      EdgeUse& use = edges[std::min(a, b) * stride + std::max(a, b)];
      ++use.faces;
      use.forward += a < b;
    }
  DisjointSets loops(static_cast<int>(v.rows()));
  std::vector<bool> on_boundary(static_cast<size_t>(v.rows()), false);
  for (const auto& [key, use] : edges) {
    if (use.faces > 2) ++hygiene.non_manifold_edges;
    if (use.faces == 2 && use.forward != 1) ++hygiene.inconsistent_edges;
    if (use.faces == 1) {
      ++hygiene.boundary_edges;
      const int a = static_cast<int>(key / stride), b = static_cast<int>(key % stride);
      loops.join(a, b);
      on_boundary[a] = on_boundary[b] = true;
    }
  }
  for (size_t w = 0; w < on_boundary.size(); ++w)
    if (on_boundary[w] && loops.root(static_cast<int>(w)) == static_cast<int>(w)) ++hygiene.holes;

  // Fans: the faces around a vertex, joined across the edges at that vertex.
  std::vector<std::vector<int>> around(static_cast<size_t>(v.rows()));
  for (Eigen::Index f = 0; f < faces.rows(); ++f)
    for (int k = 0; k < 3; ++k) around[faces(f, k)].push_back(static_cast<int>(f));
  for (Eigen::Index w = 0; w < v.rows(); ++w) {
    const std::vector<int>& ring = around[w];
    if (ring.size() < 2) continue;
    DisjointSets fans(static_cast<int>(ring.size()));
    std::unordered_map<int, int> first_with;  // other corner -> first face of the ring that has it
    for (size_t i = 0; i < ring.size(); ++i)
      for (int k = 0; k < 3; ++k) {
        const int other = faces(ring[i], k);
        if (other == w) continue;
        const auto [slot, fresh] = first_with.try_emplace(other, static_cast<int>(i));
        if (!fresh) fans.join(static_cast<int>(i), slot->second);
      }
    int count = 0;
    for (size_t i = 0; i < ring.size(); ++i) count += fans.root(static_cast<int>(i)) == static_cast<int>(i);
    if (count > 1) ++hygiene.non_manifold_vertices;
  }
  return hygiene;
}

}  // namespace rilievo
