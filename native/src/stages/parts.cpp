#include "stages/parts.hpp"

#include "mesh/voxel_grid.hpp"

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

std::vector<std::pair<int, int>> unique_pairs(const std::vector<std::pair<int, int>>& pairs) {
  std::vector<std::pair<int, int>> links;
  links.reserve(pairs.size());
  for (const auto& [v, w] : pairs)
    if (v != w) links.emplace_back(std::min(v, w), std::max(v, w));
  std::sort(links.begin(), links.end());
  links.erase(std::unique(links.begin(), links.end()), links.end());
  return links;
}

SparseMatrix link_matrix(Eigen::Index n, const std::vector<std::pair<int, int>>& links,
                         const std::vector<double>& weights) {
  std::vector<Eigen::Triplet<double>> entries;
  entries.reserve(4 * links.size());
  for (size_t k = 0; k < links.size(); ++k) {
    const auto [v, w] = links[k];
    const double mu = weights[k];
    entries.emplace_back(v, v, mu), entries.emplace_back(w, w, mu);
    entries.emplace_back(v, w, -mu), entries.emplace_back(w, v, -mu);
  }
  SparseMatrix matrix(n, n);
  matrix.setFromTriplets(entries.begin(), entries.end());
  return matrix;
}

Eigen::VectorXd link_rhs(Eigen::Index n, const std::vector<std::pair<int, int>>& links,
                         const std::vector<double>& weights, const Eigen::VectorXd& depth) {
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(n);
  for (size_t k = 0; k < links.size(); ++k) {
    const auto [v, w] = links[k];
    const double pull = weights[k] * (depth[v] - depth[w]);
    rhs[v] += pull, rhs[w] -= pull;
  }
  return rhs;
}

PartLabels linked_groups(const PartLabels& parts, const std::vector<std::pair<int, int>>& links,
                         const std::vector<double>& weights) {
  DisjointSets joined(parts.count);
  for (size_t k = 0; k < links.size(); ++k) {
    const int a = parts.part[links[k].first], b = parts.part[links[k].second];
    if (weights[k] > 0.0 && a >= 0 && b >= 0) joined.join(a, b);
  }
  std::vector<int> label(static_cast<size_t>(parts.count), -1);
  PartLabels groups;
  for (int p = 0; p < parts.count; ++p)
    if (label[joined.root(p)] < 0) label[joined.root(p)] = groups.count++;
  groups.part.resize(parts.part.size());
  for (size_t v = 0; v < parts.part.size(); ++v)
    groups.part[v] = parts.part[v] < 0 ? -1 : label[joined.root(parts.part[v])];
  return groups;
}

}  // namespace rilievo
