#include "mesh/voxel_grid.hpp"

#include <algorithm>

namespace rilievo {

VoxelGrid::VoxelGrid(const Vertices& positions, double cell_size) : cell(cell_size) {
  origin = positions.colwise().minCoeff().transpose();
  const Eigen::Vector3d extent = positions.colwise().maxCoeff().transpose() - origin;
  for (int a = 0; a < 3; ++a)
    cells_per_axis[a] = std::max(1, static_cast<int>(std::floor(extent[a] / cell)) + 1);
}

Eigen::Vector3i VoxelGrid::cell_of(const Eigen::Vector3d& p) const {
  Eigen::Vector3i c;
  for (int a = 0; a < 3; ++a)
    c[a] = std::clamp(static_cast<int>(std::floor((p[a] - origin[a]) / cell)), 0, cells_per_axis[a] - 1);
  return c;
}

}  // namespace rilievo
