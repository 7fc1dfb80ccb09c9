#pragma once
// Every parameter a user can set, once: its name, where it lives in the parameter structs, its
// range, unit, one line of help and the paper's symbol. The default is read from the structs, so
// it is written once. The CLI's options, the Python keywords and their checks, the add-on's
// properties and the documentation's reference are all made from this table.
#include <rilievo/params.hpp>
#include <rilievo/printable.hpp>

#include <Eigen/Core>

#include <functional>
#include <limits>
#include <string>
#include <variant>
#include <vector>

namespace rilievo {

// What one run is given: the relief's parameters and, to make it ready to print, the print's.
struct RunParameters {
  ReliefParams relief;
  PrintParams print;
};

// A parameter's value; std::monostate is "unset" (automatic, or not given).
using ParameterValue = std::variant<std::monostate, double, int, bool, std::string, Eigen::Vector3d>;

enum class ParameterKind { Number, Integer, Switch, Choice, Direction };
enum class ParameterScope { Relief, Print };  // which struct, and so which calls take it

struct Parameter {
  std::string name;    // the Python keyword and the add-on's property; the CLI's is --name with '-' for '_'
  ParameterKind kind = ParameterKind::Number;
  ParameterScope scope = ParameterScope::Relief;
  std::string what;    // how messages name it: "alpha", "the base thickness"
  std::string label;   // what an artist reads in the panel: "Depth"
  std::string symbol;  // the paper's, or empty: "α"
  std::string group;   // view, shape, handles, parts, solve, output, make
  std::string unit;    // "degrees", "normalized units", "input units", "mm", "GB", or empty
  std::string help;    // one line
  double minimum = -std::numeric_limits<double>::infinity();
  double maximum = std::numeric_limits<double>::infinity();
  bool minimum_open = false;         // the range is (minimum, maximum]
  std::vector<std::string> choices;  // a Choice's values
  std::string unset;                 // what leaving it unset means ("auto", "mean edge length"); empty: it cannot be
  std::string property;              // the add-on's property, when it differs from `name`
  ParameterValue artist_default;     // the panel's start where it differs from the engine's default
  bool for_artists = true;           // offered in the add-on's panel; else the CLI and Python only
  bool advanced = false;             // in the panel's Advanced sub-panel, closed by default, not its group's
  std::vector<std::string> cli_aliases;  // other CLI spellings kept for scripts ("depth-mm")

  std::function<ParameterValue(const RunParameters&)> get;
  std::function<void(RunParameters&, const ParameterValue&)> set;

  ParameterValue default_value() const { return get(RunParameters{}); }
  std::string cli_name() const;       // "detail-limit"
  std::string property_name() const;  // `property`, or `name`
  // Throws InputError in the one-line words the CLI prints when `value` is out of range, of the
  // wrong kind, or unset where it cannot be.
  void check(const ParameterValue& value) const;
};

// The table, in the order the documentation and the panel show it.
const std::vector<Parameter>& parameters();
// The one named `name`; InputError ("unknown parameter 'x'") when there is none in `scope`.
const Parameter& parameter(const std::string& name, ParameterScope scope);

// A value as text: "0.4", "auto", "0 0 -1", "paper". And back, for the parameter's kind: "auto"
// or "" is unset where that is allowed; InputError naming the parameter otherwise.
std::string parameter_text(const ParameterValue& value);
ParameterValue parse_parameter(const Parameter& parameter, const std::string& text);

// Every parameter of `scope` checked (Parameter::check).
void check_parameters(const RunParameters& run, ParameterScope scope);

}  // namespace rilievo
