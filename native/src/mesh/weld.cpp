#include "mesh/weld.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <numeric>

namespace rilievo {

Welding weld_coincident(const Mesh& mesh) {
  const Eigen::Index n = mesh.vertices.rows();
  // Sorting the vertices by position puts each position's vertices side by side, the lowest
  // index first: cheaper than a search tree of positions.
  const auto before = [&](int a, int b) {
    for (int c = 0; c < 3; ++c)
      if (mesh.vertices(a, c) != mesh.vertices(b, c)) return mesh.vertices(a, c) < mesh.vertices(b, c);
    return a < b;
  };
  std::vector<int> order(static_cast<size_t>(n));
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), before);
  std::vector<int> first_at(static_cast<size_t>(n));  // the lowest input vertex at each vertex's position
  for (size_t k = 0; k < order.size(); ++k) {
    const bool repeats = k > 0 && mesh.vertices.row(order[k - 1]) == mesh.vertices.row(order[k]);
    first_at[order[k]] = repeats ? first_at[order[k - 1]] : order[k];
  }
  Welding weld;
  weld.representative.resize(static_cast<size_t>(n));
  for (Eigen::Index v = 0; v < n; ++v) {
    if (first_at[v] == v) {
      weld.representative[v] = static_cast<int>(weld.first.size());
      weld.first.push_back(static_cast<int>(v));
    } else {
      weld.representative[v] = weld.representative[first_at[v]];
      ++weld.merged;
    }
  }

  weld.surface.vertices.resize(static_cast<Eigen::Index>(weld.first.size()), 3);
  for (size_t w = 0; w < weld.first.size(); ++w)
    weld.surface.vertices.row(static_cast<Eigen::Index>(w)) = mesh.vertices.row(weld.first[w]);

  std::vector<Eigen::Vector3i> kept;
  kept.reserve(static_cast<size_t>(mesh.faces.rows()));
  for (Eigen::Index f = 0; f < mesh.faces.rows(); ++f) {
    const Eigen::Vector3i corners(weld.representative[mesh.faces(f, 0)], weld.representative[mesh.faces(f, 1)],
                                  weld.representative[mesh.faces(f, 2)]);
    if (corners[0] != corners[1] && corners[1] != corners[2] && corners[0] != corners[2]) kept.push_back(corners);
  }
  weld.surface.faces = faces_from_rows(kept);
  return weld;
}

int leave_out_slivers(Mesh& surface) {
  constexpr double smallest_sine = 1e-5;
  const Vertices& v = surface.vertices;
  std::vector<Eigen::Vector3i> kept;
  kept.reserve(static_cast<size_t>(surface.faces.rows()));
  for (Eigen::Index f = 0; f < surface.faces.rows(); ++f) {
    const Eigen::Vector3d a = v.row(surface.faces(f, 0)), b = v.row(surface.faces(f, 1)), c = v.row(surface.faces(f, 2));
    std::array<double, 3> side{(b - c).norm(), (c - a).norm(), (a - b).norm()};
    std::sort(side.begin(), side.end());
    // sin of the smallest angle = twice the area over the product of the two longer sides.
    if ((b - a).cross(c - a).norm() > smallest_sine * side[1] * side[2]) kept.push_back(surface.faces.row(f));
  }
  const int left_out = static_cast<int>(surface.faces.rows()) - static_cast<int>(kept.size());
  surface.faces = faces_from_rows(kept);
  return left_out;
}

}  // namespace rilievo
