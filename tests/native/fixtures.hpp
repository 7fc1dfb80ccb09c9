#pragma once
// What many native tests start from: the view along −z, and a test's name from the file name of
// the shared mesh it runs on.
#include <rilievo/params.hpp>

#include <cctype>
#include <string>

namespace rilievo::testing {

inline ReliefParams along_minus_z() {
  ReliefParams params;
  params.frame.view = {0, 0, -1};
  return params;
}

// GoogleTest's names take letters, digits and underscores only: "truck.obj" becomes truck_obj.
inline std::string test_name_of(std::string file) {
  for (char& c : file)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return file;
}

}  // namespace rilievo::testing
