#pragma once
// A uniform voxel grid over a point set's bounding box, used by clustering and pair searches.
#include <rilievo/mesh.hpp>

#include <Eigen/Core>

#include <cmath>
#include <cstdint>

namespace rilievo {

struct VoxelGrid {
  Eigen::Vector3d origin;
  double cell = 1.0;
  int cells_per_axis[3] = {1, 1, 1};

  // `cell` is the voxel edge; the grid covers the bounding box of `positions`.
  VoxelGrid(const Vertices& positions, double cell_size);

  Eigen::Vector3i cell_of(const Eigen::Vector3d& p) const;
  std::int64_t key(const Eigen::Vector3i& c) const {
    return (static_cast<std::int64_t>(c.z()) * cells_per_axis[1] + c.y()) * cells_per_axis[0] + c.x();
  }
  bool contains(const Eigen::Vector3i& c) const {
    return c.x() >= 0 && c.y() >= 0 && c.z() >= 0 && c.x() < cells_per_axis[0] &&
           c.y() < cells_per_axis[1] && c.z() < cells_per_axis[2];
  }
  Eigen::Vector3d centre(const Eigen::Vector3i& c) const {
    return origin + cell * (c.cast<double>() + Eigen::Vector3d::Constant(0.5));
  }
};

}  // namespace rilievo
