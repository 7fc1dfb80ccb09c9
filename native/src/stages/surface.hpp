#pragma once
// The surface every stage works on, and what the mesh and the view alone say about it.
// Coincident vertices are welded into one and slivers left out (weld.hpp); the input's own
// vertices come back only when a relief is written out (to_input).
#include "stages/frame.hpp"
#include "mesh/topology.hpp"
#include "mesh/weld.hpp"

#include <rilievo/laplacian.hpp>
#include <rilievo/params.hpp>
#include <rilievo/relief.hpp>

#include <optional>
#include <vector>

namespace rilievo {

// Enough for the system's analysis to start: the welded surface framed and its adjacency.
struct Surface {
  Welding weld;        // weld.surface is the solve's mesh; surface vertex <-> input vertices
  Mesh welded;         // the welded surface with its slivers still in: what the hygiene report inspects
  int slivers_left_out = 0;
  ReliefFrame frame;
  Vertices normalized;  // rotated, longest side 1: the operators' geometry
  Adjacency adjacency;
  // With LaplacianKind::Intrinsic: the intrinsic Laplacian, and the adjacency joined with its
  // edges (a flip joins two vertices no face does), which the system's pattern spans.
  std::optional<Laplacian> intrinsic;
  Adjacency joined_adjacency;

  const Faces& faces() const { return weld.surface.faces; }
  const Adjacency& system_adjacency() const { return intrinsic ? joined_adjacency : adjacency; }
  int size() const { return static_cast<int>(weld.surface.vertices.rows()); }
  // The first input vertex at each surface vertex, ascending: what the caller's handle sets name.
  std::vector<int> to_input(const std::vector<int>& surface_vertices) const;
  // Per input vertex, the row of its surface vertex.
  Vertices on_input(const Vertices& surface_rows) const;
  // Whether the input's own vertices and faces are the surface's (nothing welded, nothing left out).
  bool same_as(const Mesh& mesh) const;
};

// Throws InputError when no surface is left (every face degenerate, or no area at all).
Surface make_surface(const Mesh& mesh, const FrameParams& frame, LaplacianKind laplacian = LaplacianKind::Cotangent);

// What else the mesh alone says: its pieces and parts, their orientation, its scale.
struct SurfaceFacts {
  PartLabels pieces;       // connected pieces of the welded surface: each needs a constraint
  PartLabels input_parts;  // the input's own parts, per surface vertex: what connection handles join
  std::vector<double> face_sign;  // ±1 per face: outward normals for parts stored inside out
  std::vector<bool> on_input_face;  // per surface vertex: a corner of an input face (slivers too)
  double mean_edge = 0.0;  // normalized units
  double epsilon = 0.0;    // connection distance, normalized units
};

SurfaceFacts surface_facts(const Surface& surface, const Mesh& mesh, const ConnectParams& connect);

// The hygiene report alone (--dry-run): what a run would find in the mesh.
MeshHygiene surface_hygiene(const Surface& surface, const Mesh& mesh);

}  // namespace rilievo
