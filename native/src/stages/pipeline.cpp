// The pipeline in the paper's order: frame and initial location (3.1), back handles and
// attaching points (3.2), handle targets (3.2), connection handles (3.3), detail enhancement and
// the attachment solve (3.4), then the quality measures. Each stage is a function of a file of
// its own; this file runs them in order and keeps, for re-solves, what each one made.
#include "stages/active_set.hpp"
#include "stages/ams.hpp"
#include "stages/attach.hpp"
#include "stages/attachment_system.hpp"
#include "stages/back_handles.hpp"
#include "stages/constraints.hpp"
#include "stages/depth_fit.hpp"
#include "stages/enhance.hpp"
#include "solve/factorization_cache.hpp"
#include "stages/locate.hpp"
#include "base/memory_size.hpp"
#include "stages/parts.hpp"
#include "measure/quality.hpp"
#include "mesh/raster.hpp"
#include "base/stage.hpp"
#include "base/threads.hpp"
#include "stages/surface.hpp"

#include <rilievo/relief.hpp>
#include <rilievo/resources.hpp>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <future>
#include <memory>
#include <optional>
#include <set>
#include <string>

namespace rilievo {

namespace {

using Pairs = std::vector<std::pair<int, int>>;

}  // namespace

// Stage "frame": the welded, framed surface and what the mesh alone says of it.
struct Prepared {
  Surface surface;
  SurfaceFacts facts;
  MeshHygiene hygiene;
};

// The connection pairs: found on the other core while this one runs the stages before the first
// solve, waited for the first time they are needed, and kept.
struct FoundPairs {
  std::optional<std::shared_future<Pairs>> pending;
  std::optional<Pairs> pairs;
};

// Stage "locate": the model at its initial location, compressed as the solves need it, and what
// the quality measures compare with.
struct Located {
  Location location;          // its positions at the current compression
  double compression = 0.0;   // of those positions, which the handles' targets are made from
  Vertices reference;         // the normalized surface translated so the reference point is at z = 0
  std::vector<std::uint8_t> seen;  // what the viewer sees of the model, by ray casting
  // Where each face of the surface lies over the x–y plane, which the solves keep: for that ray
  // cast, every depth-order round's and (the surface being the input's) the quality measures'.
  std::shared_ptr<const FaceGrid> cells;
  std::optional<QualityReference> compared_with;
};

// What every solve of the mesh and the view keeps: the system, its factorizations (the analysis
// starts on the other core at stage "frame") and the enhancer. None for the compress baseline.
struct KeptSolver {
  std::optional<PendingAnalysis> analysis;
  std::optional<AttachmentSystem> system;
  std::optional<FactorizationCache> factorizations;
  std::optional<Enhancer> enhancer;
};

// The handle stages (back_handles, attach, connect; or the artist's): the sets, in surface vertices.
struct Selected {
  HandleSets handles;
  PieceCounts piece_counts;
};

// Stages targets, enhance and solve: what the last solve held, what it fitted, what it gave.
struct Solved {
  Constraints constraints;
  Divergences divergences;
  Eigen::VectorXd rhs;
  Attachment attachment;  // for the compress baseline, its cut depths alone
  // The depth fit's solves since the handles were chosen (the last few), which a Live re-solve
  // starts from.
  std::vector<DepthSample> depth_samples;
};

// What a run keeps: what it was given, each stage's result, the kept solver, the relief. Every
// stage works on the welded surface (surface.hpp); the input's own vertices come back only in
// measure() and finish(). What runs on the other core reads `prepared`: declared after it, it is
// destroyed first.
struct ReliefSolver::State {
  Mesh mesh;
  ReliefParams params;
  ProgressFn progress;

  Prepared prepared;
  FoundPairs connections;
  Located located;
  KeptSolver kept;
  Selected selected;
  Solved solved;
  Relief relief;
  std::chrono::steady_clock::time_point started;

  // The paper's stages (handles, attachment solve), which the compress and ams baselines skip.
  bool solves() const { return params.method != Method::Compress && params.method != Method::Ams; }
  bool links_parts() const { return solves() && params.connect.enabled && params.method != Method::AttachOnly; }
  // This run's or re-solve's factorizations, why each was made (FactorizationCache::reasons).
  std::vector<std::string> factored_because() const {
    return kept.factorizations ? kept.factorizations->reasons() : std::vector<std::string>{};
  }
  template <typename Work>
  void stage(const std::string& name, Work&& work) {
    run_stage(name, progress, estimate_run(mesh.vertices.rows()).peak_bytes, relief.seconds, work);
  }
  // A re-solve: its clock, stage times and factorization reasons its own, on the threads free now.
  template <typename Work>
  const Relief& resolve(Work&& work) {
    started = std::chrono::steady_clock::now();
    relief.seconds.clear();
    if (kept.factorizations) kept.factorizations->forget_reasons();
    try {
      const ThreadBudget budget(params.solve.threads);
      relief.threads = budget.threads();
      work();
    } catch (...) {
      rethrow_named("re-solving the relief", estimate_run(mesh.vertices.rows()).peak_bytes);
    }
    return relief;
  }

  void run(const std::optional<HandleSets>& given);
  void prepare();
  void locate_model();
  void select_handles(const std::optional<HandleSets>& given, double t);
  void choose_attach_threshold();
  // What a change of α, β or handles redoes, its solves starting from `start` (the compression);
  // without one, from α and the compression the start's fixed set predicts (fit_depth).
  void deform_and_finish(Measure measured, std::optional<double> start);
  std::optional<double> resolve_start() const;  // where a re-solve's depth fit starts
  void compress_by(double factor);
  void set_targets();
  void enhance();
  void solve(bool depth_order, bool guarded = true);  // from the location's guards; its rounds unless not guarded
  AttachOptions attach_options(bool depth_order) const;
  void fit_depth(bool predict);  // solves again at the compression that gives α's depth
  void fit_normals(const StepFn& step);  // the ams baseline
  void measure();
  void finish();
  const Pairs& pairs();  // waits for them the first time
};

void ReliefSolver::State::run(const std::optional<HandleSets>& given) {
  started = std::chrono::steady_clock::now();
  validate_mesh(mesh);
  validate_params(params);
  if (given) validate_depth_fit_start(*given);
  check_memory(estimate_run(mesh.vertices.rows()), params.solve.memory_limit_bytes);
  stage("frame", [&] { prepare(); });
  stage("locate", [&] { locate_model(); });
  relief.t = params.attach.t.value_or(paper_attach_threshold);
  if (solves() && !given && !params.attach.t && prepared.facts.input_parts.count > 1) return choose_attach_threshold();
  if (solves()) select_handles(given, relief.t);
  deform_and_finish(Measure::Quality, given ? given->depth_fit_start : std::nullopt);
}

// The paper's t, tuned on models of one part, makes attaching points of the highest and lowest
// back handles within 0.7 of the back handles' depth range: on a model of several parts, the back
// of an element far in front of the plane (a car's roof above a draped cloth, a camera above its
// tripod) is among them, and the relief presses that element flat onto the plane. So a model of
// several parts is made at the paper's t and at the stricter one, and keeps whichever looks more
// like the model (mNA) without hiding or cutting more of what the viewer saw, or pulling touching
// parts apart.
void ReliefSolver::State::choose_attach_threshold() {
  struct Made {
    Selected selected;
    Solved solved;
    Relief relief;
  };
  select_handles(std::nullopt, paper_attach_threshold);
  deform_and_finish(Measure::Quality, std::nullopt);
  Made paper{selected, solved, relief};
  relief.t = strict_attach_threshold;
  select_handles(std::nullopt, strict_attach_threshold);
  const HandleSets &strict_handles = selected.handles, &paper_handles = paper.selected.handles;
  // The same handles make the same relief, and of two equal ones the comparison keeps the paper's.
  const bool same_handles = strict_handles.back == paper_handles.back && strict_handles.attaching == paper_handles.attaching &&
                            strict_handles.connection == paper_handles.connection;
  if (!same_handles) {
    deform_and_finish(Measure::Quality, std::nullopt);
    const Quality &strict = relief.quality, &loose = paper.relief.quality;
    // Touching parts may end up to 5 % farther apart than ε (the tests' measure) before it counts.
    const bool stricter_is_nearer = strict.mna_deg < loose.mna_deg && strict.front_cut <= loose.front_cut &&
                                    strict.front_visible_kept >= loose.front_visible_kept - 0.005 &&
                                    strict.connection_stretch <= std::max(loose.connection_stretch, 1.05);
    if (stricter_is_nearer) return;
  }
  std::vector<StageTime> seconds = std::move(relief.seconds);  // both runs' stages, added by run_stage
  selected = std::move(paper.selected);
  solved = std::move(paper.solved);
  relief = std::move(paper.relief);
  relief.seconds = std::move(seconds);
  relief.factored_because = factored_because();  // both runs'
  relief.total_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
}

void ReliefSolver::State::prepare() {
  prepared.surface = make_surface(mesh, params.frame, params.solve.laplacian);
  prepared.facts = surface_facts(prepared.surface, mesh, params.connect);
  if (solves() && params.solve.backend == SolveBackend::Fast) {
    // The system's ordering (on large meshes METIS, single-threaded, as long as a factorization)
    // needs its pattern only, which the adjacency gives, and the connection pairs when parts are
    // linked: both start first, on the other core, while this one does the stages up to the solve.
    std::promise<Pairs> found;
    connections.pending = found.get_future().share();
    kept.analysis.emplace([this, found = std::move(found), linked = links_parts(),
                              rings = system_rings(params.method)]() mutable {
      try {
        Pairs pairs = connection_handles(prepared.surface.normalized, prepared.facts.input_parts, prepared.facts.epsilon);
        LowerPattern pattern = ring_pattern(prepared.surface.system_adjacency(), rings);
        if (linked) pattern = with_pairs(pattern, pairs);
        found.set_value(std::move(pairs));
        return pattern;
      } catch (...) {
        found.set_exception(std::current_exception());
        throw;
      }
    });
  }
  prepared.hygiene = surface_hygiene(prepared.surface, mesh);
  if (solves()) kept.enhancer.emplace(prepared.surface, prepared.facts.face_sign, params.enhance);
}

void ReliefSolver::State::locate_model() {
  located.location = locate(prepared.surface.normalized, prepared.surface.faces(), params.locate);
  for (size_t v = 0; v < prepared.facts.pieces.part.size(); ++v)
    if (prepared.facts.pieces.part[v] < 0) located.location.visibility.from_back[v] = located.location.visibility.from_front[v] = 0;
  located.reference = prepared.surface.normalized;
  located.reference.col(2) = located.location.depth;
  // What the quality measures compare with, found now, while the system's ordering still runs on
  // the other core, rather than after the solve; on the input's own vertices and faces, as the
  // files are.
  const bool same_as_input = prepared.surface.same_as(mesh);
  if (solves() || same_as_input) located.cells = std::make_shared<const FaceGrid>(face_grid(located.reference, prepared.surface.faces()));
  // Seen from an eye, what it sees is found by exact rays from it (for_rays_from_eye), on the
  // same face grid: x and y are the frame's.
  const ReliefFrame& frame = prepared.surface.frame;
  const double plane_z = located.location.reference_z;
  if (solves())
    located.seen = visible_by_rays(for_rays_from_eye(frame, located.reference, plane_z), prepared.surface.faces(), ray_offset,
                                   Facing::Front, *located.cells);
  const Vertices input_reference = prepared.surface.on_input(located.reference);
  std::vector<std::uint8_t> input_seen = same_as_input ? located.seen : std::vector<std::uint8_t>{};
  std::shared_ptr<const FaceGrid> input_cells = same_as_input ? located.cells : nullptr;
  if (frame.eye && input_seen.empty()) {
    input_cells = std::make_shared<const FaceGrid>(face_grid(input_reference, mesh.faces));
    input_seen = visible_by_rays(for_rays_from_eye(frame, input_reference, plane_z), mesh.faces, ray_offset, Facing::Front, *input_cells);
  }
  const Vertices seen_reference =
      frame.eye ? from_normalized(frame, input_reference, plane_z, OutputFrame::Relief) : Vertices();
  located.compared_with = quality_reference(input_reference, mesh.faces, std::move(input_seen), std::move(input_cells),
                                            frame.eye ? &seen_reference : nullptr);
  if (solves()) {
    // Weighted by what the viewer sees, so assembled once that is known.
    kept.system = attachment_system(prepared.surface, params.method, params.solve, located.location.visibility.from_front,
                               links_parts() ? unique_pairs(pairs()) : Pairs{});
    kept.factorizations.emplace(kept.system->matrix, std::move(kept.analysis));
    kept.analysis.reset();
  }
}

const Pairs& ReliefSolver::State::pairs() {
  if (!connections.pairs) {
    connections.pairs = connections.pending ? connections.pending->get()
                                     : connection_handles(prepared.surface.normalized, prepared.facts.input_parts, prepared.facts.epsilon);
    connections.pending.reset();  // its copy of the pairs goes with it
  }
  return *connections.pairs;
}

void ReliefSolver::State::select_handles(const std::optional<HandleSets>& given, double t) {
  solved.depth_samples.clear();  // of other handles
  if (given) {
    stage("handles", [&] {
      selected.handles = surface_handles(*given, prepared.surface, static_cast<int>(mesh.vertices.rows()));
      pairs();
    });
    selected.piece_counts = {};  // the artist's handles: no piece was given attaching points here
    return;
  }
  compress_by(params.locate.alpha);  // the depth fit of an earlier run may have left another
  const Vertices& compressed = located.location.positions;
  std::vector<int> back_handles;
  stage("back_handles", [&] {
    const Vertices normals = vertex_normals(compressed, prepared.surface.faces(), prepared.facts.face_sign);
    const Eigen::VectorXd curvature = mean_curvature(compressed, cotangent_stiffness(compressed, prepared.surface.faces()),
                                                     lumped_mass(compressed, prepared.surface.faces()), normals);
    back_handles = cluster_in_voxels(
        compressed,
        back_handle_candidates(compressed, normals, curvature, located.location.visibility.from_back, params.back_handles),
        params.back_handles.grid);
  });
  AttachParams attach = params.attach;
  attach.t = t;
  stage("attach", [&] { selected.handles = select_attaching(compressed, back_handles, attach); });
  stage("connect", [&] {
    // The pairs are found even when they are not used, so the quality report can show what
    // happens to them without connection handles.
    const Pairs& paired = pairs();
    if (params.attach.minimum_per_part > 0) {
      // Every piece that stands on its own (a part, with those it touches when parts are joined)
      // and is seen from the back is attached at a few points at least.
      const Pairs touching = params.connect.enabled ? unique_pairs(paired) : Pairs{};
      const PartLabels pieces = linked_groups(prepared.facts.pieces, touching, std::vector<double>(touching.size(), 1.0));
      selected.piece_counts = attach_every_piece(compressed, pieces, located.location.visibility, back_handles, attach, selected.handles);
    }
    if (!params.connect.enabled) return;
    std::set<int> taken(selected.handles.back.begin(), selected.handles.back.end());
    taken.insert(selected.handles.attaching.begin(), selected.handles.attaching.end());
    std::set<int> connection;
    for (const auto& [v, w] : paired)
      if (!taken.count(v)) connection.insert(v);
    selected.handles.connection.assign(connection.begin(), connection.end());
  });
}

void ReliefSolver::State::deform_and_finish(Measure measured, std::optional<double> start) {
  const bool fits = solves() && params.locate.alpha_sets_depth;
  compress_by(fits && start ? *start : params.locate.alpha);
  relief.depth_fit_start = located.compression;
  if (solves()) {
    stage("targets", [&] { set_targets(); });
    stage("enhance", [&] { enhance(); });
    // With α setting the depth, the search's solves need the height only: the depth order is
    // kept once, at the compression found. A fit that predicts its start leaves the guard rounds
    // for the compression predicted.
    const bool predict = fits && !start;
    stage("solve", [&] { solve(!params.locate.alpha_sets_depth, !predict); });
    relief.depth_solves = relief.depth_predictions = 0;
    relief.depth_correction = 1.0;
    if (fits) stage("depth_fit", [&] { fit_depth(predict); });
  } else if (params.method == Method::Ams) {
    stage("ams", [&] { fit_normals(stage_steps("ams", progress)); });
  } else {
    solved.attachment = {};
    solved.attachment.depth = located.location.positions.col(2).cwiseMax(0.0);  // compressed and cut at the plane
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
  located.compression = factor;
  located.location.positions.col(2) = factor * located.location.depth;
}

void ReliefSolver::State::set_targets() {
  const bool linked = links_parts() && !kept.system->links.empty();
  if (linked) {
    // Touching parts are linked where a connection handle is: μ·(d_v − d_w − c)² keeps each
    // pair's depth difference, so the parts move together wherever the solve takes them, where
    // the paper fixes both at the inverse-distance mean of the back handles' movements (which
    // bends the parts between handles that move differently).
    std::vector<bool> connection(static_cast<size_t>(prepared.surface.size()), false);
    for (const int v : selected.handles.connection) connection[v] = true;
    std::vector<double> weights(kept.system->links.size(), 0.0);
    for (size_t k = 0; k < weights.size(); ++k) {
      const auto [v, w] = kept.system->links[k];
      if (connection[v] || connection[w])
        weights[k] = params.connect.link_stiffness * 0.5 * (kept.system->diagonal[v] + kept.system->diagonal[w]);
    }
    if (kept.system->set_link_weights(weights)) kept.factorizations->forget_factorizations();
  }
  solved.constraints = handle_constraints(
      located.location.positions, selected.handles, prepared.facts, pairs(),
      linked ? std::optional<PartLabels>(linked_groups(prepared.facts.pieces, kept.system->links, kept.system->link_weight)) : std::nullopt,
      located.location.visibility, params.method);
  relief.hidden_depth = resolved_hidden_depth(params.enhance, prepared.facts.input_parts.count);
  if (relief.hidden_depth < 1.0 && prepared.facts.input_parts.count == 1) {
    // On a model of one part the handles no viewer sees are on its back, which flattens towards
    // the plane with the faces around it (the attaching points are at 0). On one of several a
    // hidden handle also holds a part on the one behind it: flattened towards the plane, it pulls
    // the part out of its place (ToyCar at α = 0.7 and h = 0.2: mNA 2.7° → 12.5°, compression 1.8).
    const double scale = hidden_depth_scale(located.compression, relief.hidden_depth);
    for (size_t k = 0; k < solved.constraints.vertices.size(); ++k)
      if (!located.seen[static_cast<size_t>(solved.constraints.vertices[k])]) solved.constraints.depths[k] *= scale;
  }
  relief.parts = summarize_parts(selected.handles, solved.constraints, prepared.facts, params.method, selected.piece_counts);
}

void ReliefSolver::State::enhance() {
  relief.beta = resolved_beta(params.enhance, params.locate.alpha);
  solved.divergences = kept.system->divergences(
      prepared.surface, kept.enhancer->targets(located.location.positions, located.compression, relief.beta,
                                               relief.hidden_depth, located.seen));
}

AttachOptions ReliefSolver::State::attach_options(bool depth_order) const {
  AttachOptions options;
  options.max_rounds = params.solve.max_guard_rounds;
  if (depth_order && params.solve.keep_depth_order)
    options.depth_order.emplace(DepthOrder{prepared.surface.faces(), *located.cells, located.seen, selected.handles.connection,
                                           prepared.facts.mean_edge});
  return options;
}

void ReliefSolver::State::solve(bool depth_order, bool guarded) {
  solved.rhs = kept.system->rhs(solved.divergences, located.location.positions.col(2));
  AttachOptions options = attach_options(depth_order);
  if (!guarded) options.max_rounds = 0;
  solved.attachment = attach(*kept.factorizations, *kept.system, solved.rhs, solved.constraints, located.location, options);
}

// α's depth is what `compress` gives at α: α times the model's depth in front of the plane. The
// attachment moves the back onto the plane and takes the front with it, so the relief made at
// compression α is shallower; the search solves again at other compressions (same handles, same
// factorizations) until its height is within 1 %, and the rest is closed by scaling the depths
// (the plane and the attaching points stay at 0). A handle edit starts where the relief it edits
// was made; a Live re-solve (α, β) from where the earlier fits' solves put its height
// (resolve_start), which a small change leaves within the tolerance or one step of it.
//
// A fit with no such start predicts one: the same search on the fixed set the solves start from
// (the handles and the vertices the location put behind the plane), whose factorization the first
// solve made, so each step is a back-substitution. The guard rounds, whose fixed sets each cost a
// factorization (the horse's grow by 1,295 vertices at α and 552 at the compression found), are
// then run once, at the compression predicted, which the report gives as where the fit started.
void ReliefSolver::State::fit_depth(bool predict) {
  const double target = params.locate.alpha * located.location.depth.maxCoeff();
  // Kept across Live re-solves: another β or α moves the height at each compression only a
  // little, and more solves bracket more heights. The predictions' heights are a little off the
  // guarded ones (by the guards' pull), near enough for a start.
  const auto keep_samples = [&](const std::vector<DepthSample>& samples) {
    std::vector<DepthSample>& kept_samples = solved.depth_samples;
    kept_samples.insert(kept_samples.end(), samples.begin(), samples.end());
    constexpr size_t kept_at_most = 16;
    if (kept_samples.size() > kept_at_most) kept_samples.erase(kept_samples.begin(), kept_samples.end() - kept_at_most);
  };
  // The relief's height solved again at compression c, with its guard rounds or without.
  const auto height_at = [&](double c, bool guarded) {
    compress_by(c);
    set_targets();
    enhance();
    solve(false, guarded);
    return solved.attachment.depth.maxCoeff();
  };
  if (predict) {
    if (target > 0.0) {
      const DepthSearch prediction =
          search_compression([&](double c) { return height_at(c, false); }, located.compression,
                             solved.attachment.depth.maxCoeff(), target, DepthSearchParams{});
      relief.depth_predictions = prediction.solves;
      relief.depth_fit_start = located.compression;
      keep_samples(prediction.samples);
    }
    // Its last solve is the first of the rounds at that compression.
    const Attachment unguarded = std::move(solved.attachment);
    solved.attachment = attach(*kept.factorizations, *kept.system, solved.rhs, solved.constraints, located.location,
                               attach_options(false), &unguarded);
  }
  if (target > 0.0) {
    const DepthSearch search = search_compression([&](double c) { return height_at(c, true); }, located.compression,
                                                  solved.attachment.depth.maxCoeff(), target, DepthSearchParams{});
    relief.depth_solves = search.solves;
    keep_samples(search.samples);
  }
  const Attachment searched = std::move(solved.attachment);
  solved.attachment = attach(*kept.factorizations, *kept.system, solved.rhs, solved.constraints, located.location, attach_options(true), &searched);
  if (!(target > 0.0)) return;
  // A compression that falls short even at its largest is not made up by stretching more.
  relief.depth_correction = std::clamp(target / std::max(solved.attachment.depth.maxCoeff(), 1e-300), 0.95, 1.05);
  solved.attachment.depth *= relief.depth_correction;
}

// At the same α (another β), where the last fit ended: the height asked is the same. At another,
// where the solves since the handles were chosen put the new height: the height is far from
// proportional to the compression on some models (the horse's grows from 0.87 to 1.38 for a third
// more height), so from those solves rather than in proportion to the last one. What the relief
// and its solve hold, not the location: of a model of several parts made at two t, the location
// is the last one's and the relief the one kept.
std::optional<double> ReliefSolver::State::resolve_start() const {
  if (solved.depth_samples.empty()) return std::nullopt;
  if (params.locate.alpha == relief.params.locate.alpha) return relief.compression;
  const double target = params.locate.alpha * located.location.depth.maxCoeff();
  return std::clamp(predict_compression(solved.depth_samples, target), 1e-3, DepthSearchParams{}.max_compression);
}

// At compress's height (α's depth, as the method's depth fit gives it), so that the two are
// compared at equal depth.
void ReliefSolver::State::fit_normals(const StepFn& step) {
  const Surface& surface = prepared.surface;
  const SparseMatrix stiffness = surface.intrinsic ? surface.intrinsic->stiffness
                                                   : cotangent_stiffness(surface.normalized, surface.faces(), surface.adjacency);
  const Eigen::VectorXd mass = surface.intrinsic ? surface.intrinsic->mass : lumped_mass(surface.normalized, surface.faces());
  AmsParams ams;
  ams.height = params.locate.alpha * located.location.depth.maxCoeff();
  ams.hidden_weight = params.solve.hidden_weight;
  ams.backend = params.solve.backend;
  solved.attachment = {};
  if (!(ams.height > 0.0)) {
    solved.attachment.depth = Eigen::VectorXd::Zero(surface.size());
    return;
  }
  AmsRelief fitted = appearance_mimicking(stiffness, mass, located.location.depth, located.location.positions.col(2),
                                          located.location.visibility.from_front, ams, step);
  solved.attachment.depth = std::move(fitted.depth);
  solved.attachment.fixed = std::move(fitted.bounded);
  solved.attachment.rounds = fitted.rounds;
}

void ReliefSolver::State::measure() {
  Vertices relief_normalized = prepared.surface.normalized;
  relief_normalized.col(2) = solved.attachment.depth;
  // The compress baseline flattens what lies behind the plane onto it: that is its cut.
  const Eigen::VectorXd uncut = params.method == Method::Compress ? Eigen::VectorXd(located.location.positions.col(2))
                                                                  : solved.attachment.depth;
  // Measured on the input's own vertices and faces, as the files are.
  const Vertices input_reference = prepared.surface.on_input(located.reference), input_relief = prepared.surface.on_input(relief_normalized);
  Eigen::VectorXd input_uncut(input_relief.rows());
  for (Eigen::Index v = 0; v < input_uncut.size(); ++v) input_uncut[v] = uncut[prepared.surface.weld.representative[v]];
  QualityInputs inputs{input_reference, input_relief, input_uncut, mesh.faces};
  // Seen from an eye, the normals the viewer sees are those of the relief as it stands (and of the
  // model, kept with the quality reference), not those of the eye's projective frame.
  Vertices seen_relief, relief_for_rays;
  const ReliefFrame& frame = prepared.surface.frame;
  if (frame.eye) {
    const double plane_z = located.location.reference_z;
    seen_relief = from_normalized(frame, input_relief, plane_z, OutputFrame::Relief);
    relief_for_rays = for_rays_from_eye(frame, input_relief, plane_z);
    inputs.seen_relief = &seen_relief;
    inputs.relief_for_rays = &relief_for_rays;
  }
  relief.quality = rilievo::measure_quality(inputs, *located.compared_with);
  relief.quality.connection_stretch = connection_stretch(relief_normalized, pairs(), prepared.facts.epsilon);
  if (solves()) {
    // Linked vertices are held too (softly): a first-order solve leaves residual there as well.
    std::vector<int> held = solved.attachment.fixed;
    for (size_t k = 0; k < kept.system->links.size(); ++k)
      if (kept.system->link_weight[k] > 0.0) held.push_back(kept.system->links[k].first), held.push_back(kept.system->links[k].second);
    relief.quality.cusp_share = cusp_share(kept.system->stiffness, solved.divergences.plain, solved.attachment.depth, sorted_unique(held));
  }
}

void ReliefSolver::State::finish() {
  // Back to the input's vertices: each takes the depth of its position on the surface.
  const ReliefFrame& frame = prepared.surface.frame;
  Vertices relief_normalized = to_normalized(frame, mesh.vertices);
  Vertices input_reference = relief_normalized, at_alpha = relief_normalized;
  for (Eigen::Index v = 0; v < relief_normalized.rows(); ++v) {
    const int w = prepared.surface.weld.representative[v];
    relief_normalized(v, 2) = solved.attachment.depth[w];
    input_reference(v, 2) = located.reference(w, 2);
    at_alpha(v, 2) = params.locate.alpha * located.location.depth[w];  // the initial location, at α
  }
  relief.vertices = from_normalized(frame, relief_normalized, located.location.reference_z, params.output_frame);
  relief.located = from_normalized(frame, at_alpha, located.location.reference_z, params.output_frame);
  if (frame.eye) relief.eye = eye_in_output(frame, located.location.reference_z, params.output_frame);
  relief.depth = relief_normalized.col(2) / frame.scale;
  relief.reference = input_reference / frame.scale;
  relief.handles = {prepared.surface.to_input(selected.handles.back), prepared.surface.to_input(selected.handles.attaching),
                    prepared.surface.to_input(selected.handles.connection)};
  relief.anchors = prepared.surface.to_input(solved.constraints.anchors);
  relief.guards = prepared.surface.to_input(solved.attachment.guards);
  std::vector<int> raised;
  for (const auto& [v, depth] : solved.attachment.raised) raised.push_back(v);
  relief.raised = prepared.surface.to_input(raised);
  relief.factored_because = factored_because();
  relief.guard_rounds = solved.attachment.rounds;
  relief.residual = solved.attachment.residual;
  relief.compression = located.compression;
  relief.params = params;
  relief.epsilon = prepared.facts.epsilon / frame.scale;
  if (!solves()) {
    relief.beta = resolved_beta(params.enhance, params.locate.alpha);
    relief.hidden_depth = resolved_hidden_depth(params.enhance, prepared.facts.input_parts.count);
  }
  relief.input.vertices = static_cast<int>(mesh.vertices.rows());
  relief.input.faces = static_cast<int>(mesh.faces.rows());
  relief.input.parts = prepared.facts.input_parts.count;
  relief.input.welded_vertices = prepared.surface.weld.merged;
  relief.input.depth_extent =
      (prepared.surface.normalized.col(2).maxCoeff() - prepared.surface.normalized.col(2).minCoeff()) / frame.scale;
  relief.input.hygiene = prepared.hygiene;
  if (relief.parts.total == 0) relief.parts.total = prepared.facts.input_parts.count;
  relief.total_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
}

ReliefSolver::ReliefSolver(const Mesh& mesh, const ReliefParams& params, const std::optional<HandleSets>& handles,
                           const ProgressFn& progress)
    : state_(std::make_unique<State>()) {
  try {
    state_->mesh = mesh;
    state_->params = params;
    state_->progress = progress;
    const ThreadBudget budget(params.solve.threads);
    state_->relief.threads = budget.threads();
    state_->run(handles);
  } catch (...) {
    rethrow_named("making the relief", estimate_run(mesh.vertices.rows()).peak_bytes);
  }
}

ReliefSolver::~ReliefSolver() = default;
ReliefSolver::ReliefSolver(ReliefSolver&&) noexcept = default;
ReliefSolver& ReliefSolver::operator=(ReliefSolver&&) noexcept = default;

const Relief& ReliefSolver::relief() const { return state_->relief; }
int ReliefSolver::factorizations() const { return state_->kept.factorizations ? state_->kept.factorizations->factorizations() : 0; }
void ReliefSolver::set_progress(ProgressFn progress) { state_->progress = std::move(progress); }

double ReliefSolver::memory_bytes() const {
  const State& s = *state_;
  const auto mesh_bytes = [](const Mesh& mesh) { return bytes_of(mesh.vertices) + bytes_of(mesh.faces); };
  const auto handle_bytes = [](const HandleSets& h) {
    return bytes_of(h.back) + bytes_of(h.attaching) + bytes_of(h.connection);
  };
  const Surface& surface = s.prepared.surface;
  double bytes = mesh_bytes(s.mesh) + mesh_bytes(surface.weld.surface) + bytes_of(surface.weld.representative) +
                 bytes_of(surface.weld.first) + mesh_bytes(surface.welded) + bytes_of(surface.normalized) +
                 bytes_of(surface.adjacency.offsets) + bytes_of(surface.adjacency.neighbors) +
                 bytes_of(surface.joined_adjacency.offsets) + bytes_of(surface.joined_adjacency.neighbors);
  if (surface.intrinsic) bytes += bytes_of(surface.intrinsic->stiffness) + bytes_of(surface.intrinsic->mass);
  bytes += bytes_of(s.prepared.facts.pieces.part) + bytes_of(s.prepared.facts.input_parts.part) + bytes_of(s.prepared.facts.face_sign) +
           bytes_of(s.prepared.facts.on_input_face);
  bytes += bytes_of(s.located.location.positions) + bytes_of(s.located.location.depth) + bytes_of(s.located.location.visibility.from_back) +
           bytes_of(s.located.location.visibility.from_front) + bytes_of(s.located.reference) + bytes_of(s.located.seen);
  if (s.located.cells) bytes += s.located.cells->bytes();
  if (s.located.compared_with) {
    bytes += s.located.compared_with->bytes();
    if (s.located.compared_with->cells == s.located.cells) bytes -= s.located.cells->bytes();  // shared, counted once
  }
  if (s.kept.system)
    bytes += bytes_of(s.kept.system->stiffness) + bytes_of(s.kept.system->mass) + bytes_of(s.kept.system->face_weight) +
             bytes_of(s.kept.system->matrix) + bytes_of(s.kept.system->diagonal) + bytes_of(s.kept.system->links) +
             bytes_of(s.kept.system->link_weight);
  if (s.kept.factorizations) bytes += s.kept.factorizations->bytes();
  if (s.kept.enhancer) bytes += s.kept.enhancer->bytes();
  if (s.connections.pairs) bytes += bytes_of(*s.connections.pairs);
  bytes += handle_bytes(s.selected.handles) + bytes_of(s.solved.constraints.vertices) + bytes_of(s.solved.constraints.depths) +
           bytes_of(s.solved.constraints.anchors) + bytes_of(s.solved.constraints.groups.part) + bytes_of(s.solved.divergences.plain) +
           bytes_of(s.solved.divergences.weighted) + bytes_of(s.solved.rhs) + bytes_of(s.solved.attachment.depth) +
           bytes_of(s.solved.attachment.fixed) + bytes_of(s.solved.attachment.guards) + bytes_of(s.solved.attachment.raised) +
           bytes_of(s.solved.depth_samples);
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
  return s.resolve([&] { s.deform_and_finish(measure, s.resolve_start()); });
}

const Relief& ReliefSolver::resolve_handles(const HandleSets& handles, Measure measure) {
  State& s = *state_;
  return s.resolve([&] {
    validate_depth_fit_start(handles);
    // Where the relief it edits was made: an edit of a few handles moves the height little, so
    // the search has nothing or a step to do. The report says where it started (depth_fit_start),
    // and a run given the report's handles starts there too, and makes the same relief.
    const double start = handles.depth_fit_start.value_or(s.relief.compression);
    if (s.solves()) s.select_handles(handles, s.relief.t);
    s.deform_and_finish(measure, start);
  });
}

const Relief& ReliefSolver::measure_quality() {
  State& s = *state_;
  if (s.relief.quality.measured) return s.relief;
  const auto begin = std::chrono::steady_clock::now();
  const ThreadBudget budget(s.params.solve.threads);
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
