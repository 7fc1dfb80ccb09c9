#include <rilievo/mesh_io.hpp>

#include "openmesh_bridge.hpp"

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

// What a PLY header declares: its elements in order, each with its properties' types.
struct PlyLayout {
  struct Property {
    std::string type;
    std::string count_type;  // of a list's length; empty for a single value
  };
  struct Element {
    long long count = 0;
    std::vector<Property> properties;
  };
  bool ascii = false;
  std::vector<Element> elements;
  std::streamoff body = 0;  // where the data starts
};

// OpenMesh 9.0's PLY reader loops forever on a header that never ends (found by the fuzzer):
// the header is checked here first, line by line, as the PLY format defines it.
PlyLayout refuse_malformed_ply_header(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  std::string line;
  const auto malformed = [&](const std::string& why) {
    return InputError("'" + path + "' is not a valid PLY file: " + why);
  };
  std::size_t read = 0;
  std::string element;
  std::set<std::string> vertex_xyz;
  PlyLayout layout;
  for (long number = 1; std::getline(file, line); ++number) {
    read += line.size() + 1;
    if (read > 1 << 20) throw malformed("no end_header in its first megabyte");
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream words(line);
    std::string keyword;
    words >> keyword;
    std::vector<std::string> rest;
    for (std::string word; words >> word;) rest.push_back(word);
    if (number == 1) {
      if (keyword != "ply" || !rest.empty()) throw malformed("it does not start with 'ply'");
      continue;
    }
    if (keyword == "end_header") {
      if (!vertex_xyz.empty() && vertex_xyz.size() < 3) throw malformed("its vertices lack x, y or z");
      layout.body = static_cast<std::streamoff>(read);
      return layout;
    }
    // OpenMesh dereferences the current element for each property: there must be one.
    if (keyword == "property" && element.empty()) throw malformed("a property before any element");
    if (keyword == "element" && !rest.empty()) element = rest[0];
    if (keyword == "property" && element == "vertex" && rest.size() == 2 &&
        (rest[1] == "x" || rest[1] == "y" || rest[1] == "z"))
      vertex_xyz.insert(rest[1]);
    if (keyword == "property" && rest.size() == 4 && rest[1].find("int") == std::string::npos &&
        rest[1].find("char") == std::string::npos && rest[1].find("short") == std::string::npos)
      throw malformed("a list counted by a " + rest[1]);
    static const std::set<std::string> types = {"char",   "uchar",  "short",  "ushort", "int",     "uint",
                                                "float",  "double", "int8",   "uint8",  "int16",   "uint16",
                                                "int32",  "uint32", "float32", "float64"};
    const auto count = [](const std::string& word) {
      return !word.empty() && word.find_first_not_of("0123456789") == std::string::npos;
    };
    const bool known =
        (keyword == "format" && rest.size() == 2 && rest[1] == "1.0" &&
         (rest[0] == "ascii" || rest[0] == "binary_little_endian" || rest[0] == "binary_big_endian")) ||
        keyword == "comment" || keyword == "obj_info" || (keyword == "element" && rest.size() == 2 && count(rest[1])) ||
        (keyword == "property" && ((rest.size() == 2 && types.count(rest[0])) ||
                                   (rest.size() == 4 && rest[0] == "list" && types.count(rest[1]) && types.count(rest[2]))));
    if (!known) throw malformed("header line " + std::to_string(number) + " is not one PLY defines");
    if (keyword == "format") layout.ascii = rest[0] == "ascii";
    if (keyword == "element") layout.elements.push_back({std::atoll(rest[1].c_str()), {}});
    if (keyword == "property" && rest.size() == 2) layout.elements.back().properties.push_back({rest[0], ""});
    if (keyword == "property" && rest.size() == 4) layout.elements.back().properties.push_back({rest[2], rest[1]});
  }
  throw malformed("its header has no end_header");
}

// OpenMesh 9.0's ASCII PLY reader reads on with its stream failed after a number the stream
// cannot take (out of its type's range, or no number at all) and fills gigabytes (found by the
// fuzzer): every value of the data is checked against its property's type first, and a list's
// length against what a mesh needs (1000 at most).
void refuse_malformed_ascii_ply_data(const std::string& path, const PlyLayout& layout) {
  std::ifstream file(path, std::ios::binary);
  file.seekg(layout.body);
  const auto malformed = [&](const std::string& why) {
    return InputError("'" + path + "' is not a valid PLY file: " + why);
  };
  std::string word;
  const auto integer = [&](const std::string& type, long long least, long long most) {
    char* end = nullptr;
    errno = 0;
    const long long value = std::strtoll(word.c_str(), &end, 10);
    if (end == word.c_str() || *end != '\0' || errno == ERANGE || value < least || value > most)
      throw malformed("'" + word.substr(0, 24) + "' is not a " + type);
    return value;
  };
  const auto value_of = [&](const std::string& type) -> long long {
    if (type == "char" || type == "int8") return integer(type, INT8_MIN, INT8_MAX);
    if (type == "uchar" || type == "uint8") return integer(type, 0, UINT8_MAX);
    if (type == "short" || type == "int16") return integer(type, INT16_MIN, INT16_MAX);
    if (type == "ushort" || type == "uint16") return integer(type, 0, UINT16_MAX);
    if (type == "int" || type == "int32") return integer(type, INT32_MIN, INT32_MAX);
    if (type == "uint" || type == "uint32") return integer(type, 0, UINT32_MAX);
    char* end = nullptr;
    const double value = std::strtod(word.c_str(), &end);
    const double most = type == "double" || type == "float64" ? std::numeric_limits<double>::max()
                                                               : std::numeric_limits<float>::max();
    if (end == word.c_str() || *end != '\0' || !(std::abs(value) <= most))
      throw malformed("'" + word.substr(0, 24) + "' is not a " + type);
    return 0;
  };
  const auto next = [&](size_t element) {
    if (!(file >> word)) throw malformed("its data ends inside element " + std::to_string(element + 1));
  };
  constexpr long long longest_list = 1000;
  for (size_t e = 0; e < layout.elements.size(); ++e)
    for (long long item = 0; item < layout.elements[e].count; ++item)
      for (const PlyLayout::Property& property : layout.elements[e].properties) {
        next(e);
        if (property.count_type.empty()) {
          value_of(property.type);
          continue;
        }
        const long long length = value_of(property.count_type);
        if (length < 0 || length > longest_list)
          throw malformed("a list of " + std::to_string(length) + " values (1000 at most)");
        for (long long k = 0; k < length; ++k) {
          next(e);
          value_of(property.type);
        }
      }
}

// OpenMesh 9.0's OBJ reader aborts on an assertion when a face names no vertex it can use
// ("f /-1 -2 -3", found by the fuzzer): each face's corners are checked first — v, v/vt, v//vn
// or v/vt/vn, the vertex index non-zero and, when relative, not before the first vertex.
void refuse_malformed_obj_face(const std::string& path, long number, std::istringstream& words, long vertices) {
  int corners = 0;
  for (std::string word; words >> word; ++corners) {
    const std::string index = word.substr(0, word.find('/'));
    char* end = nullptr;
    // Indices are ints in OpenMesh: ten digits and a sign at most.
    const bool short_enough = !index.empty() && index.size() <= 11;
    const long value = short_enough ? std::strtol(index.c_str(), &end, 10) : 0;
    bool good = short_enough && *end == '\0' && value != 0 && value <= INT32_MAX && (value > 0 || value >= -vertices);
    for (const char c : word) good = good && (std::isdigit(static_cast<unsigned char>(c)) || c == '/' || c == '-');
    if (!good)
      throw InputError("'" + path + "' line " + std::to_string(number) + " has a face corner OBJ does not define ('" +
                       word + "')");
  }
  if (corners < 3)
    throw InputError("'" + path + "' line " + std::to_string(number) + " has a face of fewer than three corners");
}

// OpenMesh 9.0's OFF reader takes counts and indices as unsigned and loops for billions of
// lines, or allocates gigabytes, on a negative one (found by the fuzzer): the whole file's
// structure is checked first — counts, vertex lines, and faces of 3 to 1000 corners that name
// existing vertices. Binary OFF is refused.
void refuse_malformed_off(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  const auto malformed = [&](const std::string& why) { return InputError("'" + path + "' is not a valid OFF file: " + why); };
  // Line by line, as OpenMesh reads it: the words of the next line that is not blank or a comment.
  long number = 0;
  const auto next_line = [&](std::vector<std::string>& words, const char* what) {
    for (std::string line; std::getline(file, line);) {
      ++number;
      std::istringstream text(line.substr(0, line.find('#')));
      words.clear();
      for (std::string word; text >> word;) words.push_back(word);
      if (!words.empty()) return;
    }
    throw malformed(std::string("it ends before its ") + what);
  };
  const auto whole = [&](const std::string& word, long long most) {
    return !word.empty() && word.size() <= 12 && word.find_first_not_of("0123456789") == std::string::npos &&
           std::atoll(word.c_str()) <= most;
  };
  const auto numeric = [](const std::string& word) {
    char* end = nullptr;
    std::strtod(word.c_str(), &end);
    return end != word.c_str() && *end == '\0';
  };
  std::vector<std::string> words;
  next_line(words, "header");
  if (words.size() != 1 || words[0] != "OFF")
    throw malformed("its first line is not 'OFF' alone (Rilievo reads plain ASCII OFF)");
  std::error_code error;
  const auto bytes = static_cast<long long>(std::filesystem::file_size(path, error));
  next_line(words, "counts");
  if (words.size() != 3 || !whole(words[0], bytes / 6) || !whole(words[1], bytes / 8) || !whole(words[2], bytes))
    throw malformed("line " + std::to_string(number) + " is not three counts the file can hold");
  const long long vertices = std::atoll(words[0].c_str()), faces = std::atoll(words[1].c_str());
  for (long long v = 0; v < vertices; ++v) {
    next_line(words, "vertices");
    if (words.size() < 3 || !std::all_of(words.begin(), words.end(), numeric))
      throw malformed("line " + std::to_string(number) + " is not a vertex");
  }
  for (long long f = 0; f < faces; ++f) {
    next_line(words, "faces");
    if (!whole(words[0], 1000) || std::atoll(words[0].c_str()) < 3 ||
        static_cast<long long>(words.size()) < 1 + std::atoll(words[0].c_str()))
      throw malformed("line " + std::to_string(number) + " is not a face of 3 to 1000 corners");
    for (long long k = 1; k <= std::atoll(words[0].c_str()); ++k)
      if (!whole(words[k], vertices - 1))
        throw malformed("line " + std::to_string(number) + " names a vertex the file does not have");
  }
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
  // Control characters have no place in a text mesh file (OpenMesh's readers loop on some).
  file.clear();
  file.seekg(0);
  long line_of_byte = 1;
  for (char c; file.get(c);) {
    if (c == '\n') ++line_of_byte;
    const auto byte = static_cast<unsigned char>(c);
    if (byte < 0x20 && c != '\n' && c != '\r' && c != '\t') {
      if (ext == ".ply") break;  // a PLY header's end, or binary data after it, is checked elsewhere
      throw InputError("'" + path + "' line " + std::to_string(line_of_byte) +
                       " holds a control character: not a text mesh file");
    }
  }
  file.clear();
  file.seekg(0);
  std::string line;
  long vertices = 0;
  for (long number = 1; std::getline(file, line); ++number) {
    if (ext == ".ply" && line.rfind("format binary", 0) == 0) return;  // binary data: validation sees it
    if (ext == ".obj") {
      std::istringstream words(line);
      std::string keyword;
      words >> keyword;  // as OpenMesh reads it: leading blanks skipped
      if (keyword == "f") {
        refuse_malformed_obj_face(path, number, words, vertices);
        continue;
      }
      if (keyword != "v") continue;
      ++vertices;
    }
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

  const std::optional<PlyLayout> ply =
      extension_of(path) == ".ply" ? std::optional<PlyLayout>(refuse_malformed_ply_header(path)) : std::nullopt;
  if (extension_of(path) == ".off") refuse_malformed_off(path);
  refuse_non_finite_text(path, extension_of(path));
  if (ply && ply->ascii) refuse_malformed_ascii_ply_data(path, *ply);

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
