// make_relief, ReliefSolver and the report, for Python.
#include "convert.hpp"

#include <rilievo/printable.hpp>
#include <rilievo/report.hpp>
#include <rilievo/resources.hpp>

#include <pybind11/stl.h>

using namespace rilievo;
using namespace rilievo::python;

namespace {

Measure measured(bool measure) { return measure ? Measure::Quality : Measure::ReliefOnly; }

// A re-solve of `solver` with the `progress` and `cancel` keywords listening, and then the relief.
template <typename Resolve>
py::dict resolved(ReliefSolver& solver, py::kwargs& options, Resolve&& resolve) {
  const StageObserver observer(options);
  if (!options.empty()) throw InputError("a re-solve takes progress and cancel as keywords, nothing else");
  struct Listening {  // the observer hears this re-solve only
    ReliefSolver& solver;
    ~Listening() { solver.set_progress({}); }
  };
  run_released(observer, [&](const ProgressFn& progress) {
    solver.set_progress(progress);
    const Listening until_done{solver};
    resolve();
  });
  return to_python(solver.relief());
}

// make_relief's run on `mesh`, the keywords read and the GIL released around it.
Relief relief_of(const Mesh& mesh, const py::object& handles, py::kwargs& options) {
  const StageObserver observer(options);
  const ReliefParams params = run_parameters_from(options, false).relief;
  const std::optional<HandleSets> given = handles_from(handles);
  Relief relief;
  run_released(observer, [&](const ProgressFn& progress) { relief = make_relief(mesh, params, given, progress); });
  return relief;
}

}  // namespace

void bind_relief(py::module_& module) {
  module.def(
      "make_relief",
      [](VertexArray vertices, FaceArray faces, py::object handles, py::kwargs options) {
        return to_python(relief_of(mesh_from(vertices, faces), handles, options));
      },
      py::arg("vertices"), py::arg("faces"), py::arg("handles") = py::none(),
      R"(Make a relief of a triangle mesh.

vertices: float64 (n, 3); faces: int (m, 3); handles: None, or a dict of vertex-index lists
('back', 'attaching', 'connection') to use instead of selecting them. Keyword parameters: the
relief's of parameters() (view, up, alpha, beta, ...; None leaves one unset); progress (progress(stage, seconds): each stage as it
starts, seconds None, and ends) and cancel (a threading.Event: the run stops at the next stage
boundary once it is set, raising Cancelled). Returns a dict: vertices (n, 3), located (the initial
location, before deformation), depth (n,), handles (int32 arrays) and report (the CLI's JSON
report as a dict). Raises ValueError for bad input, MemoryError when memory runs out,
RuntimeError naming the stage that failed, Cancelled when cancel was set.)");

  module.def(
      "make_relief",
      [](const py::list& meshes, py::object handles, py::kwargs options) {
        std::vector<Mesh> parts;
        std::vector<Eigen::Index> counts;
        for (const py::handle& item : meshes) {
          const auto pair = item.cast<std::pair<VertexArray, FaceArray>>();
          parts.push_back(mesh_from(pair.first, pair.second));
          counts.push_back(parts.back().vertices.rows());
        }
        if (parts.empty()) throw InputError("make_relief needs at least one (vertices, faces) pair");
        const Relief relief = relief_of(join_meshes(parts), handles, options);
        py::dict result = to_python(relief);
        py::list each;
        for (const Vertices& vertices : split_vertices(relief.vertices, counts)) each.append(rows_of(vertices));
        result["meshes"] = each;
        return result;
      },
      py::arg("meshes"), py::arg("handles") = py::none(),
      R"(Make one relief of several triangle meshes (a scene's objects): as make_relief(vertices,
faces) of the meshes joined, their vertices in turn, so handles name the joined vertices. meshes:
a list of (vertices, faces) pairs. Returns what make_relief returns, for the meshes joined, and
meshes: each mesh's relief vertices in turn.)");

  module.def(
      "estimate",
      [](VertexArray vertices, FaceArray faces, bool inspect, py::kwargs options) {
        const Mesh mesh = mesh_from(vertices, faces);
        // make_printable's keywords too: with base_mm, the solid's memory and time are in it.
        const RunParameters run = run_parameters_from(options, true);
        InputSummary summary;
        RunEstimate estimate;
        double limit = run.relief.solve.memory_limit_bytes;
        {
          py::gil_scoped_release unlocked;
          if (inspect) summary = inspect_input(mesh, run.relief);
          estimate = run.print.base_mm > 0.0 ? estimate_printable(mesh, run.relief, run.print)
                                             : estimate_run(mesh.vertices.rows());
          if (!(limit > 0.0)) limit = available_memory_bytes();
        }
        nlohmann::json dry_run = {{"estimate", estimate_json(estimate, limit)}};
        if (inspect) dry_run["input"] = input_json(summary);
        return py::module_::import("json").attr("loads")(dry_run.dump());
      },
      py::arg("vertices"), py::arg("faces"), py::kw_only(), py::arg("inspect") = true,
      "What make_relief, or with make_printable's keywords make_printable, would start from and need, without "
      "running it (the CLI's --dry-run): a dict of input (counts, parts, welded vertices, depth extent, hygiene; "
      "left out with inspect=False, which skips reading the mesh) and estimate (vertices, peak_bytes, seconds on a "
      "machine like the benchmark's, memory_limit_bytes, fits; with base_mm, solid: the solid's own peak_bytes and "
      "seconds, and for kept undercuts resolution_mm, area_mm2, faces_voxelized and finest_resolution_mm, the finest "
      "that fits). Raises ValueError for what a run would refuse.");

  module.def("parameters", &parameters_to_python,
             "The parameter table: a dict per parameter (name, kind, scope, label, symbol, group, unit, help, "
             "minimum, maximum, minimum_open, choices, unset, property, for_artists, advanced, cli, default, artist_default). "
             "make_relief takes the relief's as keywords, make_printable the print's too.");

  py::class_<ReliefSolver>(module, "ReliefSolver",
                           "A relief that keeps its factorization: a change of beta re-solves without refactoring. Takes "
                           "make_relief's arguments; progress and cancel follow the first run, and each re-solve "
                           "takes its own.")
      .def(py::init([](VertexArray vertices, FaceArray faces, py::object handles, py::kwargs options) {
             const Mesh mesh = mesh_from(vertices, faces);
             const StageObserver observer(options);
             const ReliefParams params = run_parameters_from(options, false).relief;
             const std::optional<HandleSets> given = handles_from(handles);
             std::unique_ptr<ReliefSolver> solver;
             run_released(observer, [&](const ProgressFn& progress) {
               solver = std::make_unique<ReliefSolver>(mesh, params, given, progress);
               solver->set_progress({});  // the observer heard the first run; re-solves are quick and silent
             });
             return solver;
           }),
           py::arg("vertices"), py::arg("faces"), py::arg("handles") = py::none())
      .def("relief", [](const ReliefSolver& solver) { return to_python(solver.relief()); })
      .def(
          "resolve_beta",
          [](ReliefSolver& solver, std::optional<double> beta, bool measure, py::kwargs options) {
            return resolved(solver, options, [&] { solver.resolve_beta(beta, measured(measure)); });
          },
          py::arg("beta") = py::none(), py::arg("measure") = true,
          "Re-solve for another beta (None = auto) with the kept factorization. measure=False leaves the "
          "quality figures for measure_quality().")
      .def(
          "resolve_alpha",
          [](ReliefSolver& solver, double alpha, std::optional<double> beta, bool measure, py::kwargs options) {
            return resolved(solver, options, [&] { solver.resolve_alpha(alpha, beta, measured(measure)); });
          },
          py::arg("alpha"), py::arg("beta") = py::none(), py::arg("measure") = true,
          "Re-solve for another alpha (and beta) with the same handles and the kept factorization. "
          "measure=False leaves the quality figures for measure_quality().")
      .def(
          "resolve_handles",
          [](ReliefSolver& solver, const py::object& handles, bool measure, py::kwargs options) {
            const std::optional<HandleSets> given = handles_from(handles);
            if (!given) throw py::value_error("handles must be a dict of vertex-index lists");
            return resolved(solver, options, [&] { solver.resolve_handles(*given, measured(measure)); });
          },
          py::arg("handles"), py::arg("measure") = true,
          "Re-solve with edited handle sets (a dict like make_relief's), keeping alpha and beta: a few "
          "handles added or removed update a kept factorization instead of factoring again. The depth fit "
          "starts at the dict's 'depth_fit_start' if given, else where the relief it edits was made "
          "(report['solve']['depth_fit_start'] says where; make_relief given it makes the same relief).")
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
      .def_property_readonly("factorizations", &ReliefSolver::factorizations)
      .def_property_readonly("memory_bytes", &ReliefSolver::memory_bytes,
                             "What the solver keeps in memory, in bytes: its factorizations and analysis (CHOLMOD's "
                             "own sizes), the system and the mesh-sized arrays kept for re-solves.");
}
