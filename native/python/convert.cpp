// NumPy and Python values to the core's types and back, shared by the binding files.
#include "convert.hpp"

#include <rilievo/report.hpp>

#include <pybind11/stl.h>

namespace rilievo::python {

Mesh mesh_from(const VertexArray& vertices, const FaceArray& faces) {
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

ReliefParams params_from(const py::dict& options) {
  ReliefParams p;
  for (const auto& option : options) {
    const std::string key = option.first.cast<std::string>();
    const py::handle value = option.second;  // named, not bound: lambdas capture it (clang 14)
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

struct StageObserver::Callbacks {
  py::object progress, cancel;
  std::optional<py::error_already_set> failure;

  // Held by the engine's copies of the callback, which may go on a thread without the GIL.
  ~Callbacks() {
    py::gil_scoped_acquire locked;
    failure.reset();
    progress = py::object();
    cancel = py::object();
  }
};

StageObserver::StageObserver(py::dict& options) {
  const auto take = [&](const char* key) {
    py::object value = py::none();
    if (options.contains(key)) {
      value = options[key];
      PyDict_DelItemString(options.ptr(), key);
    }
    return value;
  };
  py::object progress = take("progress"), cancel = take("cancel");
  if (progress.is_none() && cancel.is_none()) return;
  if (!progress.is_none() && !PyCallable_Check(progress.ptr()))
    throw InputError("progress must be callable as progress(stage, seconds)");
  if (!cancel.is_none() && !py::hasattr(cancel, "is_set"))
    throw InputError("cancel must have is_set() (a threading.Event)");
  callbacks_ = std::make_shared<Callbacks>();
  callbacks_->progress = std::move(progress);
  callbacks_->cancel = std::move(cancel);
}

ProgressFn StageObserver::progress() const {
  if (!callbacks_) return {};
  return [callbacks = callbacks_](const StageEvent& event) {
    py::gil_scoped_acquire locked;
    try {
      if (!callbacks->progress.is_none())
        callbacks->progress(event.stage, event.seconds ? py::cast(*event.seconds) : py::none());
      return callbacks->cancel.is_none() || !callbacks->cancel.attr("is_set")().cast<bool>();
    } catch (py::error_already_set& error) {
      callbacks->failure.emplace(std::move(error));
      return false;
    }
  };
}

void StageObserver::raise_if_failed() const {
  if (callbacks_ && callbacks_->failure) {
    py::error_already_set failure = std::move(*callbacks_->failure);
    callbacks_->failure.reset();
    throw failure;
  }
}

py::array_t<std::int32_t> indices(const std::vector<int>& values) {
  py::array_t<std::int32_t> array(static_cast<py::ssize_t>(values.size()));
  std::copy(values.begin(), values.end(), array.mutable_data());
  return array;
}

py::array_t<double> rows_of(const Vertices& vertices) {
  return py::array_t<double>({vertices.rows(), Eigen::Index(3)}, vertices.data());
}

py::dict to_python(const Relief& relief) {
  py::dict result;
  result["vertices"] = rows_of(relief.vertices);
  result["located"] = rows_of(relief.located);
  result["depth"] = py::array_t<double>(relief.depth.size(), relief.depth.data());
  py::dict handles;
  handles["back"] = indices(relief.handles.back);
  handles["attaching"] = indices(relief.handles.attaching);
  handles["connection"] = indices(relief.handles.connection);
  result["handles"] = handles;
  result["report"] = py::module_::import("json").attr("loads")(report_json(relief).dump());
  return result;
}

}  // namespace rilievo::python
