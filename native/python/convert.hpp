#pragma once
// NumPy and Python values to the core's types and back, shared by the binding files.
#include <rilievo/parameters.hpp>
#include <rilievo/relief.hpp>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <memory>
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
// The keyword parameters, each by its name in the table (rilievo/parameters.hpp), None for unset;
// the print's too when `printing`. InputError for an unknown one or a value out of range.
RunParameters run_parameters_from(const py::dict& options, bool printing);
// The table, a dict per parameter: what the add-on builds its properties from.
py::list parameters_to_python();
py::array_t<std::int32_t> indices(const std::vector<int>& values);

// A run's `progress` and `cancel` keywords, taken out of the options: progress(stage, seconds)
// hears each stage start (seconds None) and end; the run stops at the next stage boundary once
// cancel.is_set() (a threading.Event) is true. Both are called from the thread running the
// engine, with the GIL taken for them. An exception the callable raises cancels the run and is
// raised again in its place (raise_if_failed).
class StageObserver {
 public:
  explicit StageObserver(py::dict& options);
  ProgressFn progress() const;  // empty when neither keyword was given
  void raise_if_failed() const;  // the callable's own exception, if it raised one

 private:
  struct Callbacks;
  std::shared_ptr<Callbacks> callbacks_;
};

// Runs `work` with the GIL released and `observer` listening: a cancelled run raises the
// callable's own exception when it raised one.
template <typename Work>
void run_released(const StageObserver& observer, Work&& work) {
  try {
    py::gil_scoped_release unlocked;
    work(observer.progress());
  } catch (const Cancelled&) {
    observer.raise_if_failed();
    throw;
  }
}
py::array_t<double> rows_of(const Vertices& vertices);  // (n, 3) float64
// vertices, located, depth, handles and the report as a dict.
py::dict to_python(const Relief& relief);

}  // namespace rilievo::python
