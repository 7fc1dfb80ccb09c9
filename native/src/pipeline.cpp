// The pipeline in the paper's order: frame and initial location (3.1), back handles and
// attaching points (3.2), handle targets (3.2), connection handles (3.3), detail enhancement
// and the attachment solve (3.4), then the quality measures.
#include "attach.hpp"
#include "back_handles.hpp"
#include "enhance.hpp"
#include "frame.hpp"
#include "hygiene.hpp"
#include "locate.hpp"
#include "operators.hpp"
#include "parts.hpp"
#include "quality.hpp"
#include "solver.hpp"
#include "stage.hpp"
#include "targets.hpp"
#include "topology.hpp"
#include "weld.hpp"

#include <rilievo/relief.hpp>
#include <rilievo/resources.hpp>

#ifdef _OPENMP
#include <omp.h>
#endif

#include <algorithm>
#include <chrono>
#include <functional>
#include <future>
#include <list>
#include <set>
#include <stdexcept>
#include <string>

namespace rilievo {

namespace {

// Depth below which a front-visible vertex counts as pulled behind the plane and gets pinned:
// a ten-thousandth of the model's longest side (0.02 mm on a 200 mm relief), below what a
// printer or a mill resolves and a tenth of what the quality measures call cut. Closer to the
// plane, the solve's dips are not cuts, and pinning them cost a round of their own (24 vertices
// between 3e-6 and 2e-5 behind it at 1M vertices: 4 s).
constexpr double guard_depth = -1e-4;

std::vector<int> sorted_unique(std::vector<int> indices) {
  std::sort(indices.begin(), indices.end());
  indices.erase(std::unique(indices.begin(), indices.end()), indices.end());
  return indices;
}

// An artist's sets, cleaned: in range, each vertex in one set only (attaching before back
// before connection, the order in which a vertex's target is most specific).
HandleSets clean_handles(const HandleSets& given, int vertex_count) {
  const auto check = [&](const std::vector<int>& set, const char* name) {
    for (const int v : set)
      if (v < 0 || v >= vertex_count)
        throw InputError(std::string("handle ") + std::to_string(v) + " in '" + name +
                         "' does not exist (the mesh has " + std::to_string(vertex_count) + " vertices)");
  };
  check(given.attaching, "attaching");
  check(given.back, "back");
  check(given.connection, "connection");
  HandleSets clean;
  clean.attaching = sorted_unique(given.attaching);
  std::set<int> taken(clean.attaching.begin(), clean.attaching.end());
  for (const int v : sorted_unique(given.back))
    if (taken.insert(v).second) clean.back.push_back(v);
  for (const int v : sorted_unique(given.connection))
    if (taken.insert(v).second) clean.connection.push_back(v);
  return clean;
}

// Runs the calling thread's parallel loops on its own core alone while it lives: the stages
// that run beside the system's analysis have time to spare, the analysis on the other core has
// none.
class OwnCoreOnly {
 public:
  OwnCoreOnly() {
#ifdef _OPENMP
    threads_ = omp_get_max_threads();
    omp_set_num_threads(1);
#endif
  }
  ~OwnCoreOnly() {
#ifdef _OPENMP
    omp_set_num_threads(threads_);
#endif
  }
  OwnCoreOnly(const OwnCoreOnly&) = delete;
  OwnCoreOnly& operator=(const OwnCoreOnly&) = delete;

 private:
  int threads_ = 1;
};

// The surface every stage works on: coincident vertices welded, slivers left out. Refuses an
// input with no surface left.
struct SolveSurface {
  Welding weld;
  Mesh welded;  // the welded surface with its slivers still in: what the hygiene report inspects
  int slivers_left_out = 0;

  MeshHygiene hygiene(const Mesh& input) const {
    MeshHygiene counted = inspect_mesh(input, welded);
    counted.slivers_left_out = slivers_left_out;
    return counted;
  }
};

SolveSurface solve_surface(const Mesh& mesh) {
  SolveSurface surface{weld_coincident(mesh), {}, 0};
  if (surface.weld.surface.faces.rows() == 0)
    throw InputError("every face names one position twice (repeated or coincident corners): there is no surface");
  surface.welded = surface.weld.surface;
  surface.slivers_left_out = leave_out_slivers(surface.weld.surface);
  if (surface.weld.surface.faces.rows() == 0)
    throw InputError("the mesh has no area: the corners of every face lie on a line (or nearly)");
  return surface;
}

}  // namespace

// Every stage works on the welded surface (one vertex per position, see weld.hpp); the input's
// own vertices come back only in finish() and in the handle indices the caller sees.
struct ReliefSolver::State {
  Mesh mesh;
  ReliefParams params;
  ProgressFn progress;

  Welding weld;
  Adjacency adjacency;
  PartLabels parts;        // connected pieces of the welded surface: each needs a constraint
  PartLabels input_parts;  // the input's own parts, per surface vertex: what connection handles join
  int input_part_count = 0;
  ReliefFrame frame;
  Vertices normalized;     // rotated, normalized surface: the operators' geometry
  Vertices reference;      // normalized surface translated so the reference point is at z = 0
  std::optional<QualityReference> compared_with;  // its normals and normal map, for every solve's quality
  std::vector<double> face_sign;
  Location location;
  double mean_edge = 0.0;  // normalized units
  double epsilon = 0.0;    // normalized units

  HandleSets handles;  // surface indices
  std::vector<std::pair<int, int>> connection_pairs;  // depend on the mesh only: found once
  bool pairs_found = false;
  std::vector<int> anchors;
  std::vector<int> constrained;      // handles in use and anchors, ascending
  Eigen::VectorXd constrained_target;  // their target depths, same order
  std::vector<int> guards;

  SparseMatrix stiffness;
  Eigen::VectorXd mass;
  SparseMatrix system;
  double system_norm = 0.0;  // ‖A‖∞, for the residual check
  Eigen::VectorXd divergence;
  Eigen::VectorXd model_detail;  // the uncompressed model's detail angles: computed once, kept for re-solves
  Vertices compressed_normals, compressed_smoothed;  // n and n° of the compressed mesh, at α = smoothed_alpha
  double smoothed_alpha = 0.0;                       // 0 until the first enhancement: α is never 0
  std::future<CholmodAnalysis> pending_analysis;  // started once the mesh is welded, on the other core
  std::optional<OwnCoreOnly> beside_analysis;     // until it is done
  std::optional<CholmodAnalysis> analysis;        // of the system's pattern: shared by every fixed set
  std::list<ConstrainedSystem> solvers;     // factorizations kept for re-solves, least recently used first
  std::vector<int> fixed;                   // what the last solve held fixed, ascending
  int factorizations = 0;

  Relief relief;
  std::chrono::steady_clock::time_point started;

  template <typename Work>
  void stage(const std::string& name, Work&& work) {
    run_stage(name, progress, needed_bytes(), relief.seconds, work);
  }
  double needed_bytes() const { return estimate_run(mesh.vertices.rows()).peak_bytes; }

  void run(const std::optional<HandleSets>& given);
  void prepare();
  void select_handles(const std::optional<HandleSets>& given);
  void set_targets();
  void enhance();
  void solve();
  Eigen::VectorXd solve_fixing(const Eigen::VectorXd& rhs, const Eigen::VectorXd& fixed_values);
  void deform_and_finish(Measure measured);  // targets, enhancement, solve, quality, output: what a change of α or β redoes
  void measure();
  void finish();

  bool solves() const { return params.method != Method::Compress; }
  const Faces& faces() const { return weld.surface.faces; }
  std::vector<int> to_input(const std::vector<int>& surface_vertices) const;
  void summarize_parts();
  void lift_clusters(std::vector<std::pair<int, double>>& targets) const;
  Eigen::VectorXd relief_depth;  // normalized
};

void ReliefSolver::State::run(const std::optional<HandleSets>& given) {
  started = std::chrono::steady_clock::now();
  validate_mesh(mesh);
  validate_params(params);
  check_memory(estimate_run(mesh.vertices.rows()), params.solve.memory_limit_bytes);
  stage("frame", [&] { prepare(); });
  stage("locate", [&] {
    location = locate(normalized, faces(), params.locate);
    for (size_t v = 0; v < parts.part.size(); ++v)
      if (parts.part[v] < 0) location.visibility.from_back[v] = location.visibility.from_front[v] = 0;
    reference = normalized;
    reference.col(2) = location.depth;
    // What the quality measures compare with, rasterized now, while the system's ordering still
    // runs on the other core, rather than after the solve.
    compared_with = quality_reference(reference, faces(), face_sign);
  });
  if (solves()) select_handles(given);
  deform_and_finish(Measure::Quality);
}

void ReliefSolver::State::deform_and_finish(Measure measured) {
  if (solves()) {
    set_targets();
    stage("enhance", [&] { enhance(); });
    stage("solve", [&] { solve(); });
  } else {
    relief_depth = location.positions.col(2).cwiseMax(0.0);  // the compress baseline
  }
  if (measured == Measure::Quality) {
    stage("quality", [&] { measure(); });
  } else {
    relief.quality = Quality{};
    relief.quality.measured = false;
  }
  finish();
}

void ReliefSolver::State::prepare() {
  frame = make_frame(mesh.vertices, params.frame);
  SolveSurface surface = solve_surface(mesh);
  weld = std::move(surface.weld);
  const int n = static_cast<int>(weld.surface.vertices.rows());
  normalized = to_normalized(frame, weld.surface.vertices);
  adjacency = vertex_adjacency(n, faces());
  if (solves()) {
    // The system depends on the mesh only. Its ordering (on large meshes METIS, single-threaded,
    // as long as a factorization at 100k vertices) needs its pattern only, which the adjacency
    // gives: it starts first and runs on the other core while this one assembles the system and
    // the rest of the stages work out the hygiene report, handles, targets and enhancement.
    const bool laplacian = params.method == Method::Laplacian;
    pending_analysis = std::async(std::launch::async, [pattern = ring_pattern(adjacency, laplacian ? 1 : 2)] {
      return CholmodAnalysis(pattern);
    });
    beside_analysis.emplace();
    stiffness = cotangent_stiffness(normalized, faces(), adjacency);
    mass = lumped_mass(normalized, faces());
    system = laplacian ? stiffness : bilaplacian(stiffness, mass, params.solve.gradient_weight);
    Eigen::VectorXd row_sums = Eigen::VectorXd::Zero(system.rows());
    for (Eigen::Index c = 0; c < system.outerSize(); ++c)
      for (SparseMatrix::InnerIterator it(system, c); it; ++it) row_sums[it.row()] += std::abs(it.value());
    system_norm = row_sums.maxCoeff();
  }
  relief.input.hygiene = surface.hygiene(mesh);

  parts = label_parts(n, faces());
  const PartLabels own = label_parts(static_cast<int>(mesh.vertices.rows()), mesh.faces);
  input_part_count = own.count;
  input_parts.count = own.count;
  input_parts.part.assign(n, -1);
  for (size_t v = 0; v < own.part.size(); ++v)
    if (own.part[v] >= 0 && input_parts.part[weld.representative[v]] < 0)
      input_parts.part[weld.representative[v]] = own.part[v];

  face_sign = outward_face_signs(normalized, faces(), parts.part, parts.count);
  mean_edge = mean_edge_length(normalized, faces());
  epsilon = params.connect.epsilon ? *params.connect.epsilon * frame.scale : mean_edge;
}

void ReliefSolver::State::select_handles(const std::optional<HandleSets>& given) {
  const Vertices& compressed = location.positions;
  if (given) {
    stage("handles", [&] {
      const HandleSets clean = clean_handles(*given, static_cast<int>(mesh.vertices.rows()));
      const auto surface = [&](const std::vector<int>& vertices) {
        std::vector<int> mapped;
        for (const int v : vertices) mapped.push_back(weld.representative[v]);
        return mapped;
      };
      handles = clean_handles({surface(clean.back), surface(clean.attaching), surface(clean.connection)},
                              static_cast<int>(compressed.rows()));
      if (!pairs_found) connection_pairs = connection_handles(normalized, input_parts, epsilon);
      pairs_found = true;
    });
    return;
  }
  std::vector<int> back_handles;
  stage("back_handles", [&] {
    const Vertices normals = vertex_normals(compressed, faces(), face_sign);
    const Eigen::VectorXd curvature = mean_curvature(
        compressed, cotangent_stiffness(compressed, faces()), lumped_mass(compressed, faces()), normals);
    back_handles = cluster_in_voxels(
        compressed,
        back_handle_candidates(compressed, normals, curvature, location.visibility.from_back, params.back_handles),
        params.back_handles.grid);
  });
  stage("attach", [&] { handles = select_attaching(compressed, back_handles, params.attach); });
  stage("connect", [&] {
    // The pairs are found even when they are not used, so the quality report can show what
    // happens to them without connection handles.
    connection_pairs = connection_handles(normalized, input_parts, epsilon);
    pairs_found = true;
    if (!params.connect.enabled) return;
    std::vector<int> paired;
    for (const auto& [v, w] : connection_pairs) paired.push_back(v);
    std::set<int> taken(handles.back.begin(), handles.back.end());
    taken.insert(handles.attaching.begin(), handles.attaching.end());
    for (const int v : sorted_unique(paired))
      if (!taken.count(v)) handles.connection.push_back(v);
  });
}

void ReliefSolver::State::set_targets() {
  stage("targets", [&] {
    const Vertices& compressed = location.positions;
    const Eigen::VectorXd back_movement = harmonic_movements(compressed, handles.back, handles.attaching);

    // Every back handle's movement, attaching points included: the sources for interpolation.
    std::vector<int> sources(handles.attaching);
    sources.insert(sources.end(), handles.back.begin(), handles.back.end());
    Eigen::VectorXd source_movement(static_cast<Eigen::Index>(sources.size()));
    for (size_t k = 0; k < handles.attaching.size(); ++k) source_movement[k] = -compressed(handles.attaching[k], 2);
    source_movement.tail(static_cast<Eigen::Index>(handles.back.size())) = back_movement;

    std::vector<std::pair<int, double>> targets;
    for (const int v : handles.attaching) targets.emplace_back(v, 0.0);
    if (params.method != Method::AttachOnly) {
      for (size_t k = 0; k < handles.back.size(); ++k)
        targets.emplace_back(handles.back[k], compressed(handles.back[k], 2) + back_movement[k]);
      const Eigen::VectorXd connection_movement =
          interpolate_movements(compressed, handles.connection, sources, source_movement);
      for (size_t k = 0; k < handles.connection.size(); ++k)
        targets.emplace_back(handles.connection[k], compressed(handles.connection[k], 2) + connection_movement[k]);
    }

    std::vector<bool> is_constrained(compressed.rows(), false);
    for (const auto& [v, depth] : targets) is_constrained[v] = true;
    anchors = fallback_anchors(compressed, parts, is_constrained);
    const Eigen::VectorXd anchor_movement = interpolate_movements(compressed, anchors, sources, source_movement);
    for (size_t k = 0; k < anchors.size(); ++k)
      targets.emplace_back(anchors[k], compressed(anchors[k], 2) + anchor_movement[k]);
    // Vertices on no face take no part in the surface: they stay where the location put them.
    for (size_t v = 0; v < parts.part.size(); ++v)
      if (parts.part[v] < 0 && !is_constrained[v]) targets.emplace_back(static_cast<int>(v), compressed(v, 2));
    // Nothing the viewer sees may be sent behind the plane, not even by a handle's target. Paired
    // connection handles are lifted together, by what the deepest visible one of their cluster
    // needs, so touching parts stay touching.
    lift_clusters(targets);
    for (auto& [v, depth] : targets)
      if (location.visibility.from_front[v]) depth = std::max(depth, 0.0);

    std::sort(targets.begin(), targets.end());
    constrained.clear();
    constrained_target.resize(static_cast<Eigen::Index>(targets.size()));
    for (size_t k = 0; k < targets.size(); ++k) {
      constrained.push_back(targets[k].first);
      constrained_target[static_cast<Eigen::Index>(k)] = targets[k].second;
    }
  });
  summarize_parts();
}

// Per part of the input: attached when it has a back handle or attaching point of its own,
// connected when its piece of the welded surface is held through connection handles or shared
// vertices, fallback when only an anchor holds that piece.
void ReliefSolver::State::summarize_parts() {
  std::vector<bool> attached(input_part_count, false), reached(parts.count, false), anchored(parts.count, false);
  const auto mark_attached = [&](const std::vector<int>& vertices) {
    for (const int v : vertices)
      if (input_parts.part[v] >= 0) attached[input_parts.part[v]] = true;
  };
  mark_attached(handles.attaching);
  if (params.method != Method::AttachOnly) mark_attached(handles.back);
  for (const int v : anchors) anchored[parts.part[v]] = true;
  for (const int v : constrained)
    if (parts.part[v] >= 0 && !anchored[parts.part[v]]) reached[parts.part[v]] = true;

  std::vector<int> piece_of(input_part_count, -1);
  for (size_t v = 0; v < input_parts.part.size(); ++v)
    if (input_parts.part[v] >= 0) piece_of[input_parts.part[v]] = parts.part[v];
  relief.parts = {input_part_count, 0, 0, 0};
  for (int p = 0; p < input_part_count; ++p) {
    if (attached[p]) ++relief.parts.attached;
    else if (piece_of[p] >= 0 && reached[piece_of[p]]) ++relief.parts.connected;
    else ++relief.parts.fallback;
  }
}

void ReliefSolver::State::lift_clusters(std::vector<std::pair<int, double>>& targets) const {
  std::vector<int> slot(weld.surface.vertices.rows(), -1);  // index in targets of connection handles
  for (size_t k = 0; k < targets.size(); ++k)
    if (std::binary_search(handles.connection.begin(), handles.connection.end(), targets[k].first))
      slot[targets[k].first] = static_cast<int>(k);
  std::vector<int> cluster(targets.size());
  for (size_t k = 0; k < cluster.size(); ++k) cluster[k] = static_cast<int>(k);
  const std::function<int(int)> root = [&](int k) { return cluster[k] == k ? k : cluster[k] = root(cluster[k]); };
  for (const auto& [v, w] : connection_pairs)
    if (slot[v] >= 0 && slot[w] >= 0) cluster[root(slot[v])] = root(slot[w]);
  std::vector<double> lift(targets.size(), 0.0);
  for (size_t k = 0; k < targets.size(); ++k)
    if (slot[targets[k].first] >= 0 && location.visibility.from_front[targets[k].first])
      lift[root(static_cast<int>(k))] = std::max(lift[root(static_cast<int>(k))], -targets[k].second);
  for (size_t k = 0; k < targets.size(); ++k)
    if (slot[targets[k].first] >= 0) targets[k].second += lift[root(static_cast<int>(k))];
}

void ReliefSolver::State::enhance() {
  const double beta = resolved_beta(params.enhance, params.locate.alpha);
  relief.beta = beta;
  const Vertices& compressed = location.positions;
  const int passes = params.enhance.smoothing_iterations;
  Eigen::VectorXd limit;
  if (params.enhance.detail_limit > 0.0) {
    if (model_detail.size() == 0)
      model_detail = detail_angles(vertex_normals(normalized, faces(), face_sign), adjacency, passes);
    limit = params.enhance.detail_limit * model_detail;
  }
  // The compressed normals and their smoothing depend on α only: a change of β reuses them.
  if (smoothed_alpha != params.locate.alpha) {
    compressed_normals = vertex_normals(compressed, faces(), face_sign);
    compressed_smoothed = smoothed_normals(compressed_normals, adjacency, passes);
    smoothed_alpha = params.locate.alpha;
  }
  const Vertices enhanced = enhanced_normals(compressed_normals, compressed_smoothed, beta, limit);
  divergence =
      corner_divergence(normalized, faces(), target_corner_depths(compressed, faces(), enhanced, face_sign));
}

// Solves with `fixed` held: on the kept factorization that needs the fewest new forward solves
// for it when the Schur complement of the difference costs less than a factorization, else on
// a new one (numeric work only: the analysis is shared). Kept: the first factorization (of the
// set a run starts from) and the two used last.
Eigen::VectorXd ReliefSolver::State::solve_fixing(const Eigen::VectorXd& rhs, const Eigen::VectorXd& fixed_values) {
  constexpr size_t kept_factorizations = 3;
  // Measured on the benchmark's meshes: a solve runs at a quarter to a sixth of the
  // factorization's flop rate, and the sparse forward solve of one unknown of a difference
  // costs about a twentieth of a solve at 100k vertices; the larger figures keep the choice on
  // the safe side. An update costs one solve, those forward solves and the Schur complement's LU.
  constexpr double solve_rate_penalty = 6.0, forward_share = 0.1;
  if (!analysis) {
    analysis.emplace(pending_analysis.get());
    beside_analysis.reset();
  }
  auto nearest = solvers.end();
  size_t unsolved = 0, distance = 0;
  for (auto kept = solvers.begin(); kept != solvers.end(); ++kept) {
    const size_t u = kept->unsolved_columns(fixed), d = kept->difference(fixed);
    if (nearest == solvers.end() || u < unsolved || (u == unsolved && d < distance)) nearest = kept, unsolved = u, distance = d;
  }
  const double dense = static_cast<double>(distance);  // the Schur complement's side: its LU costs about 2·d³
  const double update_flops =
      solve_rate_penalty * 4.0 * analysis->factor_nonzeros() * (1.0 + forward_share * static_cast<double>(unsolved)) +
      2.0 * dense * dense * dense;
  const bool update_pays = nearest != solvers.end() && (distance == 0 || update_flops < analysis->factor_flops());
  if (update_pays) {
    if (nearest != solvers.begin()) solvers.splice(solvers.end(), solvers, nearest);
  } else {
    if (solvers.size() == kept_factorizations) solvers.erase(std::next(solvers.begin()));
    solvers.emplace_back(system, *analysis, fixed);
    ++factorizations;
    nearest = std::prev(solvers.end());
  }
  return nearest->solve(rhs, fixed, fixed_values);
}

void ReliefSolver::State::solve() {
  const Eigen::VectorXd rhs = params.method == Method::Laplacian
                                  ? divergence
                                  : bilaplacian_rhs(stiffness, mass, divergence, params.solve.gradient_weight);

  // Active set: front-visible vertices that the solve pulls behind the plane are pinned onto
  // it, and the system is solved again, until none is left or the rounds run out. The rounds
  // start with the front-visible vertices that the location put behind the plane already
  // pinned: the solve moves handles towards the plane, not away from it, so it would pull
  // nearly all of them behind again, and pinning them from the start saves the factorization a
  // second round would need. The start depends on the mesh and the handles only (not on α or
  // β, since the sign of α·d̄ is the sign of d̄), so a re-solve begins where a fresh run does,
  // ends where it does, and the kept factorization of the first round serves it.
  std::vector<bool> is_constrained(parts.part.size(), false);
  for (const int v : constrained) is_constrained[v] = true;
  guards.clear();
  for (size_t v = 0; v < is_constrained.size(); ++v)
    if (location.visibility.from_front[v] && location.depth[static_cast<Eigen::Index>(v)] < 0.0 && !is_constrained[v])
      guards.push_back(static_cast<int>(v));
  relief.guard_rounds = 0;
  for (;;) {
    std::vector<std::pair<int, double>> order;
    for (size_t k = 0; k < constrained.size(); ++k) order.emplace_back(constrained[k], constrained_target[k]);
    for (const int v : guards) order.emplace_back(v, 0.0);
    std::sort(order.begin(), order.end());
    fixed.clear();
    Eigen::VectorXd fixed_values(static_cast<Eigen::Index>(order.size()));
    for (size_t k = 0; k < order.size(); ++k) {
      fixed.push_back(order[k].first);
      fixed_values[static_cast<Eigen::Index>(k)] = order[k].second;
    }
    relief_depth = solve_fixing(rhs, fixed_values);
    if (!relief_depth.allFinite())
      throw std::runtime_error("the solve produced non-finite depths (degenerate mesh?)");
    std::vector<int> cut;
    for (Eigen::Index v = 0; v < relief_depth.size(); ++v)
      if (location.visibility.from_front[v] && relief_depth[v] < guard_depth &&
          !std::binary_search(fixed.begin(), fixed.end(), static_cast<int>(v)))
        cut.push_back(static_cast<int>(v));
    if (cut.empty() || relief.guard_rounds >= params.solve.max_guard_rounds) break;
    guards.insert(guards.end(), cut.begin(), cut.end());
    guards = sorted_unique(guards);
    ++relief.guard_rounds;
  }

  // No silent nonsense: the free rows of the system must hold, relative to ‖b‖ + ‖A‖·‖x‖
  // (infinity norms), which stays meaningful when the targets and the depths are all near 0.
  const Eigen::VectorXd applied = system * relief_depth;
  double worst = 0.0;
  for (Eigen::Index v = 0; v < relief_depth.size(); ++v)
    if (!std::binary_search(fixed.begin(), fixed.end(), static_cast<int>(v)))
      worst = std::max(worst, std::abs(applied[v] - rhs[v]));
  const double scale = rhs.cwiseAbs().maxCoeff() + system_norm * relief_depth.cwiseAbs().maxCoeff();
  relief.residual = scale > 0.0 ? worst / scale : 0.0;
  if (!(relief.residual <= 1e-8))
    throw std::runtime_error("the solve's relative residual is " + std::to_string(relief.residual) +
                             ": the system is numerically singular (degenerate faces, or a part held by almost nothing)");
}

void ReliefSolver::State::measure() {
  Vertices relief_normalized = normalized;
  relief_normalized.col(2) = relief_depth;
  // The compress baseline flattens what lies behind the plane onto it: that is its cut.
  const Eigen::VectorXd uncut = solves() ? relief_depth : Eigen::VectorXd(location.positions.col(2));
  const QualityInputs inputs{reference, relief_normalized, uncut, faces(), location.visibility.from_front,
                             face_sign, location.raster_resolution, visibility_tolerance(mean_edge)};
  relief.quality = rilievo::measure_quality(inputs, *compared_with);
  relief.quality.connection_stretch = connection_stretch(relief_normalized, connection_pairs, epsilon);
  if (solves()) relief.quality.cusp_share = cusp_share(stiffness, divergence, relief_depth, fixed);
}

std::vector<int> ReliefSolver::State::to_input(const std::vector<int>& surface_vertices) const {
  std::vector<int> input;
  input.reserve(surface_vertices.size());
  for (const int v : surface_vertices) input.push_back(weld.first[v]);
  return sorted_unique(input);
}

void ReliefSolver::State::finish() {
  // Back to the input's vertices: each takes the depth of its position on the surface.
  Vertices relief_normalized = to_normalized(frame, mesh.vertices);
  Vertices input_reference = relief_normalized, located = relief_normalized;
  for (Eigen::Index v = 0; v < relief_normalized.rows(); ++v) {
    const int w = weld.representative[v];
    relief_normalized(v, 2) = relief_depth[w];
    input_reference(v, 2) = reference(w, 2);
    located(v, 2) = location.positions(w, 2);
  }
  relief.vertices = from_normalized(frame, relief_normalized, location.reference_z, params.output_frame);
  relief.located = from_normalized(frame, located, location.reference_z, params.output_frame);
  relief.depth = relief_normalized.col(2) / frame.scale;
  relief.reference = input_reference / frame.scale;
  relief.handles = {to_input(handles.back), to_input(handles.attaching), to_input(handles.connection)};
  relief.anchors = to_input(anchors);
  relief.guards = to_input(guards);
  relief.params = params;
  relief.epsilon = epsilon / frame.scale;
  if (!solves()) relief.beta = resolved_beta(params.enhance, params.locate.alpha);
  relief.input.vertices = static_cast<int>(mesh.vertices.rows());
  relief.input.faces = static_cast<int>(mesh.faces.rows());
  relief.input.parts = input_part_count;
  relief.input.welded_vertices = weld.merged;
  relief.input.depth_extent = (normalized.col(2).maxCoeff() - normalized.col(2).minCoeff()) / frame.scale;
  if (relief.parts.total == 0) relief.parts.total = input_part_count;
  relief.total_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
}

ReliefSolver::ReliefSolver(const Mesh& mesh, const ReliefParams& params, const std::optional<HandleSets>& handles,
                           const ProgressFn& progress)
    : state_(std::make_unique<State>()) {
  try {
    state_->mesh = mesh;
    state_->params = params;
    state_->progress = progress;
    state_->run(handles);
  } catch (...) {
    rethrow_named("making the relief", estimate_run(mesh.vertices.rows()).peak_bytes);
  }
}

ReliefSolver::~ReliefSolver() = default;
ReliefSolver::ReliefSolver(ReliefSolver&&) noexcept = default;
ReliefSolver& ReliefSolver::operator=(ReliefSolver&&) noexcept = default;

const Relief& ReliefSolver::relief() const { return state_->relief; }
int ReliefSolver::factorizations() const { return state_->factorizations; }
void ReliefSolver::set_progress(ProgressFn progress) { state_->progress = std::move(progress); }

const Relief& ReliefSolver::resolve_beta(std::optional<double> beta, Measure measure) {
  return resolve_alpha(state_->params.locate.alpha, beta, measure);
}

const Relief& ReliefSolver::resolve_alpha(double alpha, std::optional<double> beta, Measure measure) {
  State& s = *state_;
  ReliefParams changed = s.params;
  changed.locate.alpha = alpha;
  changed.enhance.beta = beta;
  validate_params(changed);
  s.params = changed;
  s.started = std::chrono::steady_clock::now();
  s.relief.seconds.clear();
  try {
    s.location.positions.col(2) = alpha * s.location.depth;
    s.deform_and_finish(measure);
  } catch (...) {
    rethrow_named("re-solving the relief", s.needed_bytes());
  }
  return s.relief;
}

const Relief& ReliefSolver::resolve_handles(const HandleSets& handles, Measure measure) {
  State& s = *state_;
  s.started = std::chrono::steady_clock::now();
  s.relief.seconds.clear();
  try {
    if (s.solves()) s.select_handles(handles);
    s.deform_and_finish(measure);
  } catch (...) {
    rethrow_named("re-solving the relief", s.needed_bytes());
  }
  return s.relief;
}

const Relief& ReliefSolver::measure_quality() {
  State& s = *state_;
  if (s.relief.quality.measured) return s.relief;
  const auto begin = std::chrono::steady_clock::now();
  s.stage("quality", [&] { s.measure(); });
  s.relief.total_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  return s.relief;
}

InputSummary inspect_input(const Mesh& mesh, const ReliefParams& params) {
  validate_mesh(mesh);
  validate_params(params);
  InputSummary summary;
  const SolveSurface surface = solve_surface(mesh);
  summary.hygiene = surface.hygiene(mesh);
  summary.vertices = static_cast<int>(mesh.vertices.rows());
  summary.faces = static_cast<int>(mesh.faces.rows());
  summary.parts = label_parts(summary.vertices, mesh.faces).count;
  summary.welded_vertices = surface.weld.merged;
  const ReliefFrame frame = make_frame(mesh.vertices, params.frame);
  const Vertices normalized = to_normalized(frame, mesh.vertices);
  summary.depth_extent = (normalized.col(2).maxCoeff() - normalized.col(2).minCoeff()) / frame.scale;
  return summary;
}

Relief make_relief(const Mesh& mesh, const ReliefParams& params, const std::optional<HandleSets>& handles,
                   const ProgressFn& progress) {
  return ReliefSolver(mesh, params, handles, progress).relief();
}

}  // namespace rilievo
