#include "mesh/operators.hpp"

#include "mesh/topology.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>

namespace rilievo {

namespace {

// Half cotangents of a triangle's three angles (index = corner), bounded for degenerate faces.
Eigen::Vector3d half_cotangents(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                const Eigen::Vector3d& c) {
  constexpr double bound = 1e5;
  const Eigen::Vector3d corners[3] = {a, b, c};
  Eigen::Vector3d cot;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d u = corners[(k + 1) % 3] - corners[k];
    const Eigen::Vector3d v = corners[(k + 2) % 3] - corners[k];
    const double sine = u.cross(v).norm();
    const double cosine = u.dot(v);
    const double value = sine > 1e-300 ? cosine / sine : (cosine >= 0 ? bound : -bound);
    cot[k] = 0.5 * std::clamp(value, -bound, bound);
  }
  return cot;
}

double sign_of(const std::vector<double>& face_sign, Eigen::Index f) {
  return face_sign.empty() ? 1.0 : face_sign[f];
}

}  // namespace

SparseMatrix cotangent_stiffness(const Vertices& positions, const Faces& faces) {
  return cotangent_stiffness(positions, faces, vertex_adjacency(static_cast<int>(positions.rows()), faces));
}

SparseMatrix cotangent_stiffness(const Vertices& positions, const Faces& faces, const Adjacency& adjacency,
                                 const std::vector<double>& face_weights) {
  // The pattern is known before any weight: each edge, and the diagonal of each vertex on one.
  // Filling it in place spares gathering and summing triplets, and the faces' cotangents, the
  // arithmetic, are spread over the cores.
  const Eigen::Index n = positions.rows();
  SparseMatrix stiffness(n, n);
  int* column_start = stiffness.outerIndexPtr();
  std::vector<int> rows, diagonal_slot(static_cast<size_t>(n), -1);
  rows.reserve(adjacency.neighbors.size() + static_cast<size_t>(n));
  for (int v = 0; v < n; ++v) {
    const int* neighbor = adjacency.begin(v);
    for (; neighbor != adjacency.end(v) && *neighbor < v; ++neighbor) rows.push_back(*neighbor);
    if (adjacency.degree(v) > 0) diagonal_slot[v] = static_cast<int>(rows.size()), rows.push_back(v);
    rows.insert(rows.end(), neighbor, adjacency.end(v));
    column_start[v + 1] = static_cast<int>(rows.size());
  }
  stiffness.resizeNonZeros(static_cast<Eigen::Index>(rows.size()));
  const int* row = stiffness.innerIndexPtr();
  std::copy(rows.begin(), rows.end(), stiffness.innerIndexPtr());
  double* value = stiffness.valuePtr();
  std::fill_n(value, rows.size(), 0.0);

  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> cot(faces.rows(), 3);
#pragma omp parallel for schedule(static)
  for (Eigen::Index f = 0; f < faces.rows(); ++f)
    cot.row(f) = half_cotangents(positions.row(faces(f, 0)), positions.row(faces(f, 1)), positions.row(faces(f, 2)));
  const auto slot = [&](int i, int j) {
    return static_cast<int>(std::lower_bound(row + column_start[j], row + column_start[j + 1], i) - row);
  };
  for (Eigen::Index f = 0; f < faces.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      // The edge opposite corner k joins the other two corners.
      const int i = faces(f, (k + 1) % 3), j = faces(f, (k + 2) % 3);
      if (i == j) continue;  // its four terms cancel
      const double w = face_weights.empty() ? cot(f, k) : face_weights[f] * cot(f, k);
      value[slot(i, j)] -= w;
      value[slot(j, i)] -= w;
      value[diagonal_slot[i]] += w;
      value[diagonal_slot[j]] += w;
    }
  return stiffness;
}

Eigen::VectorXd lumped_mass(const Vertices& positions, const Faces& faces) {
  Eigen::VectorXd mass = Eigen::VectorXd::Zero(positions.rows());
  for (Eigen::Index f = 0; f < faces.rows(); ++f) {
    const Eigen::Vector3d a = positions.row(faces(f, 0)), b = positions.row(faces(f, 1)),
                          c = positions.row(faces(f, 2));
    const double third = (b - a).cross(c - a).norm() / 6.0;
    for (int k = 0; k < 3; ++k) mass[faces(f, k)] += third;
  }
  const double floor = std::max(mass.maxCoeff(), 1.0) * 1e-12;
  return mass.cwiseMax(floor);
}

Vertices face_normals(const Vertices& positions, const Faces& faces,
                      const std::vector<double>& face_sign) {
  Vertices normals(faces.rows(), 3);
  for (Eigen::Index f = 0; f < faces.rows(); ++f) {
    const Eigen::Vector3d a = positions.row(faces(f, 0)), b = positions.row(faces(f, 1)),
                          c = positions.row(faces(f, 2));
    const Eigen::Vector3d n = sign_of(face_sign, f) * (b - a).cross(c - a);
    const double length = n.norm();
    normals.row(f) = length > 1e-300 ? Eigen::Vector3d(n / length) : Eigen::Vector3d::Zero();
  }
  return normals;
}

Vertices vertex_normals(const Vertices& positions, const Faces& faces,
                        const std::vector<double>& face_sign) {
  Vertices normals = Vertices::Zero(positions.rows(), 3);
  for (Eigen::Index f = 0; f < faces.rows(); ++f) {
    const Eigen::Vector3d a = positions.row(faces(f, 0)), b = positions.row(faces(f, 1)),
                          c = positions.row(faces(f, 2));
    const Eigen::Vector3d weighted = sign_of(face_sign, f) * (b - a).cross(c - a);  // 2·area·n
    for (int k = 0; k < 3; ++k) normals.row(faces(f, k)) += weighted;
  }
  for (Eigen::Index v = 0; v < normals.rows(); ++v) {
    const double length = normals.row(v).norm();
    if (length > 1e-300) normals.row(v) /= length;
  }
  return normals;
}

Vertices angle_weighted_normals(const Vertices& positions, const Faces& faces) {
  Vertices normals = Vertices::Zero(positions.rows(), 3);
  for (Eigen::Index f = 0; f < faces.rows(); ++f) {
    const Eigen::Vector3d corner[3] = {positions.row(faces(f, 0)), positions.row(faces(f, 1)),
                                       positions.row(faces(f, 2))};
    const Eigen::Vector3d cross = (corner[1] - corner[0]).cross(corner[2] - corner[0]);
    const double longest = std::max({(corner[1] - corner[0]).squaredNorm(), (corner[2] - corner[1]).squaredNorm(),
                                     (corner[0] - corner[2]).squaredNorm()});
    if (!(cross.norm() > 1e-10 * longest)) continue;  // its normal would be rounding noise
    const Eigen::Vector3d unit = cross.normalized();
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d a = corner[(k + 1) % 3] - corner[k], b = corner[(k + 2) % 3] - corner[k];
      normals.row(faces(f, k)) += std::atan2(a.cross(b).norm(), a.dot(b)) * unit;
    }
  }
  for (Eigen::Index v = 0; v < normals.rows(); ++v) {
    const double length = normals.row(v).norm();
    if (length > 1e-300) normals.row(v) /= length;
  }
  return normals;
}

Eigen::VectorXd mean_curvature(const Vertices& positions, const SparseMatrix& stiffness,
                               const Eigen::VectorXd& mass, const Vertices& normals) {
  // K·x is the integrated mean-curvature normal 2·H·n·A, pointing outward on convex surface.
  const Eigen::MatrixXd curvature_normal = stiffness * Eigen::MatrixXd(positions);
  Eigen::VectorXd curvature(positions.rows());
  for (Eigen::Index v = 0; v < positions.rows(); ++v)
    curvature[v] = curvature_normal.row(v).dot(normals.row(v)) / (2.0 * mass[v]);
  return curvature;
}

Eigen::VectorXd corner_divergence(const Vertices& positions, const Faces& faces,
                                  const FaceCorners& corner_values, const std::vector<double>& face_weights) {
  Eigen::VectorXd divergence = Eigen::VectorXd::Zero(positions.rows());
  for (Eigen::Index f = 0; f < faces.rows(); ++f) {
    const Eigen::Vector3d cot = (face_weights.empty() ? 1.0 : face_weights[f]) *
                                half_cotangents(positions.row(faces(f, 0)), positions.row(faces(f, 1)),
                                                positions.row(faces(f, 2)));
    for (int k = 0; k < 3; ++k) {
      const int ci = (k + 1) % 3, cj = (k + 2) % 3;
      const double difference = corner_values(f, ci) - corner_values(f, cj);
      divergence[faces(f, ci)] += cot[k] * difference;
      divergence[faces(f, cj)] -= cot[k] * difference;
    }
  }
  return divergence;
}

double mean_edge_length(const Vertices& positions, const Faces& faces) {
  double total = 0.0;
  for (Eigen::Index f = 0; f < faces.rows(); ++f)
    for (int k = 0; k < 3; ++k)
      total += (positions.row(faces(f, k)) - positions.row(faces(f, (k + 1) % 3))).norm();
  return faces.rows() > 0 ? total / (3.0 * faces.rows()) : 0.0;
}

std::vector<double> outward_face_signs(const Vertices& positions, const Faces& faces,
                                       const std::vector<int>& vertex_part, int part_count) {
  // Signed volume relative to each part's centroid, so the answer does not depend on the origin.
  std::vector<Eigen::Vector3d> centroid(part_count, Eigen::Vector3d::Zero());
  std::vector<int> count(part_count, 0);
  for (Eigen::Index v = 0; v < positions.rows(); ++v) {
    if (vertex_part[v] < 0) continue;
    centroid[vertex_part[v]] += positions.row(v).transpose();
    ++count[vertex_part[v]];
  }
  for (int p = 0; p < part_count; ++p)
    if (count[p] > 0) centroid[p] /= count[p];

  std::vector<double> volume(part_count, 0.0), magnitude(part_count, 0.0);
  for (Eigen::Index f = 0; f < faces.rows(); ++f) {
    const int p = vertex_part[faces(f, 0)];
    if (p < 0) continue;  // a face that collapses onto one vertex
    const Eigen::Vector3d a = positions.row(faces(f, 0)).transpose() - centroid[p];
    const Eigen::Vector3d b = positions.row(faces(f, 1)).transpose() - centroid[p];
    const Eigen::Vector3d c = positions.row(faces(f, 2)).transpose() - centroid[p];
    const double signed_volume = a.dot(b.cross(c));
    volume[p] += signed_volume;
    magnitude[p] += std::abs(signed_volume);
  }
  // An open, nearly flat part has no clear inside: leave it as stored.
  std::vector<double> sign(faces.rows());
  for (Eigen::Index f = 0; f < faces.rows(); ++f) {
    const int p = vertex_part[faces(f, 0)];
    sign[f] = p >= 0 && volume[p] < -1e-3 * magnitude[p] ? -1.0 : 1.0;
  }
  return sign;
}

}  // namespace rilievo
