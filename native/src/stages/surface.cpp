#include "stages/surface.hpp"

#include "mesh/hygiene.hpp"
#include "mesh/operators.hpp"

#include <algorithm>

namespace rilievo {

std::vector<int> Surface::to_input(const std::vector<int>& surface_vertices) const {
  std::vector<int> input;
  input.reserve(surface_vertices.size());
  for (const int v : surface_vertices) input.push_back(weld.first[v]);
  return sorted_unique(std::move(input));
}

Vertices Surface::on_input(const Vertices& surface_rows) const {
  Vertices rows(static_cast<Eigen::Index>(weld.representative.size()), surface_rows.cols());
  for (size_t v = 0; v < weld.representative.size(); ++v) rows.row(static_cast<Eigen::Index>(v)) = surface_rows.row(weld.representative[v]);
  return rows;
}

bool Surface::same_as(const Mesh& mesh) const {
  return weld.merged == 0 && faces().rows() == mesh.faces.rows() && faces() == mesh.faces;
}

Surface make_surface(const Mesh& mesh, const FrameParams& frame, LaplacianKind laplacian) {
  Surface surface;
  surface.frame = make_frame(mesh.vertices, frame);
  surface.weld = weld_coincident(mesh);
  if (surface.weld.surface.faces.rows() == 0)
    throw InputError("every face names one position twice (repeated or coincident corners): there is no surface");
  surface.welded = surface.weld.surface;
  surface.slivers_left_out = leave_out_slivers(surface.weld.surface);
  if (surface.weld.surface.faces.rows() == 0)
    throw InputError("the mesh has no area: the corners of every face lie on a line (or nearly)");
  surface.normalized = to_normalized(surface.frame, surface.weld.surface.vertices);
  surface.adjacency = vertex_adjacency(surface.size(), surface.faces());
  if (laplacian == LaplacianKind::Intrinsic) {
    surface.intrinsic = intrinsic_laplacian(surface.normalized, surface.faces());
    const SparseMatrix& stiffness = surface.intrinsic->stiffness;
    Adjacency& joined = surface.joined_adjacency;
    joined.offsets.assign(static_cast<size_t>(surface.size()) + 1, 0);
    std::vector<int> row;
    for (int v = 0; v < surface.size(); ++v) {
      row.assign(surface.adjacency.begin(v), surface.adjacency.end(v));
      for (SparseMatrix::InnerIterator entry(stiffness, v); entry; ++entry)
        if (entry.row() != v) row.push_back(static_cast<int>(entry.row()));
      std::sort(row.begin(), row.end());
      row.erase(std::unique(row.begin(), row.end()), row.end());
      joined.neighbors.insert(joined.neighbors.end(), row.begin(), row.end());
      joined.offsets[v + 1] = static_cast<int>(joined.neighbors.size());
    }
  }
  return surface;
}

MeshHygiene surface_hygiene(const Surface& surface, const Mesh& mesh) {
  MeshHygiene hygiene = inspect_mesh(mesh, surface.welded);
  hygiene.slivers_left_out = surface.slivers_left_out;
  return hygiene;
}

SurfaceFacts surface_facts(const Surface& surface, const Mesh& mesh, const ConnectParams& connect) {
  SurfaceFacts facts;
  const int n = surface.size();
  facts.pieces = label_parts(n, surface.faces());
  // The input's parts, carried to the surface vertex each input vertex was welded into.
  const PartLabels own = label_parts(static_cast<int>(mesh.vertices.rows()), mesh.faces);
  facts.input_parts.count = own.count;
  facts.input_parts.part.assign(n, -1);
  for (size_t v = 0; v < own.part.size(); ++v)
    if (own.part[v] >= 0 && facts.input_parts.part[surface.weld.representative[v]] < 0)
      facts.input_parts.part[surface.weld.representative[v]] = own.part[v];
  facts.face_sign = outward_face_signs(surface.normalized, surface.faces(), facts.pieces.part, facts.pieces.count);
  facts.on_input_face.assign(static_cast<size_t>(n), false);
  for (Eigen::Index f = 0; f < mesh.faces.rows(); ++f)
    for (int k = 0; k < 3; ++k) facts.on_input_face[surface.weld.representative[mesh.faces(f, k)]] = true;
  facts.mean_edge = mean_edge_length(surface.normalized, surface.faces());
  facts.epsilon = connect.epsilon ? *connect.epsilon * surface.frame.scale : facts.mean_edge;
  return facts;
}

}  // namespace rilievo
