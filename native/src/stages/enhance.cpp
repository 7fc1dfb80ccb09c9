#include "stages/enhance.hpp"

#include "base/memory_size.hpp"
#include "base/threads.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>

namespace rilievo {

Vertices smoothed_normals(const Vertices& normals, const Adjacency& adjacency, int iterations) {
  const Eigen::Index n = normals.rows();
  Vertices smoothed = normals;
  Vertices next(n, 3);
  // One team for every pass: each pass waits for the last at the loop's end.
#pragma omp parallel if (n >= parallel_from)
  for (int pass = 0; pass < iterations; ++pass) {
#pragma omp for schedule(static)
    for (Eigen::Index v = 0; v < n; ++v) {
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      for (const int* w = adjacency.begin(static_cast<int>(v)); w != adjacency.end(static_cast<int>(v)); ++w)
        sum += smoothed.row(*w).transpose();
      const int degree = adjacency.degree(static_cast<int>(v));
      Eigen::Vector3d blended = smoothed.row(v).transpose();
      if (degree > 0) blended = 0.5 * blended + 0.5 * sum / degree;
      const double length = blended.norm();
      next.row(v) = length > 1e-300 ? Eigen::Vector3d(blended / length) : Eigen::Vector3d(smoothed.row(v));
    }
#pragma omp single
    smoothed.swap(next);
  }
  return smoothed;
}

Eigen::VectorXd detail_angles(const Vertices& normals, const Adjacency& adjacency, int iterations) {
  const Vertices smoothed = smoothed_normals(normals, adjacency, iterations);
  Eigen::VectorXd angles(normals.rows());
#pragma omp parallel for schedule(static) if (normals.rows() >= parallel_from)
  for (Eigen::Index v = 0; v < normals.rows(); ++v)
    angles[v] = std::atan2(Eigen::Vector3d(smoothed.row(v)).cross(Eigen::Vector3d(normals.row(v))).norm(),
                           smoothed.row(v).dot(normals.row(v)));
  return angles;
}

Vertices enhanced_normals(const Vertices& normals, const Vertices& smoothed, double beta,
                          const Eigen::VectorXd& limit) {
  Vertices enhanced = normals;
#pragma omp parallel for schedule(static) if (normals.rows() >= parallel_from)
  for (Eigen::Index v = 0; v < normals.rows(); ++v) {
    if (normals(v, 2) <= 0.0) continue;  // only normals that face the viewer carry visible detail
    const Eigen::Vector3d base = smoothed.row(v), detail = normals.row(v);
    const Eigen::Vector3d axis = base.cross(detail);
    const double sine = axis.norm();
    if (sine < 1e-12) continue;
    const double angle = std::atan2(sine, base.dot(detail));
    double rotation = beta * angle;
    if (limit.size() > 0) rotation = std::min(rotation, std::max(angle, limit[v]));
    enhanced.row(v) = Eigen::AngleAxisd(rotation, axis / sine) * base;
  }
  return enhanced;
}

namespace {

// Corner depths of every face rotated about its centre onto target(f) (any length).
template <typename Target>
FaceCorners rotated_corner_depths(const Vertices& compressed, const Faces& faces, const std::vector<double>& face_sign,
                                  Target&& target_of) {
  const Vertices current = face_normals(compressed, faces, face_sign);
  FaceCorners depths(faces.rows(), 3);
#pragma omp parallel for schedule(static) if (faces.rows() >= parallel_from)
  for (Eigen::Index f = 0; f < faces.rows(); ++f) {
    const Eigen::Vector3d corners[3] = {compressed.row(faces(f, 0)), compressed.row(faces(f, 1)),
                                        compressed.row(faces(f, 2))};
    const Eigen::Vector3d centre = (corners[0] + corners[1] + corners[2]) / 3.0;
    const Eigen::Vector3d target = target_of(f, Eigen::Vector3d(current.row(f)));
    const Eigen::Vector3d normal = current.row(f);
    Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
    if (normal.squaredNorm() > 0.5 && target.norm() > 1e-12)
      rotation = Eigen::Quaterniond::FromTwoVectors(normal, target.normalized()).toRotationMatrix();
    for (int k = 0; k < 3; ++k) depths(f, k) = centre.z() + rotation.row(2).dot(corners[k] - centre);
  }
  return depths;
}

}  // namespace

FaceCorners target_corner_depths(const Vertices& compressed, const Faces& faces,
                                 const Vertices& enhanced, const std::vector<double>& face_sign) {
  return rotated_corner_depths(compressed, faces, face_sign, [&](Eigen::Index f, const Eigen::Vector3d&) {
    return Eigen::Vector3d(enhanced.row(faces(f, 0)) + enhanced.row(faces(f, 1)) + enhanced.row(faces(f, 2)));
  });
}

FaceCorners enhanced_corner_depths(const Vertices& compressed, const Faces& faces, const Vertices& normals,
                                   const Vertices& enhanced, const std::vector<double>& face_sign) {
  return rotated_corner_depths(compressed, faces, face_sign, [&](Eigen::Index f, const Eigen::Vector3d& own) {
    Eigen::Vector3d target = own;
    for (int k = 0; k < 3; ++k) target += (enhanced.row(faces(f, k)) - normals.row(faces(f, k))).transpose() / 3.0;
    return target;
  });
}

double hidden_depth_scale(double compression, double hidden_depth) {
  return compression > 0.0 ? std::max(hidden_depth * compression, compression - 1.0) / compression : 1.0;
}

std::vector<std::uint8_t> faces_near_seen(const Faces& faces, const Adjacency& adjacency,
                                          const std::vector<std::uint8_t>& seen) {
  // The ring around what is seen counts as seen: its faces shape the normals of the silhouette's
  // vertices, which bend where the hidden faces next to them flatten.
  std::vector<std::uint8_t> near_seen = seen;
  for (int v = 0; v < static_cast<int>(seen.size()); ++v)
    if (seen[static_cast<size_t>(v)])
      for (const int* w = adjacency.begin(v); w != adjacency.end(v); ++w) near_seen[static_cast<size_t>(*w)] = 1;
  std::vector<std::uint8_t> near_faces(static_cast<size_t>(faces.rows()));
  for (Eigen::Index f = 0; f < faces.rows(); ++f)
    near_faces[static_cast<size_t>(f)] = near_seen[faces(f, 0)] || near_seen[faces(f, 1)] || near_seen[faces(f, 2)];
  return near_faces;
}

void share_hidden_depth(FaceCorners& depths, const std::vector<std::uint8_t>& near_seen_faces, double compression,
                        double hidden_depth) {
  if (!(compression > 0.0)) return;
  const double seen_scale = std::min(compression, 1.0) / compression;
  const double hidden_scale = hidden_depth_scale(compression, hidden_depth);
#pragma omp parallel for schedule(static) if (depths.rows() >= parallel_from)
  for (Eigen::Index f = 0; f < depths.rows(); ++f) {
    const double scale = near_seen_faces[static_cast<size_t>(f)] ? seen_scale : hidden_scale;
    const double mean = depths.row(f).mean();
    depths.row(f) = (depths.row(f).array() - mean) * scale + mean;
  }
}

Enhancer::Enhancer(const Surface& surface, const std::vector<double>& face_sign, const EnhanceParams& params)
    : surface_(surface), face_sign_(face_sign), params_(params) {}

FaceCorners Enhancer::targets(const Vertices& compressed, double compression, double beta, double hidden_depth,
                              const std::vector<std::uint8_t>& seen) {
  const Faces& faces = surface_.faces();
  const int passes = params_.smoothing_iterations;
  Eigen::VectorXd limit;
  if (params_.detail_limit > 0.0) {
    if (!model_detail_)
      model_detail_ = detail_angles(vertex_normals(surface_.normalized, faces, face_sign_), surface_.adjacency, passes);
    limit = params_.detail_limit * *model_detail_;
  }
  if (!compressed_ || compressed_->compression != compression) {
    Vertices normals = vertex_normals(compressed, faces, face_sign_);
    Vertices smoothed = smoothed_normals(normals, surface_.adjacency, passes);
    compressed_ = Compressed{compression, std::move(normals), std::move(smoothed)};
  }
  const Vertices enhanced = enhanced_normals(compressed_->normals, compressed_->smoothed, beta, limit);
  FaceCorners depths = enhanced_corner_depths(compressed, faces, compressed_->normals, enhanced, face_sign_);
  if (hidden_depth < 1.0) {
    if (!near_seen_faces_) near_seen_faces_ = faces_near_seen(faces, surface_.adjacency, seen);
    share_hidden_depth(depths, *near_seen_faces_, compression, hidden_depth);
  }
  return depths;
}

double Enhancer::bytes() const {
  double bytes = model_detail_ ? bytes_of(*model_detail_) : 0.0;
  if (compressed_) bytes += bytes_of(compressed_->normals) + bytes_of(compressed_->smoothed);
  if (near_seen_faces_) bytes += static_cast<double>(near_seen_faces_->size());
  return bytes;
}

}  // namespace rilievo
