#include <rilievo/parameters.hpp>

#include <rilievo/mesh.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace rilievo {

namespace {

std::string number_text(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.10g", value);
  return text;
}

template <typename T>
ParameterValue value_of(const T& field) {
  return field;
}
template <typename T>
ParameterValue value_of(const std::optional<T>& field) {
  return field ? ParameterValue(*field) : ParameterValue(std::monostate{});
}
template <typename T>
void assign(T& field, const ParameterValue& value) {
  field = std::get<T>(value);
}
template <typename T>
void assign(std::optional<T>& field, const ParameterValue& value) {
  if (std::holds_alternative<std::monostate>(value)) field.reset();
  else field = std::get<T>(value);
}

// A parameter that is a field of RunParameters as it is: `field` is a generic lambda giving it.
template <typename Field>
Parameter stored(Parameter parameter, Field field) {
  parameter.get = [field](const RunParameters& run) { return value_of(field(run)); };
  parameter.set = [field](RunParameters& run, const ParameterValue& value) { assign(field(run), value); };
  return parameter;
}

// A Choice stored as an enum: `names` in the enum's order.
template <typename Enum, typename Field>
Parameter chosen(Parameter parameter, Field field) {
  parameter.kind = ParameterKind::Choice;
  const std::vector<std::string> names = parameter.choices;
  parameter.get = [field, names](const RunParameters& run) {
    return ParameterValue(names[static_cast<size_t>(field(run))]);
  };
  parameter.set = [field, names](RunParameters& run, const ParameterValue& value) {
    const auto found = std::find(names.begin(), names.end(), std::get<std::string>(value));
    field(run) = static_cast<Enum>(found - names.begin());
  };
  return parameter;
}

Parameter described(std::string name, ParameterKind kind, std::string what, std::string label, std::string symbol,
                    std::string group, std::string unit, std::string help) {
  Parameter parameter;
  parameter.name = std::move(name);
  parameter.kind = kind;
  parameter.what = std::move(what);
  parameter.label = std::move(label);
  parameter.symbol = std::move(symbol);
  parameter.group = std::move(group);
  parameter.unit = std::move(unit);
  parameter.help = std::move(help);
  return parameter;
}

Parameter ranged(Parameter parameter, double minimum, double maximum, bool minimum_open = false) {
  parameter.minimum = minimum;
  parameter.maximum = maximum;
  parameter.minimum_open = minimum_open;
  return parameter;
}

Parameter unset_means(Parameter parameter, std::string unset) {
  parameter.unset = std::move(unset);
  return parameter;
}

Parameter printing(Parameter parameter) {
  parameter.scope = ParameterScope::Print;
  return parameter;
}

Parameter developers_only(Parameter parameter) {
  parameter.for_artists = false;
  return parameter;
}

// In the panel, but in its Advanced sub-panel: what most runs leave as it is.
Parameter advanced(Parameter parameter) {
  parameter.advanced = true;
  return parameter;
}

constexpr double unbounded = std::numeric_limits<double>::infinity();
using Kind = ParameterKind;

std::vector<Parameter> make_table() {
  std::vector<Parameter> table;
  const auto add = [&](Parameter parameter) { table.push_back(std::move(parameter)); };

  // The view. The add-on takes it from the camera or the viewport, so it offers neither.
  add(developers_only(stored(
      described("view", Kind::Direction, "the view vector", "View", "", "view", "",
                "the direction the viewer looks along (the viewer stands at +z by default)"),
      [](auto& run) -> auto& { return run.relief.frame.view; })));
  add(developers_only(stored(unset_means(described("up", Kind::Direction, "the up vector", "Up", "", "view", "",
                                                   "fixes the roll around the view; must not be parallel to it"),
                                         "+y, or +z when the view is along y"),
                             [](auto& run) -> auto& { return run.relief.frame.up; })));
  add(developers_only(stored(unset_means(described("eye", Kind::Direction, "the eye", "Eye", "", "view", "",
                                                   "a perspective view from this point, looking along the view: "
                                                   "each vertex moves along its ray from the eye"),
                                         "orthographic: the viewer at infinity"),
                             [](auto& run) -> auto& { return run.relief.frame.eye; })));

  // The shape: depth and detail.
  add(stored(ranged(described("alpha", Kind::Number, "alpha", "Depth", "α", "shape", "",
                              "depth compression ratio, d = α·d̄ (paper eq. 3.1): smaller is flatter"),
                    0.0, 1.0, true),
             [](auto& run) -> auto& { return run.relief.locate.alpha; }));
  add(stored(advanced(described("alpha_sets_depth", Kind::Switch, "alpha sets the depth", "Depth as compress", "", "shape", "",
                       "the relief rises α × the model's depth in front of the plane, as compress does; off: α only "
                       "compresses (paper eq. 3.1) and the attachment may leave the relief shallower")),
             [](auto& run) -> auto& { return run.relief.locate.alpha_sets_depth; }));
  {
    Parameter beta = unset_means(ranged(described("beta", Kind::Number, "beta", "Detail", "β", "shape", "",
                                                  "detail enhancement: auto is 1 when α > 0.6, else 2 (paper 3.4)"),
                                        0.0, 10.0),
                                 "auto");
    beta.artist_default = 2.0;  // where the slider starts once auto is off
    add(stored(beta, [](auto& run) -> auto& { return run.relief.enhance.beta; }));
  }
  add(stored(advanced(ranged(described("detail_limit", Kind::Number, "detail limit", "Detail limit", "", "shape", "",
                              "the enhanced detail angle is at most this times the model's own; 0 = no limit (the "
                              "paper's formula)"),
                    0.0, unbounded)),
             [](auto& run) -> auto& { return run.relief.enhance.detail_limit; }));
  add(stored(advanced(ranged(described("smoothing", Kind::Integer, "smoothing iterations", "Smoothing passes", "", "shape", "",
                              "Laplacian filtering passes that give the smoothed normals n°"),
                    0.0, unbounded)),
             [](auto& run) -> auto& { return run.relief.enhance.smoothing_iterations; }));
  {
    Parameter hidden = unset_means(
        ranged(described("hidden_depth", Kind::Number, "hidden depth", "Hidden depth", "", "shape", "",
                         "what no viewer sees is compressed to this times the compression of what is seen: below "
                         "1 the hidden faces (and on a model of one part its hidden handles) flatten and give their "
                         "depth to the seen ones, never "
                         "steeper than the model; 1 = the paper's, every face alike; auto is 0.2 for a model of one "
                         "part, else 1"),
               0.0, 1.0),
        "auto");
    hidden.artist_default = 1.0;
    add(stored(advanced(hidden), [](auto& run) -> auto& { return run.relief.enhance.hidden_depth; }));
  }

  // The handles on the back.
  {
    Parameter t = unset_means(ranged(described("t", Kind::Number, "t", "Attach below", "t", "handles", "",
                                               "attaching threshold on the back handles' normalized depth: larger "
                                               "attaches more; auto is the paper's 0.7 for a model of one part, and "
                                               "for several the one of 0.7 and 0.3 whose relief looks more like the "
                                               "model"),
                                     0.0, 1.0),
                              "auto");
    t.artist_default = paper_attach_threshold;
    add(stored(t, [](auto& run) -> auto& { return run.relief.attach.t; }));
  }
  add(stored(ranged(described("theta", Kind::Number, "theta", "Facing within", "θ", "handles", "degrees",
                              "largest angle between a back handle's normal and −z"),
                    0.0, 90.0),
             [](auto& run) -> auto& { return run.relief.back_handles.theta_deg; }));
  add(stored(ranged(described("vd", Kind::Number, "vd", "Clearance", "v_d", "handles", "normalized units",
                              "smallest distance from a back handle to any vertex behind the plane"),
                    0.0, unbounded),
             [](auto& run) -> auto& { return run.relief.back_handles.vd; }));
  add(stored(ranged(described("grid", Kind::Integer, "grid N", "Handle grid", "N", "handles", "",
                              "N of the N×N×N voxel grid that keeps one back handle per voxel"),
                    1.0, 1000.0),
             [](auto& run) -> auto& { return run.relief.back_handles.grid; }));
  add(stored(ranged(described("groups", Kind::Integer, "groups m", "Attach groups", "m", "handles", "",
                              "m groups along x: the highest and lowest attaching point of each are kept"),
                    1.0, 10000.0),
             [](auto& run) -> auto& { return run.relief.attach.groups; }));

  add(stored(ranged(described("min_attaching", Kind::Integer, "the attaching points per piece", "Attach at least",
                              "", "handles", "",
                              "attaching points every piece seen from the back gets at least: its back vertices "
                              "nearest the plane where the paper's criteria find fewer; 0 = the paper's alone"),
                    0.0, 10000.0),
             [](auto& run) -> auto& { return run.relief.attach.minimum_per_part; }));

  // Separate parts.
  add(stored(described("connect", Kind::Switch, "connect", "Connect parts", "", "parts", "",
                       "join separate parts with connection handles (paper 3.3)"),
             [](auto& run) -> auto& { return run.relief.connect.enabled; }));
  {
    Parameter epsilon = unset_means(ranged(described("epsilon", Kind::Number, "epsilon", "Connect within", "ε",
                                                     "parts", "input units",
                                                     "distance below which vertices of two parts are joined"),
                                           0.0, unbounded),
                                    "the mean edge length");
    epsilon.artist_default = 0.01;
    add(stored(epsilon, [](auto& run) -> auto& { return run.relief.connect.epsilon; }));
  }

  add(stored(advanced(ranged(described("link_stiffness", Kind::Number, "link stiffness", "Link stiffness", "μ", "parts", "",
                              "weight of the links that keep touching parts together, relative to the system's "
                              "diagonal"),
                    0.0, unbounded, true)),
             [](auto& run) -> auto& { return run.relief.connect.link_stiffness; }));

  // The solve.
  add(stored(advanced(ranged(described("gradient_weight", Kind::Number, "gradient weight", "Shape hold", "λ", "solve", "",
                              "weight of the first-order term that holds the normals the viewer sees; 0 = the "
                              "paper's pure bi-Laplacian"),
                    0.0, unbounded)),
             [](auto& run) -> auto& { return run.relief.solve.gradient_weight; }));
  add(stored(advanced(ranged(described("hidden_weight", Kind::Number, "hidden weight", "Hidden share", "", "solve", "",
                              "share of the first-order term on faces no viewer sees: where the attachment bends"),
                    0.0, 1.0, true)),
             [](auto& run) -> auto& { return run.relief.solve.hidden_weight; }));
  add(stored(advanced(described("keep_depth_order", Kind::Switch, "keep depth order", "Keep depth order", "", "solve", "",
                       "pin what keeps every vertex the model shows from being hidden in the relief")),
             [](auto& run) -> auto& { return run.relief.solve.keep_depth_order; }));
  {
    Parameter method = described("method", Kind::Choice, "method", "Method", "", "solve", "",
                                 "the paper's method, or a baseline: compress (and cut at the plane), laplacian "
                                 "(first-order solve), attach-only (only the attaching points held), ams (appearance-mimicking "
                                 "surfaces, Schüller et al. 2014: the normals fitted within the depth, no handles)");
    method.choices = {"paper", "compress", "laplacian", "attach-only", "ams"};
    add(chosen<Method>(advanced(method), [](auto& run) -> auto& { return run.relief.method; }));
  }
  {
    Parameter solver = described("solver", Kind::Choice, "solver", "Solver", "", "solve", "",
                                 "fast: kept factorizations with Schur updates; reference: every solve factored "
                                 "afresh (slow, the fast one's oracle)");
    solver.choices = {"fast", "reference"};
    add(chosen<SolveBackend>(advanced(solver), [](auto& run) -> auto& { return run.relief.solve.backend; }));
  }
  {
    Parameter laplacian = described("laplacian", Kind::Choice, "laplacian", "Laplacian", "", "solve", "",
                                    "cotangent: on the mesh's own triangles; intrinsic: the intrinsic Delaunay "
                                    "Laplacian of the same vertices, for CAD exports whose needle triangles bend "
                                    "the cotangent one");
    laplacian.choices = {"cotangent", "intrinsic"};
    add(chosen<LaplacianKind>(advanced(laplacian), [](auto& run) -> auto& { return run.relief.solve.laplacian; }));
  }
  {
    Parameter memory = ranged(described("memory_limit_gb", Kind::Number, "the memory limit", "Memory limit", "",
                                        "solve", "GB",
                                        "refuse, before any work, a run estimated to need more; 0 = the memory "
                                        "available"),
                              0.0, unbounded);
    memory.get = [](const RunParameters& run) { return ParameterValue(run.relief.solve.memory_limit_bytes / 1e9); };
    memory.set = [](RunParameters& run, const ParameterValue& value) {
      run.relief.solve.memory_limit_bytes = std::get<double>(value) * 1e9;
    };
    add(advanced(memory));
  }
  add(advanced(stored(ranged(described("threads", Kind::Integer, "the threads", "Threads", "", "solve", "",
                                       "threads of the run's parallel loops and factorizations; 0 = the cores "
                                       "free when it starts (those it may use less the tasks other processes "
                                       "keep running), so that a busy machine is shared"),
                             0.0, 1024.0),
                      [](auto& run) -> auto& { return run.relief.solve.threads; })));
  {
    Parameter frame = described("frame", Kind::Choice, "frame", "Frame", "", "output", "",
                                "relief: the plane at z = 0, the viewer at +z; input: mapped back into the input's "
                                "frame, so the relief overlays the model seen from the view");
    frame.choices = {"relief", "input"};
    add(developers_only(chosen<OutputFrame>(frame, [](auto& run) -> auto& { return run.relief.output_frame; })));
  }

  // Ready to make: the size, the plate, the sampling.
  {
    Parameter depth = printing(unset_means(
        ranged(described("depth", Kind::Number, "the depth", "Depth", "", "make", "mm",
                         "the relief's exact height above the plane (without a size, one input unit is one mm)"),
               0.0, unbounded, true),
        "as α gives it"));
    depth.property = "depth_mm";
    depth.cli_aliases = {"depth-mm"};
    add(stored(depth, [](auto& run) -> auto& { return run.print.depth; }));
  }
  add(stored(printing(unset_means(ranged(described("width_mm", Kind::Number, "the width", "Width", "", "make", "mm",
                                                   "scale the relief to this width (the aspect is kept)"),
                                         0.0, unbounded, true),
                                  "one input unit is one mm")),
             [](auto& run) -> auto& { return run.print.width_mm; }));
  add(stored(printing(unset_means(ranged(described("height_mm", Kind::Number, "the height", "Height", "", "make", "mm",
                                                   "scale the relief to this height; with a width, to fit inside both"),
                                         0.0, unbounded, true),
                                  "not set")),
             [](auto& run) -> auto& { return run.print.height_mm; }));
  {
    Parameter base = printing(ranged(described("base_mm", Kind::Number, "the base thickness", "Base", "", "make", "mm",
                                               "a base plate this thick behind the plane; a solid needs one"),
                                     0.0, unbounded));
    base.artist_default = 3.0;  // Make Printable always makes a solid
    add(stored(base, [](auto& run) -> auto& { return run.print.base_mm; }));
  }
  {
    Parameter margin = printing(ranged(described("margin_mm", Kind::Number, "the margin", "Margin", "", "make", "mm",
                                                 "the plate reaches this far beyond the relief's outline"),
                                       0.0, unbounded));
    margin.artist_default = 5.0;
    add(stored(margin, [](auto& run) -> auto& { return run.print.margin_mm; }));
  }
  {
    Parameter outline = printing(described("outline", Kind::Choice, "outline", "Outline", "", "make", "",
                                           "the plate's shape: the relief's bounding rectangle or its silhouette, "
                                           "grown by the margin"));
    outline.choices = {"rectangle", "silhouette"};
    add(chosen<Outline>(outline, [](auto& run) -> auto& { return run.print.outline; }));
  }
  {
    Parameter dpi = printing(unset_means(ranged(described("dpi", Kind::Number, "dpi", "Resolution", "", "make",
                                                          "dots per inch",
                                                          "sampling of the solid's front and of the height map"),
                                                0.0, 10000.0, true),
                                         "512 samples along the longer side"));
    dpi.artist_default = 100.0;
    add(stored(dpi, [](auto& run) -> auto& { return run.print.dpi; }));
  }
  {
    Parameter undercuts = printing(described("undercuts", Kind::Choice, "undercuts", "Undercuts", "", "make", "",
                                             "keep: the relief itself, overhangs and all, for printing; fill: its "
                                             "front filled down to the plane, for milling"));
    undercuts.choices = {"keep", "fill"};
    add(chosen<Undercuts>(undercuts, [](auto& run) -> auto& { return run.print.undercuts; }));
  }
  add(stored(printing(ranged(described("resolution_mm", Kind::Number, "the resolution", "Printer resolution", "",
                                       "make", "mm",
                                       "kept solid: its voxel, and thinner parts are thickened to "
                                       "it; filled front: within a tenth of it of its samples"),
                             0.005, 10.0)),
             [](auto& run) -> auto& { return run.print.resolution_mm; }));
  add(developers_only(stored(
      printing(unset_means(ranged(described("samples", Kind::Integer, "the sample count", "Samples", "", "make", "",
                                            "the same sampling as samples along the longer side"),
                                  8.0, 16384.0),
                           "512")),
      [](auto& run) -> auto& { return run.print.samples; })));
  return table;
}

}  // namespace

std::string Parameter::cli_name() const {
  std::string cli = name;
  std::replace(cli.begin(), cli.end(), '_', '-');
  return cli;
}

std::string Parameter::property_name() const { return property.empty() ? name : property; }

void Parameter::check(const ParameterValue& value) const {
  if (std::holds_alternative<std::monostate>(value)) {
    if (unset.empty()) throw InputError(what + " must be given");
    return;
  }
  const bool numeric = kind == ParameterKind::Number || kind == ParameterKind::Integer;
  if (numeric) {
    const double v = kind == ParameterKind::Integer ? std::get<int>(value) : std::get<double>(value);
    const bool below = minimum_open ? !(v > minimum) : !(v >= minimum);
    if (std::isfinite(v) && !below && v <= maximum) return;
    const std::string of_unit = unit.empty() || unit == "degrees" ? "" : " of " + unit;
    std::string message;
    if (std::isfinite(maximum))
      message = what + " must be in " + (minimum_open ? "(" : "[") + number_text(minimum) + ", " +
                number_text(maximum) + "]" + (unit == "degrees" ? " degrees" : "");
    else if (minimum_open)
      message = what + " must be a positive number" + of_unit;
    else
      message = what + " must be a " + (kind == ParameterKind::Integer ? "whole " : "") + "number" + of_unit +
                " >= " + number_text(minimum);
    throw InputError(message + (unset == "auto" ? " or auto" : ""));
  }
  if (kind == ParameterKind::Choice) {
    const std::string& chosen = std::get<std::string>(value);
    if (std::find(choices.begin(), choices.end(), chosen) != choices.end()) return;
    std::string listed;
    for (const std::string& choice : choices) listed += (listed.empty() ? "" : ", ") + choice;
    throw InputError("unknown " + what + " '" + chosen + "' (" + listed + ")");
  }
}

const std::vector<Parameter>& parameters() {
  static const std::vector<Parameter> table = make_table();
  return table;
}

const Parameter& parameter(const std::string& name, ParameterScope scope) {
  for (const Parameter& p : parameters())
    if (p.name == name && p.scope == scope) return p;
  throw InputError("unknown parameter '" + name + "'");
}

std::string parameter_text(const ParameterValue& value) {
  struct Text {
    std::string operator()(std::monostate) const { return "auto"; }
    std::string operator()(double v) const { return number_text(v); }
    std::string operator()(int v) const { return std::to_string(v); }
    std::string operator()(bool v) const { return v ? "on" : "off"; }
    std::string operator()(const std::string& v) const { return v; }
    std::string operator()(const Eigen::Vector3d& v) const {
      return number_text(v.x()) + " " + number_text(v.y()) + " " + number_text(v.z());
    }
  };
  return std::visit(Text{}, value);
}

ParameterValue parse_parameter(const Parameter& parameter, const std::string& text) {
  if (!parameter.unset.empty() && (text.empty() || text == "auto")) return std::monostate{};
  const std::string or_auto = parameter.unset == "auto" ? " or auto" : "";
  std::istringstream words(text);
  switch (parameter.kind) {
    case ParameterKind::Number:
    case ParameterKind::Integer: {
      std::size_t used = 0;
      try {
        if (parameter.kind == ParameterKind::Integer) {
          const int value = std::stoi(text, &used);
          if (used == text.size()) return value;
        } else {
          const double value = std::stod(text, &used);
          if (used == text.size()) return value;
        }
      } catch (const std::exception&) {
      }
      throw InputError(parameter.what + " must be a " + (parameter.kind == ParameterKind::Integer ? "whole " : "") +
                       "number" + or_auto);
    }
    case ParameterKind::Switch:
      if (text == "on" || text == "true" || text == "1") return true;
      if (text == "off" || text == "false" || text == "0") return false;
      throw InputError(parameter.what + " must be on or off");
    case ParameterKind::Choice:
      return text;
    case ParameterKind::Direction: {
      Eigen::Vector3d v;
      std::string rest;
      if (words >> v.x() >> v.y() >> v.z() && !(words >> rest)) return v;
      throw InputError(parameter.what + " must be three numbers");
    }
  }
  return std::monostate{};
}

void check_parameters(const RunParameters& run, ParameterScope scope) {
  for (const Parameter& p : parameters())
    if (p.scope == scope) p.check(p.get(run));
}

}  // namespace rilievo
