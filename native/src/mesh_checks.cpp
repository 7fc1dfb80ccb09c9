#include "mesh_checks.hpp"

#include <rilievo/mesh.hpp>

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

constexpr long long largest_index = std::numeric_limits<int>::max();  // a mesh index is an int
constexpr long long longest_list = 1000;  // values in one PLY list, corners of one OFF face

long long file_bytes(const std::string& path) {
  std::error_code error;
  const auto bytes = std::filesystem::file_size(path, error);
  return error ? 0 : static_cast<long long>(bytes);
}

InputError malformed(const std::string& path, const std::string& format, const std::string& why) {
  return InputError("'" + path + "' is not a valid " + format + " file: " + why);
}

// "vertices", "faces", or "'<name>' elements": how a header's element reads in a message.
std::string plural(const std::string& element) {
  if (element == "vertex") return "vertices";
  if (element == "face") return "faces";
  return "'" + element + "' elements";
}

// A count as a header writes it: digits only, within 64 bits and within what a mesh index holds.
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

// Refuses `count` records of at least `record` bytes each when they need more than `left` bytes.
void check_fits(long long count, long long record, long long left, const std::string& path,
                const std::string& format, const std::string& element) {
  long long needed = 0;
  if (__builtin_mul_overflow(count, std::max(1LL, record), &needed) || needed > left)
    throw malformed(path, format, "its header claims " + std::to_string(count) + " " + plural(element) + ", but the " +
                                      std::to_string(std::max(0LL, left)) + " bytes left in the file hold at most " +
                                      std::to_string(std::max(0LL, left) / std::max(1LL, record)) + " of them" +
                                      ": it is truncated or damaged");
}

// ---- PLY -------------------------------------------------------------------------------------

int ply_type_size(const std::string& type) {
  static const std::array<std::pair<const char*, int>, 16> sizes = {{{"char", 1},    {"uchar", 1},  {"int8", 1},
                                                                     {"uint8", 1},   {"short", 2},  {"ushort", 2},
                                                                     {"int16", 2},   {"uint16", 2}, {"int", 4},
                                                                     {"uint", 4},    {"int32", 4},  {"uint32", 4},
                                                                     {"float", 4},   {"float32", 4}, {"double", 8},
                                                                     {"float64", 8}}};
  for (const auto& [name, size] : sizes)
    if (type == name) return size;
  return 0;
}

// What a PLY header declares: its elements in order, each with its properties' types.
struct PlyLayout {
  struct Property {
    std::string type;
    std::string count_type;  // of a list's length; empty for a single value
  };
  struct Element {
    std::string name;
    long long count = 0;
    std::vector<Property> properties;
  };
  enum class Encoding { Ascii, LittleEndian, BigEndian } encoding = Encoding::Ascii;
  std::vector<Element> elements;
  long long body = 0;  // where the data starts

  // The fewest bytes one record of `element` can take in the file.
  long long smallest_record(const Element& element) const {
    long long bytes = 0;
    for (const Property& property : element.properties)
      bytes += encoding == Encoding::Ascii ? 2 : ply_type_size(property.count_type.empty() ? property.type
                                                                                           : property.count_type);
    return bytes;
  }
};

// The header, line by line, as the PLY format defines it (OpenMesh 9.0 loops forever on one that
// never ends), and each element's count against the bytes after the header.
PlyLayout read_ply_header(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  std::string line;
  const auto bad = [&](const std::string& why) { return malformed(path, "PLY", why); };
  long long read = 0;
  std::string element;
  std::set<std::string> vertex_xyz;
  PlyLayout layout;
  for (long number = 1; std::getline(file, line); ++number) {
    read += static_cast<long long>(line.size()) + 1;
    if (read > 1 << 20) throw bad("no end_header in its first megabyte");
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream words(line);
    std::string keyword;
    words >> keyword;
    std::vector<std::string> rest;
    for (std::string word; words >> word;) rest.push_back(word);
    if (number == 1) {
      if (keyword != "ply" || !rest.empty()) throw bad("it does not start with 'ply'");
      continue;
    }
    if (keyword == "end_header") {
      if (!vertex_xyz.empty() && vertex_xyz.size() < 3) throw bad("its vertices lack x, y or z");
      layout.body = read;
      // Each count against what the bytes after the header can hold, the elements taken in order.
      long long left = file_bytes(path) - layout.body + (layout.encoding == PlyLayout::Encoding::Ascii ? 1 : 0);
      for (const PlyLayout::Element& declared : layout.elements) {
        const long long record = layout.smallest_record(declared);
        check_fits(declared.count, record, left, path, "PLY", declared.name);
        left -= declared.count * std::max(1LL, record);
      }
      return layout;
    }
    // OpenMesh dereferences the current element for each property: there must be one.
    if (keyword == "property" && element.empty()) throw bad("a property before any element");
    if (keyword == "element" && !rest.empty()) element = rest[0];
    if (keyword == "property" && element == "vertex" && rest.size() == 2 &&
        (rest[1] == "x" || rest[1] == "y" || rest[1] == "z"))
      vertex_xyz.insert(rest[1]);
    if (keyword == "property" && rest.size() == 4 && rest[1].find("int") == std::string::npos &&
        rest[1].find("char") == std::string::npos && rest[1].find("short") == std::string::npos)
      throw bad("a list counted by a " + rest[1]);
    const bool known =
        (keyword == "format" && rest.size() == 2 && rest[1] == "1.0" &&
         (rest[0] == "ascii" || rest[0] == "binary_little_endian" || rest[0] == "binary_big_endian")) ||
        keyword == "comment" || keyword == "obj_info" || (keyword == "element" && rest.size() == 2) ||
        (keyword == "property" && ((rest.size() == 2 && ply_type_size(rest[0])) ||
                                   (rest.size() == 4 && rest[0] == "list" && ply_type_size(rest[1]) &&
                                    ply_type_size(rest[2]))));
    if (!known) throw bad("header line " + std::to_string(number) + " is not one PLY defines");
    if (keyword == "format")
      layout.encoding = rest[0] == "ascii"                  ? PlyLayout::Encoding::Ascii
                        : rest[0] == "binary_little_endian" ? PlyLayout::Encoding::LittleEndian
                                                            : PlyLayout::Encoding::BigEndian;
    if (keyword == "element") layout.elements.push_back({rest[0], parse_count(rest[1], path, "PLY", rest[0]), {}});
    if (keyword == "property" && rest.size() == 2) layout.elements.back().properties.push_back({rest[0], ""});
    if (keyword == "property" && rest.size() == 4) layout.elements.back().properties.push_back({rest[2], rest[1]});
  }
  throw bad("its header has no end_header");
}

// OpenMesh 9.0's ASCII PLY reader reads on with its stream failed after a number the stream
// cannot take (out of its type's range, or no number at all) and fills gigabytes: every value
// is checked against its property's type first, and a list's length against what a face needs.
void check_ascii_ply_data(const std::string& path, const PlyLayout& layout) {
  std::ifstream file(path, std::ios::binary);
  file.seekg(layout.body);
  const auto bad = [&](const std::string& why) { return malformed(path, "PLY", why); };
  std::string word;
  const auto integer = [&](const std::string& type, long long least, long long most) {
    char* end = nullptr;
    errno = 0;
    const long long value = std::strtoll(word.c_str(), &end, 10);
    if (end == word.c_str() || *end != '\0' || errno == ERANGE || value < least || value > most)
      throw bad("'" + word.substr(0, 24) + "' is not a " + type);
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
      throw bad("'" + word.substr(0, 24) + "' is not a " + type);
    return 0;
  };
  const auto next = [&](size_t element) {
    if (!(file >> word)) throw bad("its data ends inside element " + std::to_string(element + 1));
  };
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
          throw bad("a list of " + std::to_string(length) + " values (" + std::to_string(longest_list) + " at most)");
        for (long long k = 0; k < length; ++k) {
          next(e);
          value_of(property.type);
        }
      }
}

// Binary data, record by record, the way OpenMesh will read it: OpenMesh 9.0 reads on past the
// end of a file whose records run short and keeps adding the last face it read, so every list's
// length is read and held within a face's corners and within the file before OpenMesh starts.
void check_binary_ply_data(const std::string& path, const PlyLayout& layout) {
  std::ifstream file(path, std::ios::binary);
  file.seekg(layout.body);
  const bool swap = layout.encoding == PlyLayout::Encoding::BigEndian;  // decoded as little endian below
  std::vector<char> buffer(1 << 16);
  size_t at = 0, filled = 0;
  long long left = file_bytes(path) - layout.body;
  const auto take = [&](char* out, long long count) {  // `count` bytes, or false at the file's end
    if (count > left) return false;
    left -= count;
    while (count > 0) {
      if (at == filled) {
        file.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
        filled = static_cast<size_t>(file.gcount());
        at = 0;
        if (filled == 0) return false;
      }
      const size_t step = std::min(static_cast<size_t>(count), filled - at);
      if (out) std::memcpy(out, buffer.data() + at, step), out += step;
      at += step;
      count -= static_cast<long long>(step);
    }
    return true;
  };
  const auto list_length = [&](const std::string& type) {
    std::array<unsigned char, 4> bytes{};
    const int size = ply_type_size(type);
    if (!take(reinterpret_cast<char*>(bytes.data()), size)) return -1LL;
    if (swap) std::reverse(bytes.begin(), bytes.begin() + size);
    std::uint32_t raw = 0;
    for (int k = size - 1; k >= 0; --k) raw = raw << 8 | bytes[static_cast<size_t>(k)];
    const bool is_signed = type == "char" || type == "int8" || type == "short" || type == "int16" ||
                           type == "int" || type == "int32";
    if (is_signed && (raw >> (8 * size - 1) & 1u)) return -2LL;  // negative
    return static_cast<long long>(raw);
  };
  for (size_t e = 0; e < layout.elements.size(); ++e) {
    const PlyLayout::Element& element = layout.elements[e];
    const auto ends = [&] {
      return malformed(path, "PLY", "its data ends inside element " + std::to_string(e + 1) + " (" +
                                        plural(element.name) + ")");
    };
    const bool lists = std::any_of(element.properties.begin(), element.properties.end(),
                                   [](const PlyLayout::Property& p) { return !p.count_type.empty(); });
    if (!lists) {
      if (!take(nullptr, element.count * layout.smallest_record(element))) throw ends();
      continue;
    }
    for (long long item = 0; item < element.count; ++item)
      for (const PlyLayout::Property& property : element.properties) {
        if (property.count_type.empty()) {
          if (!take(nullptr, ply_type_size(property.type))) throw ends();
          continue;
        }
        const long long length = list_length(property.count_type);
        if (length == -1) throw ends();
        if (length < 0 || length > longest_list)
          throw malformed(path, "PLY", "item " + std::to_string(item + 1) + " of its " + plural(element.name) +
                                           " holds a list of " +
                                           (length < 0 ? std::string("negative length") : std::to_string(length) + " values") +
                                           " (" + std::to_string(longest_list) + " at most)");
        if (!take(nullptr, length * ply_type_size(property.type))) throw ends();
      }
  }
}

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
    if (layout.encoding == PlyLayout::Encoding::Ascii) {
      check_text(path, ext);
      check_ascii_ply_data(path, layout);
    } else {
      check_binary_ply_data(path, layout);
    }
    return;
  }
  if (ext == ".off") check_off(path, false);
  if (ext == ".stl" && classify_stl(path).binary) return;  // binary: validation after reading sees it
  check_text(path, ext);
}

}  // namespace rilievo
