#pragma once
// Stage 6: detail enhancement [paper 3.4]. Vertex normals of the compressed mesh are smoothed
// by Laplacian filtering (n°); where a normal faces the viewer, n° is rotated towards the
// original n by β times their angle. Each triangle is then rotated about its centre onto the
// normalized sum of its vertices' enhanced normals, and its corner depths become the target
// depth differences (the target gradient g) of the solve.
#include "mesh/operators.hpp"
#include "stages/surface.hpp"
#include "mesh/topology.hpp"

#include <rilievo/mesh.hpp>

#include <cstdint>
#include <optional>
#include <vector>

namespace rilievo {

// Laplacian filtering of unit vertex normals: each pass blends a normal halfway towards the
// mean of its neighbours'.
Vertices smoothed_normals(const Vertices& normals, const Adjacency& adjacency, int iterations);

// Angle between each normal and its smoothed version: the detail a surface carries.
Eigen::VectorXd detail_angles(const Vertices& normals, const Adjacency& adjacency, int iterations);

// Enhanced unit vertex normals n', from the normals and their smoothed_normals() n°. When
// `limit` is not empty, vertex v's enhanced detail angle is at most max(its compressed detail
// angle, limit[v]).
Vertices enhanced_normals(const Vertices& normals, const Vertices& smoothed, double beta,
                          const Eigen::VectorXd& limit = {});

// Target corner depths of every face after rotating it onto its target normal: the normalized
// sum of its corners' enhanced normals, as the paper has it. Even at β = 1 that is not the
// face's own normal, so it smooths every face towards its neighbours.
FaceCorners target_corner_depths(const Vertices& compressed, const Faces& faces,
                                 const Vertices& enhanced, const std::vector<double>& face_sign);

// The same with each face's target normal its own normal turned by what the enhancement did to
// its corners (the mean of n'_v − n_v over them, `normals` being the unenhanced n): β = 1 keeps
// every face exactly as it is, and β adds the enhancement's change only.
FaceCorners enhanced_corner_depths(const Vertices& compressed, const Faces& faces, const Vertices& normals,
                                   const Vertices& enhanced, const std::vector<double>& face_sign);

// What no viewer sees is compressed max(hidden_depth·c, c − 1) where the model is compressed c
// (EnhanceParams::hidden_depth): this is that over c, what a hidden depth is multiplied by.
double hidden_depth_scale(double compression, double hidden_depth);

// Per face, 1 where a corner is in `seen` (per vertex) or next to a vertex in it.
std::vector<std::uint8_t> faces_near_seen(const Faces& faces, const Adjacency& adjacency,
                                          const std::vector<std::uint8_t>& seen);

// Rescales each face's target corner depths, made at compression `compression`, about their mean:
// a face of `near_seen_faces` (faces_near_seen()) to compression min(c, 1), the others by
// hidden_depth_scale(), so that at the same relief height the seen faces keep more of the
// model's slopes and the hidden ones, flatter, carry less of the depth.
void share_hidden_depth(FaceCorners& depths, const std::vector<std::uint8_t>& near_seen_faces, double compression,
                        double hidden_depth);

// The enhancement of one surface for any α and β, keeping what outlives a solve: the model's own
// detail angles (the mesh's alone) and the compressed mesh's normals with their smoothing (α's
// alone), so that a change of β at the compression last enhanced redoes only the rotation. (The
// depth fit ends at a compression of its own, so a re-solve from α makes the normals again.)
class Enhancer {
 public:
  // `surface` and `face_sign` (surface.hpp) must outlive it.
  Enhancer(const Surface& surface, const std::vector<double>& face_sign, const EnhanceParams& params);

  // The target corner depths (the target gradient g) of the located surface `compressed`, made at
  // compression `compression`, its detail enhanced by `beta`: each face turned from its own
  // normal by what the enhancement did to its corners; below a `hidden_depth` of 1, shared with
  // share_hidden_depth() between what `seen` (per vertex, the same at every call) holds and the rest.
  FaceCorners targets(const Vertices& compressed, double compression, double beta, double hidden_depth,
                      const std::vector<std::uint8_t>& seen);
  double bytes() const;  // what it keeps between solves

 private:
  const Surface& surface_;
  const std::vector<double>& face_sign_;
  EnhanceParams params_;
  std::optional<Eigen::VectorXd> model_detail_;  // computed when first needed
  struct Compressed {
    double compression = 0.0;
    Vertices normals, smoothed;  // n and n° at that compression
  };
  std::optional<Compressed> compressed_;
  std::optional<std::vector<std::uint8_t>> near_seen_faces_;  // faces_near_seen(), when first needed
};

}  // namespace rilievo
