#pragma once
// Stage 2: back handles [paper 3.2]. Candidates are back vertices whose normal is within θ of
// −z, that are locally convex, and that keep v_d away from everything behind the plane; one
// candidate per voxel of an N×N×N grid survives, the one nearest the voxel's centre.
#include <rilievo/mesh.hpp>
#include <rilievo/params.hpp>

#include <cstdint>
#include <vector>

namespace rilievo {

// `positions`: located (compressed) mesh in normalized units; `normals` outward unit normals;
// `curvature` mean curvature (positive = convex). Returns candidate vertex indices, ascending.
std::vector<int> back_handle_candidates(const Vertices& positions, const Vertices& normals,
                                        const Eigen::VectorXd& curvature,
                                        const std::vector<std::uint8_t>& back_visible,
                                        const BackHandleParams& params);

// One candidate per non-empty voxel of an N×N×N grid on the unit cube at the mesh's minimum
// corner. Returns vertex indices, ascending.
std::vector<int> cluster_in_voxels(const Vertices& positions, const std::vector<int>& candidates,
                                   int grid);

}  // namespace rilievo
