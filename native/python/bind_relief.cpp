// make_relief, ReliefSolver and the report, for Python.
#include "convert.hpp"

#include <pybind11/stl.h>

using namespace rilievo;
using namespace rilievo::python;

namespace {

Measure measured(bool measure) { return measure ? Measure::Quality : Measure::ReliefOnly; }

}  // namespace

void bind_relief(py::module_& module) {
  module.def(
      "make_relief",
      [](VertexArray vertices, FaceArray faces, py::object handles, py::kwargs options) {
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
      .def(py::init([](VertexArray vertices, FaceArray faces, py::object handles, py::kwargs options) {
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
          [](ReliefSolver& solver, std::optional<double> beta, bool measure) {
            {
              py::gil_scoped_release unlocked;
              solver.resolve_beta(beta, measured(measure));
            }
            return to_python(solver.relief());
          },
          py::arg("beta") = py::none(), py::arg("measure") = true,
          "Re-solve for another beta (None = auto) with the kept factorization. measure=False leaves the "
          "quality figures for measure_quality().")
      .def(
          "resolve_alpha",
          [](ReliefSolver& solver, double alpha, std::optional<double> beta, bool measure) {
            {
              py::gil_scoped_release unlocked;
              solver.resolve_alpha(alpha, beta, measured(measure));
            }
            return to_python(solver.relief());
          },
          py::arg("alpha"), py::arg("beta") = py::none(), py::arg("measure") = true,
          "Re-solve for another alpha (and beta) with the same handles and the kept factorization. "
          "measure=False leaves the quality figures for measure_quality().")
      .def(
          "resolve_handles",
          [](ReliefSolver& solver, const py::object& handles, bool measure) {
            const std::optional<HandleSets> given = handles_from(handles);
            if (!given) throw py::value_error("handles must be a dict of vertex-index lists");
            {
              py::gil_scoped_release unlocked;
              solver.resolve_handles(*given, measured(measure));
            }
            return to_python(solver.relief());
          },
          py::arg("handles"), py::arg("measure") = true,
          "Re-solve with edited handle sets (a dict like make_relief's), keeping alpha and beta: a few "
          "handles added or removed update a kept factorization instead of factoring again.")
      .def(
          "measure_quality",
          [](ReliefSolver& solver) {
            {
              py::gil_scoped_release unlocked;
              solver.measure_quality();
            }
            return to_python(solver.relief());
          },
          "The quality figures of the current relief, when its re-solve was told measure=False.")
      .def_property_readonly("factorizations", &ReliefSolver::factorizations);
}
