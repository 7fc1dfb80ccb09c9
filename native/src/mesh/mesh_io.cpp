#include <rilievo/mesh_io.hpp>

#include "mesh/mesh_checks.hpp"
#include "mesh/openmesh_bridge.hpp"

#include <OpenMesh/Core/IO/IOManager.hh>
#include <OpenMesh/Core/IO/MeshIO.hh>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <filesystem>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>
#include <random>
#include <set>
#include <stdexcept>
#include <vector>

namespace rilievo {

namespace {

// A sibling path that keeps the extension (OpenMesh picks the format by it).
std::filesystem::path temporary_sibling(const std::filesystem::path& target) {
  std::random_device random;
  const std::string tag = std::to_string(random());
  return target.parent_path() / ("." + target.stem().string() + ".tmp-" + tag + target.extension().string());
}

void replace_atomically(const std::filesystem::path& temporary, const std::filesystem::path& target) {
  std::error_code error;
  std::filesystem::rename(temporary, target, error);
  if (error) {
    std::filesystem::remove(temporary, error);
    throw std::runtime_error("cannot move the result into place at '" + target.string() + "'");
  }
}

// OpenMesh logs to the console; Rilievo reports its own one-line errors instead.
void silence_openmesh() {
  omlog().disable();
  omout().disable();
  omerr().disable();
}

}  // namespace

ArrayImporter::FaceHandle ArrayImporter::add_face(const VHandles& corners) {
  if (corners.size() < 3) return FaceHandle();
  const int first = static_cast<int>(triangles.size());
  if (static_cast<long long>(triangles.size() + corners.size()) > file_bytes + 2) throw Overrun{};
  for (size_t k = 1; k + 1 < corners.size(); ++k)
    triangles.push_back({corners[0].idx(), corners[k].idx(), corners[k + 1].idx()});
  ++polygons;
  return FaceHandle(first);
}

ArrayExporter::ArrayExporter(const Mesh& mesh) : mesh_(mesh) {
  face_normals_.reserve(static_cast<size_t>(mesh.faces.rows()));
  for (Eigen::Index f = 0; f < mesh.faces.rows(); ++f) {
    const Vec3d a = pointd(VertexHandle(mesh.faces(f, 0))), b = pointd(VertexHandle(mesh.faces(f, 1))),
                c = pointd(VertexHandle(mesh.faces(f, 2)));
    Vec3d n = OpenMesh::cross(b - a, c - a);
    const double length = n.norm();
    face_normals_.push_back(length > 0.0 ? Vec3d(n / length) : Vec3d(0, 0, 0));
  }
}

bool is_supported_mesh_path(const std::string& path) {
  const std::string ext = lowercase_extension(path);
  return ext == ".obj" || ext == ".ply" || ext == ".off" || ext == ".stl";
}

Mesh read_mesh(const std::string& path) {
  silence_openmesh();
  if (!is_supported_mesh_path(path))
    throw InputError("'" + path + "' is not a mesh file Rilievo reads (.obj, .ply, .off, .stl)");
  std::error_code error;
  if (!std::filesystem::is_regular_file(path, error)) throw InputError("cannot open '" + path + "': no such file");
  {
    std::ifstream probe(path, std::ios::binary);
    if (!probe) throw InputError("cannot open '" + path + "': permission denied or unreadable");
  }

  check_mesh_file(path);

  ArrayImporter importer(static_cast<long long>(std::filesystem::file_size(path, error)));
  OpenMesh::IO::Options options;
  try {
    if (!OpenMesh::IO::IOManager().read(path, importer, options))
      throw InputError("cannot read '" + path + "': not a valid mesh file");
  } catch (const ArrayImporter::Overrun&) {
    throw InputError("cannot read '" + path + "': it yields more vertices or faces than its " +
                     std::to_string(importer.file_bytes) + " bytes can hold (a damaged file)");
  }

  Mesh mesh;
  mesh.vertices.resize(static_cast<Eigen::Index>(importer.points.size()), 3);
  for (size_t v = 0; v < importer.points.size(); ++v)
    for (int k = 0; k < 3; ++k) mesh.vertices(static_cast<Eigen::Index>(v), k) = importer.points[v][k];
  mesh.faces.resize(static_cast<Eigen::Index>(importer.triangles.size()), 3);
  for (size_t f = 0; f < importer.triangles.size(); ++f)
    for (int k = 0; k < 3; ++k) mesh.faces(static_cast<Eigen::Index>(f), k) = importer.triangles[f][k];
  if (mesh.vertices.rows() == 0 || mesh.faces.rows() == 0)
    throw InputError("'" + path + "' holds no triangles" +
                     (mesh.vertices.rows() == 0 && std::filesystem::file_size(path, error) > 0
                          ? std::string(" and no vertex the reader could read (non-finite, malformed, or beyond single "
                                        "precision?)")
                          : std::string()));
  try {
    validate_mesh(mesh);
  } catch (const InputError& error) {
    // OpenMesh's text readers skip a vertex line they cannot parse (nan, inf, garbage), so the
    // faces after it name vertices that are not there.
    const bool unparsed = std::string(error.what()).find("does not exist") != std::string::npos;
    throw InputError("'" + path + "': " + error.what() +
                     (unparsed ? " (a vertex line could not be read: non-finite or malformed coordinates?)" : ""));
  }
  return mesh;
}

void write_mesh_atomic(const std::string& path, const Mesh& mesh) {
  silence_openmesh();
  if (!is_supported_mesh_path(path))
    throw InputError("'" + path + "' is not a mesh file Rilievo writes (.obj, .ply, .off, .stl)");
  validate_mesh(mesh);
  ArrayExporter exporter(mesh);
  const std::string ext = lowercase_extension(path);
  OpenMesh::IO::Options options;
  if (ext == ".stl" || ext == ".ply") options += OpenMesh::IO::Options::Binary;
  const std::filesystem::path target(path);
  const std::filesystem::path temporary = temporary_sibling(target);
  if (!OpenMesh::IO::IOManager().write(temporary.string(), exporter, options, 17)) {
    std::error_code error;
    std::filesystem::remove(temporary, error);
    throw std::runtime_error("cannot write '" + path + "'");
  }
  replace_atomically(temporary, target);
}

void write_text_atomic(const std::string& path, const std::string& text) {
  const std::filesystem::path target(path);
  const std::filesystem::path temporary = temporary_sibling(target);
  {
    std::ofstream file(temporary, std::ios::binary);
    file << text;
    if (!file.flush()) {
      std::error_code error;
      std::filesystem::remove(temporary, error);
      throw std::runtime_error("cannot write '" + path + "'");
    }
  }
  replace_atomically(temporary, target);
}

}  // namespace rilievo
