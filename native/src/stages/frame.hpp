#pragma once
// Stage 1a: the relief frame. Rotates the view onto −z with the up vector onto +y, and scales
// so the rotated bounding box's longest side is 1 (the paper's thresholds are in those units).
// Seen from an eye (perspective), the frame is the eye's projective one: each vertex's x and y
// are where its ray from the eye meets the image plane at the model's middle depth, and its z is
// its depth along the axis, so rays from the eye become lines along z and every stage after this
// one works as it does orthographically. Back in input units, a vertex with a new z goes to the
// point at that depth on its own ray (docs/method.md, "Perspective").
#include <rilievo/mesh.hpp>
#include <rilievo/params.hpp>

#include <Eigen/Geometry>

#include <optional>

namespace rilievo {

struct ReliefFrame {
  Eigen::Matrix3d rotation;  // rows: x right, y up, z toward the viewer
  // Orthographic: the input's bounding-box centre, and normalized = scale · rotation · (p − center).
  // Perspective: the bounding-box centre of the projected vertices (image-plane x, y and the
  // axis's z, around the eye), and normalized = scale · (projected(p) − center).
  Eigen::Vector3d center;
  double scale = 1.0;
  std::optional<Eigen::Vector3d> eye;  // input units; none: orthographic
  double image_depth = 0.0;            // perspective: the depth along the axis of the image plane
};

// Throws InputError for a zero view or up vector, an up vector parallel to the view, or, seen
// from an eye, a vertex that is not in front of it.
ReliefFrame make_frame(const Vertices& input, const FrameParams& params);

Vertices to_normalized(const ReliefFrame& frame, const Vertices& input);

// Normalized relief coordinates (plane at z = 0, whose frame height is plane_z) back to input
// units, either staying in the relief frame or mapped into the input's own frame. Seen from an
// eye, each row goes onto its ray at its depth; the relief frame's x and y are then measured
// from the axis, with the eye at (0, 0, eye_height(...)).
Vertices from_normalized(const ReliefFrame& frame, const Vertices& relief, double plane_z,
                         OutputFrame output);

// Normalized relief coordinates (plane at z = 0, its frame height plane_z) with z made a
// projective depth along the rays: 1/depth, scaled to normalized units at the image plane. Faces
// are flat there (the map is projective) and rays from the eye are lines along z, so a ray cast
// along z is the eye's exactly, where in the frame's own coordinates (depth kept linear, for the
// solve) faces bend a little. x and y, and so a face grid of them, are the frame's. The rows
// themselves in an orthographic frame.
Vertices for_rays_from_eye(const ReliefFrame& frame, const Vertices& relief, double plane_z);

// Where the eye is in the output frame from_normalized maps to (perspective frames only).
Eigen::Vector3d eye_in_output(const ReliefFrame& frame, double plane_z, OutputFrame output);

}  // namespace rilievo
