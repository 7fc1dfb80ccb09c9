#include "weld.hpp"

#include <array>
#include <map>

namespace rilievo {

Welding weld_coincident(const Mesh& mesh) {
  const Eigen::Index n = mesh.vertices.rows();
  Welding weld;
  weld.representative.resize(n);
  std::map<std::array<double, 3>, int> index_of;
  for (Eigen::Index v = 0; v < n; ++v) {
    const std::array<double, 3> key{mesh.vertices(v, 0), mesh.vertices(v, 1), mesh.vertices(v, 2)};
    const auto [slot, inserted] = index_of.try_emplace(key, static_cast<int>(weld.first.size()));
    if (inserted) weld.first.push_back(static_cast<int>(v));
    else ++weld.merged;
    weld.representative[v] = slot->second;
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
  weld.surface.faces.resize(static_cast<Eigen::Index>(kept.size()), 3);
  for (size_t f = 0; f < kept.size(); ++f) weld.surface.faces.row(static_cast<Eigen::Index>(f)) = kept[f];
  return weld;
}

}  // namespace rilievo
