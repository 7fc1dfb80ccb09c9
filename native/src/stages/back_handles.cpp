#include "stages/back_handles.hpp"

#include "mesh/voxel_grid.hpp"

#include <CGAL/Orthogonal_k_neighbor_search.h>
#include <CGAL/Search_traits_3.h>
#include <CGAL/Simple_cartesian.h>

#include <algorithm>
#include <cmath>
#include <unordered_map>

namespace rilievo {

std::vector<int> back_handle_candidates(const Vertices& positions, const Vertices& normals,
                                        const Eigen::VectorXd& curvature,
                                        const std::vector<std::uint8_t>& back_visible,
                                        const BackHandleParams& params) {
  using Kernel = CGAL::Simple_cartesian<double>;
  using Traits = CGAL::Search_traits_3<Kernel>;
  using Search = CGAL::Orthogonal_k_neighbor_search<Traits>;

  std::vector<Kernel::Point_3> behind;
  for (Eigen::Index v = 0; v < positions.rows(); ++v)
    if (positions(v, 2) < 0.0) behind.emplace_back(positions(v, 0), positions(v, 1), positions(v, 2));
  Search::Tree tree(behind.begin(), behind.end());

  const double min_cos = std::cos(params.theta_deg * M_PI / 180.0);
  const double vd_squared = params.vd * params.vd;
  std::vector<int> candidates;
  for (Eigen::Index v = 0; v < positions.rows(); ++v) {
    if (!back_visible[v] || curvature[v] <= 0.0 || -normals(v, 2) < min_cos) continue;
    if (!behind.empty()) {
      const Search search(tree, Kernel::Point_3(positions(v, 0), positions(v, 1), positions(v, 2)), 1);
      if (search.begin()->second <= vd_squared) continue;  // squared distance to the nearest
    }
    candidates.push_back(static_cast<int>(v));
  }
  return candidates;
}

std::vector<int> cluster_in_voxels(const Vertices& positions, const std::vector<int>& candidates,
                                   int grid) {
  const VoxelGrid voxels(positions, 1.0 / grid);
  std::unordered_map<std::int64_t, std::pair<int, double>> nearest;  // voxel -> (vertex, distance²)
  for (const int v : candidates) {
    const Eigen::Vector3d p = positions.row(v);
    const Eigen::Vector3i c = voxels.cell_of(p);
    const double distance = (p - voxels.centre(c)).squaredNorm();
    auto [slot, inserted] = nearest.try_emplace(voxels.key(c), v, distance);
    if (!inserted && distance < slot->second.second) slot->second = {v, distance};
  }
  std::vector<int> handles;
  handles.reserve(nearest.size());
  for (const auto& [key, chosen] : nearest) handles.push_back(chosen.first);
  std::sort(handles.begin(), handles.end());
  return handles;
}

}  // namespace rilievo
