#pragma once
// The intrinsic Delaunay Laplacian of a triangle mesh, on any mesh: needles, fans, seams split,
// non-manifold edges, duplicate shells.
#include <rilievo/mesh.hpp>

#include <Eigen/SparseCore>

namespace rilievo {

struct Laplacian {
  Eigen::SparseMatrix<double> stiffness;  // n × n, symmetric, rows summing to 0: (K·u)_i = Σ_j w_ij (u_i − u_j)
  Eigen::VectorXd mass;                   // n lumped vertex areas (a third of each intrinsic face's)
  int flips = 0;                          // edge flips that made the cover Delaunay
  double mollified = 0.0;                 // the length added to every edge
};

// Sharp & Crane 2020, "A Laplacian for Nonmanifold Triangle Meshes": every face taken twice, as
// its two sides, glued around each edge in the order the faces turn about it (the tufted cover,
// a closed manifold whatever the mesh is); its edge lengths mollified, so that no triangle is
// flatter than `mollify_factor` × the mean edge length; its edges flipped until it is intrinsic
// Delaunay (Fisher et al. 2007); and the cotangent weights and areas of that triangulation,
// halved (the cover is the surface twice). The weights are then non-negative (to 1e-6): a maximum
// principle holds whatever the triangles were. Same vertices, same faces in, the same as the
// cotangent Laplacian on a mesh that is Delaunay already. Faces that repeat a vertex are left out,
// and a vertex no face uses gets a zero row and the smallest mass of the others.
// Throws InputError for an index out of range, a non-finite coordinate or mollify_factor <= 0.
Laplacian intrinsic_laplacian(const Vertices& vertices, const Faces& faces, double mollify_factor = 1e-5);

}  // namespace rilievo
