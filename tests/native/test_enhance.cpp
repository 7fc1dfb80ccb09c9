// Stage 6: detail enhancement (enhance.hpp).
#include "stages/enhance.hpp"
#include "mesh/operators.hpp"
#include "mesh/topology.hpp"

#include <rilievo/shapes.hpp>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <random>
#include <vector>

namespace rilievo {
namespace {

double angle(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

// A detailed surface: a blob whose vertex normals vary from vertex to vertex, half facing +z.
struct Surface {
  Mesh mesh;
  Adjacency adjacency;
  Vertices normals;
};

Surface detailed_surface() {
  Surface surface;
  surface.mesh = shapes::blob(3);
  surface.adjacency = vertex_adjacency(static_cast<int>(surface.mesh.vertices.rows()), surface.mesh.faces);
  surface.normals = vertex_normals(surface.mesh.vertices, surface.mesh.faces);
  return surface;
}

TEST(StageEnhance, BetaOneKeepsOriginalNormals) {
  const Surface s = detailed_surface();
  const Vertices enhanced = enhanced_normals(s.normals, smoothed_normals(s.normals, s.adjacency, 10), 1.0);
  for (Eigen::Index v = 0; v < s.normals.rows(); ++v)
    if (s.normals(v, 2) > 0.0) {
      EXPECT_LT((enhanced.row(v) - s.normals.row(v)).norm(), 1e-9) << "vertex " << v;
    }
}

TEST(StageEnhance, BetaZeroGivesSmoothedNormals) {
  const Surface s = detailed_surface();
  const Vertices smoothed = enhanced_normals(s.normals, smoothed_normals(s.normals, s.adjacency, 10), 0.0);
  // Without smoothing passes n° is n itself.
  const Vertices unsmoothed = enhanced_normals(s.normals, smoothed_normals(s.normals, s.adjacency, 0), 0.0);
  double spread_in = 0.0, spread_out = 0.0, moved = 0.0;
  for (Eigen::Index v = 0; v < s.normals.rows(); ++v) {
    if (s.normals(v, 2) <= 0.0) continue;
    EXPECT_NEAR(smoothed.row(v).norm(), 1.0, 1e-12);
    EXPECT_LT((unsmoothed.row(v) - s.normals.row(v)).norm(), 1e-12);
    moved += angle(smoothed.row(v), s.normals.row(v));
    // Smoothing reduces the variation between neighbours that both face the viewer.
    for (const int* w = s.adjacency.begin(static_cast<int>(v)); w != s.adjacency.end(static_cast<int>(v)); ++w) {
      if (s.normals(*w, 2) <= 0.0) continue;
      spread_in += angle(s.normals.row(v), s.normals.row(*w));
      spread_out += angle(smoothed.row(v), smoothed.row(*w));
    }
  }
  EXPECT_GT(moved, 0.0);
  EXPECT_LT(spread_out, spread_in);
}

TEST(StageEnhance, BetaZeroRemovesNoiseFromASphere) {
  // Radial normals with about 10° of noise: smoothing brings them back toward the radial ones.
  const Mesh sphere = shapes::icosphere(3);
  const Adjacency adjacency = vertex_adjacency(static_cast<int>(sphere.vertices.rows()), sphere.faces);
  std::mt19937 random(13);
  std::normal_distribution<double> noise(0.0, 0.1);
  Vertices noisy(sphere.vertices.rows(), 3);
  for (Eigen::Index v = 0; v < noisy.rows(); ++v) {
    const Eigen::Vector3d n = sphere.vertices.row(v).transpose() + Eigen::Vector3d(noise(random), noise(random), noise(random));
    noisy.row(v) = n.normalized();
  }
  const Vertices smoothed = enhanced_normals(noisy, smoothed_normals(noisy, adjacency, 10), 0.0);
  double before = 0.0, after = 0.0;
  int facing = 0;
  for (Eigen::Index v = 0; v < noisy.rows(); ++v) {
    if (noisy(v, 2) <= 0.0) continue;
    before += angle(noisy.row(v), sphere.vertices.row(v));
    after += angle(smoothed.row(v), sphere.vertices.row(v));
    ++facing;
  }
  ASSERT_GT(facing, 100);
  EXPECT_LT(after, 0.5 * before);
}

TEST(StageEnhance, BetaZeroKeepsAUniformField) {
  // Equal normals everywhere are their own smoothing.
  const Mesh plane = shapes::height_field(6, [](double x, double y) { return 0.2 * x - 0.1 * y; });
  const Adjacency adjacency = vertex_adjacency(static_cast<int>(plane.vertices.rows()), plane.faces);
  const Vertices normals = vertex_normals(plane.vertices, plane.faces);
  const Vertices smoothed = enhanced_normals(normals, smoothed_normals(normals, adjacency, 10), 0.0);
  EXPECT_LT((smoothed - normals).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(StageEnhance, BetaZeroSpreadsALoneTilt) {
  // One tilted normal among +z normals: smoothing leaves it between +z and its tilt, in their plane.
  const Mesh plane = shapes::height_field(8, [](double, double) { return 0.0; });
  const Adjacency adjacency = vertex_adjacency(static_cast<int>(plane.vertices.rows()), plane.faces);
  Vertices normals = Vertices::Zero(plane.vertices.rows(), 3);
  normals.col(2).setOnes();
  const int centre = 4 * 9 + 4;
  const Eigen::Vector3d tilt = Eigen::Vector3d(0.3, 0.1, 1.0).normalized();
  normals.row(centre) = tilt;
  const Vertices smoothed = enhanced_normals(normals, smoothed_normals(normals, adjacency, 3), 0.0);
  const Eigen::Vector3d at_centre = smoothed.row(centre);
  EXPECT_GT(angle(at_centre, Eigen::Vector3d::UnitZ()), 0.0);
  EXPECT_LT(angle(at_centre, Eigen::Vector3d::UnitZ()), angle(tilt, Eigen::Vector3d::UnitZ()));
  EXPECT_NEAR(at_centre.dot(Eigen::Vector3d::UnitZ().cross(tilt).normalized()), 0.0, 1e-12);
  const Eigen::Vector3d at_neighbour = smoothed.row(centre + 1);
  EXPECT_GT(at_neighbour.x(), 0.0);  // the tilt spreads to the neighbours
}

TEST(StageEnhance, BetaTwoDoublesTheAngle) {
  const Surface s = detailed_surface();
  const Vertices base = enhanced_normals(s.normals, smoothed_normals(s.normals, s.adjacency, 10), 0.0);
  const Vertices doubled = enhanced_normals(s.normals, smoothed_normals(s.normals, s.adjacency, 10), 2.0);
  int checked = 0;
  for (Eigen::Index v = 0; v < s.normals.rows(); ++v) {
    if (s.normals(v, 2) <= 0.0) continue;
    const Eigen::Vector3d b = base.row(v), n = s.normals.row(v), d = doubled.row(v);
    const double detail = angle(b, n);
    if (detail < 1e-6 || detail > 0.5) continue;  // small angles, away from degenerate ones
    EXPECT_NEAR(angle(b, d), 2.0 * detail, 1e-9) << "vertex " << v;
    // On the great circle from n° through n, beyond n.
    EXPECT_NEAR(angle(b, n) + angle(n, d), angle(b, d), 1e-9) << "vertex " << v;
    EXPECT_NEAR(d.norm(), 1.0, 1e-12);
    ++checked;
  }
  EXPECT_GT(checked, 100);
}

TEST(StageEnhance, NormalsFacingAwayAreUnchanged) {
  const Surface s = detailed_surface();
  for (const double beta : {0.0, 0.5, 2.0, 3.0}) {
    const Vertices enhanced = enhanced_normals(s.normals, smoothed_normals(s.normals, s.adjacency, 10), beta);
    int away = 0;
    for (Eigen::Index v = 0; v < s.normals.rows(); ++v)
      if (s.normals(v, 2) <= 0.0) {
        EXPECT_EQ(enhanced.row(v), s.normals.row(v)) << "vertex " << v << ", beta " << beta;
        ++away;
      }
    EXPECT_GT(away, 100);
  }
  // A normal exactly in the picture plane faces away too.
  const Mesh plane = shapes::height_field(2, [](double, double) { return 0.0; });
  const Adjacency adjacency = vertex_adjacency(static_cast<int>(plane.vertices.rows()), plane.faces);
  Vertices normals = Vertices::Zero(plane.vertices.rows(), 3);
  normals.col(2).setOnes();
  normals.row(4) << 1.0, 0.0, 0.0;
  EXPECT_EQ(enhanced_normals(normals, smoothed_normals(normals, adjacency, 5), 2.0).row(4), normals.row(4));
}

TEST(StageEnhance, FlatMeshWithItsOwnNormalsKeepsItsDepths) {
  const Mesh plane = shapes::height_field(6, [](double x, double y) { return 0.3 * x - 0.2 * y + 0.1; });
  const Vertices normals = vertex_normals(plane.vertices, plane.faces);
  const FaceCorners depths = target_corner_depths(plane.vertices, plane.faces, normals, {});
  for (Eigen::Index f = 0; f < plane.faces.rows(); ++f)
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(depths(f, k), plane.vertices(plane.faces(f, k), 2), 1e-12);

  // Stored inside out but with its face signs: the same.
  Mesh flipped = plane;
  flipped.faces.col(1).swap(flipped.faces.col(2));
  const std::vector<double> signs(static_cast<size_t>(flipped.faces.rows()), -1.0);
  const FaceCorners same = target_corner_depths(flipped.vertices, flipped.faces,
                                                vertex_normals(flipped.vertices, flipped.faces, signs), signs);
  for (Eigen::Index f = 0; f < flipped.faces.rows(); ++f)
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(same(f, k), flipped.vertices(flipped.faces(f, k), 2), 1e-12);
}

TEST(StageEnhance, TiltedTargetRotatesTheTriangle) {
  // A horizontal triangle rotated about the x axis by φ onto normal (0, −sin φ, cos φ): a corner
  // at offset (dx, dy) from the centre rises by dy·sin φ.
  Mesh triangle;
  triangle.vertices.resize(3, 3);
  triangle.vertices << 0.0, 0.0, 0.5,
                       1.0, 0.0, 0.5,
                       0.2, 0.9, 0.5;
  triangle.faces.resize(1, 3);
  triangle.faces << 0, 1, 2;
  const double phi = 0.3;
  Vertices target(3, 3);
  target.rowwise() = Eigen::RowVector3d(0.0, -std::sin(phi), std::cos(phi));
  const FaceCorners depths = target_corner_depths(triangle.vertices, triangle.faces, target, {});
  const Eigen::RowVector3d centre = triangle.vertices.colwise().mean();
  for (int k = 0; k < 3; ++k)
    EXPECT_NEAR(depths(0, k), 0.5 + (triangle.vertices(k, 1) - centre.y()) * std::sin(phi), 1e-12) << "corner " << k;
}

TEST(StageEnhance, CornerDepthsKeepEachFaceCentre) {
  // Rotation about the centre: the mean of a face's corner depths is its centre's depth.
  const Surface s = detailed_surface();
  const Vertices enhanced = enhanced_normals(s.normals, smoothed_normals(s.normals, s.adjacency, 10), 2.0);
  const FaceCorners depths = target_corner_depths(s.mesh.vertices, s.mesh.faces, enhanced, {});
  for (Eigen::Index f = 0; f < s.mesh.faces.rows(); ++f) {
    double centre = 0.0;
    for (int k = 0; k < 3; ++k) centre += s.mesh.vertices(s.mesh.faces(f, k), 2) / 3.0;
    EXPECT_NEAR(depths.row(f).mean(), centre, 1e-12) << "face " << f;
  }
}

TEST(StageEnhance, BetaOneKeepsEveryFaceAsItIs) {
  // With the corners' enhancement (none at β = 1) added to each face's own normal, the targets
  // are the surface itself; the paper's sum of corner normals smooths every face instead.
  const Surface s = detailed_surface();
  const Vertices enhanced = enhanced_normals(s.normals, smoothed_normals(s.normals, s.adjacency, 10), 1.0);
  const FaceCorners kept = enhanced_corner_depths(s.mesh.vertices, s.mesh.faces, s.normals, enhanced, {});
  const FaceCorners paper = target_corner_depths(s.mesh.vertices, s.mesh.faces, enhanced, {});
  double smoothed = 0.0;
  for (Eigen::Index f = 0; f < s.mesh.faces.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(kept(f, k), s.mesh.vertices(s.mesh.faces(f, k), 2), 1e-12);
      smoothed = std::max(smoothed, std::abs(paper(f, k) - s.mesh.vertices(s.mesh.faces(f, k), 2)));
    }
  EXPECT_GT(smoothed, 1e-3);

  // β = 2 turns faces where the detail is, about their centres.
  const Vertices stronger = enhanced_normals(s.normals, smoothed_normals(s.normals, s.adjacency, 10), 2.0);
  const FaceCorners turned = enhanced_corner_depths(s.mesh.vertices, s.mesh.faces, s.normals, stronger, {});
  double moved = 0.0;
  for (Eigen::Index f = 0; f < s.mesh.faces.rows(); ++f) {
    double centre = 0.0;
    for (int k = 0; k < 3; ++k) {
      centre += s.mesh.vertices(s.mesh.faces(f, k), 2) / 3.0;
      moved = std::max(moved, std::abs(turned(f, k) - s.mesh.vertices(s.mesh.faces(f, k), 2)));
    }
    EXPECT_NEAR(turned.row(f).mean(), centre, 1e-12);
  }
  EXPECT_GT(moved, 1e-3);
}

TEST(StageEnhance, HiddenDepthRescalesEachFaceAboutItsCentre) {
  // Two faces, the first with a seen corner: below compression 1 a seen face keeps its target
  // and a hidden one is compressed hidden_depth times as much; beyond 1 a seen face is brought
  // back to the model's slope and a hidden one takes the rest.
  const Faces faces = (Faces(2, 3) << 0, 1, 2, 3, 4, 5).finished();
  const Adjacency adjacency = vertex_adjacency(6, faces);
  const std::vector<std::uint8_t> seen = {0, 1, 0, 0, 0, 0};
  const FaceCorners targets = (FaceCorners(2, 3) << 0.0, 0.3, 0.6, 1.0, 1.0, 1.6).finished();
  const auto rescaled = [&](double compression, double hidden_depth) {
    FaceCorners depths = targets;
    share_hidden_depth(depths, faces_near_seen(faces, adjacency, seen), compression, hidden_depth);
    return depths;
  };
  FaceCorners depths = rescaled(0.5, 0.4);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(depths(0, k), targets(0, k), 1e-15);
    EXPECT_NEAR(depths(1, k), 1.2 + 0.4 * (targets(1, k) - 1.2), 1e-15);
  }
  depths = rescaled(2.0, 0.0);  // seen at compression 1 (half its target's slope), hidden at 1
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(depths(0, k), 0.3 + 0.5 * (targets(0, k) - 0.3), 1e-15);
    EXPECT_NEAR(depths(1, k), 1.2 + 0.5 * (targets(1, k) - 1.2), 1e-15);
  }
  depths = rescaled(0.5, 1.0);  // at 1 and below compression 1 nothing changes
  EXPECT_LT((depths - targets).cwiseAbs().maxCoeff(), 1e-15);

  // A face next to a seen vertex counts as seen: joined at vertex 2, the second face keeps its target.
  const Faces joined = (Faces(2, 3) << 0, 1, 2, 2, 4, 5).finished();
  FaceCorners kept = targets;
  share_hidden_depth(kept, faces_near_seen(joined, vertex_adjacency(6, joined), {0, 0, 0, 0, 0, 1}), 0.5, 0.0);
  EXPECT_LT((kept - targets).cwiseAbs().maxCoeff(), 1e-15);
}

}  // namespace
}  // namespace rilievo
