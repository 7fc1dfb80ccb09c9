#pragma once
// The kept surface with as few faces as a tolerance allows (CGAL's edge collapse).
#include <rilievo/mesh.hpp>

#include <vector>

namespace rilievo {

// `surface` (oriented, manifold, its boundary on the plane z = 0 and the rest above it)
// simplified: every new vertex within `tolerance` of the planes of the faces it replaces, their
// normals turned by less than 90°, the boundary where it was, every vertex off the boundary at
// z >= `above`. Returns the faces removed.
long long simplify_within(Mesh& surface, double tolerance, double above);

// Drops every connected piece of `faces` whose vertices all lie at z <= `height` (a skin on the
// plane thinner than the resolution) and renumbers the points the others use.
void drop_specks(std::vector<Eigen::Vector3d>& points, std::vector<Eigen::Vector3i>& faces, double height);

}  // namespace rilievo
