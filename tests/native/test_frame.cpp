// Stage 1a: the relief frame (frame.hpp).
#include "stages/frame.hpp"

#include <rilievo/shapes.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace rilievo {
namespace {

// An asymmetric point cloud, so no axis of its bounding box is special.
Vertices sample_points() {
  Vertices points(6, 3);
  points << 1.0, 2.0, 3.0,
            -4.0, 0.5, 2.0,
            2.5, -3.0, -1.0,
            0.0, 7.0, 0.25,
            -1.5, -2.0, 5.5,
            3.0, 1.0, -2.5;
  return points;
}

FrameParams with_view(const Eigen::Vector3d& view) {
  FrameParams params;
  params.view = view;
  return params;
}

FrameParams with_view_up(const Eigen::Vector3d& view, const Eigen::Vector3d& up) {
  FrameParams params = with_view(view);
  params.up = up;
  return params;
}

void expect_vector_near(const Eigen::Vector3d& actual, const Eigen::Vector3d& expected, double tolerance) {
  EXPECT_LT((actual - expected).norm(), tolerance) << "actual " << actual.transpose() << ", expected "
                                                   << expected.transpose();
}

TEST(StageFrame, RotationIsProper) {
  const ReliefFrame frame = make_frame(sample_points(), with_view_up({1.0, -2.0, 0.5}, {0.3, 0.2, 1.0}));
  EXPECT_LT((frame.rotation * frame.rotation.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  // A reflection would mirror the relief left to right.
  EXPECT_NEAR(frame.rotation.determinant(), 1.0, 1e-12);
}

TEST(StageFrame, ViewMapsOntoMinusZ) {
  for (const Eigen::Vector3d& view : {Eigen::Vector3d(0, 0, -1), Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(1, 2, 3),
                                      Eigen::Vector3d(-0.2, 5.0, -1.0), Eigen::Vector3d(0, 0, 4)}) {
    const ReliefFrame frame = make_frame(sample_points(), with_view(view));
    expect_vector_near(frame.rotation * view.normalized(), Eigen::Vector3d(0, 0, -1), 1e-12);
  }
}

TEST(StageFrame, ProjectedUpMapsOntoPlusY) {
  const Eigen::Vector3d view(1.0, 2.0, -3.0);
  const Eigen::Vector3d up(0.5, -1.0, 2.0);  // not perpendicular to the view: only its projection counts
  const ReliefFrame frame = make_frame(sample_points(), with_view_up(view, up));
  const Eigen::Vector3d mapped = frame.rotation * up;
  EXPECT_NEAR(mapped.x(), 0.0, 1e-12);
  EXPECT_GT(mapped.y(), 0.0);
  const Eigen::Vector3d projected = up - up.dot(view.normalized()) * view.normalized();
  expect_vector_near(frame.rotation * projected.normalized(), Eigen::Vector3d(0, 1, 0), 1e-12);
}

TEST(StageFrame, DefaultViewIsIdentity) {
  // Looking along −z with +y up is already the relief frame: x right, y up, z toward the viewer.
  const ReliefFrame frame = make_frame(sample_points(), FrameParams{});
  EXPECT_LT((frame.rotation - Eigen::Matrix3d::Identity()).norm(), 1e-12);
}

TEST(StageFrame, DefaultUpIsPlusY) {
  const ReliefFrame frame = make_frame(sample_points(), with_view({1.0, 0.0, 0.0}));
  expect_vector_near(frame.rotation * Eigen::Vector3d::UnitY(), Eigen::Vector3d(0, 1, 0), 1e-12);
  // Looking along +x with +y up, the viewer's right (forward × up) is the input's +z.
  expect_vector_near(frame.rotation * Eigen::Vector3d::UnitZ(), Eigen::Vector3d(1, 0, 0), 1e-12);
}

TEST(StageFrame, DefaultUpIsPlusZWhenViewParallelToY) {
  for (const Eigen::Vector3d& view : {Eigen::Vector3d(0, -1, 0), Eigen::Vector3d(0, 3, 0)}) {
    const ReliefFrame frame = make_frame(sample_points(), with_view(view));
    expect_vector_near(frame.rotation * Eigen::Vector3d::UnitZ(), Eigen::Vector3d(0, 1, 0), 1e-12);
    expect_vector_near(frame.rotation * view.normalized(), Eigen::Vector3d(0, 0, -1), 1e-12);
  }
}

TEST(StageFrame, LongestSideOfNormalizedBoxIsOne) {
  const Mesh ellipsoid = shapes::ellipsoid(2, {3.0, 0.5, 1.2}, {10.0, -4.0, 2.0});
  for (const Eigen::Vector3d& view : {Eigen::Vector3d(0, 0, -1), Eigen::Vector3d(1, 1, 0), Eigen::Vector3d(0.3, -2, 1)}) {
    const ReliefFrame frame = make_frame(ellipsoid.vertices, with_view(view));
    const Vertices normalized = to_normalized(frame, ellipsoid.vertices);
    const Eigen::Vector3d extent =
        (normalized.colwise().maxCoeff() - normalized.colwise().minCoeff()).transpose();
    EXPECT_NEAR(extent.maxCoeff(), 1.0, 1e-12);
    // The box is centred: normalization keeps the bounding-box centre at the origin.
    const Eigen::Vector3d middle =
        0.5 * (normalized.colwise().maxCoeff() + normalized.colwise().minCoeff()).transpose();
    EXPECT_LT(middle.norm(), 1e-12);
  }
}

TEST(StageFrame, NormalizedIsScaledRotation) {
  const Vertices input = sample_points();
  const ReliefFrame frame = make_frame(input, with_view_up({2.0, 1.0, -1.0}, {0.0, 0.0, 1.0}));
  const Vertices normalized = to_normalized(frame, input);
  // Distances scale uniformly: no shear or anisotropic scaling.
  for (int a = 0; a < input.rows(); ++a)
    for (int b = a + 1; b < input.rows(); ++b)
      EXPECT_NEAR((normalized.row(a) - normalized.row(b)).norm(),
                  frame.scale * (input.row(a) - input.row(b)).norm(), 1e-12);
}

TEST(StageFrame, RoundTripToInputFrame) {
  const Vertices input = sample_points();
  for (const Eigen::Vector3d& view : {Eigen::Vector3d(0, 0, -1), Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(0, 1, 0)}) {
    const ReliefFrame frame = make_frame(input, with_view(view));
    const Vertices normalized = to_normalized(frame, input);
    EXPECT_LT((from_normalized(frame, normalized, 0.0, OutputFrame::Input) - input).cwiseAbs().maxCoeff(), 1e-12);

    // The pipeline hands back relief coordinates whose plane sits at frame height plane_z.
    const double plane_z = -0.237;
    Vertices relief = normalized;
    relief.col(2).array() -= plane_z;
    EXPECT_LT((from_normalized(frame, relief, plane_z, OutputFrame::Input) - input).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(StageFrame, ReliefOutputOnlyUndoesTheScale) {
  const Vertices input = sample_points();
  const ReliefFrame frame = make_frame(input, with_view({1.0, 2.0, 3.0}));
  const Vertices relief = to_normalized(frame, input);
  const Vertices out = from_normalized(frame, relief, 0.4, OutputFrame::Relief);
  EXPECT_LT((out * frame.scale - relief).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(StageFrame, RejectsZeroView) {
  EXPECT_THROW(make_frame(sample_points(), with_view(Eigen::Vector3d::Zero())), InputError);
}

TEST(StageFrame, RejectsNonFiniteView) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_THROW(make_frame(sample_points(), with_view({nan, 0.0, -1.0})), InputError);
  EXPECT_THROW(make_frame(sample_points(), with_view({0.0, inf, 0.0})), InputError);
}

TEST(StageFrame, RejectsZeroOrNonFiniteUp) {
  EXPECT_THROW(make_frame(sample_points(), with_view_up({0, 0, -1}, Eigen::Vector3d::Zero())), InputError);
  EXPECT_THROW(make_frame(sample_points(),
                          with_view_up({0, 0, -1}, {std::numeric_limits<double>::quiet_NaN(), 1.0, 0.0})),
               InputError);
}

TEST(StageFrame, RejectsUpParallelToView) {
  const Eigen::Vector3d view(1.0, -2.0, 0.5);
  EXPECT_THROW(make_frame(sample_points(), with_view_up(view, 3.0 * view)), InputError);
  EXPECT_THROW(make_frame(sample_points(), with_view_up(view, -view)), InputError);
}

TEST(StageFrame, RejectsCoincidentVertices) {
  Vertices same(4, 3);
  same.rowwise() = Eigen::RowVector3d(1.0, 2.0, 3.0);
  EXPECT_THROW(make_frame(same, FrameParams{}), InputError);
}

}  // namespace
}  // namespace rilievo
