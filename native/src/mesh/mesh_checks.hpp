#pragma once
// A mesh file checked before OpenMesh reads it. OpenMesh 9.0 believes what a file says about
// itself: it loops, aborts or allocates gigabytes on counts and structures a damaged file
// claims (the fuzzer found each). A header's counts are claims: each is parsed without overflow,
// kept within what a mesh index holds, and held against the bytes the file has, before anything
// is allocated for it.
#include <optional>
#include <string>

namespace rilievo {

// What a header says the file holds, each count already checked. Empty where the format does
// not say (OBJ, ASCII STL).
struct HeaderCounts {
  std::optional<long long> vertices;
  std::optional<long long> faces;  // polygons; triangles for STL
};

// ".obj", ".ply", ...: the path's extension in lower case, which names its format.
std::string lowercase_extension(const std::string& path);

// The header alone, in milliseconds: what the memory estimate may trust before reading. Throws
// InputError naming the file, the element and the count when a count overflows, exceeds a mesh
// index or outruns the file.
HeaderCounts checked_header_counts(const std::string& path);

// The whole file's structure against what its header and format allow: PLY (header, ASCII values,
// binary records), OFF, OBJ face corners, STL's binary size, and no non-finite numbers or control
// characters in text. Throws InputError naming what is wrong and where.
void check_mesh_file(const std::string& path);

}  // namespace rilievo
