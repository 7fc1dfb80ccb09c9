#pragma once
// A triangle mesh as two plain matrices, so the API carries no mesh library's types.
#include <rilievo/errors.hpp>

#include <Eigen/Core>

#include <string>
#include <vector>

namespace rilievo {

using Vertices = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;  // n × 3 positions
using Faces = Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>;        // m × 3 vertex indices

struct Mesh {
  Vertices vertices;
  Faces faces;
};

// Rows gathered one by one, as the matrices: what generators and filters build.
Vertices vertices_from_rows(const std::vector<Eigen::Vector3d>& points);
Faces faces_from_rows(const std::vector<Eigen::Vector3i>& triangles);

// Throws InputError unless the mesh has faces, finite coordinates and valid face indices.
void validate_mesh(const Mesh& mesh);

// Several meshes as one (a scene's objects made into one relief): their vertices in turn, each
// mesh's faces renumbered to its own, so mesh k's vertex i is the joined vertex i plus the vertex
// counts of the meshes before it.
Mesh join_meshes(const std::vector<Mesh>& meshes);
// One vertex count per mesh joined: the rows of the joined mesh (or of its relief) back in turn.
std::vector<Vertices> split_vertices(const Vertices& joined, const std::vector<Eigen::Index>& counts);

}  // namespace rilievo
