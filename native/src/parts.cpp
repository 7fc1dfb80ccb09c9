#include "parts.hpp"

#include "voxel_grid.hpp"

#include <algorithm>
#include <cmath>
#include <unordered_map>

namespace rilievo {

std::vector<std::pair<int, int>> connection_handles(const Vertices& positions, const PartLabels& parts,
                                                    double epsilon) {
  std::vector<std::pair<int, int>> pairs;
  if (parts.count < 2 || positions.rows() == 0) return pairs;
  const VoxelGrid voxels(positions, std::max(epsilon, 1e-9));

  std::unordered_map<std::int64_t, std::vector<int>> members;
  std::unordered_map<std::int64_t, int> part_in_voxel;  // a part id, or −1 when several share it
  members.reserve(static_cast<size_t>(positions.rows()));
  for (Eigen::Index v = 0; v < positions.rows(); ++v) {
    const std::int64_t key = voxels.key(voxels.cell_of(positions.row(v)));
    if (parts.part[v] < 0) continue;
    members[key].push_back(static_cast<int>(v));
    auto [slot, inserted] = part_in_voxel.try_emplace(key, parts.part[v]);
    if (!inserted && slot->second != parts.part[v]) slot->second = -1;
  }

  const double epsilon_squared = epsilon * epsilon;
  for (Eigen::Index v = 0; v < positions.rows(); ++v) {
    const Eigen::Vector3d p = positions.row(v);
    const Eigen::Vector3i c = voxels.cell_of(p);
    const int own = parts.part[v];
    if (own < 0) continue;
    int nearest = -1;
    double nearest_squared = epsilon_squared;
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const Eigen::Vector3i neighbour = c + Eigen::Vector3i(dx, dy, dz);
          if (!voxels.contains(neighbour)) continue;
          const std::int64_t key = voxels.key(neighbour);
          const auto only = part_in_voxel.find(key);
          if (only == part_in_voxel.end() || only->second == own) continue;
          for (const int w : members[key]) {
            if (parts.part[w] == own) continue;
            const double squared = (positions.row(w).transpose() - p).squaredNorm();
            if (squared <= nearest_squared) {
              nearest_squared = squared;
              nearest = w;
            }
          }
        }
    if (nearest >= 0) pairs.emplace_back(static_cast<int>(v), nearest);
  }
  return pairs;
}

Eigen::VectorXd interpolate_movements(const Vertices& positions, const std::vector<int>& targets,
                                      const std::vector<int>& sources,
                                      const Eigen::VectorXd& source_movements) {
  Eigen::VectorXd movement = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(targets.size()));
  if (sources.empty()) return movement;
  for (size_t i = 0; i < targets.size(); ++i) {
    const Eigen::Vector3d p = positions.row(targets[i]);
    double weight_sum = 0.0, weighted = 0.0;
    bool on_source = false;
    for (size_t j = 0; j < sources.size() && !on_source; ++j) {
      const double distance = (positions.row(sources[j]).transpose() - p).norm();
      if (distance < 1e-12) {
        movement[i] = source_movements[j];
        on_source = true;
      } else {
        weight_sum += 1.0 / distance;
        weighted += source_movements[j] / distance;
      }
    }
    if (!on_source) movement[i] = weighted / weight_sum;
  }
  return movement;
}

std::vector<int> fallback_anchors(const Vertices& positions, const PartLabels& parts,
                                  const std::vector<bool>& constrained) {
  std::vector<bool> reached(parts.count, false);
  for (size_t v = 0; v < constrained.size(); ++v)
    if (constrained[v] && parts.part[v] >= 0) reached[parts.part[v]] = true;
  std::vector<int> deepest(parts.count, -1);
  for (Eigen::Index v = 0; v < positions.rows(); ++v) {
    const int p = parts.part[v];
    if (p >= 0 && !reached[p] && (deepest[p] < 0 || positions(v, 2) < positions(deepest[p], 2)))
      deepest[p] = static_cast<int>(v);
  }
  std::vector<int> anchors;
  for (const int v : deepest)
    if (v >= 0) anchors.push_back(v);
  std::sort(anchors.begin(), anchors.end());
  return anchors;
}

}  // namespace rilievo
