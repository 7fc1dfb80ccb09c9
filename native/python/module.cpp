// _rilievo: the Python face of the core. NumPy in and out; the GIL is released while the core
// works; InputError becomes ValueError and std::runtime_error RuntimeError (pybind11's own
// translations), with the message the CLI prints.
#include <pybind11/pybind11.h>

namespace py = pybind11;

void bind_relief(py::module_& module);
void bind_printable(py::module_& module);
void bind_io(py::module_& module);

PYBIND11_MODULE(_rilievo, module) {
  module.doc() = "Rilievo's relief engine: turn a triangle mesh into a high relief.";
  bind_relief(module);
  bind_printable(module);
  bind_io(module);
}
