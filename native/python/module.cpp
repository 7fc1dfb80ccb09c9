// _rilievo: the Python face of the core. NumPy in and out; the GIL is released while the core
// works; InputError becomes ValueError, OutOfMemoryError MemoryError, Cancelled _rilievo.Cancelled
// and any other std::runtime_error RuntimeError, each with the message the CLI prints.
#include <rilievo/errors.hpp>

#include <pybind11/pybind11.h>

namespace py = pybind11;

void bind_relief(py::module_& module);
void bind_printable(py::module_& module);
void bind_io(py::module_& module);
void bind_operators(py::module_& module);

PYBIND11_MODULE(_rilievo, module) {
  module.doc() = "Rilievo's relief engine: turn a triangle mesh into a high relief.";
  py::register_exception<rilievo::Cancelled>(module, "Cancelled");
  py::register_exception_translator([](std::exception_ptr raised) {
    try {
      if (raised) std::rethrow_exception(raised);
    } catch (const rilievo::OutOfMemoryError& error) {
      PyErr_SetString(PyExc_MemoryError, error.what());
    }
  });
  bind_relief(module);
  bind_printable(module);
  bind_io(module);
  bind_operators(module);
}
