#pragma once
// What the mesh file checks share: a header's counts parsed and held against the file, and the
// one-line messages that name the file, the element and the count.
#include <rilievo/mesh.hpp>

#include <string>

namespace rilievo {

constexpr long long largest_index = 2147483647;  // a mesh index is an int
constexpr long long longest_list = 1000;         // values in one PLY list, corners of one OFF face

long long file_bytes(const std::string& path);

// "'<path>' is not a valid <format> file: <why>".
InputError malformed(const std::string& path, const std::string& format, const std::string& why);

// "vertices", "faces", or "'<name>' elements": how a header's element reads in a message.
std::string plural(const std::string& element);

// A count as a header writes it: digits only, within 64 bits and within what a mesh index holds.
long long parse_count(const std::string& word, const std::string& path, const std::string& format,
                      const std::string& element);

// Refuses `count` records of at least `record` bytes each when they need more than `left` bytes.
void check_fits(long long count, long long record, long long left, const std::string& path,
                const std::string& format, const std::string& element);

}  // namespace rilievo
