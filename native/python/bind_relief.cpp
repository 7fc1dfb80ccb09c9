// make_relief, ReliefSolver and the report, for Python.
#include <rilievo/relief.hpp>
#include <rilievo/report.hpp>

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <optional>
#include <string>

namespace py = pybind11;
using namespace rilievo;

namespace {

Mesh mesh_from(const py::array_t<double, py::array::c_style | py::array::forcecast>& vertices,
               const py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>& faces) {
  if (vertices.ndim() != 2 || vertices.shape(1) != 3) throw InputError("vertices must be an array of shape (n, 3)");
  if (faces.ndim() != 2 || faces.shape(1) != 3) throw InputError("faces must be an array of shape (m, 3)");
  Mesh mesh;
  mesh.vertices = Eigen::Map<const Vertices>(vertices.data(), vertices.shape(0), 3);
  mesh.faces.resize(faces.shape(0), 3);
  const auto f = faces.unchecked<2>();
  for (py::ssize_t i = 0; i < faces.shape(0); ++i)
    for (int k = 0; k < 3; ++k) {
      const std::int64_t v = f(i, k);
      if (v < 0 || v >= vertices.shape(0))
        throw InputError("face " + std::to_string(i) + " names vertex " + std::to_string(v) + ", which does not exist");
      mesh.faces(i, k) = static_cast<int>(v);
    }
  return mesh;
}

std::optional<HandleSets> handles_from(const py::object& handles) {
  if (handles.is_none()) return std::nullopt;
  const py::dict sets = handles.cast<py::dict>();
  HandleSets result;
  const auto read = [&](const char* name, std::vector<int>& into) {
    if (sets.contains(name)) into = sets[name].cast<std::vector<int>>();
  };
  read("back", result.back);
  read("attaching", result.attaching);
  read("connection", result.connection);
  return result;
}

ReliefParams params_from(const py::kwargs& options) {
  ReliefParams p;
  for (const auto& [key_object, value] : options) {
    const std::string key = key_object.cast<std::string>();
    const auto vector = [&] {
      const auto v = value.cast<std::vector<double>>();
      if (v.size() != 3) throw InputError(key + " must have three components");
      return Eigen::Vector3d(v[0], v[1], v[2]);
    };
    if (key == "view") p.frame.view = vector();
    else if (key == "up") { if (!value.is_none()) p.frame.up = vector(); }
    else if (key == "alpha") p.locate.alpha = value.cast<double>();
    else if (key == "beta") { if (!value.is_none()) p.enhance.beta = value.cast<double>(); }
    else if (key == "t") p.attach.t = value.cast<double>();
    else if (key == "theta") p.back_handles.theta_deg = value.cast<double>();
    else if (key == "vd") p.back_handles.vd = value.cast<double>();
    else if (key == "grid") p.back_handles.grid = value.cast<int>();
    else if (key == "groups") p.attach.groups = value.cast<int>();
    else if (key == "epsilon") { if (!value.is_none()) p.connect.epsilon = value.cast<double>(); }
    else if (key == "connect") p.connect.enabled = value.cast<bool>();
    else if (key == "method") p.method = parse_method(value.cast<std::string>());
    else if (key == "frame") {
      const auto frame = value.cast<std::string>();
      if (frame != "relief" && frame != "input") throw InputError("frame must be relief or input");
      p.output_frame = frame == "relief" ? OutputFrame::Relief : OutputFrame::Input;
    } else if (key == "detail_limit") p.enhance.detail_limit = value.cast<double>();
    else if (key == "gradient_weight") p.solve.gradient_weight = value.cast<double>();
    else if (key == "smoothing") p.enhance.smoothing_iterations = value.cast<int>();
    else throw InputError("unknown parameter '" + key + "'");
  }
  validate_params(p);
  return p;
}

py::array_t<std::int32_t> indices(const std::vector<int>& values) {
  py::array_t<std::int32_t> array(static_cast<py::ssize_t>(values.size()));
  std::copy(values.begin(), values.end(), array.mutable_data());
  return array;
}

py::dict to_python(const Relief& relief) {
  py::dict result;
  result["vertices"] = py::array_t<double>({relief.vertices.rows(), Eigen::Index(3)}, relief.vertices.data());
  result["located"] = py::array_t<double>({relief.located.rows(), Eigen::Index(3)}, relief.located.data());
  result["depth"] = py::array_t<double>(relief.depth.size(), relief.depth.data());
  py::dict handles;
  handles["back"] = indices(relief.handles.back);
  handles["attaching"] = indices(relief.handles.attaching);
  handles["connection"] = indices(relief.handles.connection);
  result["handles"] = handles;
  result["report"] = py::module_::import("json").attr("loads")(report_json(relief).dump());
  return result;
}

}  // namespace

void bind_relief(py::module_& module) {
  module.def(
      "make_relief",
      [](py::array_t<double, py::array::c_style | py::array::forcecast> vertices,
         py::array_t<std::int64_t, py::array::c_style | py::array::forcecast> faces, py::object handles,
         py::kwargs options) {
        const Mesh mesh = mesh_from(vertices, faces);
        const ReliefParams params = params_from(options);
        const std::optional<HandleSets> given = handles_from(handles);
        Relief relief;
        {
          py::gil_scoped_release unlocked;
          relief = make_relief(mesh, params, given);
        }
        return to_python(relief);
      },
      py::arg("vertices"), py::arg("faces"), py::arg("handles") = py::none(),
      R"(Make a relief of a triangle mesh.

vertices: float64 (n, 3); faces: int (m, 3); handles: None, or a dict of vertex-index lists
('back', 'attaching', 'connection') to use instead of selecting them. Keyword parameters: view,
up, alpha, beta (None = auto), t, theta, vd, grid, groups, epsilon, connect, method, frame,
detail_limit, gradient_weight, smoothing. Returns a dict: vertices (n, 3), located (the initial
location, before deformation), depth (n,), handles (int32 arrays) and report (the CLI's JSON
report as a dict). Raises ValueError for bad input, RuntimeError when the solve fails.)");

  py::class_<ReliefSolver>(module, "ReliefSolver",
                           "A relief that keeps its factorization: a change of beta re-solves without refactoring.")
      .def(py::init([](py::array_t<double, py::array::c_style | py::array::forcecast> vertices,
                       py::array_t<std::int64_t, py::array::c_style | py::array::forcecast> faces, py::object handles,
                       py::kwargs options) {
             const Mesh mesh = mesh_from(vertices, faces);
             const ReliefParams params = params_from(options);
             const std::optional<HandleSets> given = handles_from(handles);
             py::gil_scoped_release unlocked;
             return std::make_unique<ReliefSolver>(mesh, params, given);
           }),
           py::arg("vertices"), py::arg("faces"), py::arg("handles") = py::none())
      .def("relief", [](const ReliefSolver& solver) { return to_python(solver.relief()); })
      .def(
          "resolve_beta",
          [](ReliefSolver& solver, std::optional<double> beta) {
            {
              py::gil_scoped_release unlocked;
              solver.resolve_beta(beta);
            }
            return to_python(solver.relief());
          },
          py::arg("beta") = py::none(), "Re-solve for another beta (None = auto) with the kept factorization.")
      .def(
          "resolve_alpha",
          [](ReliefSolver& solver, double alpha, std::optional<double> beta) {
            {
              py::gil_scoped_release unlocked;
              solver.resolve_alpha(alpha, beta);
            }
            return to_python(solver.relief());
          },
          py::arg("alpha"), py::arg("beta") = py::none(),
          "Re-solve for another alpha (and beta) with the same handles and the kept factorization.")
      .def_property_readonly("factorizations", &ReliefSolver::factorizations);
}
