#pragma once
// Discrete differential operators on a triangle mesh (linear finite elements).
#include <rilievo/mesh.hpp>

#include <Eigen/SparseCore>

#include <vector>

namespace rilievo {

struct Adjacency;  // topology.hpp

using SparseMatrix = Eigen::SparseMatrix<double>;
using FaceCorners = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;  // a value per corner

// Cotangent stiffness K (symmetric, positive semi-definite): (K·u)_i = Σ_j w_ij (u_i − u_j).
// Cotangents of needle and zero-area triangles are bounded, so K is always finite.
SparseMatrix cotangent_stiffness(const Vertices& positions, const Faces& faces);
// The same on the faces' adjacency, when it is at hand; with `face_weights` (one per face, may be
// empty) each face's terms are scaled by its weight, on the same pattern.
SparseMatrix cotangent_stiffness(const Vertices& positions, const Faces& faces, const Adjacency& adjacency,
                                 const std::vector<double>& face_weights = {});

// Lumped (barycentric) vertex areas, floored at a tiny positive value.
Eigen::VectorXd lumped_mass(const Vertices& positions, const Faces& faces);

// Area-weighted unit vertex normals; `face_sign` (±1 per face, may be empty) flips faces of
// inward-oriented parts.
Vertices vertex_normals(const Vertices& positions, const Faces& faces,
                        const std::vector<double>& face_sign = {});
Vertices face_normals(const Vertices& positions, const Faces& faces,
                      const std::vector<double>& face_sign = {});

// Unit vertex normals weighted by each face's corner angle, as Blender and libigl compute them
// (the standard the quality measures follow). A face whose corners lie on a line (to 1e-10 of
// its longest edge, squared) has no normal and adds nothing; a vertex on such faces only, or
// on none, gets the zero vector.
Vertices angle_weighted_normals(const Vertices& positions, const Faces& faces);

// Mean curvature, positive where the surface is locally convex along its normal.
Eigen::VectorXd mean_curvature(const Vertices& positions, const SparseMatrix& stiffness,
                               const Eigen::VectorXd& mass, const Vertices& normals);

// Integrated divergence of the gradient field of per-face corner values: Σ_t K_t · f_t (each
// face's term scaled by its weight when `face_weights` is given). When the corner values agree
// with a vertex function u, this is exactly K·u (with the same weights).
Eigen::VectorXd corner_divergence(const Vertices& positions, const Faces& faces,
                                  const FaceCorners& corner_values, const std::vector<double>& face_weights = {});

double mean_edge_length(const Vertices& positions, const Faces& faces);

// +1 for faces of parts whose signed volume is non-negative, −1 for the others: reliefs need
// outward normals, and some files store whole parts inside out.
std::vector<double> outward_face_signs(const Vertices& positions, const Faces& faces,
                                       const std::vector<int>& vertex_part, int part_count);

}  // namespace rilievo
