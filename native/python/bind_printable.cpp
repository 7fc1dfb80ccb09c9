// make_printable and the writers of its outputs, for Python.
#include "convert.hpp"

#include <rilievo/mesh_io.hpp>
#include <rilievo/printable.hpp>

#include <pybind11/stl.h>

using namespace rilievo;
using namespace rilievo::python;

void bind_printable(py::module_& module) {
  module.def(
      "make_printable",
      [](VertexArray vertices, FaceArray faces, py::object handles, py::kwargs options) {
        const Mesh mesh = mesh_from(vertices, faces);
        py::dict relief_options(options);
        const StageObserver observer(relief_options);
        const RunParameters run = run_parameters_from(relief_options, true);
        const ReliefParams& params = run.relief;
        const PrintParams& print = run.print;
        const std::optional<HandleSets> given = handles_from(handles);
        Printable made;
        run_released(observer,
                     [&](const ProgressFn& progress) { made = make_printable(mesh, params, print, given, progress); });
        py::dict result = to_python(made.result);
        result["relief"] = rows_of(made.relief.vertices);
        result["solid_vertices"] = rows_of(made.solid.vertices);
        py::array_t<std::int32_t> solid_faces({made.solid.faces.rows(), Eigen::Index(3)});
        std::copy(made.solid.faces.data(), made.solid.faces.data() + made.solid.faces.size(), solid_faces.mutable_data());
        result["solid_faces"] = solid_faces;
        py::array_t<std::uint16_t> map({made.height_map.height, made.height_map.width});
        std::copy(made.height_map.pixels.begin(), made.height_map.pixels.end(), map.mutable_data());
        result["height_map"] = map;
        result["report"]["print"] = py::module_::import("json").attr("loads")(print_report(made, print).dump());
        return result;
      },
      py::arg("vertices"), py::arg("faces"), py::arg("handles") = py::none(),
      R"(Make a relief ready to print or mill.

Keyword parameters: those of make_relief (progress and cancel too), and depth (the relief's exact height above the plane:
mm with a size, else input units), width_mm, height_mm, base_mm, margin_mm, outline
('rectangle' or 'silhouette'), dpi or samples, undercuts ('keep': the relief itself, overhangs
and all; 'fill': its front filled down to the plane) and resolution_mm. Returns make_relief's dict (its vertices in input
units) and relief (n, 3: millimetres, relief frame, exact depth), solid_vertices and solid_faces
(the relief fused with its plate; empty without base_mm), height_map (uint16, rows from the top),
and report['print'].)");

  module.def(
      "write_mesh",
      [](const std::string& path, VertexArray vertices, FaceArray faces) {
        const Mesh mesh = mesh_from(vertices, faces);
        py::gil_scoped_release unlocked;
        write_mesh_atomic(path, mesh);
      },
      py::arg("path"), py::arg("vertices"), py::arg("faces"),
      "Write a triangle mesh (.stl binary, .obj, .ply, .off) atomically: no partial file on failure.");

  module.def(
      "write_solid",
      [](const std::string& path, VertexArray vertices, FaceArray faces) {
        const Mesh mesh = mesh_from(vertices, faces);
        py::gil_scoped_release unlocked;
        write_solid_atomic(path, mesh);
      },
      py::arg("path"), py::arg("vertices"), py::arg("faces"),
      "Write a solid (.3mf in millimetres, one object; or as write_mesh writes) atomically: no partial file on failure.");

  module.def(
      "write_height_map",
      [](const std::string& path, py::array_t<std::uint16_t, py::array::c_style | py::array::forcecast> pixels) {
        if (pixels.ndim() != 2) throw InputError("a height map is a 2-D uint16 array");
        HeightMap map;
        map.height = static_cast<int>(pixels.shape(0));
        map.width = static_cast<int>(pixels.shape(1));
        map.pixels.assign(pixels.data(), pixels.data() + pixels.size());
        py::gil_scoped_release unlocked;
        write_height_map(path, map);
      },
      py::arg("path"), py::arg("pixels"), "Write a 16-bit grayscale PNG atomically.");
}
