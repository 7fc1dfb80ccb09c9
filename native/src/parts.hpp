#pragma once
// Stage 5: connection handles between topologically separate parts [paper 3.3], their
// movements, and the fallback for parts that no handle reaches.
#include "topology.hpp"

#include <rilievo/mesh.hpp>

#include <Eigen/Core>

#include <vector>

namespace rilievo {

// Every vertex that lies within `epsilon` of a vertex of another part (coincident ones
// included), paired with its nearest such vertex; ascending by the first. The vertices are
// found through a hashed voxel grid whose cells are `epsilon` wide, so only the 27 voxels
// around a vertex are searched: the same pairs as the paper's N×N×N grid with neighbouring
// voxels, in time linear in the vertex count. The first vertices are the connection handles.
std::vector<std::pair<int, int>> connection_handles(const Vertices& positions, const PartLabels& parts,
                                                    double epsilon);

// Inverse-distance-weighted mean of the sources' movements at each of `targets` (weights sum to
// one; a target on a source takes its movement). Zero everywhere when there is no source.
Eigen::VectorXd interpolate_movements(const Vertices& positions, const std::vector<int>& targets,
                                      const std::vector<int>& sources,
                                      const Eigen::VectorXd& source_movements);

// For every part (vertices of no part aside) with no constrained vertex, its deepest vertex: pinning it (at its depth
// plus the interpolated movement) moves the part as a whole and keeps the system regular.
std::vector<int> fallback_anchors(const Vertices& positions, const PartLabels& parts,
                                  const std::vector<bool>& constrained);

}  // namespace rilievo
