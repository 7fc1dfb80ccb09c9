#include <rilievo/mesh.hpp>

#include <limits>
#include <stdexcept>
#include <string>

namespace rilievo {

Vertices vertices_from_rows(const std::vector<Eigen::Vector3d>& points) {
  Vertices vertices(static_cast<Eigen::Index>(points.size()), 3);
  for (size_t v = 0; v < points.size(); ++v) vertices.row(static_cast<Eigen::Index>(v)) = points[v];
  return vertices;
}

Faces faces_from_rows(const std::vector<Eigen::Vector3i>& triangles) {
  Faces faces(static_cast<Eigen::Index>(triangles.size()), 3);
  for (size_t f = 0; f < triangles.size(); ++f) faces.row(static_cast<Eigen::Index>(f)) = triangles[f];
  return faces;
}

void validate_mesh(const Mesh& mesh) {
  if (mesh.vertices.rows() == 0) throw InputError("mesh has no vertices");
  if (mesh.faces.rows() == 0) throw InputError("mesh has no faces");
  // Beyond 1e100 the squared lengths the frame and the operators form overflow.
  constexpr double largest = 1e100;
  for (Eigen::Index v = 0; v < mesh.vertices.rows(); ++v) {
    if (!mesh.vertices.row(v).allFinite())
      throw InputError("vertex " + std::to_string(v) + " has a non-finite coordinate");
    if (mesh.vertices.row(v).cwiseAbs().maxCoeff() > largest)
      throw InputError("vertex " + std::to_string(v) + "'s coordinates are too large (beyond 1e100): rescale the model");
  }
  const auto n = mesh.vertices.rows();
  for (Eigen::Index f = 0; f < mesh.faces.rows(); ++f)
    for (int k = 0; k < 3; ++k)
      if (mesh.faces(f, k) < 0 || mesh.faces(f, k) >= n)
        throw InputError("face " + std::to_string(f) + " names vertex " + std::to_string(mesh.faces(f, k)) +
                         ", which does not exist");
}

Mesh join_meshes(const std::vector<Mesh>& meshes) {
  Eigen::Index vertices = 0, faces = 0;
  for (const Mesh& mesh : meshes) vertices += mesh.vertices.rows(), faces += mesh.faces.rows();
  if (vertices > std::numeric_limits<int>::max()) throw InputError("the meshes have more vertices together than an index holds");
  Mesh joined;
  joined.vertices.resize(vertices, 3);
  joined.faces.resize(faces, 3);
  Eigen::Index vertex = 0, face = 0;
  for (const Mesh& mesh : meshes) {
    joined.vertices.middleRows(vertex, mesh.vertices.rows()) = mesh.vertices;
    joined.faces.middleRows(face, mesh.faces.rows()) = mesh.faces.array() + static_cast<int>(vertex);
    vertex += mesh.vertices.rows();
    face += mesh.faces.rows();
  }
  return joined;
}

std::vector<Vertices> split_vertices(const Vertices& joined, const std::vector<Eigen::Index>& counts) {
  std::vector<Vertices> parts;
  Eigen::Index first = 0;
  for (const Eigen::Index count : counts) {
    if (first + count > joined.rows()) throw std::invalid_argument("split_vertices: more vertices asked than joined");
    parts.emplace_back(joined.middleRows(first, count));
    first += count;
  }
  return parts;
}

}  // namespace rilievo
