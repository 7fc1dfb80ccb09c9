// The plate as few large faces. Sampled on the front's grid, a 120 mm plate was 1 M facets of
// flat plane; its top, walls and back are flat, so each is what its outline needs and no more.
#include "print/solid_plate.hpp"

#include "mesh/topology.hpp"

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <deque>
#include <map>
#include <stdexcept>
#include <unordered_map>
#include <unordered_set>

namespace rilievo {

namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
struct Nesting {
  int level = -1;  // constrained edges crossed from the outside; -1 not reached yet
};
using VertexBase = CGAL::Triangulation_vertex_base_with_info_2<int, Kernel>;
using FaceBase = CGAL::Constrained_triangulation_face_base_2<Kernel, CGAL::Triangulation_face_base_with_info_2<Nesting, Kernel>>;
using Triangulation = CGAL::Constrained_Delaunay_triangulation_2<
    Kernel, CGAL::Triangulation_data_structure_2<VertexBase, FaceBase>, CGAL::No_constraint_intersection_tag>;

// Each face's nesting level, by a flood from the infinite face that goes one level deeper at
// every constrained edge (CGAL's polygon-with-holes recipe).
void mark_nesting(Triangulation& triangulation) {
  std::deque<std::pair<Triangulation::Face_handle, int>> border{{triangulation.infinite_face(), 0}};
  while (!border.empty()) {
    const auto [start, level] = border.front();
    border.pop_front();
    if (start->info().level != -1) continue;
    std::deque<Triangulation::Face_handle> region{start};
    start->info().level = level;
    while (!region.empty()) {
      const Triangulation::Face_handle face = region.front();
      region.pop_front();
      for (int k = 0; k < 3; ++k) {
        const Triangulation::Face_handle next = face->neighbor(k);
        if (next->info().level != -1) continue;
        if (triangulation.is_constrained({face, k})) {
          border.emplace_back(next, level + 1);
        } else {
          next->info().level = level;
          region.push_back(next);
        }
      }
    }
  }
}

}  // namespace

std::vector<Loop> cell_outline(const std::vector<std::uint8_t>& cells, const std::vector<double>& x,
                               const std::vector<double>& y) {
  const int cx = static_cast<int>(x.size()) - 1, cy = static_cast<int>(y.size()) - 1;
  const auto in = [&](int i, int j) { return i >= 0 && j >= 0 && i < cx && j < cy && cells[static_cast<size_t>(j) * cx + i]; };
  const auto corner = [&](int i, int j) { return j * (cx + 1) + i; };
  // Each boundary side of a cell as an edge with the cell on its left; with no cells touching
  // at a corner only, every grid point starts at most one.
  std::unordered_map<int, int> next;
  for (int j = 0; j < cy; ++j)
    for (int i = 0; i < cx; ++i) {
      if (!in(i, j)) continue;
      if (!in(i, j - 1)) next[corner(i, j)] = corner(i + 1, j);
      if (!in(i + 1, j)) next[corner(i + 1, j)] = corner(i + 1, j + 1);
      if (!in(i, j + 1)) next[corner(i + 1, j + 1)] = corner(i, j + 1);
      if (!in(i - 1, j)) next[corner(i, j + 1)] = corner(i, j);
    }
  std::vector<Loop> loops;
  std::unordered_set<int> done;
  for (const auto& [start, unused] : next) {
    if (done.count(start)) continue;
    std::vector<int> chain;
    for (int at = start; done.insert(at).second; at = next.at(at)) chain.push_back(at);
    Loop loop;
    const size_t n = chain.size();
    for (size_t k = 0; k < n; ++k) {
      const int before = chain[(k + n - 1) % n], here = chain[k], after = chain[(k + 1) % n];
      const bool same_column = before % (cx + 1) == here % (cx + 1) && here % (cx + 1) == after % (cx + 1);
      const bool same_row = before / (cx + 1) == here / (cx + 1) && here / (cx + 1) == after / (cx + 1);
      if (!same_column && !same_row) loop.emplace_back(x[here % (cx + 1)], y[here / (cx + 1)]);  // a turn
    }
    loops.push_back(std::move(loop));
  }
  return loops;
}

std::vector<Eigen::Vector3i> triangulate_region(const std::vector<Eigen::Vector2d>& points,
                                                const std::vector<std::array<int, 2>>& edges) {
  Triangulation triangulation;
  std::vector<Triangulation::Vertex_handle> handles(points.size());
  for (size_t p = 0; p < points.size(); ++p) {
    handles[p] = triangulation.insert({points[p].x(), points[p].y()});
    handles[p]->info() = static_cast<int>(p);
  }
  if (triangulation.number_of_vertices() != points.size())
    throw std::logic_error("two points of a plate's outline coincide");
  try {
    for (const auto& [a, b] : edges) triangulation.insert_constraint(handles[a], handles[b]);
  } catch (const Triangulation::Intersection_of_constraints_exception&) {
    throw std::logic_error("two edges of a plate's outline cross");
  }
  for (const auto& [a, b] : edges)
    if (!triangulation.is_edge(handles[a], handles[b]))
      throw std::logic_error("an edge of a plate's outline runs through a point of it");
  mark_nesting(triangulation);
  std::vector<Eigen::Vector3i> triangles;
  for (const Triangulation::Face_handle face : triangulation.finite_face_handles())
    if (face->info().level % 2 == 1)
      triangles.emplace_back(face->vertex(0)->info(), face->vertex(1)->info(), face->vertex(2)->info());
  return triangles;
}

Mesh close_with_plate(const Mesh& top, double base_mm) {
  // The boundary, as the top's faces run along it, and a twin at −base for each of its vertices.
  const std::vector<std::array<int, 2>> boundary = boundary_edges(top.faces);
  std::map<int, int> twin;
  for (const auto& [a, b] : boundary) twin.emplace(a, 0), twin.emplace(b, 0);
  const Eigen::Index n = top.vertices.rows();
  Vertices vertices(n + static_cast<Eigen::Index>(twin.size()), 3);
  vertices.topRows(n) = top.vertices;
  std::vector<Eigen::Vector2d> outline;  // the twins in order: twin n + k is outline point k
  for (auto& [vertex, below] : twin) {
    below = static_cast<int>(n + outline.size());
    vertices.row(below) << top.vertices(vertex, 0), top.vertices(vertex, 1), -base_mm;
    outline.emplace_back(top.vertices(vertex, 0), top.vertices(vertex, 1));
  }
  std::vector<Eigen::Vector3i> faces;
  faces.reserve(static_cast<size_t>(top.faces.rows()) + 4 * boundary.size());
  for (Eigen::Index f = 0; f < top.faces.rows(); ++f) faces.emplace_back(top.faces.row(f).transpose());
  std::vector<std::array<int, 2>> outline_edges;
  for (const auto& [a, b] : boundary) {
    faces.emplace_back(b, a, twin[a]);
    faces.emplace_back(b, twin[a], twin[b]);
    outline_edges.push_back({twin[a] - static_cast<int>(n), twin[b] - static_cast<int>(n)});
  }
  for (const Eigen::Vector3i& t : triangulate_region(outline, outline_edges))
    faces.emplace_back(static_cast<int>(n) + t[0], static_cast<int>(n) + t[2], static_cast<int>(n) + t[1]);
  return {vertices, faces_from_rows(faces)};
}

}  // namespace rilievo
