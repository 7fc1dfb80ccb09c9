// The mesh operators the engine solves with, for Python and for the tests against other
// implementations of them.
#include "convert.hpp"

#include <rilievo/laplacian.hpp>

#include <cstdint>
#include <type_traits>
#include <vector>

using namespace rilievo;
using namespace rilievo::python;

void bind_operators(py::module_& module) {
  module.def(
      "intrinsic_laplacian",
      [](const VertexArray& vertices, const FaceArray& faces, double mollify_factor) {
        const Mesh mesh = mesh_from(vertices, faces);
        Laplacian laplacian;
        {
          py::gil_scoped_release unlocked;
          laplacian = intrinsic_laplacian(mesh.vertices, mesh.faces, mollify_factor);
        }
        // Compressed columns (scipy.sparse.csc_matrix((data, indices, indptr)) takes them as they are).
        const Eigen::SparseMatrix<double>& k = laplacian.stiffness;
        std::vector<double> values;
        std::vector<std::int64_t> rows, starts;
        for (Eigen::Index column = 0; column < k.outerSize(); ++column) {
          starts.push_back(static_cast<std::int64_t>(values.size()));
          for (Eigen::SparseMatrix<double>::InnerIterator entry(k, column); entry; ++entry)
            values.push_back(entry.value()), rows.push_back(entry.row());
        }
        starts.push_back(static_cast<std::int64_t>(values.size()));
        const auto array = [](const auto& v) {
          using Value = typename std::decay_t<decltype(v)>::value_type;
          return py::array_t<Value>(static_cast<py::ssize_t>(v.size()), v.data());
        };
        const std::vector<double> mass(laplacian.mass.data(), laplacian.mass.data() + laplacian.mass.size());
        py::dict result;
        result["stiffness"] = py::make_tuple(array(values), array(rows), array(starts));
        result["mass"] = array(mass);
        result["flips"] = laplacian.flips;
        result["mollified"] = laplacian.mollified;
        return result;
      },
      py::arg("vertices"), py::arg("faces"), py::arg("mollify_factor") = 1e-5,
      R"(The intrinsic Delaunay Laplacian on the tufted cover (Sharp & Crane 2020) of a triangle mesh,
any mesh (non-manifold, split at seams, needles): a dict with 'stiffness' as compressed columns
(data, indices, indptr) of the n × n positive semi-definite matrix (rows summing to 0), 'mass'
float64 (n,) lumped areas, 'flips' (the intrinsic edge flips made) and 'mollified' (the length
added to every edge). Raises ValueError for a wrong shape, an index out of range, a non-finite
coordinate or a non-positive mollify_factor.)");
}
