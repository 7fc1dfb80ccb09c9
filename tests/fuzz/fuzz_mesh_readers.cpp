// libFuzzer: any bytes as a mesh file of each format Rilievo reads. The first byte picks the
// format; the rest is the file. A reader may refuse (InputError) but must not crash, hang or
// hand back a mesh that fails validation.
#include <rilievo/mesh_io.hpp>

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  static const char* extensions[] = {".obj", ".ply", ".off", ".stl"};
  static const std::string folder = [] {
    char pattern[] = "/tmp/rilievo_fuzz_XXXXXX";
    const char* made = mkdtemp(pattern);
    return std::string(made ? made : "/tmp");
  }();
  const std::string path = folder + "/input" + extensions[data[0] % 4];
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(data + 1), static_cast<std::streamsize>(size - 1));
  try {
    const rilievo::Mesh mesh = rilievo::read_mesh(path);
    rilievo::validate_mesh(mesh);  // what the reader returns is always a valid mesh
  } catch (const rilievo::InputError&) {
  }
  std::remove(path.c_str());
  return 0;
}
