// Reliefs seen from an eye (FrameParams::eye): every vertex on its ray, the relief between the
// plane and the depth asked, the relief's invariants kept, an eye far away giving the
// orthographic relief, and an eye the model is not in front of refused. Several meshes as one.
#include "relief_checks.hpp"
#include "stages/frame.hpp"

#include <rilievo/printable.hpp>
#include <rilievo/relief.hpp>
#include <rilievo/shapes.hpp>

#include <gtest/gtest.h>

namespace rilievo {
namespace {

// The largest sine of the angle between each relief vertex's ray from the eye and the input's.
double largest_off_ray(const Vertices& input, const Vertices& relief, const Eigen::Vector3d& eye) {
  double largest = 0.0;
  for (Eigen::Index v = 0; v < input.rows(); ++v) {
    const Eigen::Vector3d a = (input.row(v).transpose() - eye).normalized(), b = (relief.row(v).transpose() - eye).normalized();
    largest = std::max(largest, a.cross(b).norm());
  }
  return largest;
}

// The figure seen from the front, a little above and to the side, from 1.5 of its size away.
ReliefParams seen_from_near(const Mesh& mesh, OutputFrame output) {
  ReliefParams params;
  const Eigen::Vector3d centre = 0.5 * (mesh.vertices.colwise().minCoeff() + mesh.vertices.colwise().maxCoeff()).transpose();
  const double size = testing::bounding_diagonal(mesh.vertices);
  params.frame.eye = centre + size * Eigen::Vector3d(0.3, 0.2, 1.5);
  params.frame.view = centre - *params.frame.eye;
  params.locate.alpha = 0.3;
  params.output_frame = output;
  return params;
}

TEST(Perspective, EveryVertexLiesOnItsRayFromTheEye) {
  const Mesh mesh = shapes::figure(3);
  const Relief in_place = make_relief(mesh, seen_from_near(mesh, OutputFrame::Input));
  ASSERT_TRUE(in_place.eye);
  EXPECT_TRUE(in_place.eye->isApprox(*in_place.params.frame.eye));
  EXPECT_LT(largest_off_ray(mesh.vertices, in_place.vertices, *in_place.eye), 1e-12);
  // Moved, not only kept: the relief is flatter than the model along the view.
  EXPECT_GT((in_place.vertices - mesh.vertices).rowwise().norm().maxCoeff(), 0.05 * testing::bounding_diagonal(mesh.vertices));

  // In the relief frame the eye is on the axis above the plane, and the same rays hold there.
  const Relief framed = make_relief(mesh, seen_from_near(mesh, OutputFrame::Relief));
  ASSERT_TRUE(framed.eye);
  EXPECT_NEAR(framed.eye->x(), 0.0, 1e-12);
  EXPECT_NEAR(framed.eye->y(), 0.0, 1e-12);
  EXPECT_GT(framed.eye->z(), framed.vertices.col(2).maxCoeff());
  const ReliefFrame frame = make_frame(mesh.vertices, framed.params.frame);
  Vertices around(mesh.vertices.rows(), 3);  // the input in the eye's frame, moved as the relief frame is
  for (Eigen::Index v = 0; v < around.rows(); ++v)
    around.row(v) = (frame.rotation * (mesh.vertices.row(v).transpose() - *frame.eye)).transpose() + framed.eye->transpose();
  EXPECT_LT(largest_off_ray(around, framed.vertices, *framed.eye), 1e-12);
  testing::expect_relief_invariants(mesh, framed);
}

TEST(Perspective, TheReliefRisesFromThePlaneToTheDepthAsked) {
  const Mesh mesh = shapes::figure(3);
  const Relief relief = make_relief(mesh, seen_from_near(mesh, OutputFrame::Relief));
  // α sets the depth along the axis: α times the model's depth in front of the plane.
  const double in_front = relief.reference.col(2).maxCoeff();
  EXPECT_NEAR(relief.depth.maxCoeff(), 0.3 * in_front, 1e-9 * in_front);
  for (const int v : relief.handles.attaching) EXPECT_NEAR(relief.vertices(v, 2), 0.0, 1e-9 * in_front);
  EXPECT_EQ(relief.quality.front_cut, 0.0);
  EXPECT_GT(relief.quality.front_visible_kept, 0.97);
  EXPECT_GT(relief.quality.mna_deg, 0.0);
}

TEST(Perspective, AnEyeFarAwayGivesTheOrthographicRelief) {
  const Mesh mesh = shapes::blob_with_vertices(3000);
  ReliefParams orthographic;
  orthographic.solve.threads = 1;
  ReliefParams far = orthographic;
  far.frame.eye = Eigen::Vector3d(0.0, 0.0, 1e5);  // along the default view, −z, from far in front
  const Relief a = make_relief(mesh, orthographic), b = make_relief(mesh, far);
  EXPECT_FALSE(a.eye);
  ASSERT_TRUE(b.eye);
  EXPECT_EQ(a.handles.attaching, b.handles.attaching);
  EXPECT_LT((a.depth - b.depth).cwiseAbs().maxCoeff(), 1e-3 * a.depth.maxCoeff());
  EXPECT_NEAR(a.quality.mna_deg, b.quality.mna_deg, 0.05);
}

TEST(Perspective, AnEyeTheModelIsNotInFrontOfIsRefused) {
  const Mesh mesh = shapes::blob_with_vertices(2000);
  ReliefParams params;
  for (const Eigen::Vector3d eye : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0, 0, -5), Eigen::Vector3d(0, 0, 1e-6)}) {
    params.frame.eye = eye;
    EXPECT_THROW(make_relief(mesh, params), InputError) << eye.transpose();
  }
  params.frame.eye = Eigen::Vector3d(0, 0, std::numeric_limits<double>::quiet_NaN());
  EXPECT_THROW(make_relief(mesh, params), InputError);
}

TEST(Perspective, APrintedDepthChangesTheHeightsAlongTheRays) {
  const Mesh mesh = shapes::figure(3);
  PrintParams print;
  print.width_mm = 100.0;
  print.depth = 6.0;
  print.base_mm = 0.0;  // the relief alone: its rays are what is checked
  const Printable made = make_printable(mesh, seen_from_near(mesh, OutputFrame::Relief), print);
  ASSERT_TRUE(made.result.eye);
  EXPECT_NEAR(made.depth_mm, 6.0, 1e-6);
  const Eigen::Vector3d eye = *made.result.eye * made.mm_per_unit;
  const Vertices as_made = made.result.vertices * made.mm_per_unit;
  EXPECT_LT(largest_off_ray(as_made, made.relief.vertices, eye), 1e-9);
}

TEST(SeveralMeshes, JoinedInTurnAndSplitBack) {
  const Mesh a = shapes::blob_with_vertices(500), b = shapes::figure(1);
  const Mesh joined = join_meshes({a, b});
  ASSERT_EQ(joined.vertices.rows(), a.vertices.rows() + b.vertices.rows());
  ASSERT_EQ(joined.faces.rows(), a.faces.rows() + b.faces.rows());
  EXPECT_EQ(joined.faces.topRows(a.faces.rows()), a.faces);
  EXPECT_EQ(Faces(joined.faces.bottomRows(b.faces.rows()).array() - static_cast<int>(a.vertices.rows())), b.faces);
  const std::vector<Vertices> parts = split_vertices(joined.vertices, {a.vertices.rows(), b.vertices.rows()});
  ASSERT_EQ(parts.size(), 2u);
  EXPECT_EQ(parts[0], a.vertices);
  EXPECT_EQ(parts[1], b.vertices);
  EXPECT_THROW(split_vertices(joined.vertices, {joined.vertices.rows() + 1}), std::invalid_argument);
}

}  // namespace
}  // namespace rilievo
