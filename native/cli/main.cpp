// rilievo: turns a mesh file into a high relief. Parses, runs the pipeline, writes the result
// and its report. Exit codes: 0 done, 2 bad input or arguments, 1 the computation failed.
#include <rilievo/mesh_io.hpp>
#include <rilievo/parameters.hpp>
#include <rilievo/preview.hpp>
#include <rilievo/printable.hpp>
#include <rilievo/relief.hpp>
#include <rilievo/report.hpp>
#include <rilievo/resources.hpp>

#include <CLI/CLI.hpp>

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <list>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

namespace {

rilievo::Mesh with_vertices(rilievo::Mesh mesh, const rilievo::Vertices& vertices) {
  mesh.vertices = vertices;
  return mesh;
}

// What `work` returns; what escapes it named by `activity` (errors.hpp).
template <typename Work>
auto named(const std::string& activity, double needed_bytes, Work&& work) -> decltype(work()) {
  try {
    return work();
  } catch (...) {
    rilievo::rethrow_named(activity, needed_bytes);
  }
}

// What a run reads and writes: INPUT OUTPUT, or with an output folder every path an input and
// its relief there under its own name.
struct Files {
  std::vector<std::string> inputs, outputs;
};

Files files_from(const std::vector<std::string>& paths, const std::string& output_dir) {
  Files files;
  if (output_dir.empty()) {
    if (paths.size() != 2)
      throw rilievo::InputError("give INPUT OUTPUT, or several inputs and the folder to write their reliefs to "
                                "(INPUT... --output-dir DIR)");
    return {{paths[0]}, {paths[1]}};
  }
  if (!std::filesystem::is_directory(output_dir))
    throw rilievo::InputError("the output folder '" + output_dir + "' does not exist");
  std::vector<std::string> names;
  for (const std::string& input : paths) {
    const std::string name = std::filesystem::path(input).filename().string();
    if (std::find(names.begin(), names.end(), name) != names.end())
      throw rilievo::InputError("two inputs are named '" + name + "': their reliefs would be one file in '" +
                                output_dir + "'");
    names.push_back(name);
    files.inputs.push_back(input);
    files.outputs.push_back((std::filesystem::path(output_dir) / name).string());
  }
  for (const std::string& output : files.outputs)
    if (std::find(files.inputs.begin(), files.inputs.end(), output) != files.inputs.end())
      throw rilievo::InputError("'" + output + "' would be written over its own input: choose another folder");
  return files;
}

int fail(int code, const std::string& message) {
  std::cerr << "rilievo: error: " << message << "\n";
  return code;
}

}  // namespace

// The table's parameters as options (rilievo/parameters.hpp): each one given is parsed and set
// once the whole line is read.
class ParameterOptions {
 public:
  explicit ParameterOptions(CLI::App& app) {
    for (const rilievo::Parameter& parameter : rilievo::parameters()) {
      const std::string group = parameter.scope == rilievo::ParameterScope::Print
                                    ? "Ready to make (relief frame, millimetres when a size is given)"
                                    : "Relief";
      std::string help = parameter.help;
      if (!parameter.symbol.empty()) help += " [" + parameter.symbol + "]";
      if (!parameter.unit.empty()) help += " (" + parameter.unit + ")";
      Given given{&parameter, nullptr, {}};
      entries_.push_back(given);
      Given& entry = entries_.back();
      if (parameter.kind == rilievo::ParameterKind::Switch) {
        const bool on = std::get<bool>(parameter.default_value());
        entry.option = app.add_flag("--" + std::string(on ? "no-" : "") + parameter.cli_name())
                           ->description((on ? "do not " : "") + help);
      } else {
        std::string names = "--" + parameter.cli_name();
        for (const std::string& alias : parameter.cli_aliases) names += ",--" + alias;
        if (!parameter.unset.empty()) help += "; without it: " + parameter.unset;
        entry.option = app.add_option(names, entry.texts, help)
                           ->expected(parameter.kind == rilievo::ParameterKind::Direction ? 3 : 1)
                           ->type_name(type_name(parameter));
        const rilievo::ParameterValue fallback = parameter.default_value();
        if (!std::holds_alternative<std::monostate>(fallback)) entry.option->default_str(rilievo::parameter_text(fallback));
      }
      entry.option->group(group);
    }
  }

  // The values given, set into `run`; whether any print parameter was among them.
  bool apply(rilievo::RunParameters& run) const {
    bool printing = false;
    for (const Given& entry : entries_) {
      if (entry.option->count() == 0) continue;
      const rilievo::Parameter& parameter = *entry.parameter;
      const size_t words = parameter.kind == rilievo::ParameterKind::Direction ? 3 : 1;
      if (parameter.kind != rilievo::ParameterKind::Switch && entry.texts.size() > words)
        throw rilievo::InputError("give --" + parameter.cli_name() + " once (its spellings name one parameter)");
      if (parameter.kind == rilievo::ParameterKind::Switch) {
        parameter.set(run, !std::get<bool>(parameter.default_value()));
      } else {
        std::string text;
        for (const std::string& word : entry.texts) text += (text.empty() ? "" : " ") + word;
        const rilievo::ParameterValue value = rilievo::parse_parameter(parameter, text);
        parameter.check(value);
        parameter.set(run, value);
      }
      printing = printing || parameter.scope == rilievo::ParameterScope::Print;
    }
    return printing;
  }

 private:
  struct Given {
    const rilievo::Parameter* parameter;
    CLI::Option* option;
    std::vector<std::string> texts;
  };
  static std::string type_name(const rilievo::Parameter& parameter) {
    switch (parameter.kind) {
      case rilievo::ParameterKind::Integer: return "N";
      case rilievo::ParameterKind::Direction: return "X Y Z";
      case rilievo::ParameterKind::Choice: {
        std::string choices;
        for (const std::string& choice : parameter.choices) choices += (choices.empty() ? "" : "|") + choice;
        return choices;
      }
      default: return parameter.unset == "auto" ? "X|auto" : "X";
    }
  }
  std::list<Given> entries_;  // CLI11 keeps pointers to each entry's texts
};

int main(int argc, char** argv) {
  CLI::App app{"Rilievo: turn a 3D model into a high relief (Laplacian-based deformation)."};
  std::vector<std::string> paths;
  std::string output_dir, handles_path, report_path, preview_prefix, solid_path, height_map_path;
  bool quiet = false, dry_run = false;

  app.add_option("INPUT OUTPUT", paths,
                 "the input mesh and the output mesh (.obj, .ply, .off, .stl); with --output-dir, every path is an "
                 "input, and the meshes are made into one relief (a scene's objects)")
      ->required();
  app.add_option("-o,--output-dir", output_dir,
                 "write each input's relief here, under the input's own file name; the inputs make one relief "
                 "together (parts joined where they touch, attached to one plane)");
  const ParameterOptions parameter_options(app);
  app.add_option("--handles", handles_path, "JSON with handle sets (a report or its 'handles') to use as given");
  app.add_option("--report", report_path, "write the JSON report here");
  app.add_option("--preview", preview_prefix, "write PREFIX_front.png, PREFIX_side.png and PREFIX_angle.png");
  app.add_flag("--quiet", quiet, "no progress lines on stderr");
  app.add_flag("--dry-run", dry_run, "check the input and print what the run would need (JSON); write nothing");
  auto* making = "Ready to make (relief frame, millimetres when a size is given)";
  app.add_option("--solid", solid_path, "write the relief fused with its plate: one closed solid (.3mf, .stl, .obj)")
      ->group(making);
  app.add_option("--height-map", height_map_path, "write a 16-bit grayscale PNG height map (plane 0, peak 65535)")
      ->group(making);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    return fail(2, e.what());
  }

  try {
    rilievo::RunParameters run;
    bool printing = parameter_options.apply(run);
    rilievo::ReliefParams& params = run.relief;
    rilievo::PrintParams& print = run.print;
    const Files files = files_from(paths, output_dir);
    for (const std::string& output : files.outputs)
      if (!rilievo::is_supported_mesh_path(output))
        throw rilievo::InputError("'" + output + "' is not a mesh file Rilievo writes (.obj, .ply, .off, .stl)");
    rilievo::validate_params(params);
    rilievo::validate_print_params(print);
    printing = printing || !solid_path.empty() || !height_map_path.empty();
    if (printing && params.output_frame != rilievo::OutputFrame::Relief)
      throw rilievo::InputError("making ready to print works in the relief frame: drop --frame input");
    if (!solid_path.empty() && !(print.base_mm > 0.0))
      throw rilievo::InputError("a solid needs a base plate: give --base-mm");
    if (!solid_path.empty() && !rilievo::is_supported_solid_path(solid_path))
      throw rilievo::InputError("'" + solid_path + "' is not a solid file Rilievo writes (.3mf, .stl, .obj, .ply, .off)");
    if (!height_map_path.empty() && std::filesystem::path(height_map_path).extension() != ".png")
      throw rilievo::InputError("the height map is a PNG: '" + height_map_path + "' does not end in .png");

    // A file whose header already says it is too large is refused before it is read.
    long long hinted = 0;
    for (const std::string& input : files.inputs) {
      const long long hint = rilievo::vertex_count_hint(input);
      hinted = hint < 0 || hinted < 0 ? -1 : hinted + hint;
    }
    const rilievo::RunEstimate before_reading = rilievo::estimate_run(std::max(0LL, hinted));
    const double limit = params.solve.memory_limit_bytes > 0.0 ? params.solve.memory_limit_bytes
                                                               : rilievo::available_memory_bytes();
    if (dry_run && hinted >= 0 && before_reading.peak_bytes > limit) {
      std::cout << nlohmann::json{{"estimate", rilievo::estimate_json(before_reading, limit)}}.dump(2) << "\n";
      return 0;
    }
    if (hinted >= 0) rilievo::check_memory(before_reading, params.solve.memory_limit_bytes);

    const auto started = std::chrono::steady_clock::now();  // the closing line's total: the whole run
    std::vector<rilievo::Mesh> meshes;
    std::vector<Eigen::Index> counts;
    for (const std::string& input : files.inputs) {
      meshes.push_back(named("reading '" + input + "'", hinted >= 0 ? before_reading.peak_bytes : 0.0,
                             [&] { return rilievo::read_mesh(input); }));
      counts.push_back(meshes.back().vertices.rows());
    }
    const rilievo::Mesh mesh = meshes.size() == 1 ? meshes.front() : rilievo::join_meshes(meshes);
    if (dry_run) {
      const rilievo::InputSummary summary = rilievo::inspect_input(mesh, params);
      const rilievo::RunEstimate estimate =
          printing ? rilievo::estimate_printable(mesh, params, print) : rilievo::estimate_run(mesh.vertices.rows());
      std::cout << nlohmann::json{{"input", rilievo::input_json(summary)},
                                  {"estimate", rilievo::estimate_json(estimate, limit)}}
                       .dump(2)
                << "\n";
      return 0;
    }
    std::optional<rilievo::HandleSets> handles;
    if (!handles_path.empty()) handles = rilievo::read_handles(handles_path, static_cast<int>(mesh.vertices.rows()));

    // A stage's line when it ends; on the way through a long one, on a terminal, one line that
    // moves (its step and share), elsewhere a line as each step begins.
    const bool terminal = isatty(fileno(stderr));
    std::string step_told;
    bool line_open = false;
    const auto progress = [&](const rilievo::StageEvent& event) {
      if (quiet) return true;
      if (event.fraction) {
        if (terminal) {
          std::fprintf(stderr, "\rrilievo: %-13s %3.0f %%  %-24s", event.stage.c_str(), 100.0 * *event.fraction,
                       event.step.c_str());
          line_open = true;
        } else if (event.step != step_told) {
          std::fprintf(stderr, "rilievo: %-13s          %s\n", event.stage.c_str(), event.step.c_str());
        }
        step_told = event.step;
      } else if (event.seconds) {
        if (line_open) std::fprintf(stderr, "\r\033[K");
        line_open = false;
        step_told.clear();
        std::fprintf(stderr, "rilievo: %-13s %8.3f s\n", event.stage.c_str(), *event.seconds);
      }
      return true;
    };
    rilievo::Relief relief;
    std::optional<rilievo::Printable> printable;
    if (printing) {
      printable = rilievo::make_printable(mesh, params, print, handles, progress);
      relief = printable->result;
    } else {
      relief = rilievo::make_relief(mesh, params, handles, progress);
    }

    // Every file or none: a result without its report, solid or map is half a result.
    std::vector<std::string> written;
    try {
      const std::vector<rilievo::Vertices> made =
          rilievo::split_vertices(printable ? printable->relief.vertices : relief.vertices, counts);
      for (size_t k = 0; k < meshes.size(); ++k) {
        rilievo::write_mesh_atomic(files.outputs[k], with_vertices(meshes[k], made[k]));
        written.push_back(files.outputs[k]);
      }
      if (!solid_path.empty()) {
        rilievo::write_solid_atomic(solid_path, printable->solid);
        written.push_back(solid_path);
      }
      if (!height_map_path.empty()) {
        rilievo::write_height_map(height_map_path, printable->height_map);
        written.push_back(height_map_path);
      }
      if (!report_path.empty()) {
        nlohmann::json report = rilievo::report_json(relief);
        if (printable) report["print"] = rilievo::print_report(*printable, print);
        rilievo::write_text_atomic(report_path, report.dump(2) + "\n");
      }
    } catch (...) {
      std::error_code ignored;
      for (const std::string& path : written) std::filesystem::remove(path, ignored);
      rilievo::rethrow_named("writing the results");
    }
    if (!preview_prefix.empty())
      for (const std::string& picture :
           named("drawing the previews", 0.0, [&] { return rilievo::write_previews(preview_prefix, mesh, relief); }))
        if (!quiet) std::fprintf(stderr, "rilievo: preview       %s\n", picture.c_str());
    if (!quiet && printable && printable->margin_mm > print.margin_mm)
      std::fprintf(stderr, "rilievo: margin        %.3g mm, not the %.3g mm asked: the plate reaches past the kept undercuts\n",
                   printable->margin_mm, print.margin_mm);
    if (!quiet)
      std::fprintf(stderr, "rilievo: %-13s %8.3f s  (%d back handles, %d attaching, %d connection)\n", "total",
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count(), static_cast<int>(relief.handles.back.size()),
                   static_cast<int>(relief.handles.attaching.size()),
                   static_cast<int>(relief.handles.connection.size()));
    return 0;
  } catch (const rilievo::InputError& e) {
    return fail(2, e.what());
  } catch (const std::bad_alloc&) {
    return fail(1, rilievo::OutOfMemoryError("preparing the run", 0.0, rilievo::available_memory_bytes()).what());
  } catch (const std::exception& e) {
    return fail(1, e.what());
  }
}
