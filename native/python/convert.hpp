#pragma once
// NumPy and Python values to the core's types and back, shared by the binding files.
#include <rilievo/relief.hpp>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <optional>
#include <vector>

namespace rilievo::python {

namespace py = pybind11;

using VertexArray = py::array_t<double, py::array::c_style | py::array::forcecast>;
using FaceArray = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>;

// float64 (n, 3) and int (m, 3); InputError (ValueError) for a wrong shape or a missing vertex.
Mesh mesh_from(const VertexArray& vertices, const FaceArray& faces);
// None, or a dict of index lists: 'back', 'attaching', 'connection'.
std::optional<HandleSets> handles_from(const py::object& handles);
// The relief's keyword parameters (view, up, alpha, beta, ...); InputError for an unknown one.
ReliefParams params_from(const py::dict& options);
py::array_t<std::int32_t> indices(const std::vector<int>& values);
py::array_t<double> rows_of(const Vertices& vertices);  // (n, 3) float64
// vertices, located, depth, handles and the report as a dict.
py::dict to_python(const Relief& relief);

}  // namespace rilievo::python
