#include "stages/frame.hpp"

#include <cmath>

namespace rilievo {

namespace {

bool usable_direction(const Eigen::Vector3d& v) {
  return v.allFinite() && v.norm() > 1e-12;
}

// Around the eye, the rotated input: x right, y up, z toward the eye (so the depth is −z).
Vertices around_eye(const ReliefFrame& frame, const Vertices& input) {
  return (input.rowwise() - frame.eye->transpose()) * frame.rotation.transpose();
}

// Each vertex's ray met at the image plane, with its depth along the axis kept as z.
Vertices projected(const ReliefFrame& frame, const Vertices& input) {
  Vertices out = around_eye(frame, input);
  for (Eigen::Index v = 0; v < out.rows(); ++v) {
    const double magnify = frame.image_depth / -out(v, 2);
    out(v, 0) *= magnify;
    out(v, 1) *= magnify;
  }
  return out;
}

// The plane's z around the eye (input units; −z is its depth along the axis).
double plane_around_eye(const ReliefFrame& frame, double plane_z) { return plane_z / frame.scale + frame.center.z(); }

}  // namespace

ReliefFrame make_frame(const Vertices& input, const FrameParams& params) {
  if (!usable_direction(params.view)) throw InputError("view vector must be finite and non-zero");
  const Eigen::Vector3d toward_viewer = -params.view.normalized();

  Eigen::Vector3d up;
  if (params.up) {
    if (!usable_direction(*params.up)) throw InputError("up vector must be finite and non-zero");
    up = params.up->normalized();
    if (std::abs(up.dot(toward_viewer)) > 1.0 - 1e-9)
      throw InputError("up vector must not be parallel to the view vector");
  } else {
    up = Eigen::Vector3d::UnitY();
    if (std::abs(up.dot(toward_viewer)) > 1.0 - 1e-9) up = Eigen::Vector3d::UnitZ();
  }
  const Eigen::Vector3d y_axis = (up - up.dot(toward_viewer) * toward_viewer).normalized();
  const Eigen::Vector3d x_axis = y_axis.cross(toward_viewer);

  ReliefFrame frame;
  frame.rotation.row(0) = x_axis;
  frame.rotation.row(1) = y_axis;
  frame.rotation.row(2) = toward_viewer;
  Vertices rotated;
  if (params.eye) {
    if (!params.eye->allFinite()) throw InputError("the eye must be three finite numbers");
    frame.eye = *params.eye;
    const Eigen::VectorXd depth = -around_eye(frame, input).col(2);
    const double nearest = depth.minCoeff(), farthest = depth.maxCoeff();
    // A vertex at the eye or behind it has no ray through the image plane; one nearer than a
    // thousandth of the farthest would be magnified past what the solve can carry.
    if (!(nearest > 1e-3 * farthest) || !std::isfinite(farthest))
      throw InputError("every vertex must lie in front of the eye, along the view: the eye is inside the model, "
                       "behind it, or nearer to it than a thousandth of its depth");
    frame.image_depth = 0.5 * (nearest + farthest);
    rotated = projected(frame, input);
    frame.center = 0.5 * (rotated.colwise().minCoeff() + rotated.colwise().maxCoeff()).transpose();
    rotated.rowwise() -= frame.center.transpose();
  } else {
    frame.center = 0.5 * (input.colwise().minCoeff() + input.colwise().maxCoeff()).transpose();
    rotated = (input.rowwise() - frame.center.transpose()) * frame.rotation.transpose();
  }
  const double longest = (rotated.colwise().maxCoeff() - rotated.colwise().minCoeff()).maxCoeff();
  if (!(longest > 0.0) || !std::isfinite(longest))
    throw InputError("mesh has no extent: all vertices coincide");
  frame.scale = 1.0 / longest;
  return frame;
}

Vertices to_normalized(const ReliefFrame& frame, const Vertices& input) {
  if (frame.eye) return frame.scale * (projected(frame, input).rowwise() - frame.center.transpose());
  return frame.scale * ((input.rowwise() - frame.center.transpose()) * frame.rotation.transpose());
}

Vertices from_normalized(const ReliefFrame& frame, const Vertices& relief, double plane_z,
                         OutputFrame output) {
  Vertices scaled = relief / frame.scale;
  if (!frame.eye) {
    if (output == OutputFrame::Relief) return scaled;
    scaled.col(2).array() += plane_z / frame.scale;
    return (scaled * frame.rotation).rowwise() + frame.center.transpose();
  }
  // Around the eye: each row's depth, and the image-plane point shrunk or grown to that depth.
  const double plane = plane_around_eye(frame, plane_z);
  Vertices around = scaled;
  for (Eigen::Index v = 0; v < around.rows(); ++v) {
    const double z = scaled(v, 2) + plane;
    const double shrink = -z / frame.image_depth;
    around(v, 0) = (scaled(v, 0) + frame.center.x()) * shrink;
    around(v, 1) = (scaled(v, 1) + frame.center.y()) * shrink;
    around(v, 2) = z;
  }
  if (output == OutputFrame::Relief) {
    around.col(2).array() -= plane;
    return around;
  }
  return (around * frame.rotation).rowwise() + frame.eye->transpose();
}

Vertices for_rays_from_eye(const ReliefFrame& frame, const Vertices& relief, double plane_z) {
  if (!frame.eye) return relief;
  Vertices rays = relief;
  const double plane = plane_around_eye(frame, plane_z);
  for (Eigen::Index v = 0; v < rays.rows(); ++v) {
    const double depth = -(relief(v, 2) / frame.scale + plane);  // along the axis, input units
    rays(v, 2) = frame.scale * frame.image_depth * frame.image_depth / depth;
  }
  return rays;
}

Eigen::Vector3d eye_in_output(const ReliefFrame& frame, double plane_z, OutputFrame output) {
  if (output == OutputFrame::Input) return *frame.eye;
  return {0.0, 0.0, -plane_around_eye(frame, plane_z)};
}

}  // namespace rilievo
