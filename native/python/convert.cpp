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
  if (sets.contains("depth_fit_start") && !sets["depth_fit_start"].is_none()) {
    const py::object start = sets["depth_fit_start"];
    if (py::isinstance<py::bool_>(start) || !(py::isinstance<py::float_>(start) || py::isinstance<py::int_>(start)))
      throw InputError("the handles' depth_fit_start must be a number");
    result.depth_fit_start = start.cast<double>();
  }
  return result;
}

namespace {

// A keyword's value as the parameter's kind takes it; None is unset.
ParameterValue value_from(const Parameter& parameter, const py::handle& value) {
  if (value.is_none()) return std::monostate{};
  try {
    switch (parameter.kind) {
      case ParameterKind::Number: return value.cast<double>();
      case ParameterKind::Integer:
        if (!py::isinstance<py::int_>(value)) throw py::cast_error();
        return value.cast<int>();
      case ParameterKind::Switch: return value.cast<bool>();
      case ParameterKind::Choice: return value.cast<std::string>();
      case ParameterKind::Direction: {
        const auto v = value.cast<std::vector<double>>();
        if (v.size() != 3) break;
        return Eigen::Vector3d(v[0], v[1], v[2]);
      }
    }
  } catch (const py::cast_error&) {
  }
  const char* expected[] = {"a number", "a whole number", "True or False", "a string", "three numbers"};
  throw InputError(parameter.name + " must be " + expected[static_cast<int>(parameter.kind)]);
}

}  // namespace

RunParameters run_parameters_from(const py::dict& options, bool printing) {
  RunParameters run;
  for (const auto& option : options) {
    const std::string key = option.first.cast<std::string>();
    const Parameter* found = nullptr;
    for (const Parameter& candidate : parameters())
      if (candidate.name == key && (printing || candidate.scope == ParameterScope::Relief)) found = &candidate;
    if (!found) throw InputError("unknown parameter '" + key + "'");
    const ParameterValue value = value_from(*found, option.second);
    found->check(value);
    found->set(run, value);
  }
  validate_params(run.relief);
  if (printing) validate_print_params(run.print);
  return run;
}

py::list parameters_to_python() {
  static const char* kinds[] = {"number", "integer", "switch", "choice", "direction"};
  py::list table;
  for (const Parameter& p : parameters()) {
    py::dict entry;
    entry["name"] = p.name;
    entry["kind"] = kinds[static_cast<int>(p.kind)];
    entry["scope"] = p.scope == ParameterScope::Relief ? "relief" : "print";
    entry["label"] = p.label;
    entry["symbol"] = p.symbol;
    entry["group"] = p.group;
    entry["unit"] = p.unit;
    entry["help"] = p.help;
    entry["minimum"] = p.minimum;
    entry["maximum"] = p.maximum;
    entry["minimum_open"] = p.minimum_open;
    entry["choices"] = p.choices;
    entry["unset"] = p.unset;
    entry["property"] = p.property_name();
    entry["for_artists"] = p.for_artists;
    entry["advanced"] = p.advanced;
    entry["cli"] = "--" + p.cli_name();
    const auto python = [](const ParameterValue& value) -> py::object {
      return py::module_::import("json").attr("loads")(parameter_json(value).dump());
    };
    entry["default"] = python(p.default_value());
    entry["artist_default"] =
        std::holds_alternative<std::monostate>(p.artist_default) ? entry["default"] : python(p.artist_default);
    table.append(entry);
  }
  return table;
}

struct StageObserver::Callbacks {
  py::object progress, cancel;
  bool hears_steps = false;  // progress takes step= and fraction= (a long stage on its way)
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
  if (!progress.is_none()) {
    // A callable written for progress(stage, seconds) alone is not told the steps.
    try {
      py::module_::import("inspect").attr("signature")(progress).attr("bind")("plate", py::none(), py::arg("step") = "",
                                                                             py::arg("fraction") = 0.0);
      callbacks_->hears_steps = true;
    } catch (py::error_already_set&) {
    }
  }
  callbacks_->progress = std::move(progress);
  callbacks_->cancel = std::move(cancel);
}

ProgressFn StageObserver::progress() const {
  if (!callbacks_) return {};
  return [callbacks = callbacks_](const StageEvent& event) {
    py::gil_scoped_acquire locked;
    try {
      if (callbacks->progress.is_none()) {
      } else if (!event.fraction) {
        callbacks->progress(event.stage, event.seconds ? py::cast(*event.seconds) : py::none());
      } else if (callbacks->hears_steps) {
        callbacks->progress(event.stage, py::none(), py::arg("step") = event.step, py::arg("fraction") = *event.fraction);
      }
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
