#pragma once
// Mesh files through OpenMesh: .obj, .ply, .off, .stl. Polygons are triangulated on reading;
// vertex order is kept both ways.
#include <rilievo/mesh.hpp>

#include <string>

namespace rilievo {

// Throws InputError when the file is missing, unreadable, of an unknown kind, or empty.
Mesh read_mesh(const std::string& path);

// Writes through a temporary file in the same folder, renamed into place, so a failure never
// leaves a partial file. Throws std::runtime_error when writing fails.
void write_mesh_atomic(const std::string& path, const Mesh& mesh);

// Writes text the same way.
void write_text_atomic(const std::string& path, const std::string& text);

bool is_supported_mesh_path(const std::string& path);

}  // namespace rilievo
