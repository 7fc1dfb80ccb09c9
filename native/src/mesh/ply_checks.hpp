#pragma once
// PLY files checked before OpenMesh reads them: the header line by line as the format defines it,
// each element's count held against the bytes after the header, and then every value (ASCII) or
// record (binary) against its property's type and the file's end.
#include <string>
#include <vector>

namespace rilievo {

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

};

// Throws InputError for a header that is not one PLY defines or whose counts cannot be true.
PlyLayout read_ply_header(const std::string& path);

// The data after the header, as OpenMesh will read it; throws InputError naming what is wrong.
void check_ply_data(const std::string& path, const PlyLayout& layout);

}  // namespace rilievo
