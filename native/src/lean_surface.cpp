// The voxels' surface has two or three faces per voxel it crosses, flat or not: at 0.05 mm that is
// millions. Edge collapses (Garland–Heckbert's quadrics choose the order and the new points)
// take most of them back where the surface is flat, cheapest first, until the cheapest would put
// a point farther than the tolerance from the plane of a face it replaces (its quadric is the sum
// of those squared distances, so bounding it bounds each). A collapse is refused when it would
// turn a face over, move the boundary the plate meets, or go down to the plate. CGAL's polyhedral
// envelope bounds the distance to the faces themselves, but took over ten minutes for a
// 40 mm relief's 2.7 M faces.
#include "lean_surface.hpp"

#include "topology.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/repair.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Bounded_normal_change_filter.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/GarlandHeckbert_plane_policies.h>
#include <CGAL/Surface_mesh_simplification/edge_collapse.h>
#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <unordered_map>
#include <vector>

namespace rilievo {

namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Surface = CGAL::Surface_mesh<Kernel::Point_3>;
namespace SMS = CGAL::Surface_mesh_simplification;

// The collapses the plate forbids: of an edge with an end on the boundary (the plate's edge
// there must stay as it is), or to a point lower than `above`.
struct KeepsThePlate {
  double above = 0.0;
  template <typename Profile>
  boost::optional<typename Profile::Point> operator()(const Profile& profile,
                                                      boost::optional<typename Profile::Point> point) const {
    if (!point || point->z() < above) return boost::none;
    if (CGAL::is_border(profile.v0(), profile.surface_mesh()) || CGAL::is_border(profile.v1(), profile.surface_mesh()))
      return boost::none;
    return point;
  }
};

struct WithinTolerance {
  double squared = 0.0;
  template <typename Cost, typename Profile>
  bool operator()(const Cost& cost, const Profile&, std::size_t, std::size_t) const {
    return cost > squared;
  }
};

}  // namespace

long long simplify_within(Mesh& surface, double tolerance, double above) {
  std::vector<Kernel::Point_3> points;
  points.reserve(static_cast<size_t>(surface.vertices.rows()));
  for (Eigen::Index v = 0; v < surface.vertices.rows(); ++v)
    points.emplace_back(surface.vertices(v, 0), surface.vertices(v, 1), surface.vertices(v, 2));
  std::vector<std::array<int, 3>> triangles;
  triangles.reserve(static_cast<size_t>(surface.faces.rows()));
  for (Eigen::Index f = 0; f < surface.faces.rows(); ++f)
    triangles.push_back({surface.faces(f, 0), surface.faces(f, 1), surface.faces(f, 2)});
  Surface mesh;
  CGAL::Polygon_mesh_processing::polygon_soup_to_polygon_mesh(points, triangles, mesh);
  CGAL::Polygon_mesh_processing::remove_isolated_vertices(mesh);  // those of the faces left to the plate
  const long long before = static_cast<long long>(mesh.number_of_faces());

  SMS::GarlandHeckbert_plane_policies<Surface, Kernel> quadrics(mesh);
  const SMS::Bounded_normal_change_filter<KeepsThePlate> filter(KeepsThePlate{above});
  SMS::edge_collapse(mesh, WithinTolerance{tolerance * tolerance},
                     CGAL::parameters::get_cost(quadrics.get_cost()).get_placement(quadrics.get_placement()).filter(filter));
  mesh.collect_garbage();

  Vertices vertices(static_cast<Eigen::Index>(mesh.number_of_vertices()), 3);
  for (const Surface::Vertex_index v : mesh.vertices()) {
    const Kernel::Point_3& p = mesh.point(v);
    vertices.row(static_cast<Eigen::Index>(v)) << p.x(), p.y(), p.z();
  }
  Faces faces(static_cast<Eigen::Index>(mesh.number_of_faces()), 3);
  for (const Surface::Face_index f : mesh.faces()) {
    int k = 0;
    for (const Surface::Vertex_index v : CGAL::vertices_around_face(mesh.halfedge(f), mesh))
      faces(static_cast<Eigen::Index>(f), k++) = static_cast<int>(v);
  }
  surface = {vertices, faces};
  return before - static_cast<long long>(mesh.number_of_faces());
}

// A piece of the surface within half a voxel of the plane is relief lying on it, a skin thinner
// than the printer's resolution: left in, the plate closes it on its own, a second shell of the
// solid touching the plate without being fused to it. Such pieces go, and the plate covers where
// they were; the points the faces keep are renumbered.
void drop_specks(std::vector<Eigen::Vector3d>& points, std::vector<Eigen::Vector3i>& faces, double height) {
  DisjointSets pieces(static_cast<int>(points.size()));
  for (const Eigen::Vector3i& f : faces) pieces.join(f[0], f[1]), pieces.join(f[0], f[2]);
  std::unordered_map<int, bool> speck;  // per piece's root: every vertex low so far
  for (const Eigen::Vector3i& f : faces)
    for (int k = 0; k < 3; ++k) {
      const auto [slot, inserted] = speck.try_emplace(pieces.root(f[k]), true);
      if (points[f[k]].z() > height) slot->second = false;
    }
  std::vector<Eigen::Vector3i> kept;
  kept.reserve(faces.size());
  for (const Eigen::Vector3i& f : faces)
    if (!speck[pieces.root(f[0])]) kept.push_back(f);
  if (kept.size() == faces.size()) return;
  std::vector<int> renumbered(points.size(), -1);
  std::vector<Eigen::Vector3d> used;
  for (Eigen::Vector3i& f : kept)
    for (int k = 0; k < 3; ++k) {
      if (renumbered[f[k]] < 0) renumbered[f[k]] = static_cast<int>(used.size()), used.push_back(points[f[k]]);
      f[k] = renumbered[f[k]];
    }
  points = std::move(used);
  faces = std::move(kept);
}

}  // namespace rilievo
