// The pipeline in the paper's order: frame and initial location (3.1), back handles and
// attaching points (3.2), handle targets (3.2), connection handles (3.3), detail enhancement and
// the attachment solve (3.4), then the quality measures. Each stage is a function of a file of
// its own; this file runs them in order and keeps, for re-solves, what each one made.
#include "active_set.hpp"
#include "attach.hpp"
#include "attachment_system.hpp"
#include "back_handles.hpp"
#include "constraints.hpp"
#include "enhance.hpp"
#include "factorization_cache.hpp"
#include "locate.hpp"
#include "memory_size.hpp"
#include "parts.hpp"
#include "quality.hpp"
#include "stage.hpp"
#include "surface.hpp"

#include <rilievo/relief.hpp>
#include <rilievo/resources.hpp>

#include <algorithm>
#include <chrono>
#include <optional>
#include <set>
#include <string>

namespace rilievo {

// What a run keeps, by how long it lives. Every stage works on the welded surface (surface.hpp);
// the input's own vertices come back only in finish().
struct ReliefSolver::State {
  // What the run was given.
  Mesh mesh;
  ReliefParams params;
  ProgressFn progress;

  // What the mesh and the view make (stages frame and locate): the same for every re-solve.
  Surface surface;
  SurfaceFacts facts;
  Location location;   // its positions at the current α
  Vertices reference;  // the normalized surface translated so the reference point is at z = 0
  std::optional<QualityReference> compared_with;
  std::optional<AttachmentSystem> system;            // none for the compress baseline
  std::optional<FactorizationCache> factorizations;  // of the system, for every fixed set
  std::optional<Enhancer> enhancer;
  std::optional<std::vector<std::pair<int, int>>> connection_pairs;  // the mesh's: found when first needed

  // What the handle set makes, in surface vertices.
  HandleSets handles;
  Constraints constraints;

  // The last solve, and the relief it gives.
  Eigen::VectorXd divergence;
  Attachment attachment;  // for the compress baseline, its cut depths alone
  Relief relief;
  std::chrono::steady_clock::time_point started;

  bool solves() const { return params.method != Method::Compress; }
  template <typename Work>
  void stage(const std::string& name, Work&& work) {
    run_stage(name, progress, estimate_run(mesh.vertices.rows()).peak_bytes, relief.seconds, work);
  }

  void run(const std::optional<HandleSets>& given);
  void prepare();
  void locate_model();
  void select_handles(const std::optional<HandleSets>& given);
  void deform_and_finish(Measure measured);  // what a change of α, β or handles redoes
  void measure();
  void finish();
  const std::vector<std::pair<int, int>>& pairs();
};

void ReliefSolver::State::run(const std::optional<HandleSets>& given) {
  started = std::chrono::steady_clock::now();
  validate_mesh(mesh);
  validate_params(params);
  check_memory(estimate_run(mesh.vertices.rows()), params.solve.memory_limit_bytes);
  stage("frame", [&] { prepare(); });
  stage("locate", [&] { locate_model(); });
  if (solves()) select_handles(given);
  deform_and_finish(Measure::Quality);
}

void ReliefSolver::State::prepare() {
  surface = make_surface(mesh, params.frame);
  if (solves()) {
    // The system's ordering (on large meshes METIS, single-threaded, as long as a factorization)
    // needs its pattern only, which the adjacency gives: it starts first and runs on the other
    // core while this one assembles the system and the stages after it do their work.
    std::optional<PendingAnalysis> analysis;
    if (params.solve.backend == SolveBackend::Fast)
      analysis.emplace(ring_pattern(surface.adjacency, system_rings(params.method)));
    system = attachment_system(surface, params.method, params.solve.gradient_weight);
    factorizations.emplace(system->matrix, std::move(analysis));
  }
  facts = surface_facts(surface, mesh, params.connect);
  if (solves()) enhancer.emplace(surface, facts.face_sign, params.enhance);
}

void ReliefSolver::State::locate_model() {
  location = locate(surface.normalized, surface.faces(), params.locate);
  for (size_t v = 0; v < facts.pieces.part.size(); ++v)
    if (facts.pieces.part[v] < 0) location.visibility.from_back[v] = location.visibility.from_front[v] = 0;
  reference = surface.normalized;
  reference.col(2) = location.depth;
  // What the quality measures compare with, rasterized now, while the system's ordering still
  // runs on the other core, rather than after the solve.
  compared_with = quality_reference(reference, surface.faces(), facts.face_sign);
}

const std::vector<std::pair<int, int>>& ReliefSolver::State::pairs() {
  if (!connection_pairs) connection_pairs = connection_handles(surface.normalized, facts.input_parts, facts.epsilon);
  return *connection_pairs;
}

void ReliefSolver::State::select_handles(const std::optional<HandleSets>& given) {
  if (given) {
    stage("handles", [&] {
      handles = surface_handles(*given, surface, static_cast<int>(mesh.vertices.rows()));
      pairs();
    });
    return;
  }
  const Vertices& compressed = location.positions;
  std::vector<int> back_handles;
  stage("back_handles", [&] {
    const Vertices normals = vertex_normals(compressed, surface.faces(), facts.face_sign);
    const Eigen::VectorXd curvature = mean_curvature(compressed, cotangent_stiffness(compressed, surface.faces()),
                                                     lumped_mass(compressed, surface.faces()), normals);
    back_handles = cluster_in_voxels(
        compressed,
        back_handle_candidates(compressed, normals, curvature, location.visibility.from_back, params.back_handles),
        params.back_handles.grid);
  });
  stage("attach", [&] { handles = select_attaching(compressed, back_handles, params.attach); });
  stage("connect", [&] {
    // The pairs are found even when they are not used, so the quality report can show what
    // happens to them without connection handles.
    const auto& paired = pairs();
    if (!params.connect.enabled) return;
    std::set<int> taken(handles.back.begin(), handles.back.end());
    taken.insert(handles.attaching.begin(), handles.attaching.end());
    std::set<int> connection;
    for (const auto& [v, w] : paired)
      if (!taken.count(v)) connection.insert(v);
    handles.connection.assign(connection.begin(), connection.end());
  });
}

void ReliefSolver::State::deform_and_finish(Measure measured) {
  if (solves()) {
    stage("targets", [&] {
      constraints = handle_constraints(location.positions, handles, facts, pairs(), location.visibility, params.method);
      relief.parts = summarize_parts(handles, constraints, facts, params.method);
    });
    stage("enhance", [&] {
      relief.beta = resolved_beta(params.enhance, params.locate.alpha);
      divergence = enhancer->divergence(location.positions, params.locate.alpha, relief.beta);
    });
    stage("solve", [&] {
      attachment = attach(*factorizations, *system, system->rhs(divergence), constraints, location,
                          params.solve.max_guard_rounds);
    });
  } else {
    attachment = {};
    attachment.depth = location.positions.col(2).cwiseMax(0.0);  // compressed and cut at the plane
  }
  if (measured == Measure::Quality) {
    stage("quality", [&] { measure(); });
  } else {
    relief.quality = Quality{};
    relief.quality.measured = false;
  }
  finish();
}

void ReliefSolver::State::measure() {
  Vertices relief_normalized = surface.normalized;
  relief_normalized.col(2) = attachment.depth;
  // The compress baseline flattens what lies behind the plane onto it: that is its cut.
  const Eigen::VectorXd uncut = solves() ? attachment.depth : Eigen::VectorXd(location.positions.col(2));
  const QualityInputs inputs{reference,          relief_normalized,
                             uncut,              surface.faces(),
                             location.visibility.from_front, facts.face_sign,
                             location.raster_resolution, visibility_tolerance(facts.mean_edge)};
  relief.quality = rilievo::measure_quality(inputs, *compared_with);
  relief.quality.connection_stretch = connection_stretch(relief_normalized, pairs(), facts.epsilon);
  if (solves()) relief.quality.cusp_share = cusp_share(system->stiffness, divergence, attachment.depth, attachment.fixed);
}

void ReliefSolver::State::finish() {
  // Back to the input's vertices: each takes the depth of its position on the surface.
  const ReliefFrame& frame = surface.frame;
  Vertices relief_normalized = to_normalized(frame, mesh.vertices);
  Vertices input_reference = relief_normalized, located = relief_normalized;
  for (Eigen::Index v = 0; v < relief_normalized.rows(); ++v) {
    const int w = surface.weld.representative[v];
    relief_normalized(v, 2) = attachment.depth[w];
    input_reference(v, 2) = reference(w, 2);
    located(v, 2) = location.positions(w, 2);
  }
  relief.vertices = from_normalized(frame, relief_normalized, location.reference_z, params.output_frame);
  relief.located = from_normalized(frame, located, location.reference_z, params.output_frame);
  relief.depth = relief_normalized.col(2) / frame.scale;
  relief.reference = input_reference / frame.scale;
  relief.handles = {surface.to_input(handles.back), surface.to_input(handles.attaching),
                    surface.to_input(handles.connection)};
  relief.anchors = surface.to_input(constraints.anchors);
  relief.guards = surface.to_input(attachment.guards);
  relief.guard_rounds = attachment.rounds;
  relief.residual = attachment.residual;
  relief.params = params;
  relief.epsilon = facts.epsilon / frame.scale;
  if (!solves()) relief.beta = resolved_beta(params.enhance, params.locate.alpha);
  relief.input.vertices = static_cast<int>(mesh.vertices.rows());
  relief.input.faces = static_cast<int>(mesh.faces.rows());
  relief.input.parts = facts.input_parts.count;
  relief.input.welded_vertices = surface.weld.merged;
  relief.input.depth_extent =
      (surface.normalized.col(2).maxCoeff() - surface.normalized.col(2).minCoeff()) / frame.scale;
  relief.input.hygiene = facts.hygiene;
  if (relief.parts.total == 0) relief.parts.total = facts.input_parts.count;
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
int ReliefSolver::factorizations() const { return state_->factorizations ? state_->factorizations->factorizations() : 0; }
void ReliefSolver::set_progress(ProgressFn progress) { state_->progress = std::move(progress); }

double ReliefSolver::memory_bytes() const {
  const State& s = *state_;
  const auto mesh_bytes = [](const Mesh& mesh) { return bytes_of(mesh.vertices) + bytes_of(mesh.faces); };
  const auto handle_bytes = [](const HandleSets& h) {
    return bytes_of(h.back) + bytes_of(h.attaching) + bytes_of(h.connection);
  };
  const Surface& surface = s.surface;
  double bytes = mesh_bytes(s.mesh) + mesh_bytes(surface.weld.surface) + bytes_of(surface.weld.representative) +
                 bytes_of(surface.weld.first) + mesh_bytes(surface.welded) + bytes_of(surface.normalized) +
                 bytes_of(surface.adjacency.offsets) + bytes_of(surface.adjacency.neighbors);
  bytes += bytes_of(s.facts.pieces.part) + bytes_of(s.facts.input_parts.part) + bytes_of(s.facts.face_sign);
  bytes += bytes_of(s.location.positions) + bytes_of(s.location.depth) + bytes_of(s.location.visibility.from_back) +
           bytes_of(s.location.visibility.from_front) + bytes_of(s.reference);
  if (s.compared_with) bytes += bytes_of(s.compared_with->normals) + bytes_of(s.compared_with->normal_map);
  if (s.system) bytes += bytes_of(s.system->stiffness) + bytes_of(s.system->mass) + bytes_of(s.system->matrix);
  if (s.factorizations) bytes += s.factorizations->bytes();
  if (s.enhancer) bytes += s.enhancer->bytes();
  if (s.connection_pairs) bytes += bytes_of(*s.connection_pairs);
  bytes += handle_bytes(s.handles) + bytes_of(s.constraints.vertices) + bytes_of(s.constraints.depths) +
           bytes_of(s.constraints.anchors) + bytes_of(s.divergence) + bytes_of(s.attachment.depth) +
           bytes_of(s.attachment.fixed) + bytes_of(s.attachment.guards);
  const Relief& r = s.relief;
  bytes += bytes_of(r.vertices) + bytes_of(r.depth) + bytes_of(r.reference) + bytes_of(r.located) +
           handle_bytes(r.handles) + bytes_of(r.guards) + bytes_of(r.anchors);
  return bytes;
}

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
    rethrow_named("re-solving the relief", estimate_run(s.mesh.vertices.rows()).peak_bytes);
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
    rethrow_named("re-solving the relief", estimate_run(s.mesh.vertices.rows()).peak_bytes);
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
  const Surface surface = make_surface(mesh, params.frame);
  InputSummary summary;
  summary.hygiene = surface_hygiene(surface, mesh);
  summary.vertices = static_cast<int>(mesh.vertices.rows());
  summary.faces = static_cast<int>(mesh.faces.rows());
  summary.parts = label_parts(summary.vertices, mesh.faces).count;
  summary.welded_vertices = surface.weld.merged;
  const Vertices normalized = to_normalized(surface.frame, mesh.vertices);
  summary.depth_extent = (normalized.col(2).maxCoeff() - normalized.col(2).minCoeff()) / surface.frame.scale;
  return summary;
}

Relief make_relief(const Mesh& mesh, const ReliefParams& params, const std::optional<HandleSets>& handles,
                   const ProgressFn& progress) {
  return ReliefSolver(mesh, params, handles, progress).relief();
}

}  // namespace rilievo
