#pragma once
// Stage 1a: the relief frame. Rotates the view onto −z with the up vector onto +y, and scales
// so the rotated bounding box's longest side is 1 (the paper's thresholds are in those units).
#include <rilievo/mesh.hpp>
#include <rilievo/params.hpp>

#include <Eigen/Geometry>

namespace rilievo {

struct ReliefFrame {
  Eigen::Matrix3d rotation;  // rows: x right, y up, z toward the viewer
  Eigen::Vector3d center;    // the input's bounding-box centre
  double scale = 1.0;        // normalized = scale · rotation · (p − center)
};

// Throws InputError for a zero view or up vector, or an up vector parallel to the view.
ReliefFrame make_frame(const Vertices& input, const FrameParams& params);

Vertices to_normalized(const ReliefFrame& frame, const Vertices& input);

// Normalized relief coordinates (plane at z = 0, whose frame height is plane_z) back to input
// units, either staying in the relief frame or mapped into the input's own frame.
Vertices from_normalized(const ReliefFrame& frame, const Vertices& relief, double plane_z,
                         OutputFrame output);

}  // namespace rilievo
