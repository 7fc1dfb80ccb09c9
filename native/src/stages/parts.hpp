#pragma once
// Stage 5: connection handles between topologically separate parts [paper 3.3], their
// movements, and the fallback for parts that no handle reaches.
#include "mesh/operators.hpp"
#include "mesh/topology.hpp"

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

// Links between touching parts: each pair of connection_handles() once, (v, w) with v < w,
// ascending. A link adds μ·(d_v − d_w − c)² to the solve's energy, c the pair's depth difference
// in the located model: linked vertices move together, wherever the solve takes them, instead of
// being fixed at interpolated targets.
std::vector<std::pair<int, int>> unique_pairs(const std::vector<std::pair<int, int>>& pairs);

// Σ μ_k·(e_v − e_w)(e_v − e_w)ᵀ over the links, n × n. Every link is in the pattern, weight 0
// or not, so a matrix with other weights has the same pattern (and the same analysis).
SparseMatrix link_matrix(Eigen::Index n, const std::vector<std::pair<int, int>>& links,
                         const std::vector<double>& weights);
// Σ μ_k·c_k·(e_v − e_w), c_k = depth[v] − depth[w]: the right-hand side that keeps each link's
// depth difference.
Eigen::VectorXd link_rhs(Eigen::Index n, const std::vector<std::pair<int, int>>& links,
                         const std::vector<double>& weights, const Eigen::VectorXd& depth);

// The parts joined through links of positive weight, as labels: groups.part[v] is the group of
// v's part (−1 for vertices of no part).
PartLabels linked_groups(const PartLabels& parts, const std::vector<std::pair<int, int>>& links,
                         const std::vector<double>& weights);

}  // namespace rilievo
