// The pipeline in the paper's order: frame and initial location (3.1), back handles and
// attaching points (3.2), handle targets (3.2), connection handles (3.3), detail enhancement and
// the attachment solve (3.4), then the quality measures. Each stage is a function of a file of
// its own; this file runs them in order and keeps, for re-solves, what each one made.
#include "active_set.hpp"
#include "attach.hpp"
#include "attachment_system.hpp"
#include "back_handles.hpp"
#include "constraints.hpp"
#include "depth_fit.hpp"
#include "enhance.hpp"
#include "factorization_cache.hpp"
#include "locate.hpp"
#include "memory_size.hpp"
#include "parts.hpp"
#include "quality.hpp"
#include "raster.hpp"
#include "stage.hpp"
#include "surface.hpp"

#include <rilievo/relief.hpp>
#include <rilievo/resources.hpp>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <future>
#include <optional>
#include <set>
#include <string>

namespace rilievo {

namespace {

using Pairs = std::vector<std::pair<int, int>>;

}  // namespace

// What a run keeps, by how long it lives. Every stage works on the welded surface (surface.hpp);
// the input's own vertices come back only in measure() and finish().
struct ReliefSolver::State {
  // What the run was given.
  Mesh mesh;
  ReliefParams params;
  ProgressFn progress;

  // What the mesh and the view make (stages frame and locate): the same for every re-solve.
  Surface surface;
  SurfaceFacts facts;
  MeshHygiene hygiene;
  // The connection pairs and the system's analysis, worked out on the other core while this one
  // runs the stages before the first solve (declared after what they read: destroyed first).
  std::optional<std::shared_future<Pairs>> pending_pairs;
  std::optional<PendingAnalysis> pending_analysis;
  std::optional<Pairs> connection_pairs;
  Location location;   // its positions at the current compression
  Vertices reference;  // the normalized surface translated so the reference point is at z = 0
  std::vector<std::uint8_t> seen;  // what the viewer sees of the model, by ray casting
  std::optional<QualityReference> compared_with;
  std::optional<AttachmentSystem> system;            // none for the compress baseline
  std::optional<FactorizationCache> factorizations;  // of the system, for every fixed set
  std::optional<Enhancer> enhancer;

  // What the handle set makes, in surface vertices.
  HandleSets handles;
  PieceCounts piece_counts;
  Constraints constraints;

  // The last solve, and the relief it gives.
  double compression = 0.0;  // of the location the handles' targets were made from
  Divergences divergences;
  Eigen::VectorXd rhs;
  Attachment attachment;  // for the compress baseline, its cut depths alone
  Relief relief;
  std::chrono::steady_clock::time_point started;

  bool solves() const { return params.method != Method::Compress; }
  bool links_parts() const { return solves() && params.connect.enabled && params.method != Method::AttachOnly; }
  template <typename Work>
  void stage(const std::string& name, Work&& work) {
    run_stage(name, progress, estimate_run(mesh.vertices.rows()).peak_bytes, relief.seconds, work);
  }

  void run(const std::optional<HandleSets>& given);
  void prepare();
  void locate_model();
  void select_handles(const std::optional<HandleSets>& given);
  void deform_and_finish(Measure measured);  // what a change of α, β or handles redoes
  void compress_by(double factor);
  void set_targets();
  void enhance();
  void solve(bool depth_order);  // from the location's guards
  AttachOptions attach_options(bool depth_order) const;
  void fit_depth();  // solves again at the compression that gives α's depth
  void measure();
  void finish();
  const Pairs& pairs();  // waits for them the first time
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
  facts = surface_facts(surface, mesh, params.connect);
  if (solves() && params.solve.backend == SolveBackend::Fast) {
    // The system's ordering (on large meshes METIS, single-threaded, as long as a factorization)
    // needs its pattern only, which the adjacency gives, and the connection pairs when parts are
    // linked: both start first, on the other core, while this one does the stages up to the solve.
    std::promise<Pairs> found;
    pending_pairs = found.get_future().share();
    pending_analysis.emplace([this, found = std::move(found), linked = links_parts(),
                              rings = system_rings(params.method)]() mutable {
      try {
        Pairs pairs = connection_handles(surface.normalized, facts.input_parts, facts.epsilon);
        LowerPattern pattern = ring_pattern(surface.adjacency, rings);
        if (linked) pattern = with_pairs(pattern, pairs);
        found.set_value(std::move(pairs));
        return pattern;
      } catch (...) {
        found.set_exception(std::current_exception());
        throw;
      }
    });
  }
  hygiene = surface_hygiene(surface, mesh);
  if (solves()) enhancer.emplace(surface, facts.face_sign, params.enhance);
}

void ReliefSolver::State::locate_model() {
  location = locate(surface.normalized, surface.faces(), params.locate);
  for (size_t v = 0; v < facts.pieces.part.size(); ++v)
    if (facts.pieces.part[v] < 0) location.visibility.from_back[v] = location.visibility.from_front[v] = 0;
  reference = surface.normalized;
  reference.col(2) = location.depth;
  // What the quality measures compare with, found now, while the system's ordering still runs on
  // the other core, rather than after the solve; on the input's own vertices and faces, as the
  // files are.
  if (solves()) seen = visible_by_rays(reference, surface.faces(), ray_offset, Facing::Front);
  compared_with = quality_reference(surface.on_input(reference), mesh.faces,
                                    surface.same_as(mesh) ? seen : std::vector<std::uint8_t>{});
  if (solves()) {
    // Weighted by what the viewer sees, so assembled once that is known.
    system = attachment_system(surface, params.method, params.solve, location.visibility.from_front,
                               links_parts() ? unique_pairs(pairs()) : Pairs{});
    factorizations.emplace(system->matrix, std::move(pending_analysis));
    pending_analysis.reset();
  }
}

const Pairs& ReliefSolver::State::pairs() {
  if (!connection_pairs) {
    connection_pairs = pending_pairs ? pending_pairs->get()
                                     : connection_handles(surface.normalized, facts.input_parts, facts.epsilon);
    pending_pairs.reset();  // its copy of the pairs goes with it
  }
  return *connection_pairs;
}

void ReliefSolver::State::select_handles(const std::optional<HandleSets>& given) {
  if (given) {
    stage("handles", [&] {
      handles = surface_handles(*given, surface, static_cast<int>(mesh.vertices.rows()));
      pairs();
    });
    piece_counts = {};  // the artist's handles: no piece was given attaching points here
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
    const Pairs& paired = pairs();
    if (params.attach.minimum_per_part > 0) {
      // Every piece that stands on its own (a part, with those it touches when parts are joined)
      // and is seen from the back is attached at a few points at least.
      const Pairs touching = params.connect.enabled ? unique_pairs(paired) : Pairs{};
      const PartLabels pieces = linked_groups(facts.pieces, touching, std::vector<double>(touching.size(), 1.0));
      piece_counts = attach_every_piece(compressed, pieces, location.visibility, back_handles, params.attach, handles);
    }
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
  compress_by(params.locate.alpha);
  if (solves()) {
    stage("targets", [&] { set_targets(); });
    stage("enhance", [&] { enhance(); });
    // With α setting the depth, the search's solves need the height only: the depth order is
    // kept once, at the compression found.
    stage("solve", [&] { solve(!params.locate.alpha_sets_depth); });
    relief.depth_solves = 0;
    relief.depth_correction = 1.0;
    if (params.locate.alpha_sets_depth) stage("depth_fit", [&] { fit_depth(); });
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

void ReliefSolver::State::compress_by(double factor) {
  compression = factor;
  location.positions.col(2) = factor * location.depth;
}

void ReliefSolver::State::set_targets() {
  const bool linked = links_parts() && !system->links.empty();
  if (linked) {
    // Touching parts are linked where a connection handle is: μ·(d_v − d_w − c)² keeps each
    // pair's depth difference, so the parts move together wherever the solve takes them, where
    // the paper fixes both at the inverse-distance mean of the back handles' movements (which
    // bends the parts between handles that move differently).
    std::vector<bool> connection(static_cast<size_t>(surface.size()), false);
    for (const int v : handles.connection) connection[v] = true;
    std::vector<double> weights(system->links.size(), 0.0);
    for (size_t k = 0; k < weights.size(); ++k) {
      const auto [v, w] = system->links[k];
      if (connection[v] || connection[w])
        weights[k] = params.connect.link_stiffness * 0.5 * (system->diagonal[v] + system->diagonal[w]);
    }
    if (system->set_link_weights(weights)) factorizations->forget_factorizations();
  }
  constraints = handle_constraints(
      location.positions, handles, facts, pairs(),
      linked ? std::optional<PartLabels>(linked_groups(facts.pieces, system->links, system->link_weight)) : std::nullopt,
      location.visibility, params.method);
  relief.parts = summarize_parts(handles, constraints, facts, params.method, piece_counts);
}

void ReliefSolver::State::enhance() {
  relief.beta = resolved_beta(params.enhance, params.locate.alpha);
  divergences = system->divergences(surface, enhancer->targets(location.positions, compression, relief.beta));
}

AttachOptions ReliefSolver::State::attach_options(bool depth_order) const {
  AttachOptions options;
  options.max_rounds = params.solve.max_guard_rounds;
  if (depth_order && params.solve.keep_depth_order)
    options.depth_order.emplace(DepthOrder{surface.faces(), seen, handles.connection, facts.mean_edge});
  return options;
}

void ReliefSolver::State::solve(bool depth_order) {
  rhs = system->rhs(divergences, location.positions.col(2));
  attachment = attach(*factorizations, *system, rhs, constraints, location, attach_options(depth_order));
}

// α's depth is what `compress` gives at α: α times the model's depth in front of the plane. The
// attachment moves the back onto the plane and takes the front with it, so the relief made at
// compression α is shallower; the search solves again at other compressions (same handles, same
// factorizations) until its height is within 1 %, and the rest is closed by scaling the depths
// (the plane and the attaching points stay at 0). Always from α, so a re-solve ends where a
// fresh run does.
void ReliefSolver::State::fit_depth() {
  const double target = params.locate.alpha * location.depth.maxCoeff();
  if (target > 0.0) {
    const DepthSearch search = search_compression(
        [&](double c) {
          compress_by(c);
          set_targets();
          enhance();
          solve(false);
          return attachment.depth.maxCoeff();
        },
        compression, attachment.depth.maxCoeff(), target, DepthSearchParams{});
    relief.depth_solves = search.solves;
  }
  const Attachment searched = std::move(attachment);
  attachment = attach(*factorizations, *system, rhs, constraints, location, attach_options(true), &searched);
  if (!(target > 0.0)) return;
  // A compression that falls short even at its largest is not made up by stretching more.
  relief.depth_correction = std::clamp(target / std::max(attachment.depth.maxCoeff(), 1e-300), 0.95, 1.05);
  attachment.depth *= relief.depth_correction;
}

void ReliefSolver::State::measure() {
  Vertices relief_normalized = surface.normalized;
  relief_normalized.col(2) = attachment.depth;
  // The compress baseline flattens what lies behind the plane onto it: that is its cut.
  const Eigen::VectorXd uncut = solves() ? attachment.depth : Eigen::VectorXd(location.positions.col(2));
  // Measured on the input's own vertices and faces, as the files are.
  const Vertices input_reference = surface.on_input(reference), input_relief = surface.on_input(relief_normalized);
  Eigen::VectorXd input_uncut(input_relief.rows());
  for (Eigen::Index v = 0; v < input_uncut.size(); ++v) input_uncut[v] = uncut[surface.weld.representative[v]];
  relief.quality = rilievo::measure_quality({input_reference, input_relief, input_uncut, mesh.faces}, *compared_with);
  relief.quality.connection_stretch = connection_stretch(relief_normalized, pairs(), facts.epsilon);
  if (solves()) {
    // Linked vertices are held too (softly): a first-order solve leaves residual there as well.
    std::vector<int> held = attachment.fixed;
    for (size_t k = 0; k < system->links.size(); ++k)
      if (system->link_weight[k] > 0.0) held.push_back(system->links[k].first), held.push_back(system->links[k].second);
    relief.quality.cusp_share = cusp_share(system->stiffness, divergences.plain, attachment.depth, sorted_unique(held));
  }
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
    located(v, 2) = params.locate.alpha * location.depth[w];  // the initial location, at α
  }
  relief.vertices = from_normalized(frame, relief_normalized, location.reference_z, params.output_frame);
  relief.located = from_normalized(frame, located, location.reference_z, params.output_frame);
  relief.depth = relief_normalized.col(2) / frame.scale;
  relief.reference = input_reference / frame.scale;
  relief.handles = {surface.to_input(handles.back), surface.to_input(handles.attaching),
                    surface.to_input(handles.connection)};
  relief.anchors = surface.to_input(constraints.anchors);
  relief.guards = surface.to_input(attachment.guards);
  std::vector<int> raised;
  for (const auto& [v, depth] : attachment.raised) raised.push_back(v);
  relief.raised = surface.to_input(raised);
  relief.guard_rounds = attachment.rounds;
  relief.residual = attachment.residual;
  relief.compression = compression;
  relief.params = params;
  relief.epsilon = facts.epsilon / frame.scale;
  if (!solves()) relief.beta = resolved_beta(params.enhance, params.locate.alpha);
  relief.input.vertices = static_cast<int>(mesh.vertices.rows());
  relief.input.faces = static_cast<int>(mesh.faces.rows());
  relief.input.parts = facts.input_parts.count;
  relief.input.welded_vertices = surface.weld.merged;
  relief.input.depth_extent =
      (surface.normalized.col(2).maxCoeff() - surface.normalized.col(2).minCoeff()) / frame.scale;
  relief.input.hygiene = hygiene;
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
  bytes += bytes_of(s.facts.pieces.part) + bytes_of(s.facts.input_parts.part) + bytes_of(s.facts.face_sign) +
           bytes_of(s.facts.on_input_face);
  bytes += bytes_of(s.location.positions) + bytes_of(s.location.depth) + bytes_of(s.location.visibility.from_back) +
           bytes_of(s.location.visibility.from_front) + bytes_of(s.reference) + bytes_of(s.seen);
  if (s.compared_with)
    bytes += bytes_of(s.compared_with->normals) + bytes_of(s.compared_with->front_visible) +
             bytes_of(s.compared_with->normal_map);
  if (s.system)
    bytes += bytes_of(s.system->stiffness) + bytes_of(s.system->mass) + bytes_of(s.system->face_weight) +
             bytes_of(s.system->matrix) + bytes_of(s.system->diagonal) + bytes_of(s.system->links) +
             bytes_of(s.system->link_weight);
  if (s.factorizations) bytes += s.factorizations->bytes();
  if (s.enhancer) bytes += s.enhancer->bytes();
  if (s.connection_pairs) bytes += bytes_of(*s.connection_pairs);
  bytes += handle_bytes(s.handles) + bytes_of(s.constraints.vertices) + bytes_of(s.constraints.depths) +
           bytes_of(s.constraints.anchors) + bytes_of(s.constraints.groups.part) + bytes_of(s.divergences.plain) +
           bytes_of(s.divergences.weighted) + bytes_of(s.rhs) + bytes_of(s.attachment.depth) +
           bytes_of(s.attachment.fixed) + bytes_of(s.attachment.guards) + bytes_of(s.attachment.raised);
  const Relief& r = s.relief;
  bytes += bytes_of(r.vertices) + bytes_of(r.depth) + bytes_of(r.reference) + bytes_of(r.located) +
           handle_bytes(r.handles) + bytes_of(r.guards) + bytes_of(r.anchors) + bytes_of(r.raised);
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
