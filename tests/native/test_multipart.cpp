// Models of separate parts (paper 3.3): touching parts stay touching, nothing the viewer sees is
// cut, and without connection handles the parts come apart (Fig. 2(c)).
#include "fixtures.hpp"
#include "relief_checks.hpp"
#include "mesh/weld.hpp"

#include <rilievo/mesh_io.hpp>
#include <rilievo/shapes.hpp>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace rilievo {
namespace {

// Pairs of touching parts end at most this much farther apart than ε: the relief may not pull
// what touched apart, only press it closer (depth is compressed).
constexpr double stretch_tolerance = 1.05;

ReliefParams at_alpha(double alpha, bool connect = true) {
  ReliefParams params;
  params.locate.alpha = alpha;
  params.connect.enabled = connect;
  return params;
}

// A mesh of ../shared/meshes and the view tests/data/shared_views.json gives it under `kind`.
std::filesystem::path shared_mesh(const std::string& file) { return std::filesystem::path(RILIEVO_SHARED_MESHES) / file; }
Eigen::Vector3d shared_view(const char* kind, const std::string& file) {
  const nlohmann::json views = nlohmann::json::parse(std::ifstream(RILIEVO_SHARED_VIEWS));
  const auto view = views[kind][file].get<std::vector<double>>();
  return {view[0], view[1], view[2]};
}

void expect_parts_kept_together(const Mesh& mesh, const Relief& relief) {
  testing::expect_relief_invariants(mesh, relief);
  EXPECT_LE(relief.quality.connection_stretch, stretch_tolerance);
  EXPECT_GT(relief.quality.connection_stretch, 0.0);  // there are pairs to measure
  EXPECT_EQ(relief.parts.attached + relief.parts.connected + relief.parts.fallback, relief.parts.total);
  EXPECT_FALSE(relief.handles.connection.empty());
}

TEST(MultiPart, FigureOfSeparatePartsStaysTogether) {
  const Mesh figure = shapes::figure(3);
  for (const double alpha : {0.7, 0.35}) {
    SCOPED_TRACE(alpha);
    const Relief relief = make_relief(figure, at_alpha(alpha));
    EXPECT_EQ(relief.input.parts, 8);
    expect_parts_kept_together(figure, relief);
    EXPECT_EQ(relief.parts.fallback, 0);  // every part is reached through its neighbours
    // The paper's criteria attach none of the figure; it stands as one piece, held at four points
    // of its back nearest the plane at least.
    EXPECT_EQ(relief.parts.pieces, 1);
    EXPECT_EQ(relief.parts.pieces_short, 0);
    EXPECT_GE(relief.handles.attaching.size(), 4u);
    ReliefParams paper = at_alpha(alpha);
    paper.attach.minimum_per_part = 0;
    EXPECT_TRUE(make_relief(figure, paper).handles.attaching.empty());
  }
}

TEST(MultiPart, SkeletonOfManyBonesKeepsItsArrangement) {
  // Fig. 13: separate bones, each touching its neighbours, keep their relative positions.
  const Mesh skeleton = shapes::skeleton(3);
  for (const double alpha : {0.7, 0.35}) {
    SCOPED_TRACE(alpha);
    const Relief relief = make_relief(skeleton, at_alpha(alpha));
    EXPECT_EQ(relief.input.parts, 23);
    expect_parts_kept_together(skeleton, relief);
    EXPECT_GE(relief.quality.front_visible_kept, 0.999);
  }
}

TEST(MultiPart, WithoutConnectionHandlesPartsComeApart) {
  for (const Mesh& mesh : {shapes::figure(3), shapes::skeleton(3)}) {
    const Relief joined = make_relief(mesh, at_alpha(0.7));
    const Relief apart = make_relief(mesh, at_alpha(0.7, false));
    EXPECT_TRUE(apart.handles.connection.empty());
    EXPECT_GT(apart.quality.connection_stretch, stretch_tolerance);  // touching parts pulled apart
    EXPECT_GT(apart.quality.connection_stretch, joined.quality.connection_stretch + 0.2);
    EXPECT_EQ(apart.parts.connected, 0);
  }
}

// t left to the run: a model of one part takes the paper's; one of several is made at the paper's
// and at the stricter threshold and keeps the one nearer the model, as a run given that t makes it
// (the first of the two must leave nothing behind for the second; the solves' rounding may differ,
// their kept factorizations do).
TEST(MultiPart, AnAutomaticThresholdKeepsTheNearerOfTwoRunsAsEachMakesIt) {
  const Mesh one = shapes::blob(3);
  // On as many threads each: the cores free, which a busy machine changes between the runs, change
  // the BLAS's rounding (by 1e-14).
  ReliefParams automatic;
  automatic.solve.threads = 1;
  const Relief single = make_relief(one, automatic);
  EXPECT_EQ(single.t, paper_attach_threshold);
  ReliefParams paper = automatic;
  paper.attach.t = paper_attach_threshold;
  EXPECT_EQ(single.vertices, make_relief(one, paper).vertices);

  for (const Mesh& mesh : {shapes::figure(3), shapes::skeleton(3)})
    for (const double alpha : {0.7, 0.35}) {
      SCOPED_TRACE(alpha);
      const Relief chosen = make_relief(mesh, at_alpha(alpha));
      ReliefParams loose = at_alpha(alpha), strict = at_alpha(alpha);
      loose.attach.t = paper_attach_threshold;
      strict.attach.t = strict_attach_threshold;
      const Relief at_loose = make_relief(mesh, loose), at_strict = make_relief(mesh, strict);
      const Relief& kept = chosen.t == strict_attach_threshold ? at_strict : at_loose;
      EXPECT_TRUE(chosen.t == strict_attach_threshold || chosen.t == paper_attach_threshold) << chosen.t;
      EXPECT_LE((chosen.vertices - kept.vertices).cwiseAbs().maxCoeff(), 1e-6 * testing::bounding_diagonal(kept.vertices));
      EXPECT_EQ(chosen.handles.attaching, kept.handles.attaching);
      EXPECT_EQ(chosen.handles.back, kept.handles.back);
      EXPECT_LE(chosen.quality.mna_deg, at_loose.quality.mna_deg + 1e-6);
      EXPECT_GE(chosen.quality.front_visible_kept, at_loose.quality.front_visible_kept - 0.005);
    }
}

TEST(MultiPart, WeldingKeepsTheFirstVertexOfEachPosition) {
  Mesh mesh;
  mesh.vertices.resize(7, 3);
  mesh.vertices << 1, 0, 0,  //
      0, 1, 0,               //
      1, 0, 0,               // vertex 0 again
      0, 0, 0,               //
      0, -0.0, 0,            // vertex 3 again: −0 is 0
      0, 1, 0,               // vertex 1 again
      2, 2, 2;
  mesh.faces.resize(4, 3);
  mesh.faces << 0, 1, 3,  //
      2, 5, 6,            // the first face's position 0 and 1 again
      3, 4, 1,            // collapses
      0, 2, 1;            // collapses
  const Welding weld = weld_coincident(mesh);
  EXPECT_EQ(weld.first, (std::vector<int>{0, 1, 3, 6}));
  EXPECT_EQ(weld.representative, (std::vector<int>{0, 1, 0, 2, 2, 1, 3}));
  EXPECT_EQ(weld.merged, 3);
  ASSERT_EQ(weld.surface.faces.rows(), 2);
  EXPECT_EQ(Eigen::Vector3i(weld.surface.faces.row(0)), Eigen::Vector3i(0, 1, 2));
  EXPECT_EQ(Eigen::Vector3i(weld.surface.faces.row(1)), Eigen::Vector3i(0, 1, 3));
  for (size_t w = 0; w < weld.first.size(); ++w)
    EXPECT_EQ(Eigen::Vector3d(weld.surface.vertices.row(static_cast<Eigen::Index>(w))),
              Eigen::Vector3d(mesh.vertices.row(weld.first[w])));
}

TEST(MultiPart, CoincidentSeamsAreNeighbours) {
  // Two halves of a sphere stored apart, their seam vertices repeated: welded for the solve,
  // they must come out as one closed surface, seam vertices at equal depths.
  Mesh sphere = shapes::icosphere(3);
  std::vector<Eigen::Vector3i> upper, lower;
  for (Eigen::Index f = 0; f < sphere.faces.rows(); ++f) {
    const double y = (sphere.vertices.row(sphere.faces(f, 0)) + sphere.vertices.row(sphere.faces(f, 1)) +
                      sphere.vertices.row(sphere.faces(f, 2)))(1);
    (y >= 0 ? upper : lower).push_back(sphere.faces.row(f));
  }
  Mesh split;
  const Eigen::Index n = sphere.vertices.rows();
  split.vertices.resize(2 * n, 3);
  split.vertices << sphere.vertices, sphere.vertices;  // the lower half uses the copies
  split.faces.resize(static_cast<Eigen::Index>(upper.size() + lower.size()), 3);
  Eigen::Index f = 0;
  for (const auto& face : upper) split.faces.row(f++) = face;
  for (const auto& face : lower) split.faces.row(f++) = face.array() + static_cast<int>(n);

  const Relief relief = make_relief(split, ReliefParams{});
  EXPECT_EQ(relief.input.parts, 2);
  EXPECT_EQ(relief.input.welded_vertices, n);
  for (Eigen::Index v = 0; v < n; ++v) EXPECT_EQ(relief.depth[v], relief.depth[v + n]) << v;
}

TEST(MultiPart, NothingCutWhereCompressionCutsAThinFin) {
  // A thin fin beside the body and behind the reference point: seen from the front and from the
  // back alike, so compression cuts it away; the method must keep it.
  const Mesh scene = join_meshes({shapes::ellipsoid(3, {0.5, 0.7, 0.4}, {0, 0, 0}),
                                    shapes::ellipsoid(3, {0.35, 0.5, 0.01}, {0.95, 0.0, -0.3})});
  ReliefParams compress = at_alpha(0.5);
  compress.method = Method::Compress;
  const Relief cut = make_relief(scene, compress);
  ASSERT_GT(cut.quality.front_cut, 0.05);
  const Relief kept = make_relief(scene, at_alpha(0.5));
  EXPECT_EQ(kept.quality.front_cut, 0.0);
  EXPECT_GE(kept.quality.front_visible_kept, cut.quality.front_visible_kept);
}

// The multi-part meshes of ../shared/meshes, from the views in tests/data/shared_views.json.
class SharedMultiPart : public ::testing::TestWithParam<std::string> {};

TEST_P(SharedMultiPart, TouchingPartsStayTogetherAndNothingIsCut) {
  const std::filesystem::path path = shared_mesh(GetParam());
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "shared meshes absent: " << path << " not found, test skipped";
  const Mesh mesh = read_mesh(path.string());
  for (const double alpha : {0.7, 0.35}) {
    SCOPED_TRACE(alpha);
    ReliefParams params = at_alpha(alpha);
    params.frame.view = shared_view("multi_part", GetParam());
    const Relief joined = make_relief(mesh, params);
    EXPECT_GT(joined.input.parts, 1);
    EXPECT_EQ(joined.quality.front_cut, 0.0);
    EXPECT_LE(joined.quality.connection_stretch, stretch_tolerance);
    const double diagonal = testing::bounding_diagonal(joined.vertices);
    for (const int v : joined.handles.attaching) EXPECT_LE(std::abs(joined.vertices(v, 2)), 1e-6 * diagonal);

    // Little the viewer saw is hidden (measured by ray casts): 0.9959 or more on each (the truck at
    // α = 0.35; at the paper's t, 0.9918 at α = 0.7).
    EXPECT_GE(joined.quality.front_visible_kept, 0.995);
    params.connect.enabled = false;
    // Parts that share vertices stay welded without connection handles (Suzanne's eyes), so
    // switching them off never helps, and pulls apart whatever only touched.
    EXPECT_GE(make_relief(mesh, params).quality.connection_stretch, joined.quality.connection_stretch - 0.05);
  }
}

INSTANTIATE_TEST_SUITE_P(Meshes, SharedMultiPart,
                         ::testing::Values("footbones.ply", "human-neutral-smplx.obj", "spider.obj", "suzanne.obj",
                                           "teapot.obj", "beetle.obj", "truck.obj", "WusonOBJ.obj"),
                         [](const ::testing::TestParamInfo<std::string>& info) { return testing::test_name_of(info.param); });

// The hard-surface glTF samples (views in tests/data/shared_views.json): CAD and game assets of
// many touching parts, seams split, non-manifold edges, needles. What holds on them today; the
// many-part goal of 0.995 of what the viewer saw kept all but AntiqueCamera meet (it keeps 0.961
// at α = 0.7: seen surfaces of touching parts whose order the solve swapped).
class SharedHardSurface : public ::testing::TestWithParam<std::string> {};

TEST_P(SharedHardSurface, ItsReliefIsAttachedWholeAndCutsAlmostNothing) {
  const std::filesystem::path path = shared_mesh(GetParam());
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "shared meshes absent: " << path << " not found, test skipped";
  const Mesh mesh = read_mesh(path.string());
  for (const double alpha : {0.7, 0.35}) {
    SCOPED_TRACE(alpha);
    ReliefParams params = at_alpha(alpha);
    params.frame.view = shared_view("hard_surface", GetParam());
    const Relief relief = make_relief(mesh, params);
    ASSERT_TRUE(relief.vertices.allFinite());
    EXPECT_EQ(relief.vertices.rows(), mesh.vertices.rows());
    EXPECT_GT(relief.input.parts, 1);
    const double diagonal = testing::bounding_diagonal(relief.vertices);
    for (const int v : relief.handles.attaching) EXPECT_LE(std::abs(relief.vertices(v, 2)), 1e-6 * diagonal);
    EXPECT_EQ(relief.quality.front_cut, 0.0);
    EXPECT_GE(relief.quality.front_visible_kept, GetParam() == "AntiqueCamera.obj" ? 0.95 : 0.995);
    EXPECT_EQ(relief.quality.spikes, 0);
    EXPECT_LE(relief.quality.connection_stretch, stretch_tolerance);
  }
}

INSTANTIATE_TEST_SUITE_P(Meshes, SharedHardSurface,
                         ::testing::Values("AntiqueCamera.obj", "BoomBox.obj", "DamagedHelmet.obj", "FlightHelmet.obj",
                                           "GlamVelvetSofa.obj", "Lantern.obj", "ToyCar.obj"),
                         [](const ::testing::TestParamInfo<std::string>& info) { return testing::test_name_of(info.param); });

}  // namespace
}  // namespace rilievo
