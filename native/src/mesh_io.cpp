#include <rilievo/mesh_io.hpp>

#include "openmesh_bridge.hpp"

#include <OpenMesh/Core/IO/IOManager.hh>
#include <OpenMesh/Core/IO/MeshIO.hh>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <random>
#include <stdexcept>

namespace rilievo {

namespace {

std::string extension_of(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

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

// Text files are scanned for non-finite numbers before OpenMesh reads them: its readers skip
// or misread such a line in ways that depend on the format (and then name another fault).
void refuse_non_finite_text(const std::string& path, const std::string& ext) {
  std::ifstream file(path, std::ios::binary);
  char head[5] = {};
  file.read(head, 5);
  const std::string start(head, static_cast<size_t>(file.gcount()));
  const bool text = ext == ".obj" || ext == ".off" || (ext == ".ply" && start.rfind("ply", 0) == 0) ||
                    (ext == ".stl" && start == "solid");
  if (!text) return;
  file.clear();
  file.seekg(0);
  std::string line;
  for (long number = 1; std::getline(file, line); ++number) {
    if (ext == ".ply" && line.rfind("format binary", 0) == 0) return;  // binary data: validation sees it
    if (ext == ".obj" && line.rfind("v ", 0) != 0) continue;
    std::istringstream words(line);
    for (std::string word; words >> word;) {
      char* end = nullptr;
      const double value = std::strtod(word.c_str(), &end);
      if (end != word.c_str() && *end == '\0' && !std::isfinite(value))
        throw InputError("'" + path + "' line " + std::to_string(number) + " has a non-finite coordinate ('" + word + "')");
    }
  }
}

}  // namespace

ArrayImporter::FaceHandle ArrayImporter::add_face(const VHandles& corners) {
  if (corners.size() < 3) return FaceHandle();
  const int first = static_cast<int>(triangles.size());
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
  const std::string ext = extension_of(path);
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

  refuse_non_finite_text(path, extension_of(path));

  ArrayImporter importer;
  OpenMesh::IO::Options options;
  if (!OpenMesh::IO::IOManager().read(path, importer, options))
    throw InputError("cannot read '" + path + "': not a valid mesh file");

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
  const std::string ext = extension_of(path);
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
