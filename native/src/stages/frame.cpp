#include "stages/frame.hpp"

#include <cmath>

namespace rilievo {

namespace {

bool usable_direction(const Eigen::Vector3d& v) {
  return v.allFinite() && v.norm() > 1e-12;
}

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
  frame.center = 0.5 * (input.colwise().minCoeff() + input.colwise().maxCoeff()).transpose();

  const Vertices rotated = (input.rowwise() - frame.center.transpose()) * frame.rotation.transpose();
  const double longest = (rotated.colwise().maxCoeff() - rotated.colwise().minCoeff()).maxCoeff();
  if (!(longest > 0.0) || !std::isfinite(longest))
    throw InputError("mesh has no extent: all vertices coincide");
  frame.scale = 1.0 / longest;
  return frame;
}

Vertices to_normalized(const ReliefFrame& frame, const Vertices& input) {
  return frame.scale * ((input.rowwise() - frame.center.transpose()) * frame.rotation.transpose());
}

Vertices from_normalized(const ReliefFrame& frame, const Vertices& relief, double plane_z,
                         OutputFrame output) {
  Vertices scaled = relief / frame.scale;
  if (output == OutputFrame::Relief) return scaled;
  scaled.col(2).array() += plane_z / frame.scale;
  return (scaled * frame.rotation).rowwise() + frame.center.transpose();
}

}  // namespace rilievo
