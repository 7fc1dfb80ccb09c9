// rilievo_bench: the pipeline's time per stage and peak memory on generated and real meshes,
// against a bare CHOLMOD factor + solve of the same constrained system in the same process,
// each the best of a few runs taken in turns.
// Each case runs in a child process, so its peak memory is its own. Writes a Markdown table.
#include "base/threads.hpp"
#include "stages/frame.hpp"
#include "mesh/operators.hpp"
#include "mesh/png_image.hpp"
#include "stages/attachment_system.hpp"
#include "solve/solver.hpp"
#include "mesh/weld.hpp"

#include <rilievo/mesh_io.hpp>
#include <rilievo/relief.hpp>
#include <rilievo/shapes.hpp>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <numeric>
#include <optional>
#include <set>
#include <sstream>
#include <thread>

using namespace rilievo;

namespace {

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// One factorization and one solve of the system the pipeline solved last, nothing else.
double bare_factor_and_solve(const Mesh& mesh, const ReliefParams& params, const Relief& relief) {
  const Welding weld = weld_coincident(mesh);
  const ReliefFrame frame = make_frame(mesh.vertices, params.frame);
  const Vertices positions = to_normalized(frame, weld.surface.vertices);
  std::vector<int> fixed;
  // (Without the links between touching parts, which the pipeline's pattern also holds.)
  for (const auto* set : {&relief.handles.back, &relief.handles.attaching, &relief.handles.connection,
                          &relief.anchors, &relief.guards, &relief.raised})
    for (const int v : *set) fixed.push_back(weld.representative[v]);
  std::sort(fixed.begin(), fixed.end());
  fixed.erase(std::unique(fixed.begin(), fixed.end()), fixed.end());
  const SparseMatrix stiffness = cotangent_stiffness(positions, weld.surface.faces);
  const Eigen::VectorXd mass = lumped_mass(positions, weld.surface.faces);
  const SparseMatrix system = bilaplacian(stiffness, mass, params.solve.gradient_weight);
  const Eigen::VectorXd rhs = Eigen::VectorXd::Ones(system.rows());
  const Eigen::VectorXd values = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(fixed.size()));
  const auto start = std::chrono::steady_clock::now();
  const Eigen::VectorXd depth = solve_constrained(system, fixed, rhs, values);
  if (!depth.allFinite()) throw std::runtime_error("bare solve failed");
  return seconds_since(start);
}

// The process's largest resident set so far.
double peak_resident_mb() {
  struct rusage usage {};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss / 1024.0;  // kilobytes on Linux
}

// Ten handles removed (back handles first, then attaching points) and ten back handles added
// at the deepest vertices that are none yet: an artist's edit.
HandleSets edit_handles(const Relief& relief, int* changed) {
  HandleSets edited = relief.handles;
  const size_t from_back = std::min<size_t>(10, edited.back.size());
  const size_t from_attaching = std::min<size_t>(10 - from_back, edited.attaching.size());
  edited.back.erase(edited.back.begin(), edited.back.begin() + static_cast<long>(from_back));
  edited.attaching.erase(edited.attaching.begin(), edited.attaching.begin() + static_cast<long>(from_attaching));
  std::vector<int> order(static_cast<size_t>(relief.located.rows()));
  for (size_t v = 0; v < order.size(); ++v) order[v] = static_cast<int>(v);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return relief.located(a, 2) < relief.located(b, 2); });
  std::set<int> taken(relief.handles.back.begin(), relief.handles.back.end());
  taken.insert(relief.handles.attaching.begin(), relief.handles.attaching.end());
  taken.insert(relief.handles.connection.begin(), relief.handles.connection.end());
  int added = 0;
  for (size_t k = 0; k < order.size() && added < 10; k += 11)
    if (!taken.count(order[k])) edited.back.push_back(order[k]), ++added;
  std::sort(edited.back.begin(), edited.back.end());
  *changed = static_cast<int>(from_back + from_attaching) + added;
  return edited;
}

nlohmann::json run_case(const std::string& name, const Mesh& mesh, const Eigen::Vector3d& view, int repeats) {
  ReliefParams params;
  params.frame.view = view;
  // The pipeline and the bare factor + solve of the system it solved last take turns, and each
  // is credited with its best time: the speed of this machine drifts within a run and between
  // runs by up to 1.5×, and the least time is what the code costs when nothing else gets in
  // its way.
  std::vector<double> bare_times;
  std::optional<ReliefSolver> solver;  // one at a time: the peak memory is a run's own
  Relief relief;
  double first_run_peak_mb = 0.0;
  for (int run = 0; run < repeats; ++run) {
    solver.reset();
    solver.emplace(mesh, params);
    // Before the bare factor + solve, which runs beside the kept solver and would add its own
    // factorization to the peak.
    if (run == 0) first_run_peak_mb = peak_resident_mb();
    if (run == 0 || solver->relief().total_seconds < relief.total_seconds) relief = solver->relief();
    bare_times.push_back(bare_factor_and_solve(mesh, params, solver->relief()));
  }
  nlohmann::json result = {{"mesh", name},
                           {"vertices", mesh.vertices.rows()},
                           {"parts", relief.input.parts},
                           {"total", relief.total_seconds},
                           {"guard_rounds", relief.guard_rounds},
                           {"depth_solves", relief.depth_solves},
                           {"depth_predictions", relief.depth_predictions},
                           {"guards", relief.guards.size()},
                           {"factorizations", solver->factorizations()}};
  for (const StageTime& stage : relief.seconds) {
    result["stages"][stage.stage] = stage.seconds;
    result["memory"][stage.stage] = {{"resident_mb", stage.resident_bytes / 1e6}, {"kept_mb", stage.kept_bytes / 1e6}};
  }
  result["bare"] = *std::min_element(bare_times.begin(), bare_times.end());
  result["bare_times"] = bare_times;
  // Re-solves on the kept factorizations: another β, another α, edited handles.
  const double solve_seconds = result["stages"]["solve"].get<double>();
  const auto solve_stage = [](const Relief& r) {
    for (const StageTime& stage : r.seconds)
      if (stage.stage == "solve") return stage.seconds;
    return 0.0;
  };
  // β and α as Live moves them: the relief first, its quality figures when the slider rests.
  // β 1.5, not the run's automatic 2 at α 0.4: the same β would leave the right-hand side as it
  // was, and its forward solve kept.
  result["beta_resolve"] = solver->resolve_beta(1.5, Measure::ReliefOnly).total_seconds;
  for (const StageTime& stage : solver->relief().seconds) result["beta_stages"][stage.stage] = stage.seconds;
  result["beta_quality"] = solver->measure_quality().total_seconds - result["beta_resolve"].get<double>();
  result["alpha_resolve"] = solver->resolve_alpha(0.3, std::nullopt, Measure::ReliefOnly).total_seconds;
  for (const StageTime& stage : solver->relief().seconds) result["alpha_stages"][stage.stage] = stage.seconds;
  result["first_solve"] = solve_seconds;
  int changed = 0;
  const HandleSets edited = edit_handles(solver->resolve_alpha(params.locate.alpha, std::nullopt), &changed);
  const int factored = solver->factorizations();
  const Relief& updated = solver->resolve_handles(edited);
  result["handles_changed"] = changed;
  result["handles_resolve"] = updated.total_seconds;
  result["handles_resolve_solve"] = solve_stage(updated);
  for (const StageTime& stage : updated.seconds) result["handles_stages"][stage.stage] = stage.seconds;
  result["handles_guard_rounds"] = updated.guard_rounds;
  result["handles_factorizations"] = solver->factorizations() - factored;
  result["peak_mb"] = first_run_peak_mb;
  result["peak_with_resolves_mb"] = peak_resident_mb();  // and the bare solves beside it
  return result;
}

// Runs `work` in a child process and returns what it printed (one JSON document).
template <typename Work>
nlohmann::json in_child(Work&& work) {
  int channel[2];
  if (pipe(channel) != 0) throw std::runtime_error("pipe failed");
  const pid_t child = fork();
  if (child == 0) {
    close(channel[0]);
    std::string text;
    try {
      text = work().dump();
    } catch (const std::exception& error) {
      text = nlohmann::json{{"error", error.what()}}.dump();
    }
    if (write(channel[1], text.data(), text.size()) < 0) _exit(2);
    _exit(0);
  }
  close(channel[1]);
  std::string text;
  char buffer[4096];
  for (ssize_t got; (got = read(channel[0], buffer, sizeof buffer)) > 0;) text.append(buffer, got);
  close(channel[0]);
  int status = 0;
  waitpid(child, &status, 0);
  if (text.empty()) return {{"error", "the case crashed"}};
  return nlohmann::json::parse(text);
}

// Processes that keep a core each busy until they are ended: the benchmark's competition.
class BusyProcesses {
 public:
  explicit BusyProcesses(int count) {
    for (int k = 0; k < count; ++k) {
      const pid_t child = fork();
      if (child < 0) throw std::runtime_error("fork failed");
      if (child == 0)
        for (volatile unsigned long spin = 0;; spin = spin + 1) {
        }
      children_.push_back(child);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(200));  // scheduled, and the load seen
  }
  ~BusyProcesses() {
    for (const pid_t child : children_) kill(child, SIGKILL);
    for (const pid_t child : children_) waitpid(child, nullptr, 0);
  }
  BusyProcesses(const BusyProcesses&) = delete;
  BusyProcesses& operator=(const BusyProcesses&) = delete;

 private:
  std::vector<pid_t> children_;
};

double median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  return values[values.size() / 2];
}

// A run that shares the machine: the model alone (the best of `repeats`) and beside as many busy
// processes as there are cores (the median of at least five: the competition spreads them), with the
// threads chosen from the cores free and with every core's thread as before.
nlohmann::json busy_case(const std::string& name, const Mesh& mesh, const Eigen::Vector3d& view, int repeats) {
  nlohmann::json rows = nlohmann::json::array();
  const int cores = usable_cores();
  for (const int threads : {0, cores, 1}) {
    ReliefParams params;
    params.frame.view = view;
    params.solve.threads = threads;
    std::vector<double> alone, busy;
    int took_alone = 0, took_busy = 0;
    for (int run = 0; run < repeats; ++run) {
      const Relief relief = make_relief(mesh, params);
      alone.push_back(relief.total_seconds);
      took_alone = relief.threads;
    }
    {
      const BusyProcesses competition(cores);
      for (int run = 0; run < std::max(repeats, 5); ++run) {
        const Relief relief = make_relief(mesh, params);
        busy.push_back(relief.total_seconds);
        took_busy = relief.threads;
      }
    }
    rows.push_back({{"mesh", name},           {"vertices", mesh.vertices.rows()}, {"threads", threads},
                    {"busy_processes", cores}, {"alone", *std::min_element(alone.begin(), alone.end())},
                    {"busy", median(busy)},    {"busy_times", busy},
                    {"threads_alone", took_alone}, {"threads_busy", took_busy}});
  }
  return rows;
}

// A catalogue made by `engines` processes at once, each of `threads` threads (0: the cores free
// when each run starts), as rilievo-batch's engines make it: models a minute over `models` runs.
nlohmann::json batch_split(const Mesh& mesh, const Eigen::Vector3d& view, int models, int engines, int threads) {
  const auto started = std::chrono::steady_clock::now();
  std::vector<pid_t> children;
  for (int e = 0; e < engines; ++e) {
    const pid_t child = fork();
    if (child < 0) throw std::runtime_error("fork failed");
    if (child == 0) {
      ReliefParams params;
      params.frame.view = view;
      params.solve.threads = threads;
      for (int m = e; m < models; m += engines) make_relief(mesh, params);
      _exit(0);
    }
    children.push_back(child);
  }
  for (const pid_t child : children) waitpid(child, nullptr, 0);
  const double seconds = seconds_since(started);
  return {{"engines", engines}, {"threads", threads}, {"models", models}, {"seconds", seconds},
          {"models_per_minute", 60.0 * models / seconds}};
}

// Log-log plot of seconds against vertices: the pipeline in red, the bare factor + solve in
// blue, from the benchmark's own results. Decades are labelled on both axes.
void write_plot(const std::string& path, const std::vector<nlohmann::json>& results) {
  const int width = 720, height = 480, left = 90, right = 20, top = 20, bottom = 60;
  Image image(width, height, {255, 255, 255});
  double x_low = 1e300, x_high = 0, y_low = 1e300, y_high = 0;
  for (const auto& r : results) {
    x_low = std::min(x_low, r["vertices"].get<double>());
    x_high = std::max(x_high, r["vertices"].get<double>());
    y_low = std::min({y_low, r["bare"].get<double>(), r["total"].get<double>()});
    y_high = std::max({y_high, r["bare"].get<double>(), r["total"].get<double>()});
  }
  const double lx0 = std::floor(std::log10(x_low)), lx1 = std::ceil(std::log10(x_high));
  const double ly0 = std::floor(std::log10(y_low)), ly1 = std::ceil(std::log10(y_high));
  const auto px = [&](double v) { return left + (std::log10(v) - lx0) / (lx1 - lx0) * (width - left - right); };
  const auto py = [&](double s) { return height - bottom - (std::log10(s) - ly0) / (ly1 - ly0) * (height - top - bottom); };
  const Rgb grey{200, 200, 200}, black{0, 0, 0};
  for (double d = lx0; d <= lx1; ++d) {
    const int x = static_cast<int>(px(std::pow(10.0, d)));
    for (int y = top; y < height - bottom; ++y) image.at(x, y) = grey;
    const std::string label = std::to_string(static_cast<long long>(std::llround(std::pow(10.0, d))));
    const int label_width = 12 * static_cast<int>(label.size());
    image.text(label, std::clamp(x - label_width / 2, 0, width - label_width), height - bottom + 10, 2, black);
  }
  for (double d = ly0; d <= ly1; ++d) {
    const int y = static_cast<int>(py(std::pow(10.0, d)));
    for (int x = left; x < width - right; ++x) image.at(x, y) = grey;
    char label[32];
    std::snprintf(label, sizeof label, d < 0 ? "%.*f" : "%.0f", d < 0 ? static_cast<int>(-d) : 0, std::pow(10.0, d));
    image.text(label, 8, y - 7, 2, black);
  }
  const auto dot = [&](double x, double y, Rgb colour) {
    for (int dy = -4; dy <= 4; ++dy)
      for (int dx = -4; dx <= 4; ++dx)
        if (dx * dx + dy * dy <= 16 && image.inside(static_cast<int>(x) + dx, static_cast<int>(y) + dy))
          image.at(static_cast<int>(x) + dx, static_cast<int>(y) + dy) = colour;
  };
  for (const auto& r : results) {
    dot(px(r["vertices"].get<double>()), py(r["total"].get<double>()), {210, 40, 40});
    dot(px(r["vertices"].get<double>()), py(r["bare"].get<double>()), {40, 80, 210});
  }
  write_png(path, image);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Benchmark the relief pipeline against a bare CHOLMOD factor + solve."};
  std::vector<int> sizes{20000, 100000, 500000, 1000000};
  std::string shared, views, out;
  app.add_option("--sizes", sizes, "vertex counts of the generated blobs");
  app.add_option("--shared", shared, "../shared/meshes: adds igea, horse and armadillo-libigl when present");
  app.add_option("--views", views,
                 "tests/data/shared_views.json: with --shared, adds its multi-part and hard-surface meshes, each from "
                 "its view");
  app.add_option("--out", out, "write the Markdown table here too");
  std::string only;
  app.add_option("--only", only, "run only the cases whose name contains this (e.g. igea)");
  int repeats = 3;
  app.add_option("--repeat", repeats, "runs of the pipeline (and of the bare factor + solve) per case; the best counts")
      ->check(CLI::PositiveNumber);
  bool sharing = true;
  app.add_flag("!--no-sharing", sharing, "leave out the runs beside busy processes and the batch's thread splits");
  CLI11_PARSE(app, argc, argv);

  struct Case {
    std::string name;
    std::function<Mesh()> make;
    Eigen::Vector3d view;
  };
  std::vector<Case> cases;
  for (const int size : sizes)
    cases.push_back({"blob " + std::to_string(size), [size] { return shapes::blob_with_vertices(size); }, {0, 0, -1}});
  for (const int k : {4, 5, 6})
    cases.push_back({"figure (8 parts), k=" + std::to_string(k), [k] { return shapes::figure(k); }, {0, 0, -1}});
  if (!shared.empty())
    for (const auto& [file, view] : std::vector<std::pair<std::string, Eigen::Vector3d>>{
             {"horse.ply", {-1, 0, 0}}, {"armadillo-libigl.obj", {0, 0, -1}}, {"igea.ply", {0, 0, -1}}})
      if (std::filesystem::exists(std::filesystem::path(shared) / file)) {
        const std::string path = (std::filesystem::path(shared) / file).string();
        cases.push_back({file, [path] { return read_mesh(path); }, view});
      }
  // The many-part and hard-surface models, where connection handles and bad triangles cost most.
  if (!shared.empty() && !views.empty()) {
    const nlohmann::json shared_views = nlohmann::json::parse(std::ifstream(views));
    for (const char* kind : {"multi_part", "hard_surface"})
      for (const auto& [file, view] : shared_views.at(kind).items())
        if (std::filesystem::exists(std::filesystem::path(shared) / file)) {
          const std::string path = (std::filesystem::path(shared) / file).string();
          cases.push_back({file, [path] { return read_mesh(path); },
                           Eigen::Vector3d(view[0].get<double>(), view[1].get<double>(), view[2].get<double>())});
        }
  }

  const char* stage_names[] = {"frame",   "locate", "back_handles", "attach",   "connect",
                               "targets", "enhance", "solve",       "depth_fit", "quality"};
  std::ostringstream table;
  table << "| mesh | vertices | parts | total s | bare factor+solve s | total / bare | guard rounds | depth re-solves | depth predictions |";
  for (const char* stage : stage_names) table << " " << stage << " s |";
  table << " peak MB |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|";
  for (size_t i = 0; i < std::size(stage_names); ++i) table << "---:|";
  table << "---:|\n";
  std::ostringstream resolves;
  resolves << "| mesh | vertices | first run s | β re-solve s | β / first | α re-solve s | α / first | "
              "then quality s | handles changed | handles re-solve s | handles / bare | "
              "factorizations (first run, handles) |\n"
              "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  std::vector<nlohmann::json> measured;
  for (const Case& c : cases) {
    if (c.name.find(only) == std::string::npos) continue;
    std::cerr << "bench: " << c.name << " ..." << std::endl;
    const nlohmann::json r = in_child([&] { return run_case(c.name, c.make(), c.view, repeats); });
    if (!r.contains("error")) measured.push_back(r);
    if (r.contains("error")) {
      table << "| " << c.name << " | failed: " << r["error"].get<std::string>() << " |\n";
      continue;
    }
    char line[256];
    std::snprintf(line, sizeof line, "| %s | %lld | %d | %.2f | %.2f | %.2f | %d | %d | %d |", c.name.c_str(),
                  r["vertices"].get<long long>(), r["parts"].get<int>(), r["total"].get<double>(),
                  r["bare"].get<double>(), r["total"].get<double>() / r["bare"].get<double>(), r["guard_rounds"].get<int>(),
                  r["depth_solves"].get<int>(), r["depth_predictions"].get<int>());
    table << line;
    for (const char* stage : stage_names) {
      std::snprintf(line, sizeof line, " %.2f |", r["stages"].value(stage, 0.0));
      table << line;
    }
    std::snprintf(line, sizeof line, " %.0f |\n", r["peak_mb"].get<double>());
    table << line;
    const double first = r["total"].get<double>();
    std::snprintf(line, sizeof line, "| %s | %lld | %.2f | %.3f | %.3f | %.3f | %.3f | %.3f | %d | %.3f | %.3f | %d, %d |\n",
                  c.name.c_str(), r["vertices"].get<long long>(), first, r["beta_resolve"].get<double>(),
                  r["beta_resolve"].get<double>() / first, r["alpha_resolve"].get<double>(),
                  r["alpha_resolve"].get<double>() / first, r["beta_quality"].get<double>(), r["handles_changed"].get<int>(),
                  r["handles_resolve"].get<double>(), r["handles_resolve"].get<double>() / r["bare"].get<double>(),
                  r["factorizations"].get<int>(), r["handles_factorizations"].get<int>());
    resolves << line;
    std::cerr << "bench: " << c.name << ": " << r.dump() << std::endl;
  }
  table << "\nRe-solves on the kept factorizations: another β and another α as Live makes them (the relief, then its "
           "quality figures once the slider rests), and edited handles as Re-solve makes them (quality included):\n\n"
        << resolves.str();
  if (sharing && only.empty()) {
    // A CAD model of many parts, where the parallel loops are many and short: AntiqueCamera when
    // the shared meshes are there, else the generated figure.
    std::string name = "figure (8 parts), k=4";
    std::function<Mesh()> make = [] { return shapes::figure(4); };
    Eigen::Vector3d view(0, 0, -1);
    const std::filesystem::path camera = std::filesystem::path(shared) / "AntiqueCamera.obj";
    if (!shared.empty() && std::filesystem::exists(camera)) {
      name = "AntiqueCamera.obj";
      make = [path = camera.string()] { return read_mesh(path); };
    }
    std::cerr << "bench: " << name << " beside busy processes ..." << std::endl;
    const nlohmann::json rows = in_child([&] { return busy_case(name, make(), view, repeats); });
    table << "\nA run beside busy processes, as many as the cores, started by the benchmark (alone: the best of "
          << repeats << " runs; beside them: the median of " << std::max(repeats, 5) << "), with the threads chosen from the cores free (0), as "
                         "many as the cores (as every run took them before), and one:\n\n"
             "| mesh | vertices | threads asked | took alone | took beside | busy processes | alone s | beside s | "
             "beside / alone |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|\n";
    for (const nlohmann::json& row : rows.is_array() ? rows : nlohmann::json::array()) {
      char line[256];
      std::snprintf(line, sizeof line, "| %s | %lld | %d | %d | %d | %d | %.2f | %.2f | %.2f |\n",
                    row["mesh"].get<std::string>().c_str(), row["vertices"].get<long long>(), row["threads"].get<int>(),
                    row["threads_alone"].get<int>(), row["threads_busy"].get<int>(), row["busy_processes"].get<int>(),
                    row["alone"].get<double>(), row["busy"].get<double>(),
                    row["busy"].get<double>() / row["alone"].get<double>());
      table << line;
    }
    std::cerr << "bench: beside busy processes: " << rows.dump() << std::endl;
    // The batch: the same model 12 times by 1 or 2 engines at once, each at each thread count.
    const Mesh model = make();
    const int cores = usable_cores();
    table << "\nA catalogue of the same model 12 times, made by engine processes side by side as rilievo-batch's "
             "are, at each split of the "
          << cores << " cores (threads 0: each run takes the cores free when it starts):\n\n"
                      "| engines at once | threads each | seconds | models a minute |\n|---:|---:|---:|---:|\n";
    for (const int engines : {1, cores})
      for (const int threads : {1, cores, 0}) {
        const nlohmann::json split = batch_split(model, view, 12, engines, threads);
        char line[160];
        std::snprintf(line, sizeof line, "| %d | %d | %.2f | %.1f |\n", engines, threads, split["seconds"].get<double>(),
                      split["models_per_minute"].get<double>());
        table << line;
        std::cerr << "bench: batch split: " << split.dump() << std::endl;
      }
  }
  std::cout << table.str();
  if (!out.empty()) {
    std::ofstream(out) << table.str();
    if (!measured.empty()) write_plot(std::filesystem::path(out).replace_extension(".png").string(), measured);
  }
  return 0;
}
