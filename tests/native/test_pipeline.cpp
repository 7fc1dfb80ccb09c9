// End to end on generated meshes: the pipeline's invariants, the baselines, the re-solve.
#include "relief_checks.hpp"

#include <rilievo/report.hpp>
#include <rilievo/shapes.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include <Eigen/Geometry>

namespace rilievo {
namespace {

using testing::expect_like_a_fresh_run;
using testing::expect_relief_invariants;

// A bust-like blob seen from the front: a sculpture with detail and back handles.
Mesh bust() {
  Mesh mesh = shapes::blob(4);
  mesh.vertices.col(2) *= 0.6;
  return mesh;
}

ReliefParams with_method(Method method, double alpha = 0.4) {
  ReliefParams params;
  params.method = method;
  params.locate.alpha = alpha;
  return params;
}

TEST(Pipeline, SkeletonKeepsTopologyAttachesAndCutsNothing) {
  const Mesh mesh = shapes::skeleton(3);
  const Relief relief = make_relief(mesh, ReliefParams{});
  expect_relief_invariants(mesh, relief);
  EXPECT_GE(relief.handles.attaching.size(), 4u);
  EXPECT_EQ(relief.input.vertices, mesh.vertices.rows());
  EXPECT_EQ(relief.input.faces, mesh.faces.rows());
  for (const StageTime& stage : relief.seconds) EXPECT_GE(stage.seconds, 0.0);
  EXPECT_GT(relief.total_seconds, 0.0);
}

TEST(Pipeline, EveryMethodKeepsTheInvariants) {
  const Mesh mesh = shapes::skeleton(2);
  for (const Method method : {Method::Paper, Method::Laplacian, Method::AttachOnly}) {
    SCOPED_TRACE(method_name(method));
    expect_relief_invariants(mesh, make_relief(mesh, with_method(method)));
  }
}

TEST(Pipeline, CompressBaselineIsCompressionAndCut) {
  const Mesh mesh = bust();
  const Relief relief = make_relief(mesh, with_method(Method::Compress, 0.5));
  const Relief untouched = make_relief(mesh, with_method(Method::Compress, 1.0));
  // Depth is α·d̄ cut at the plane, so at α = 0.5 every positive depth halves.
  int positive = 0;
  for (Eigen::Index v = 0; v < mesh.vertices.rows(); ++v) {
    EXPECT_GE(relief.depth[v], 0.0);
    if (untouched.depth[v] > 0.0) {
      EXPECT_NEAR(relief.depth[v], 0.5 * untouched.depth[v], 1e-9);
      ++positive;
    }
  }
  EXPECT_GT(positive, 0);
  EXPECT_TRUE(relief.handles.attaching.empty());
}

TEST(Pipeline, BiLaplacianHasNoCuspWhereLaplacianHasOne) {
  // Fig. 7: the first-order solve puts the whole Laplacian residual on the handles (a kink at
  // each); the bi-Laplacian spreads it over the surface.
  const Mesh mesh = shapes::skeleton(3);
  const Relief bilaplacian = make_relief(mesh, with_method(Method::Paper));
  const Relief laplacian = make_relief(mesh, with_method(Method::Laplacian));
  ASSERT_FALSE(bilaplacian.handles.back.empty());
  EXPECT_GT(laplacian.quality.cusp_share, 0.99);
  EXPECT_LT(bilaplacian.quality.cusp_share, 0.8);
  EXPECT_LT(bilaplacian.quality.cusp_share, laplacian.quality.cusp_share - 0.2);
}

TEST(Pipeline, AllBackHandlesKeepDepthOrderBetterThanAttachingPointsAlone) {
  // Fig. 5: constraining only the attaching points lets parts sink into others. Measured by ray
  // casts, neither loses more than a tenth of a percent of what the viewer saw on this skeleton
  // now (the first-order term holds what is seen, links keep touching bones together; without
  // the depth-order pins both keep 0.9983), and the depth-order pins keep the rest in sight.
  const Mesh mesh = shapes::skeleton(3);
  const Relief paper = make_relief(mesh, with_method(Method::Paper, 0.7));
  ReliefParams unpinned = with_method(Method::Paper, 0.7);
  unpinned.solve.keep_depth_order = false;
  const Relief loose = make_relief(mesh, unpinned);
  EXPECT_GE(paper.quality.front_visible_kept, 0.999);
  EXPECT_GE(paper.quality.front_visible_kept, loose.quality.front_visible_kept);
  EXPECT_GE(make_relief(mesh, with_method(Method::AttachOnly, 0.7)).quality.front_visible_kept, 0.999);
}

TEST(Pipeline, InputFrameOverlaysTheOriginalFromTheView) {
  const Mesh mesh = shapes::skeleton(2);
  ReliefParams params;
  params.frame.view = Eigen::Vector3d(0.3, -0.2, -1.0);
  params.output_frame = OutputFrame::Input;
  const Relief relief = make_relief(mesh, params);
  // Seen along the view, every vertex stays where it was: only its depth along the view moves.
  const Eigen::Vector3d view = params.frame.view.normalized();
  for (Eigen::Index v = 0; v < mesh.vertices.rows(); ++v) {
    const Eigen::Vector3d moved = relief.vertices.row(v) - mesh.vertices.row(v);
    EXPECT_LT((moved - moved.dot(view) * view).norm(), 1e-9) << v;
  }
  // The plane passes through the reference point, perpendicular to the view: the attaching
  // points all have the same depth along it.
  ASSERT_GE(relief.handles.attaching.size(), 2u);
  const double plane = view.dot(relief.vertices.row(relief.handles.attaching.front()).transpose());
  for (const int v : relief.handles.attaching)
    EXPECT_NEAR(view.dot(relief.vertices.row(v).transpose()), plane, 1e-9);
}

TEST(Pipeline, GivenHandlesAreHonouredExactly) {
  const Mesh mesh = shapes::skeleton(2);
  const Relief first = make_relief(mesh, ReliefParams{});
  HandleSets edited = first.handles;
  ASSERT_GE(edited.attaching.size(), 4u);
  edited.attaching.resize(edited.attaching.size() / 2);  // the artist removes half ...
  const int added = first.handles.back.empty() ? 0 : first.handles.back.front();
  edited.attaching.push_back(added);  // ... and attaches a back handle instead
  const Relief second = make_relief(mesh, ReliefParams{}, edited);
  EXPECT_EQ(second.handles.attaching.size(), edited.attaching.size());
  const double diagonal = testing::bounding_diagonal(second.vertices);
  for (const int v : edited.attaching) EXPECT_LE(std::abs(second.vertices(v, 2)), 1e-6 * diagonal);
  for (const int v : second.handles.back) EXPECT_NE(v, added);  // a vertex sits in one set only
}

TEST(Pipeline, HandlesNamingMissingVerticesAreRefused) {
  const Mesh mesh = shapes::icosphere(1);
  HandleSets bad;
  bad.attaching = {0, static_cast<int>(mesh.vertices.rows())};
  EXPECT_THROW(make_relief(mesh, ReliefParams{}, bad), InputError);
}

TEST(Pipeline, SphereWithoutHandlesFallsBackAndStaysRegular) {
  // A sphere's back lies behind the plane already: no handle qualifies (every back vertex is
  // within v_d of what lies behind), and with the paper's criteria alone the fallback anchor
  // keeps the system regular.
  const Mesh mesh = shapes::icosphere(3);
  ReliefParams paper;
  paper.attach.minimum_per_part = 0;
  const Relief relief = make_relief(mesh, paper);
  EXPECT_TRUE(relief.handles.attaching.empty());
  EXPECT_EQ(relief.parts.fallback, 1);
  EXPECT_EQ(relief.anchors.size(), 1u);
  EXPECT_TRUE(relief.vertices.allFinite());
  EXPECT_EQ(relief.quality.front_cut, 0.0);
  EXPECT_EQ(relief.parts.pieces_short, 0);  // not counted without a minimum
}

TEST(Pipeline, PartsTheCriteriaMissAreAttachedAtTheirBackNearestThePlane) {
  // The same sphere, by default: its back vertices nearest the plane, top and bottom of two
  // groups along x, are attached, on the plane, and nothing is cut.
  const Mesh mesh = shapes::icosphere(3);
  const Relief relief = make_relief(mesh, ReliefParams{});
  ASSERT_GE(relief.handles.attaching.size(), 4u);
  EXPECT_EQ(relief.parts.attached, 1);
  EXPECT_EQ(relief.parts.fallback, 0);
  EXPECT_TRUE(relief.anchors.empty());
  EXPECT_EQ(relief.parts.pieces, 1);
  EXPECT_EQ(relief.parts.pieces_seen_from_back, 1);
  EXPECT_EQ(relief.parts.pieces_short, 0);
  expect_relief_invariants(mesh, relief);
  const double radius = 1.0, close = 0.1 * radius;
  for (const int v : relief.handles.attaching) EXPECT_LT(std::abs(relief.located(v, 2)), close) << v;
  // Spread over the sphere, as the paper spreads attaching points: top and bottom.
  double x_lo = 1.0, x_hi = -1.0, y_lo = 1.0, y_hi = -1.0;
  for (const int v : relief.handles.attaching) {
    x_lo = std::min(x_lo, relief.vertices(v, 0)), x_hi = std::max(x_hi, relief.vertices(v, 0));
    y_lo = std::min(y_lo, relief.vertices(v, 1)), y_hi = std::max(y_hi, relief.vertices(v, 1));
  }
  EXPECT_LT(x_lo, 0.0);  // in both halves along x
  EXPECT_GE(x_hi, 0.0);
  EXPECT_GT(y_hi - y_lo, radius);  // top and bottom
}

TEST(Pipeline, ResolveBetaReusesTheFactorization) {
  const Mesh mesh = shapes::skeleton(2);
  ReliefSolver solver(mesh, ReliefParams{});
  const int factored = solver.factorizations();
  const Relief& again = solver.resolve_beta(std::nullopt);
  // The unguarded system and the two guarded ones used last are kept.
  EXPECT_LE(solver.factorizations(), factored + std::max(0, again.guard_rounds - 2));
  const Relief fresh = make_relief(mesh, ReliefParams{});
  EXPECT_LT((again.depth - fresh.depth).norm(), 1e-9 * (1.0 + fresh.depth.norm()));

  // Nothing changed: the depth fit starts where the last one ended and needs no search.
  EXPECT_NEAR(again.depth_fit_start, fresh.compression, 1e-12);
  EXPECT_EQ(again.depth_solves, 0);

  // Another β: a new right-hand side on the kept factorization without guards; the active set
  // is rebuilt from there and the depth fit starts from the last compression, so the result is a
  // fresh run's within the depth search's tolerance, at the same height.
  const Eigen::VectorXd depth_before = again.depth;
  const double compression_before = again.compression;
  const Relief& stronger = solver.resolve_beta(3.0);
  EXPECT_EQ(stronger.beta, 3.0);
  EXPECT_NEAR(stronger.depth_fit_start, compression_before, 1e-12);
  EXPECT_GT((stronger.depth - depth_before).cwiseAbs().maxCoeff(), 1e-6);  // β took effect
  EXPECT_LE(solver.factorizations(), factored + again.guard_rounds + stronger.guard_rounds);  // not the unguarded one
  ReliefParams params;
  params.enhance.beta = 3.0;
  const Relief fresh_stronger = make_relief(mesh, params);
  expect_like_a_fresh_run(mesh, stronger, fresh_stronger);
}

TEST(Pipeline, TheReportSaysWhatEachStageLeftResident) {
  // The solve stage factors the system and keeps the factorization for re-solves: tens of MB at
  // 20k vertices, which the process holds from then on.
  ReliefSolver solver(shapes::blob_with_vertices(20000), ReliefParams{});
  const nlohmann::json memory = report_json(solver.relief())["memory"];
  EXPECT_GT(memory["solve"]["kept_mb"].get<double>(), 0.1 * solver.memory_bytes() / 1e6);
  EXPECT_GE(memory["quality"]["resident_mb"].get<double>(), memory["solve"]["kept_mb"].get<double>());
}

TEST(Pipeline, ReportCarriesEverySection) {
  const Mesh mesh = shapes::skeleton(1);
  const nlohmann::json report = report_json(make_relief(mesh, ReliefParams{}));
  for (const char* key : {"input", "params", "handles", "quality", "seconds", "memory", "parts", "solve"})
    EXPECT_TRUE(report.contains(key)) << key;
  // Every stage timed says what the process held resident when it ended, and what it kept.
  for (const auto& [stage, seconds] : report["seconds"].items()) {
    if (stage == "total") continue;
    ASSERT_TRUE(report["memory"].contains(stage)) << stage;
    EXPECT_GT(report["memory"][stage]["resident_mb"].get<double>(), 1.0) << stage;
    EXPECT_TRUE(std::isfinite(report["memory"][stage]["kept_mb"].get<double>())) << stage;
  }
  EXPECT_EQ(report["input"]["vertices"], mesh.vertices.rows());
  EXPECT_EQ(report["params"]["beta"], 2.0);  // auto at α = 0.4
  EXPECT_GT(report["params"]["epsilon"].get<double>(), 0.0);
  for (const char* key : {"mna_deg", "normal_psnr_db", "front_visible_kept", "front_cut", "depth_ratio"})
    EXPECT_TRUE(report["quality"].contains(key)) << key;
  for (const char* key : {"total", "frame", "locate", "back_handles", "attach", "targets", "enhance", "solve", "quality"})
    EXPECT_TRUE(report["seconds"].contains(key)) << key;
}

TEST(Pipeline, BadParametersAreRefused) {
  const Mesh mesh = shapes::icosphere(1);
  const auto refused = [&](auto change) {
    ReliefParams params;
    change(params);
    EXPECT_THROW(make_relief(mesh, params), InputError);
  };
  refused([](ReliefParams& p) { p.locate.alpha = 0.0; });
  refused([](ReliefParams& p) { p.locate.alpha = 1.5; });
  refused([](ReliefParams& p) { p.locate.alpha = std::nan(""); });
  refused([](ReliefParams& p) { p.attach.t = -0.1; });
  refused([](ReliefParams& p) { p.attach.t = 1.1; });
  refused([](ReliefParams& p) { p.back_handles.grid = 0; });
  refused([](ReliefParams& p) { p.attach.groups = 0; });
  refused([](ReliefParams& p) { p.back_handles.theta_deg = -1; });
  refused([](ReliefParams& p) { p.back_handles.vd = -1; });
  refused([](ReliefParams& p) { p.enhance.beta = -1.0; });
  refused([](ReliefParams& p) { p.enhance.hidden_depth = -0.1; });
  refused([](ReliefParams& p) { p.enhance.hidden_depth = 1.5; });
  refused([](ReliefParams& p) { p.enhance.hidden_depth = std::nan(""); });
  refused([](ReliefParams& p) { p.connect.epsilon = -1.0; });
  refused([](ReliefParams& p) { p.frame.view = Eigen::Vector3d::Zero(); });
  refused([](ReliefParams& p) { p.frame.up = Eigen::Vector3d(0, 0, 2); });  // parallel to the view
}

TEST(Pipeline, BadMeshesAreRefused) {
  Mesh empty;
  EXPECT_THROW(make_relief(empty, ReliefParams{}), InputError);
  Mesh nan = shapes::icosphere(1);
  nan.vertices(3, 1) = std::nan("");
  EXPECT_THROW(make_relief(nan, ReliefParams{}), InputError);
  Mesh infinite = shapes::icosphere(1);
  infinite.vertices(0, 0) = INFINITY;
  EXPECT_THROW(make_relief(infinite, ReliefParams{}), InputError);
  Mesh bad_index = shapes::icosphere(1);
  bad_index.faces(0, 0) = 1000;
  EXPECT_THROW(make_relief(bad_index, ReliefParams{}), InputError);
  Mesh point;
  point.vertices = Vertices::Zero(3, 3);
  point.faces = Faces(1, 3);
  point.faces << 0, 1, 2;
  EXPECT_THROW(make_relief(point, ReliefParams{}), InputError);
}

}  // namespace
}  // namespace rilievo

namespace rilievo {
namespace {

TEST(Shapes, BlobOfAnySizeIsClosedAndOutward) {
  for (const int size : {500, 20000}) {
    const Mesh blob = shapes::blob_with_vertices(size);
    EXPECT_NEAR(static_cast<double>(blob.vertices.rows()), size, 0.1 * size);
    std::map<std::pair<int, int>, int> directed;  // each edge once in each direction: closed, consistent
    double volume = 0.0;
    for (Eigen::Index f = 0; f < blob.faces.rows(); ++f) {
      for (int k = 0; k < 3; ++k) ++directed[{blob.faces(f, k), blob.faces(f, (k + 1) % 3)}];
      volume += Eigen::Vector3d(blob.vertices.row(blob.faces(f, 0)))
                    .dot(Eigen::Vector3d(blob.vertices.row(blob.faces(f, 1)))
                             .cross(Eigen::Vector3d(blob.vertices.row(blob.faces(f, 2)))));
    }
    for (const auto& [edge, count] : directed) {
      EXPECT_EQ(count, 1);
      EXPECT_EQ(directed.count({edge.second, edge.first}), 1u);
    }
    EXPECT_GT(volume, 0.0);
  }
}

}  // namespace
}  // namespace rilievo

namespace rilievo {
namespace {

TEST(Pipeline, ResolveAlphaKeepsHandlesAndFactorization) {
  const Mesh mesh = shapes::skeleton(2);
  ReliefSolver solver(mesh, ReliefParams{});
  const HandleSets handles = solver.relief().handles;
  const int factored = solver.factorizations();
  const Relief& flatter = solver.resolve_alpha(0.25, std::nullopt);
  ReliefParams params;
  params.locate.alpha = 0.25;
  const Relief fresh = make_relief(mesh, params, handles);
  EXPECT_EQ(flatter.handles.attaching, handles.attaching);
  expect_like_a_fresh_run(mesh, flatter, fresh);
  EXPECT_LT(flatter.quality.depth_ratio, make_relief(mesh, ReliefParams{}).quality.depth_ratio);
  // The matrix does not depend on α: only guard rounds may factor again.
  EXPECT_LE(solver.factorizations(), factored + flatter.guard_rounds);
  EXPECT_THROW(solver.resolve_alpha(0.0, std::nullopt), InputError);
}

}  // namespace
}  // namespace rilievo

namespace rilievo {
namespace {

// `count` back handles added and as many removed, as an artist would in Blender.
HandleSets edited(const HandleSets& handles, const Relief& relief, size_t count = 10) {
  HandleSets changed = handles;
  const size_t from_back = std::min(count, changed.back.size());
  changed.back.erase(changed.back.begin(), changed.back.begin() + from_back);
  changed.attaching.erase(changed.attaching.begin(), changed.attaching.begin() + (count - from_back));
  std::vector<int> order(static_cast<size_t>(relief.depth.size()));
  for (size_t v = 0; v < order.size(); ++v) order[v] = static_cast<int>(v);
  // The deepest vertices of the located model, not yet handles: where a back handle goes.
  std::sort(order.begin(), order.end(), [&](int a, int b) { return relief.located(a, 2) < relief.located(b, 2); });
  std::set<int> taken(handles.back.begin(), handles.back.end());
  taken.insert(handles.attaching.begin(), handles.attaching.end());
  taken.insert(handles.connection.begin(), handles.connection.end());
  int added = 0;
  for (size_t k = 0; k < order.size() && added < static_cast<int>(count); k += 7)
    if (!taken.count(order[k])) changed.back.push_back(order[k]), ++added;
  std::sort(changed.back.begin(), changed.back.end());
  return changed;
}

TEST(Pipeline, ResolveHandlesMatchesAFreshRun) {
  const Mesh mesh = shapes::skeleton(3);
  ReliefSolver solver(mesh, ReliefParams{});
  ASSERT_GE(solver.relief().handles.back.size() + solver.relief().handles.attaching.size(), 20u);
  const HandleSets changed = edited(solver.relief().handles, solver.relief());
  ASSERT_NE(changed.back, solver.relief().handles.back);
  ASSERT_EQ(changed.back.size() + changed.attaching.size(),
            solver.relief().handles.back.size() + solver.relief().handles.attaching.size());
  const int factored = solver.factorizations();
  const Relief& updated = solver.resolve_handles(changed);
  EXPECT_EQ(updated.handles.back, changed.back);
  // Each factorization the edit cost is one the report says why of.
  EXPECT_EQ(updated.factored_because.size(), static_cast<size_t>(solver.factorizations() - factored));
  for (const std::string& reason : updated.factored_because) EXPECT_NE(reason.find("update would cost"), std::string::npos) << reason;
  // Replayed from where its depth fit started, as the report's handles replay it.
  HandleSets replayed = changed;
  replayed.depth_fit_start = updated.depth_fit_start;
  const Relief fresh = make_relief(mesh, ReliefParams{}, replayed);
  EXPECT_EQ(updated.guards, fresh.guards);
  EXPECT_LT((updated.depth - fresh.depth).cwiseAbs().maxCoeff(), 1e-8 * fresh.depth.cwiseAbs().maxCoeff());
  // Its report is the fresh run's too, not the automatic selection's that came before.
  EXPECT_EQ(updated.parts.pieces, fresh.parts.pieces);
  EXPECT_EQ(updated.parts.pieces_seen_from_back, fresh.parts.pieces_seen_from_back);
  EXPECT_EQ(updated.parts.pieces_short, fresh.parts.pieces_short);
  // The handles did change the result.
  EXPECT_GT((updated.depth - ReliefSolver(mesh, ReliefParams{}).relief().depth).cwiseAbs().maxCoeff(),
            1e-6 * fresh.depth.cwiseAbs().maxCoeff());
  EXPECT_THROW(solver.resolve_handles(HandleSets{{static_cast<int>(mesh.vertices.rows())}, {}, {}}), InputError);
}

TEST(Pipeline, AFewEditedHandlesUpdateAKeptFactorization) {
  // One handle moved: a block solve of two columns on the kept factorization costs less than a
  // factorization even on this small mesh (at 100k vertices twenty do, see the benchmark), and
  // the guard rounds after it reuse those columns. The result is a fresh run's.
  const Mesh mesh = shapes::skeleton(3);
  ReliefSolver solver(mesh, ReliefParams{});
  const HandleSets changed = edited(solver.relief().handles, solver.relief(), 1);
  const int factored = solver.factorizations();
  // The first run says why it factored: nothing was kept yet.
  ASSERT_EQ(solver.relief().factored_because.size(), static_cast<size_t>(factored));
  EXPECT_EQ(solver.relief().factored_because.front().rfind("none kept", 0), 0u);
  const double made_at = solver.relief().compression;
  const Relief& updated = solver.resolve_handles(changed);
  EXPECT_EQ(solver.factorizations(), factored);
  EXPECT_TRUE(updated.factored_because.empty());
  HandleSets replayed = changed;
  replayed.depth_fit_start = updated.depth_fit_start;
  const Relief fresh = make_relief(mesh, ReliefParams{}, replayed);
  EXPECT_EQ(updated.guards, fresh.guards);
  EXPECT_LT((updated.depth - fresh.depth).cwiseAbs().maxCoeff(), 1e-8 * fresh.depth.cwiseAbs().maxCoeff());
  // The edit started where the relief it edits was made, and one handle moved the height too
  // little for the search to take a step; a run given the handles alone predicts its start from
  // α, and ends like it.
  EXPECT_EQ(updated.depth_fit_start, made_at);
  EXPECT_EQ(updated.depth_solves, 0);
  EXPECT_EQ(updated.depth_predictions, 0);
  const Relief from_alpha = make_relief(mesh, ReliefParams{}, changed);
  EXPECT_GT(from_alpha.depth_fit_start, ReliefParams{}.locate.alpha);
  EXPECT_GT(from_alpha.depth_predictions, 0);
  testing::expect_like_a_fresh_run(mesh, updated, from_alpha);
}

}  // namespace
}  // namespace rilievo

namespace rilievo {
namespace {

TEST(Pipeline, AlphaSetsTheDepthCompressGives) {
  // The skeleton's attachment pulls its back, and its front with it, towards the plane: at
  // compression α alone the relief is shallower than compress at α. By default α sets the depth.
  const Mesh mesh = shapes::skeleton(3);
  for (const double alpha : {0.35, 0.7}) {
    SCOPED_TRACE(alpha);
    const Relief squash = make_relief(mesh, with_method(Method::Compress, alpha));
    const Relief fitted = make_relief(mesh, with_method(Method::Paper, alpha));
    ReliefParams paper = with_method(Method::Paper, alpha);
    paper.locate.alpha_sets_depth = false;
    const Relief compressed = make_relief(mesh, paper);
    const double depth = squash.depth.maxCoeff();
    EXPECT_LT(compressed.depth.maxCoeff(), 0.97 * depth);
    EXPECT_NEAR(fitted.depth.maxCoeff(), depth, 1e-9 * depth);
    EXPECT_GT(fitted.compression, alpha);
    EXPECT_GE(fitted.depth_predictions, 1);
    EXPECT_LE(fitted.depth_predictions + fitted.depth_solves, 4);
    EXPECT_NEAR(fitted.depth_correction, 1.0, 0.01);
    EXPECT_EQ(compressed.compression, alpha);
    expect_relief_invariants(mesh, fitted);
    // The initial location is still the one at α.
    EXPECT_LT((fitted.located - compressed.located).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(Pipeline, APredictedStartSavesTheGuardRoundsAtAlpha) {
  // A blob seen at a slant: at α the solve pulls many seen vertices behind the plane, at the
  // compression that gives α's depth far fewer. Predicting that compression on the first fixed set
  // spares the rounds at α and their factorizations; the relief is the one a run from α makes,
  // within the search's tolerance, at the same height.
  const Mesh mesh = shapes::blob_with_vertices(20000);;
  ReliefParams params = with_method(Method::Paper, 0.7);
  params.frame.view = Eigen::Vector3d(0.5, 0.3, -0.8);
  params.solve.threads = 1;
  const Relief predicted = make_relief(mesh, params);
  HandleSets from_alpha_handles = predicted.handles;
  from_alpha_handles.depth_fit_start = 0.7;
  const Relief from_alpha = make_relief(mesh, params, from_alpha_handles);
  EXPECT_EQ(from_alpha.depth_fit_start, 0.7);
  EXPECT_GT(predicted.depth_fit_start, 0.7);
  EXPECT_GE(predicted.depth_predictions, 1);
  EXPECT_LT(predicted.factored_because.size(), from_alpha.factored_because.size());
  testing::expect_like_a_fresh_run(mesh, predicted, from_alpha);
  expect_relief_invariants(mesh, predicted);
}

TEST(Pipeline, HiddenDepthGivesTheSeenFacesMoreOfTheModelAtTheSameDepth) {
  // A model of one part flattens what no viewer sees by default: the depth fit finds a weaker
  // compression of what is seen for the same height, and the relief looks more like the model
  // than with every face compressed alike, its invariants kept. A ring seen at a slant hides its
  // back half behind its front.
  const Mesh mesh = shapes::ring(128, 1.0, 0.35, 0.12);
  ReliefParams params = with_method(Method::Paper, 0.35);
  params.frame.view = Eigen::Vector3d(0.5, 0.3, -0.8);
  const Relief shared = make_relief(mesh, params);
  params.enhance.hidden_depth = 1.0;
  const Relief alike = make_relief(mesh, params);
  EXPECT_EQ(shared.hidden_depth, one_part_hidden_depth);
  EXPECT_EQ(alike.hidden_depth, 1.0);
  expect_relief_invariants(mesh, shared);
  EXPECT_GT(shared.compression, alike.compression);
  EXPECT_NEAR(shared.depth.maxCoeff(), alike.depth.maxCoeff(), 1e-9 * alike.depth.maxCoeff());
  EXPECT_LT(shared.quality.mna_deg, alike.quality.mna_deg);
  EXPECT_GE(shared.quality.front_visible_kept, 0.995);

  // A model of several parts keeps the paper's compression unless asked: there the same
  // flattening cost some models what the viewer saw.
  const Mesh skeleton = shapes::skeleton(3);
  const Relief parts = make_relief(skeleton, with_method(Method::Paper, 0.35));
  EXPECT_EQ(parts.hidden_depth, 1.0);
  ReliefParams flattening = with_method(Method::Paper, 0.35);
  flattening.enhance.hidden_depth = 0.0;
  const Relief flattened = make_relief(skeleton, flattening);
  expect_relief_invariants(skeleton, flattened);
  EXPECT_NEAR(flattened.depth.maxCoeff(), parts.depth.maxCoeff(), 1e-9 * parts.depth.maxCoeff());

  // At the same compression and handles, a model of one part flattens its hidden back handles
  // towards the plane; on one of several they hold parts on each other and keep their depths.
  const auto back_handle_shift = [](const Mesh& model, const Eigen::Vector3d& view) {
    ReliefParams fixed = with_method(Method::Paper, 0.35);
    fixed.frame.view = view;
    fixed.locate.alpha_sets_depth = false;
    fixed.attach.t = paper_attach_threshold;
    fixed.enhance.hidden_depth = 1.0;
    const Relief paper = make_relief(model, fixed);
    fixed.enhance.hidden_depth = 0.2;
    const Relief shared = make_relief(model, fixed);
    EXPECT_EQ(shared.handles.back, paper.handles.back);
    EXPECT_FALSE(paper.handles.back.empty());
    double shift = 0.0;
    for (const int v : paper.handles.back) shift = std::max(shift, std::abs(shared.depth[v] - paper.depth[v]));
    return shift / paper.depth.maxCoeff();
  };
  EXPECT_GT(back_handle_shift(mesh, Eigen::Vector3d(0.5, 0.3, -0.8)), 1e-3);
  EXPECT_LT(back_handle_shift(skeleton, Eigen::Vector3d(0.0, 0.0, -1.0)), 1e-9);
}

}  // namespace
}  // namespace rilievo

namespace rilievo {
namespace {

TEST(Pipeline, ALiveReSolveStartsItsDepthFitWhereTheLastOneEnded) {
  // The skeleton's attachment costs a third of its depth: a fresh run searches the compression
  // from α; a re-solve at a nearby α starts where the last fit's solves put its height, and needs
  // fewer steps for the same height; at the same α (another β), where the last fit ended.
  const Mesh mesh = shapes::skeleton(3);
  ReliefSolver solver(mesh, with_method(Method::Paper, 0.35));
  const Relief first = solver.relief();
  ASSERT_GE(first.depth_predictions, 1) << "the model no longer makes the search work";
  EXPECT_GT(first.depth_fit_start, 0.35);
  for (const double alpha : {0.38, 0.33, 0.45}) {
    SCOPED_TRACE(alpha);
    const Relief& live = solver.resolve_alpha(alpha, std::nullopt);
    EXPECT_GT(live.depth_fit_start, alpha);  // the attachment's cost, known from the last fit
    const Relief fresh = make_relief(mesh, with_method(Method::Paper, alpha), first.handles);
    EXPECT_LT(live.depth_solves + live.depth_predictions, fresh.depth_solves + fresh.depth_predictions);
    expect_like_a_fresh_run(mesh, live, fresh);
    expect_relief_invariants(mesh, live);
  }
}

}  // namespace
}  // namespace rilievo
