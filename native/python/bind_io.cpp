// Reading meshes and height maps, for Python (their writers sit with make_printable).
#include "convert.hpp"

#include <rilievo/mesh_io.hpp>
#include <rilievo/printable.hpp>

#include <pybind11/stl.h>

#include <algorithm>

using namespace rilievo;
using namespace rilievo::python;

void bind_io(py::module_& module) {
  module.def(
      "read_mesh",
      [](const std::string& path) {
        Mesh mesh;
        {
          py::gil_scoped_release unlocked;
          mesh = read_mesh(path);
        }
        py::array_t<std::int32_t> faces({mesh.faces.rows(), Eigen::Index(3)});
        std::copy(mesh.faces.data(), mesh.faces.data() + mesh.faces.size(), faces.mutable_data());
        return py::make_tuple(rows_of(mesh.vertices), faces);
      },
      py::arg("path"),
      R"(Read a triangle mesh (.obj, .ply, .off, .stl): (vertices float64 (n, 3), faces int32 (m, 3)).

Polygons are triangulated; vertex order is kept. Raises ValueError when the file is missing,
unreadable, of an unknown kind, or empty.)");

  module.def(
      "read_height_map",
      [](const std::string& path) {
        HeightMap map;
        {
          py::gil_scoped_release unlocked;
          map = read_height_map(path);
        }
        py::array_t<std::uint16_t> pixels({map.height, map.width});
        std::copy(map.pixels.begin(), map.pixels.end(), pixels.mutable_data());
        return pixels;
      },
      py::arg("path"),
      R"(Read a height map (a grayscale PNG, as write_height_map writes): uint16 (rows, columns), rows
from the top. 8-bit images are scaled to the full 16-bit range. Raises ValueError for a missing,
damaged or non-grayscale file.)");
}
