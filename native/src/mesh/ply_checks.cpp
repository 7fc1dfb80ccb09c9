#include "mesh/ply_checks.hpp"

#include "mesh/file_claims.hpp"

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <vector>

namespace rilievo {

namespace {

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

// The fewest bytes one record of `element` can take in the file.
long long smallest_record(const PlyLayout& layout, const PlyLayout::Element& element) {
  long long bytes = 0;
  for (const PlyLayout::Property& property : element.properties)
    bytes += layout.encoding == PlyLayout::Encoding::Ascii
                 ? 2
                 : ply_type_size(property.count_type.empty() ? property.type : property.count_type);
  return bytes;
}

}  // namespace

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
      // OpenMesh takes what follows the keyword on its line as the first data.
      if (!rest.empty()) throw bad("its end_header line holds more than end_header");
      if (!vertex_xyz.empty() && vertex_xyz.size() < 3) throw bad("its vertices lack x, y or z");
      layout.body = read;
      // Each count against what the bytes after the header can hold, the elements taken in order.
      long long left = file_bytes(path) - layout.body + (layout.encoding == PlyLayout::Encoding::Ascii ? 1 : 0);
      for (const PlyLayout::Element& declared : layout.elements) {
        const long long record = smallest_record(layout, declared);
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

namespace {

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
      if (!take(nullptr, element.count * smallest_record(layout, element))) throw ends();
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

}  // namespace

void check_ply_data(const std::string& path, const PlyLayout& layout) {
  if (layout.encoding == PlyLayout::Encoding::Ascii) check_ascii_ply_data(path, layout);
  else check_binary_ply_data(path, layout);
}

}  // namespace rilievo
