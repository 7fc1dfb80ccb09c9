// rilievo: turns a mesh file into a high relief. Parses, runs the pipeline, writes the result
// and its report. Exit codes: 0 done, 2 bad input or arguments, 1 the computation failed.
#include <rilievo/mesh_io.hpp>
#include <rilievo/preview.hpp>
#include <rilievo/relief.hpp>
#include <rilievo/report.hpp>

#include <CLI/CLI.hpp>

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
  bool no_connect = false, quiet = false;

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

    const rilievo::Mesh mesh = rilievo::read_mesh(input);
    std::optional<rilievo::HandleSets> handles;
    if (!handles_path.empty()) handles = rilievo::read_handles(handles_path, static_cast<int>(mesh.vertices.rows()));

    const auto progress = [quiet](const std::string& stage, double seconds) {
      if (!quiet) std::fprintf(stderr, "rilievo: %-13s %8.3f s\n", stage.c_str(), seconds);
    };
    const rilievo::Relief relief = rilievo::make_relief(mesh, params, handles, progress);

    rilievo::write_mesh_atomic(output, with_vertices(mesh, relief.vertices));
    if (!report_path.empty()) {
      try {
        rilievo::write_text_atomic(report_path, rilievo::report_json(relief).dump(2) + "\n");
      } catch (...) {
        std::error_code ignored;
        std::filesystem::remove(output, ignored);  // a result without its report is half a result
        throw;
      }
    }
    if (!preview_prefix.empty())
      for (const std::string& picture : rilievo::write_previews(preview_prefix, mesh, relief))
        if (!quiet) std::fprintf(stderr, "rilievo: preview       %s\n", picture.c_str());
    if (!quiet)
      std::fprintf(stderr, "rilievo: %-13s %8.3f s  (%d back handles, %d attaching, %d connection)\n", "total",
                   relief.total_seconds, static_cast<int>(relief.handles.back.size()),
                   static_cast<int>(relief.handles.attaching.size()),
                   static_cast<int>(relief.handles.connection.size()));
    return 0;
  } catch (const rilievo::InputError& e) {
    return fail(2, e.what());
  } catch (const std::exception& e) {
    return fail(1, e.what());
  }
}
