#pragma once
// The quality measures of the method notes, in the normalized relief frame.
#include "mesh/operators.hpp"
#include "mesh/raster.hpp"
#include "mesh/topology.hpp"

#include <rilievo/relief.hpp>

#include <cstdint>
#include <memory>
#include <vector>

namespace rilievo {

// Everything on the input's own vertices and faces (as written: seams not welded, slivers
// kept), the way Blender or libigl would measure the files.
struct QualityInputs {
  const Vertices& reference;  // input after rotation and translation, before compression
  const Vertices& relief;
  const Eigen::VectorXd& uncut_depth;  // depth before a cut at the plane (the compress baseline's)
  const Faces& faces;
  // Seen from an eye, the relief as it stands (on its rays): the mean normal angle is measured on
  // it, against QualityReference::seen_normals. And the relief with its z made for rays from the
  // eye (for_rays_from_eye): its visibility is cast there. The other measures stay in the eye's
  // frame, where rays are lines along z.
  const Vertices* seen_relief = nullptr;
  const Vertices* relief_for_rays = nullptr;
};

// A ray cast from a vertex towards the viewer starts this far off the surface (normalized units,
// the longest side is 1): a face nearer in front than that does not hide it.
constexpr double ray_offset = 1e-5;

// What the relief is compared with: the reference's vertex normals (weighted by corner angle),
// the vertices a ray cast sees from the front, and its front-view normal map (512 px on the
// longest side), the same for every re-solve of one mesh and view. Every relief of them has the
// reference's x and y and its faces, so what depends on those alone is made here once: where
// each face lies over the x–y plane (for the relief's ray casts) and each vertex's neighbours
// (for its spikes).
struct QualityReference {
  Vertices normals;
  std::vector<std::uint8_t> front_visible;
  RasterGrid grid;
  std::vector<Eigen::Vector3f> normal_map;
  std::shared_ptr<const FaceGrid> cells;
  Adjacency adjacency;
  Vertices seen_normals;  // seen from an eye: the normals of the reference as it stands; else empty
  double bytes() const;
};
// `front_visible`, when given, is visible_by_rays(reference, faces, ray_offset, Facing::Front)
// already (seen from an eye, of the reference for rays from it), and `cells`, when given,
// face_grid(reference, faces).
// `seen`, when given, is the reference as it stands seen from an eye (seen_normals are its).
QualityReference quality_reference(const Vertices& reference, const Faces& faces,
                                   std::vector<std::uint8_t> front_visible = {},
                                   std::shared_ptr<const FaceGrid> cells = nullptr, const Vertices* seen = nullptr);

// All measures but cusp_share and connection_stretch.
Quality measure_quality(const QualityInputs& inputs, const QualityReference& reference);

// Vertices of `relief` farther from the least-squares plane of their neighbours (in `adjacency`,
// the vertex_adjacency of the faces the relief and the reference share; three or more) than
// `reach` times the mean length of their edges in `reference`: a spike the solve drove out of the
// surface it belongs to. No vertex is that far in the reference itself (its neighbours are all
// within an edge of it), nor in any relief that only compresses it.
int count_spikes(const Vertices& relief, const Vertices& reference, const Adjacency& adjacency, double reach = 5.0);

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
