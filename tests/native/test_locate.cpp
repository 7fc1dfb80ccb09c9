// Stage 1b: visibility, reference point and compression (locate.hpp).
#include "stages/frame.hpp"
#include "stages/locate.hpp"
#include "mesh/operators.hpp"
#include "mesh/topology.hpp"

#include <rilievo/shapes.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>
#include <vector>

namespace rilievo {
namespace {

// Normalized frame of a mesh seen along −z (rotation is the identity, so z keeps its meaning).
Vertices normalized(const Mesh& mesh) {
  return to_normalized(make_frame(mesh.vertices, FrameParams{}), mesh.vertices);
}

Location locate_mesh(const Mesh& mesh, double alpha) {
  LocateParams params;
  params.alpha = alpha;
  return locate(normalized(mesh), mesh.faces,
                params);
}

// Near the silhouette (|z| below the band, unit sphere) either answer is right.
constexpr double equator_band = 0.1;

// Exact visibility on a convex polyhedron: a vertex all of whose faces face +z lies on the
// upper hull only, so the body hides it from a viewer below; likewise for −z.
struct FacingOfFaces {
  std::vector<bool> all_front, all_back;
};

FacingOfFaces incident_facing(const Mesh& mesh) {
  const Vertices normals = face_normals(mesh.vertices, mesh.faces);
  FacingOfFaces facing{std::vector<bool>(mesh.vertices.rows(), true), std::vector<bool>(mesh.vertices.rows(), true)};
  for (Eigen::Index f = 0; f < mesh.faces.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int v = mesh.faces(f, k);
      if (normals(f, 2) <= 0.0) facing.all_front[v] = false;
      if (normals(f, 2) >= 0.0) facing.all_back[v] = false;
    }
  return facing;
}

void expect_sphere_visibility(int subdivisions) {
  const Mesh sphere = shapes::icosphere(subdivisions);
  const FacingOfFaces facing = incident_facing(sphere);
  const Location location = locate_mesh(sphere, 1.0);
  int front_checked = 0, back_checked = 0;
  for (Eigen::Index v = 0; v < sphere.vertices.rows(); ++v) {
    const double z = sphere.vertices(v, 2);
    // A coarse sphere's faces reach across the equator: a vertex touching a face seen edge-on
    // or from the other side lies on the silhouette, where either answer is right too.
    if (z > equator_band && facing.all_front[v]) {
      EXPECT_TRUE(location.visibility.from_front[v]) << "vertex " << v << " at z = " << z;
      EXPECT_FALSE(location.visibility.from_back[v]) << "vertex " << v << " at z = " << z;
      ++front_checked;
    } else if (z < -equator_band && facing.all_back[v]) {
      EXPECT_FALSE(location.visibility.from_front[v]) << "vertex " << v << " at z = " << z;
      EXPECT_TRUE(location.visibility.from_back[v]) << "vertex " << v << " at z = " << z;
      ++back_checked;
    }
  }
  // Most of each hemisphere is checked.
  EXPECT_GT(front_checked, 0.35 * static_cast<double>(sphere.vertices.rows()));
  EXPECT_GT(back_checked, 0.35 * static_cast<double>(sphere.vertices.rows()));
}

// Shows a core defect on the coarse sphere (see the report): vertices at z = ±0.31, all of
// whose faces face one way, are taken as seen through the sphere.
TEST(StageLocate, SphereVisibilityCoarse) { expect_sphere_visibility(2); }

TEST(StageLocate, SphereVisibilityFine) { expect_sphere_visibility(5); }

// Fails with SphereVisibilityCoarse, for the same vertices.
TEST(StageLocate, SphereVisibilityIndependentOfTessellation) {
  // Subdivision appends vertices, so the coarse sphere's vertices are the fine one's first ones.
  const Mesh coarse = shapes::icosphere(2), fine = shapes::icosphere(5);
  ASSERT_LT((fine.vertices.topRows(coarse.vertices.rows()) - coarse.vertices).cwiseAbs().maxCoeff(), 1e-15);
  const Location a = locate_mesh(coarse, 1.0), b = locate_mesh(fine, 1.0);
  const FacingOfFaces facing = incident_facing(coarse);
  for (Eigen::Index v = 0; v < coarse.vertices.rows(); ++v) {
    // On the coarse sphere's silhouette either answer is right (see expect_sphere_visibility).
    if (std::abs(coarse.vertices(v, 2)) < equator_band || !(facing.all_front[v] || facing.all_back[v])) continue;
    EXPECT_EQ(a.visibility.from_front[v], b.visibility.from_front[v]) << "vertex " << v;
    EXPECT_EQ(a.visibility.from_back[v], b.visibility.from_back[v]) << "vertex " << v;
  }
  // Whatever the tessellation, about half the sphere is seen from each side.
  const auto share = [](const std::vector<std::uint8_t>& flags) {
    double count = 0;
    for (const auto f : flags) count += f;
    return count / static_cast<double>(flags.size());
  };
  for (const Location* location : {&a, &b}) {
    EXPECT_NEAR(share(location->visibility.from_front), 0.5, 0.1);
    EXPECT_NEAR(share(location->visibility.from_back), 0.5, 0.1);
  }
}

// The reference point is the least deep front vertex, so it cannot lie above a vertex that the
// sphere certainly hides from the back (its far side lies at least 2·band behind it).
void expect_reference_not_above_hidden(int subdivisions) {
  const Mesh sphere = shapes::icosphere(subdivisions);
  const FacingOfFaces facing = incident_facing(sphere);
  double lowest_hidden = 1.0;
  for (Eigen::Index v = 0; v < sphere.vertices.rows(); ++v)
    if (facing.all_front[v] && sphere.vertices(v, 2) > equator_band)
      lowest_hidden = std::min(lowest_hidden, sphere.vertices(v, 2));
  const Location location = locate_mesh(sphere, 1.0);
  EXPECT_LE(sphere.vertices(location.reference_vertex, 2), lowest_hidden + 1e-12);
}

// Shows the same defect as SphereVisibilityCoarse (here by a little: the vertex at z = 0.260
// is taken as seen from the back, so the reference point is the one at z = 0.263).
TEST(StageLocate, SphereReferencePointCoarse) { expect_reference_not_above_hidden(2); }

TEST(StageLocate, SphereReferencePointFine) { expect_reference_not_above_hidden(5); }

TEST(StageLocate, ResolutionFollowsEdgeLength) {
  // About two pixels per mean edge, so finer meshes are sampled more finely.
  EXPECT_NEAR(visibility_resolution(2.0 / 1000.0), 1000, 1);
  EXPECT_GE(visibility_resolution(0.001), visibility_resolution(0.002));
  EXPECT_GE(visibility_resolution(0.002), visibility_resolution(0.1));
  EXPECT_GT(visibility_resolution(1.0), 0);
  EXPECT_GT(visibility_tolerance(0.01), 0.0);
  EXPECT_LT(visibility_tolerance(0.01), 0.01);  // below an edge: neighbouring sheets stay apart
}

// A small sphere floating above a gently waving, plane-like sheet.
struct SphereOverSheet {
  Mesh mesh;
  Eigen::Index sheet_vertices = 0;
  Eigen::Vector3d centre{0.1, -0.1, 0.5};
  double radius = 0.3;
};

SphereOverSheet sphere_over_sheet() {
  SphereOverSheet scene;
  const Mesh sheet = shapes::height_field(40, [](double x, double y) { return 0.02 * std::sin(3 * x) * std::cos(2 * y); });
  const Mesh ball = shapes::ellipsoid(3, Eigen::Vector3d::Constant(scene.radius), scene.centre);
  scene.sheet_vertices = sheet.vertices.rows();
  scene.mesh = join_meshes({sheet, ball});
  return scene;
}

TEST(StageLocate, SheetUnderSphereHiddenFromFrontSeenFromBack) {
  const SphereOverSheet scene = sphere_over_sheet();
  const Location location = locate_mesh(scene.mesh, 1.0);
  int under = 0, open = 0;
  for (Eigen::Index v = 0; v < scene.sheet_vertices; ++v) {
    const double r = (scene.mesh.vertices.row(v).head<2>().transpose() - scene.centre.head<2>()).norm();
    EXPECT_TRUE(location.visibility.from_back[v]) << "sheet vertex " << v;  // nothing lies below the sheet
    if (r < scene.radius - 0.05) {
      EXPECT_FALSE(location.visibility.from_front[v]) << "sheet vertex " << v << " under the sphere";
      ++under;
    } else if (r > scene.radius + 0.05) {
      EXPECT_TRUE(location.visibility.from_front[v]) << "sheet vertex " << v << " in the open";
      ++open;
    }
  }
  EXPECT_GT(under, 20);
  EXPECT_GT(open, 100);
  // Seen from the back, the sheet covers the sphere entirely.
  for (Eigen::Index v = scene.sheet_vertices; v < scene.mesh.vertices.rows(); ++v)
    EXPECT_FALSE(location.visibility.from_back[v]) << "sphere vertex " << v;
}

void expect_reference_and_compression(double alpha) {
  const SphereOverSheet scene = sphere_over_sheet();
  const Vertices input = normalized(scene.mesh);
  const Location location = locate_mesh(scene.mesh, alpha);

  // Every sphere vertex is a front vertex (the sheet hides it from the back), every sheet vertex
  // a back vertex: the reference point is the sphere's lowest vertex.
  Eigen::Index lowest = scene.sheet_vertices;
  for (Eigen::Index v = scene.sheet_vertices; v < input.rows(); ++v)
    if (input(v, 2) < input(lowest, 2)) lowest = v;
  EXPECT_EQ(location.reference_vertex, lowest);
  EXPECT_DOUBLE_EQ(location.reference_z, input(lowest, 2));
  EXPECT_NEAR(location.positions(lowest, 2), 0.0, 1e-15);

  for (Eigen::Index v = 0; v < input.rows(); ++v) {
    EXPECT_NEAR(location.depth[v], input(v, 2) - location.reference_z, 1e-12);
    EXPECT_NEAR(location.positions(v, 2), alpha * (input(v, 2) - location.reference_z), 1e-12);
    EXPECT_EQ(location.positions(v, 0), input(v, 0));
    EXPECT_EQ(location.positions(v, 1), input(v, 1));
  }
  // The sheet lies below the sphere: it ends inside the background.
  EXPECT_LT(location.positions.topRows(scene.sheet_vertices).col(2).maxCoeff(), 0.0);
}

TEST(StageLocate, ReferencePointAndCompressionAlphaHalf) { expect_reference_and_compression(0.5); }

TEST(StageLocate, ReferencePointAndCompressionAlphaOne) { expect_reference_and_compression(1.0); }

TEST(StageLocate, CompressionScalesDepthRange) {
  const SphereOverSheet scene = sphere_over_sheet();
  const Location full = locate_mesh(scene.mesh, 1.0), half = locate_mesh(scene.mesh, 0.5);
  EXPECT_EQ(full.reference_vertex, half.reference_vertex);
  EXPECT_EQ(full.visibility.from_front, half.visibility.from_front);  // visibility is measured before compression
  const double full_range = full.positions.col(2).maxCoeff() - full.positions.col(2).minCoeff();
  const double half_range = half.positions.col(2).maxCoeff() - half.positions.col(2).minCoeff();
  EXPECT_NEAR(half_range, 0.5 * full_range, 1e-12);
}

TEST(StageLocate, AllBackVerticesFallBackToDeepest) {
  // A single height field is seen whole from below: every vertex is a back vertex.
  const Mesh sheet = shapes::height_field(12, [](double x, double y) { return 0.3 * x * x - 0.2 * y; });
  const Vertices input = normalized(sheet);
  const Location location = locate_mesh(sheet, 0.5);
  for (const auto back : location.visibility.from_back) ASSERT_TRUE(back);
  Eigen::Index deepest;
  input.col(2).minCoeff(&deepest);
  EXPECT_EQ(location.reference_vertex, deepest);
  EXPECT_NEAR(location.positions.col(2).minCoeff(), 0.0, 1e-15);
}

}  // namespace
}  // namespace rilievo

namespace rilievo {
namespace {

// A fine sphere, and one tiny triangle (far smaller than a depth buffer's pixel would be) just
// in front of one of its front vertices, and a large square behind everything: ray-cast
// visibility finds what a depth buffer could miss, and lists a large face without listing it
// in every cell.
TEST(StageLocate, RayVisibilityFindsTinyFacesInFront) {
  Mesh mesh = shapes::icosphere(4);
  Eigen::Index top = 0;
  mesh.vertices.col(2).maxCoeff(&top);
  const Eigen::Vector3d p = mesh.vertices.row(top);
  const Eigen::Index n = mesh.vertices.rows(), f = mesh.faces.rows();
  mesh.vertices.conservativeResize(n + 7, 3);
  const double tiny = 1e-4;
  mesh.vertices.row(n) << p.x() - tiny, p.y() - tiny, p.z() + 1e-3;
  mesh.vertices.row(n + 1) << p.x() + tiny, p.y() - tiny, p.z() + 1e-3;
  mesh.vertices.row(n + 2) << p.x(), p.y() + tiny, p.z() + 1e-3;
  mesh.vertices.row(n + 3) << -5, -5, -3;
  mesh.vertices.row(n + 4) << 5, -5, -3;
  mesh.vertices.row(n + 5) << 5, 5, -3;
  mesh.vertices.row(n + 6) << -5, 5, -3;
  mesh.faces.conservativeResize(f + 3, 3);
  mesh.faces.row(f) << n, n + 1, n + 2;
  mesh.faces.row(f + 1) << n + 3, n + 4, n + 5;
  mesh.faces.row(f + 2) << n + 3, n + 5, n + 6;
  const FaceGrid grid = face_grid(mesh.vertices, mesh.faces);
  const auto front = visible_by_rays(mesh.vertices, mesh.faces, 1e-5, Facing::Front, grid);
  const auto back = visible_by_rays(mesh.vertices, mesh.faces, 1e-5, Facing::Back, grid);
  EXPECT_FALSE(front[top]);
  EXPECT_TRUE(front[n]);
  int seen_front = 0, seen_back = 0;
  for (Eigen::Index v = 0; v < n; ++v) {
    seen_front += front[v], seen_back += back[v];
    if (mesh.vertices(v, 2) < -0.2) EXPECT_FALSE(front[v]) << v;  // behind the sphere's front
  }
  EXPECT_EQ(seen_back, 0);  // the square hides the whole sphere from behind
  EXPECT_NEAR(seen_front, 0.5 * static_cast<double>(n), 0.06 * static_cast<double>(n));
}

// A face grid depends on x and y alone: made once for the model, it answers the ray casts of
// every relief of it (the same x and y, other depths) as a grid made for that relief does. On a
// figure of overlapping parts, above the size where the cells are sorted on both cores.
TEST(StageLocate, FaceGridMadeOnceAnswersEveryReliefLikeItsOwn) {
  const Mesh model = shapes::figure(5);
  ASSERT_GE(model.faces.rows(), 50'000);
  const Vertices positions = normalized(model);
  const FaceGrid once = face_grid(positions, model.faces);
  std::vector<Vertices> reliefs(3, positions);
  reliefs[0].col(2) *= 0.3;                             // compressed
  reliefs[1].col(2) = -positions.col(2);                // turned over: the back is in front
  for (Eigen::Index v = 0; v < positions.rows(); ++v)  // squashed unevenly: the depth order changes
    reliefs[2](v, 2) = std::sin(7.0 * positions(v, 0)) * std::abs(positions(v, 2));
  const std::vector<std::uint8_t> every(static_cast<size_t>(positions.rows()), 1);
  for (size_t k = 0; k < reliefs.size(); ++k) {
    const Vertices& relief = reliefs[k];
    const FaceGrid own = face_grid(relief, model.faces);
    for (const Facing facing : {Facing::Front, Facing::Back}) {
      const auto shared = visible_by_rays(relief, model.faces, 1e-5, facing, once);
      EXPECT_EQ(shared, visible_by_rays(relief, model.faces, 1e-5, facing, own)) << k;
      const long seen = std::count(shared.begin(), shared.end(), 1);
      EXPECT_GT(seen, positions.rows() / 10) << k;  // a real answer, not all hidden
      EXPECT_LT(seen, positions.rows()) << k;       // nor all seen: the parts hide each other
    }
    const Cover shared = highest_cover(relief, model.faces, every, once), fresh = highest_cover(relief, model.faces, every, own);
    EXPECT_EQ(shared.face, fresh.face) << k;
    EXPECT_TRUE(shared.height.cwiseEqual(fresh.height).all()) << k;
    // And as every face tested in turn says, at every 499th vertex (plain arithmetic: the
    // sanitizers' builds run it too).
    for (Eigen::Index v = 0; v < relief.rows(); v += 499) {
      const double x = relief(v, 0), y = relief(v, 1);
      double highest = -std::numeric_limits<double>::infinity();
      for (Eigen::Index f = 0; f < model.faces.rows(); ++f) {
        const int i = model.faces(f, 0), j = model.faces(f, 1), l = model.faces(f, 2);
        if (i == v || j == v || l == v) continue;
        const double ax = relief(i, 0), ay = relief(i, 1), bx = relief(j, 0) - ax, by = relief(j, 1) - ay,
                     cx = relief(l, 0) - ax, cy = relief(l, 1) - ay;
        const double twice = bx * cy - by * cx;
        if (std::abs(twice) < 1e-300) continue;  // edge-on: no ray meets it
        const double wb = ((x - ax) * cy - (y - ay) * cx) / twice, wc = (bx * (y - ay) - by * (x - ax)) / twice;
        if (wb < -1e-9 || wc < -1e-9 || 1.0 - wb - wc < -1e-9) continue;
        highest = std::max(highest, (1.0 - wb - wc) * relief(i, 2) + wb * relief(j, 2) + wc * relief(l, 2));
      }
      if (std::isinf(highest)) EXPECT_EQ(shared.height[v], highest) << k << " " << v;  // nothing over it
      else EXPECT_NEAR(shared.height[v], highest, 1e-12) << k << " " << v;
    }
  }
  // A grid of another mesh is refused, not read past its end.
  const Mesh other = shapes::icosphere(2);
  EXPECT_THROW(visible_by_rays(normalized(other), other.faces, 1e-5, Facing::Front, once), std::invalid_argument);
}

}  // namespace
}  // namespace rilievo

namespace rilievo {
namespace {

// Two triangles, one over the other in x–y: the lower one's corner 0 is under the upper face.
Mesh two_layers(double upper_z) {
  Mesh mesh;
  mesh.vertices.resize(6, 3);
  mesh.vertices << 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0,  // lower face
      -0.5, -0.5, upper_z, 1.5, -0.5, upper_z, -0.5, 1.5, upper_z;  // upper face, over vertex 0
  mesh.faces.resize(2, 3);
  mesh.faces << 0, 1, 2, 3, 4, 5;
  return mesh;
}

TEST(StageLocate, DepthOrderPinsLowerWhatNoOneSeesOrIsFarAboveAndRaiseTheRest) {
  const Mesh mesh = two_layers(0.1);
  const FaceGrid grid = face_grid(mesh.vertices, mesh.faces);  // x and y alone: the same for every depth below
  // Vertex 0 was seen; the upper face, seen by nobody, now covers it by 0.1: it goes down.
  std::vector<std::uint8_t> seen = {1, 1, 1, 0, 0, 0};
  DepthOrderPins pins = depth_order_pins(mesh.vertices, mesh.faces, grid, seen, {}, 1e-5, 1e-3, 1.0);
  EXPECT_EQ(pins.hidden, 3);  // all three lower corners lie under the upper face
  ASSERT_EQ(pins.pins.size(), 3u);
  for (const auto& [v, depth] : pins.pins) {
    EXPECT_GE(v, 3);
    EXPECT_NEAR(depth, 0.1 - 0.1 - 1e-3, 1e-12);
  }
  // Seen, the upper face stays where it is and the lower vertices rise above it.
  seen = {1, 1, 1, 1, 1, 1};
  pins = depth_order_pins(mesh.vertices, mesh.faces, grid, seen, {}, 1e-5, 1e-3, 1.0);
  std::map<int, double> at(pins.pins.begin(), pins.pins.end());
  for (int v = 0; v < 3; ++v) EXPECT_NEAR(at.at(v), 0.1 + 1e-3, 1e-12) << v;
  for (int v = 3; v < 6; ++v) EXPECT_NEAR(at.at(v), 0.1, 1e-12) << v;
  // Not raised by more than allowed: too far below the seen face, the face goes down instead,
  // unless it touches another part.
  pins = depth_order_pins(mesh.vertices, mesh.faces, grid, seen, {}, 1e-5, 1e-3, 0.05);
  ASSERT_EQ(pins.pins.size(), 3u);
  for (const auto& [v, depth] : pins.pins) {
    EXPECT_GE(v, 3);
    EXPECT_NEAR(depth, 0.1 - 0.1 - 1e-3, 1e-12);
  }
  EXPECT_TRUE(depth_order_pins(mesh.vertices, mesh.faces, grid, seen, {}, 1e-5, 1e-3, 0.05, {4}).pins.empty());
  // A vertex that is fixed is not pinned.
  EXPECT_EQ(depth_order_pins(mesh.vertices, mesh.faces, grid, seen, {0, 1, 2}, 1e-5, 1e-3, 1.0).pins.size(), 0u);
  // Within the tolerance nothing is hidden.
  EXPECT_EQ(depth_order_pins(two_layers(5e-6).vertices, mesh.faces, grid, seen, {}, 1e-5, 1e-3, 1.0).hidden, 0);
}

}  // namespace
}  // namespace rilievo
