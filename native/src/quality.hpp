#pragma once
// The quality measures of the method notes, in the normalized relief frame.
#include "operators.hpp"
#include "raster.hpp"

#include <rilievo/relief.hpp>

#include <cstdint>
#include <vector>

namespace rilievo {

struct QualityInputs {
  const Vertices& reference;  // input after rotation and translation, before compression
  const Vertices& relief;
  const Eigen::VectorXd& uncut_depth;  // depth before a cut at the plane (the compress baseline's)
  const Faces& faces;
  const std::vector<std::uint8_t>& front_visible;  // of the reference
  const std::vector<double>& face_sign;
  int visibility_resolution;
  double visibility_tolerance;
};

// What the relief is compared with: the reference's vertex normals and front-view normal map
// (512 px on the longest side), the same for every re-solve of one mesh and view.
struct QualityReference {
  Vertices normals;
  RasterGrid grid;
  std::vector<Eigen::Vector3f> normal_map;
};
QualityReference quality_reference(const Vertices& reference, const Faces& faces, const std::vector<double>& face_sign);

// All measures but cusp_share.
Quality measure_quality(const QualityInputs& inputs, const QualityReference& reference);

// Front-view normal map, normals mapped to [0, 1]; pixels no face covers stay at −1.
std::vector<Eigen::Vector3f> normal_map(const Vertices& positions, const Faces& faces,
                                        const Vertices& vertex_normals, const RasterGrid& grid);

// Share of the mass-weighted Laplacian residual |K·d − div g| that sits on the fixed
// vertices. A first-order solve leaves all of it there (a cusp at every handle); the
// bi-Laplacian spreads it over the surface.
double cusp_share(const SparseMatrix& stiffness, const Eigen::VectorXd& divergence, const Eigen::VectorXd& depth,
                  const std::vector<int>& fixed);

// The largest distance, in units of ε, between the two vertices of a pair of parts that were
// within ε of each other in the input: above 1, the relief pulled touching parts apart.
double connection_stretch(const Vertices& relief, const std::vector<std::pair<int, int>>& pairs, double epsilon);

}  // namespace rilievo
