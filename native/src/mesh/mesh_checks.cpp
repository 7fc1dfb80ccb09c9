#include "mesh/mesh_checks.hpp"

#include "mesh/file_claims.hpp"
#include "mesh/ply_checks.hpp"

#include <rilievo/mesh.hpp>
#include <rilievo/resources.hpp>

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <vector>

namespace rilievo {

namespace {

// ---- STL -------------------------------------------------------------------------------------

// As OpenMesh tells them apart: binary when the size is exactly 84 + 50 bytes a triangle, the
// count the header claims; ASCII otherwise, which must then start with "solid".
struct StlKind {
  bool binary = false;
  long long triangles = 0;  // the binary header's count
};

StlKind classify_stl(const std::string& path) {
  const long long bytes = file_bytes(path);
  std::ifstream file(path, std::ios::binary);
  std::array<char, 84> header{};
  file.read(header.data(), header.size());
  const std::string start(header.data(), static_cast<size_t>(file.gcount()));
  std::uint32_t triangles = 0;
  if (bytes >= 84) std::memcpy(&triangles, header.data() + 80, 4);  // little endian, as STL is written
  const long long expected = 84 + 50 * static_cast<long long>(triangles);
  if (bytes >= 84 && bytes == expected) return {true, triangles};
  const size_t text = start.find_first_not_of(" \t\r\n");
  if (text != std::string::npos && start.compare(text, 5, "solid") == 0) return {false, 0};
  if (bytes < 84)
    throw malformed(path, "STL", "it is too short for a binary STL (" + std::to_string(bytes) +
                                     " bytes, 84 at least) and does not start with 'solid' as ASCII STL does");
  throw malformed(path, "STL", "its header claims " + std::to_string(triangles) + " triangles, " +
                                   std::to_string(expected) + " bytes as binary STL, but the file has " +
                                   std::to_string(bytes) +
                                   (bytes < expected ? ": it is truncated or damaged"
                                                     : ": it is damaged, or ASCII STL that does not start with 'solid'"));
}

// ---- OFF -------------------------------------------------------------------------------------

// OpenMesh 9.0's OFF reader takes counts and indices as unsigned and loops for billions of
// lines, or allocates gigabytes, on a negative one: the whole file's structure is checked
// first — counts, vertex lines, and faces of 3 to 1000 corners that name existing vertices.
// `counts_only` stops after the counts. Binary OFF is refused.
HeaderCounts check_off(const std::string& path, bool counts_only) {
  std::ifstream file(path, std::ios::binary);
  const auto bad = [&](const std::string& why) { return malformed(path, "OFF", why); };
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
    throw bad(std::string("it ends before its ") + what);
  };
  const auto index_within = [](const std::string& word, long long most) {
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
    throw bad("its first line is not 'OFF' alone (Rilievo reads plain ASCII OFF)");
  next_line(words, "counts");
  if (words.size() != 3) throw bad("line " + std::to_string(number) + " is not three counts");
  const long long bytes = file_bytes(path);
  // A vertex line takes at least "0 0 0\n", a face line "3 0 1 2\n".
  const long long vertices = parse_count(words[0], path, "OFF", "vertex");
  check_fits(vertices, 6, bytes, path, "OFF", "vertex");
  const long long faces = parse_count(words[1], path, "OFF", "face");
  check_fits(faces, 8, bytes - 6 * vertices, path, "OFF", "face");
  if (words[2].find_first_not_of("0123456789") != std::string::npos)
    throw bad("its count of edges '" + words[2].substr(0, 32) + "' is not a number");
  if (counts_only) return {vertices, faces};
  for (long long v = 0; v < vertices; ++v) {
    next_line(words, "vertices");
    if (words.size() < 3 || !std::all_of(words.begin(), words.end(), numeric))
      throw bad("line " + std::to_string(number) + " is not a vertex");
  }
  for (long long f = 0; f < faces; ++f) {
    next_line(words, "faces");
    if (!index_within(words[0], longest_list) || std::atoll(words[0].c_str()) < 3 ||
        static_cast<long long>(words.size()) < 1 + std::atoll(words[0].c_str()))
      throw bad("line " + std::to_string(number) + " is not a face of 3 to 1000 corners");
    for (long long k = 1; k <= std::atoll(words[0].c_str()); ++k)
      if (!index_within(words[static_cast<size_t>(k)], vertices - 1))
        throw bad("line " + std::to_string(number) + " names a vertex the file does not have");
  }
  return {vertices, faces};
}

// ---- OBJ and text ----------------------------------------------------------------------------

// OpenMesh 9.0's OBJ reader aborts on an assertion when a face names no vertex it can use
// ("f /-1 -2 -3"): each corner is checked first — v, v/vt, v//vn or v/vt/vn, each index within
// what a mesh index holds, the vertex index non-zero and, when relative, not before the first vertex.
void check_obj_face(const std::string& path, long number, std::istringstream& words, long long vertices) {
  const auto at = [&] { return "'" + path + "' line " + std::to_string(number); };
  int corners = 0;
  for (std::string word; words >> word; ++corners) {
    bool good = word.find_first_not_of("0123456789/-") == std::string::npos;
    std::istringstream parts(word);
    std::string index;
    for (int component = 0; good && std::getline(parts, index, '/'); ++component) {
      if (index.empty() && component > 0) continue;  // v//vn
      const bool negative = !index.empty() && index[0] == '-';
      const std::string digits = negative ? index.substr(1) : index;
      if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos) {
        good = false;
        break;
      }
      errno = 0;
      const unsigned long long value = std::strtoull(digits.c_str(), nullptr, 10);
      if (errno == ERANGE)
        throw InputError(at() + ": the face corner '" + word.substr(0, 48) + "' names an index beyond 64 bits");
      if (value > static_cast<unsigned long long>(largest_index))
        throw InputError(at() + ": the face corner '" + word.substr(0, 48) +
                         "' names an index beyond what a mesh index holds (" + std::to_string(largest_index) + ")");
      if (component == 0)
        good = value != 0 && (!negative || static_cast<long long>(value) <= vertices);
    }
    if (!good)
      throw InputError(at() + " has a face corner OBJ does not define ('" + word.substr(0, 48) + "')");
  }
  if (corners < 3) throw InputError(at() + " has a face of fewer than three corners");
}

// Text files are scanned for non-finite numbers before OpenMesh reads them: its readers skip
// or misread such a line in ways that depend on the format (and then name another fault).
// Control characters have no place in them either (OpenMesh's readers loop on some).
void check_text(const std::string& path, const std::string& ext) {
  std::ifstream file(path, std::ios::binary);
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
  long long vertices = 0;
  for (long number = 1; std::getline(file, line); ++number) {
    if (ext == ".ply" && line.rfind("format binary", 0) == 0) return;  // binary data: validation sees it
    if (ext == ".obj") {
      std::istringstream words(line);
      std::string keyword;
      words >> keyword;  // as OpenMesh reads it: leading blanks skipped
      if (keyword == "f") {
        check_obj_face(path, number, words, vertices);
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

long long file_bytes(const std::string& path) {
  std::error_code error;
  const auto bytes = std::filesystem::file_size(path, error);
  return error ? 0 : static_cast<long long>(bytes);
}

InputError malformed(const std::string& path, const std::string& format, const std::string& why) {
  return InputError("'" + path + "' is not a valid " + format + " file: " + why);
}

std::string plural(const std::string& element) {
  if (element == "vertex") return "vertices";
  if (element == "face") return "faces";
  return "'" + element + "' elements";
}

long long parse_count(const std::string& word, const std::string& path, const std::string& format,
                      const std::string& element) {
  const std::string shown = word.size() > 32 ? word.substr(0, 32) + "…" : word;
  if (word.empty() || word.find_first_not_of("0123456789") != std::string::npos)
    throw malformed(path, format, "its count of " + plural(element) + " '" + shown + "' is not a number");
  errno = 0;
  const unsigned long long value = std::strtoull(word.c_str(), nullptr, 10);
  if (errno == ERANGE)
    throw malformed(path, format, "its header claims " + shown + " " + plural(element) +
                                      ", a count beyond 64 bits: the file is damaged");
  if (value > static_cast<unsigned long long>(largest_index))
    throw malformed(path, format, "its header claims " + shown + " " + plural(element) +
                                      ", more than a mesh index can number (" + std::to_string(largest_index) + ")");
  return static_cast<long long>(value);
}

void check_fits(long long count, long long record, long long left, const std::string& path,
                const std::string& format, const std::string& element) {
  long long needed = 0;
  if (__builtin_mul_overflow(count, std::max(1LL, record), &needed) || needed > left)
    throw malformed(path, format, "its header claims " + std::to_string(count) + " " + plural(element) + ", but the " +
                                      std::to_string(std::max(0LL, left)) + " bytes left in the file hold at most " +
                                      std::to_string(std::max(0LL, left) / std::max(1LL, record)) + " of them" +
                                      ": it is truncated or damaged");
}

std::string lowercase_extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

HeaderCounts checked_header_counts(const std::string& path) {
  const std::string ext = lowercase_extension(path);
  if (ext == ".ply") {
    const PlyLayout layout = read_ply_header(path);
    HeaderCounts counts;
    for (const PlyLayout::Element& element : layout.elements) {
      if (element.name == "vertex") counts.vertices = element.count;
      if (element.name == "face") counts.faces = element.count;
    }
    return counts;
  }
  if (ext == ".off") return check_off(path, true);
  if (ext == ".stl") {
    const StlKind kind = classify_stl(path);
    if (kind.binary) return {std::nullopt, kind.triangles};
  }
  return {};
}

void check_mesh_file(const std::string& path) {
  const std::string ext = lowercase_extension(path);
  if (ext == ".ply") {
    const PlyLayout layout = read_ply_header(path);
    if (layout.encoding == PlyLayout::Encoding::Ascii) check_text(path, ext);
    check_ply_data(path, layout);
    return;
  }
  if (ext == ".off") check_off(path, false);
  if (ext == ".stl" && classify_stl(path).binary) return;  // binary: validation after reading sees it
  check_text(path, ext);
}

long long vertex_count_hint(const std::string& path) {
  const HeaderCounts counts = checked_header_counts(path);
  if (counts.vertices) return *counts.vertices;
  // STL says only its triangles: a closed mesh has half as many vertices.
  if (counts.faces && lowercase_extension(path) == ".stl") return *counts.faces / 2 + 2;
  return -1;  // OBJ says nothing before its last line
}

}  // namespace rilievo
