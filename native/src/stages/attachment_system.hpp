#pragma once
// Stage 7's linear system [paper 3.4]. With L = M⁻¹K (cotangent stiffness K, lumped mass M) on
// the uncompressed normalized model, so that α does not change the matrix: the bi-Laplacian
// ‖L·d − M⁻¹·div g‖²_M plus λ times the first-order energy Σ_f w_f·‖∇d − g‖²_f, weighted by
// what the viewer sees, whose normal equations are (K·M⁻¹·K + λ·K_w)·d = K·M⁻¹·div g +
// λ·div_w g; plus the links that keep touching parts together; or the first-order system
// K·d = div g alone (the `laplacian` baseline, the paper's eq. 3.6).
#include "solve/cholmod_factor.hpp"
#include "mesh/operators.hpp"
#include "stages/surface.hpp"

#include <rilievo/params.hpp>

#include <cstdint>
#include <utility>
#include <vector>

namespace rilievo {

// What the system asks of a solve's targets: div g, and div g with the first-order term's face
// weights (the same where there are none).
struct Divergences {
  Eigen::VectorXd plain, weighted;
};

struct AttachmentSystem {
  SparseMatrix stiffness;           // K
  Eigen::VectorXd mass;             // M's diagonal
  std::vector<double> face_weight;  // of the first-order term: 1 where the viewer sees a corner; empty: first order
  SparseMatrix matrix;              // K·M⁻¹·K + λ·K_w with the links, or K
  Eigen::VectorXd diagonal;         // the matrix's diagonal without links: the scale of their weights
  double norm = 0.0;                // ‖matrix‖∞, for the residual check
  double gradient_weight = 0.0;
  bool first_order = false;
  // Links between touching parts (parts.hpp): every pair is in the matrix's pattern; its weight
  // (0 where no connection handle asks for it) is what the matrix holds now.
  std::vector<std::pair<int, int>> links;
  std::vector<double> link_weight;

  Divergences divergences(const Surface& surface, const FaceCorners& targets) const;
  // The right-hand side for those targets, the links keeping the depth differences of `located`.
  Eigen::VectorXd rhs(const Divergences& divergences, const Eigen::VectorXd& located) const;
  // Gives the links these weights; true when the matrix changed (its factorizations no longer hold).
  bool set_link_weights(const std::vector<double>& weights);
};

// `front_visible` weights the first-order term per face (SolveParams::hidden_weight where no
// corner is seen); `links` (possibly none) enter the pattern at weight 0.
AttachmentSystem attachment_system(const Surface& surface, Method method, const SolveParams& params,
                                   const std::vector<std::uint8_t>& front_visible,
                                   std::vector<std::pair<int, int>> links);

// The rings of the adjacency the system's pattern spans: 1 for the first-order system, 2 for the
// bi-Laplacian.
int system_rings(Method method);

// The lower triangle of the pattern of a system on a mesh with this adjacency: for each vertex
// on an edge, its neighbours and itself (rings = 1: the stiffness matrix), or its neighbours,
// theirs and itself (rings = 2: the bi-Laplacian). An ordering needs nothing more, so the
// system's analysis can start before any of its values is computed.
LowerPattern ring_pattern(const Adjacency& adjacency, int rings);

// K·M⁻¹·K + λ·K (its right-hand side: AttachmentSystem::rhs).
SparseMatrix bilaplacian(const SparseMatrix& stiffness, const Eigen::VectorXd& mass, double gradient_weight);

// The pattern with the pairs' entries added (links between parts that share no edge).
LowerPattern with_pairs(const LowerPattern& pattern, const std::vector<std::pair<int, int>>& pairs);

// The same with the first-order term weighted per face, K_w = Σ_f w_f·K_f (the stiffness built
// with face weights, on K's pattern): (K·M⁻¹·K + λ·K_w)·d = K·M⁻¹·div g + λ·div_w g.
SparseMatrix weighted_bilaplacian(const SparseMatrix& stiffness, const SparseMatrix& weighted_stiffness,
                                  const Eigen::VectorXd& mass, double gradient_weight);

// Per face: 1 when a corner is seen from the front, `hidden` when none is. The first-order term
// then holds the gradients the viewer sees, and the faces no one sees bend instead.
std::vector<double> seen_face_weights(const Faces& faces, const std::vector<std::uint8_t>& front_visible,
                                      double hidden);

}  // namespace rilievo
