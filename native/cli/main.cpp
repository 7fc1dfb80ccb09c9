// rilievo: turns a mesh file into a high relief. Parses, runs the pipeline, writes the result
// and its report. Exit codes: 0 done, 2 bad input or arguments, 1 the computation failed.
#include <rilievo/mesh_io.hpp>
#include <rilievo/preview.hpp>
#include <rilievo/printable.hpp>
#include <rilievo/relief.hpp>
#include <rilievo/report.hpp>
#include <rilievo/resources.hpp>

#include <CLI/CLI.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

namespace {

Eigen::Vector3d vector_of(const std::vector<double>& values) { return {values[0], values[1], values[2]}; }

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

int fail(int code, const std::string& message) {
  std::cerr << "rilievo: error: " << message << "\n";
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Rilievo: turn a 3D model into a high relief (Laplacian-based deformation)."};
  std::string input, output, handles_path, report_path, preview_prefix, beta_text = "auto", method_text = "paper",
                                                           frame_text = "relief";
  std::vector<double> view{0.0, 0.0, -1.0}, up;
  rilievo::ReliefParams params;
  double epsilon = -1.0;
  bool no_connect = false, quiet = false, dry_run = false;
  double memory_limit_gb = 0.0;
  rilievo::PrintParams print;
  double depth = 0.0, depth_mm = 0.0, width_mm = 0.0, height_mm = 0.0, dpi = 0.0;
  int samples = 0;
  std::string outline_text = "rectangle", solid_path, height_map_path;

  app.add_option("INPUT", input, "input mesh (.obj, .ply, .off, .stl)")->required();
  app.add_option("OUTPUT", output, "output mesh (.obj, .ply, .off, .stl)")->required();
  app.add_option("--view", view, "view direction: the viewer looks along it")->expected(3)->default_str("0 0 -1");
  app.add_option("--up", up, "up vector; default +y (+z when the view is along y)")->expected(3);
  app.add_option("--alpha", params.locate.alpha, "depth compression ratio in (0, 1]")->default_val(0.4);
  app.add_option("--beta", beta_text, "detail enhancement factor, or auto (1 if alpha > 0.6, else 2)")
      ->default_str("auto");
  app.add_option("--t", params.attach.t, "attaching threshold on normalized back-handle depth, [0, 1]")
      ->default_val(0.7);
  app.add_option("--theta", params.back_handles.theta_deg, "max back-handle normal angle to -z, degrees")
      ->default_val(10.0);
  app.add_option("--vd", params.back_handles.vd, "min distance of a back handle to vertices behind the plane "
                                                 "(normalized units)")->default_val(0.1);
  app.add_option("--grid", params.back_handles.grid, "N of the N x N x N clustering grid")->default_val(20);
  app.add_option("--groups", params.attach.groups, "m groups along x for attaching points")->default_val(10);
  app.add_option("--epsilon", epsilon, "connection distance between parts, input units (default: mean edge)");
  app.add_option("--smoothing", params.enhance.smoothing_iterations,
                 "Laplacian filtering passes for the smoothed normals of the enhancement")->default_val(10);
  app.add_option("--detail-limit", params.enhance.detail_limit,
                 "enhanced detail angle at most this times the model's own; 0 = no limit (paper)")
      ->default_val(1.0);
  app.add_option("--gradient-weight", params.solve.gradient_weight,
                 "first-order term that holds the large-scale shape; 0 = pure bi-Laplacian (paper)")
      ->default_val(300.0);
  app.add_flag("--no-connect", no_connect, "do not join separate parts with connection handles");
  app.add_option("--method", method_text, "paper, compress, laplacian or attach-only")->default_str("paper");
  app.add_option("--handles", handles_path, "JSON with handle sets (a report or its 'handles') to use as given");
  app.add_option("--report", report_path, "write the JSON report here");
  app.add_option("--frame", frame_text, "output frame: relief (plane z = 0) or input")->default_str("relief");
  app.add_option("--preview", preview_prefix, "write PREFIX_front.png, PREFIX_side.png and PREFIX_angle.png");
  app.add_flag("--quiet", quiet, "no progress lines on stderr");
  app.add_flag("--dry-run", dry_run, "check the input and print what the run would need (JSON); write nothing");
  app.add_option("--memory-limit-gb", memory_limit_gb, "refuse a run estimated to need more (default: what is free)");
  auto* making = "Ready to make (relief frame, millimetres when a size is given)";
  app.add_option("--depth", depth, "the relief's exact height above the plane, output units")->group(making);
  app.add_option("--depth-mm", depth_mm, "the same in millimetres (with --width-mm or --height-mm)")->group(making);
  app.add_option("--width-mm", width_mm, "scale so the relief is this wide (the aspect is kept)")->group(making);
  app.add_option("--height-mm", height_mm, "scale so the relief is this tall (with --width-mm: fit inside both)")
      ->group(making);
  app.add_option("--base-mm", print.base_mm, "base plate thickness behind the plane")->group(making);
  app.add_option("--margin-mm", print.margin_mm, "plate beyond the relief's outline")->group(making);
  app.add_option("--outline", outline_text, "plate outline: rectangle or silhouette")->default_str("rectangle")
      ->group(making);
  app.add_option("--dpi", dpi, "sampling of the solid and the height map, dots per inch")->group(making);
  app.add_option("--samples", samples, "the same as samples along the longer side (default 512)")->group(making);
  app.add_option("--solid", solid_path, "write the relief fused with its plate: one closed solid (.stl, .obj)")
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
    params.frame.view = vector_of(view);
    if (!up.empty()) params.frame.up = vector_of(up);
    if (beta_text != "auto") {
      std::size_t used = 0;
      double beta = 0.0;
      try {
        beta = std::stod(beta_text, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != beta_text.size()) throw rilievo::InputError("beta must be a number or auto");
      params.enhance.beta = beta;
    }
    params.method = rilievo::parse_method(method_text);
    if (frame_text == "relief") params.output_frame = rilievo::OutputFrame::Relief;
    else if (frame_text == "input") params.output_frame = rilievo::OutputFrame::Input;
    else throw rilievo::InputError("frame must be relief or input");
    if (app.count("--epsilon")) params.connect.epsilon = epsilon;
    params.connect.enabled = !no_connect;
    if (!rilievo::is_supported_mesh_path(output))
      throw rilievo::InputError("'" + output + "' is not a mesh file Rilievo writes (.obj, .ply, .off, .stl)");
    rilievo::validate_params(params);
    const auto given = [&](const char* option) { return app.count(option) > 0; };
    if (given("--depth") && given("--depth-mm")) throw rilievo::InputError("give --depth or --depth-mm, not both");
    if (given("--depth")) print.depth = depth;
    if (given("--depth-mm")) print.depth = depth_mm;
    if (given("--width-mm")) print.width_mm = width_mm;
    if (given("--height-mm")) print.height_mm = height_mm;
    if (given("--dpi")) print.dpi = dpi;
    if (given("--samples")) print.samples = samples;
    print.outline = rilievo::parse_outline(outline_text);
    rilievo::validate_print_params(print);
    const bool printing = print.depth || print.width_mm || print.height_mm || given("--base-mm") ||
                          given("--margin-mm") || !solid_path.empty() || !height_map_path.empty();
    if (printing && params.output_frame != rilievo::OutputFrame::Relief)
      throw rilievo::InputError("making ready to print works in the relief frame: drop --frame input");
    if (!solid_path.empty() && !(print.base_mm > 0.0))
      throw rilievo::InputError("a solid needs a base plate: give --base-mm");
    if (!solid_path.empty() && !rilievo::is_supported_mesh_path(solid_path))
      throw rilievo::InputError("'" + solid_path + "' is not a mesh file Rilievo writes (.obj, .ply, .off, .stl)");
    if (!height_map_path.empty() && std::filesystem::path(height_map_path).extension() != ".png")
      throw rilievo::InputError("the height map is a PNG: '" + height_map_path + "' does not end in .png");

    if (!(std::isfinite(memory_limit_gb) && memory_limit_gb >= 0.0))
      throw rilievo::InputError("the memory limit must be a number of GB >= 0");
    params.solve.memory_limit_bytes = memory_limit_gb * 1e9;
    // A file whose header already says it is too large is refused before it is read.
    const long long hinted = rilievo::vertex_count_hint(input);
    const rilievo::RunEstimate before_reading = rilievo::estimate_run(std::max(0LL, hinted));
    const double limit = params.solve.memory_limit_bytes > 0.0 ? params.solve.memory_limit_bytes
                                                               : rilievo::available_memory_bytes();
    const auto estimate_json = [&](const rilievo::RunEstimate& estimate) {
      return nlohmann::json{{"vertices", estimate.vertices},
                            {"peak_bytes", estimate.peak_bytes},
                            {"seconds", estimate.seconds},
                            {"memory_limit_bytes", limit},
                            {"fits", estimate.peak_bytes <= limit}};
    };
    if (dry_run && hinted >= 0 && before_reading.peak_bytes > limit) {
      std::cout << nlohmann::json{{"estimate", estimate_json(before_reading)}}.dump(2) << "\n";
      return 0;
    }
    if (hinted >= 0) rilievo::check_memory(before_reading, params.solve.memory_limit_bytes);

    const rilievo::Mesh mesh = named("reading '" + input + "'", hinted >= 0 ? before_reading.peak_bytes : 0.0, [&] { return rilievo::read_mesh(input); });
    if (dry_run) {
      const rilievo::InputSummary summary = rilievo::inspect_input(mesh, params);
      const rilievo::RunEstimate estimate = rilievo::estimate_run(mesh.vertices.rows());
      std::cout << nlohmann::json{{"input", rilievo::input_json(summary)}, {"estimate", estimate_json(estimate)}}.dump(2)
                << "\n";
      return 0;
    }
    std::optional<rilievo::HandleSets> handles;
    if (!handles_path.empty()) handles = rilievo::read_handles(handles_path, static_cast<int>(mesh.vertices.rows()));

    const auto progress = [quiet](const rilievo::StageEvent& event) {
      if (!quiet && event.seconds) std::fprintf(stderr, "rilievo: %-13s %8.3f s\n", event.stage.c_str(), *event.seconds);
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
      rilievo::write_mesh_atomic(output, printable ? printable->relief : with_vertices(mesh, relief.vertices));
      written.push_back(output);
      if (!solid_path.empty()) {
        rilievo::write_mesh_atomic(solid_path, printable->solid);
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
    if (!quiet)
      std::fprintf(stderr, "rilievo: %-13s %8.3f s  (%d back handles, %d attaching, %d connection)\n", "total",
                   relief.total_seconds, static_cast<int>(relief.handles.back.size()),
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
