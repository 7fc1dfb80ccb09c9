#pragma once
// Stage 7's linear system [paper 3.4]. With L = M⁻¹K (cotangent stiffness K, lumped mass M) on
// the uncompressed normalized model, so that α does not change the matrix: the bi-Laplacian
// ‖L·d − M⁻¹·div g‖²_M plus λ times the first-order energy ‖∇d − g‖², whose normal equations are
// (K·M⁻¹·K + λ·K)·d = K·M⁻¹·div g + λ·div g; or the first-order system K·d = div g alone (the
// `laplacian` baseline, the paper's eq. 3.6).
#include "cholmod_factor.hpp"
#include "operators.hpp"
#include "surface.hpp"

#include <rilievo/params.hpp>

namespace rilievo {

struct AttachmentSystem {
  SparseMatrix stiffness;  // K
  Eigen::VectorXd mass;    // M's diagonal
  SparseMatrix matrix;     // K·M⁻¹·K + λ·K, or K
  double norm = 0.0;       // ‖matrix‖∞, for the residual check
  double gradient_weight = 0.0;
  bool first_order = false;

  // The right-hand side for a target divergence div g.
  Eigen::VectorXd rhs(const Eigen::VectorXd& divergence) const;
};

AttachmentSystem attachment_system(const Surface& surface, Method method, double gradient_weight);

// The rings of the adjacency the system's pattern spans: 1 for the first-order system, 2 for the
// bi-Laplacian.
int system_rings(Method method);

// The lower triangle of the pattern of a system on a mesh with this adjacency: for each vertex
// on an edge, its neighbours and itself (rings = 1: the stiffness matrix), or its neighbours,
// theirs and itself (rings = 2: the bi-Laplacian). An ordering needs nothing more, so the
// system's analysis can start before any of its values is computed.
LowerPattern ring_pattern(const Adjacency& adjacency, int rings);

// K·M⁻¹·K + λ·K and its right-hand side K·M⁻¹·div g + λ·div g.
SparseMatrix bilaplacian(const SparseMatrix& stiffness, const Eigen::VectorXd& mass, double gradient_weight);
Eigen::VectorXd bilaplacian_rhs(const SparseMatrix& stiffness, const Eigen::VectorXd& mass,
                                const Eigen::VectorXd& divergence, double gradient_weight);

}  // namespace rilievo
