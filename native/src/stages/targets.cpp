#include "stages/targets.hpp"

#include <CGAL/Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <Eigen/Eigenvalues>
#include <Eigen/SparseCholesky>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace rilievo {

namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using VertexBase = CGAL::Triangulation_vertex_base_with_info_2<int, Kernel>;
using DataStructure = CGAL::Triangulation_data_structure_2<VertexBase>;
using Delaunay = CGAL::Delaunay_triangulation_2<Kernel, DataStructure>;

// Half the cotangent of the angle at `apex` opposite the edge (a, b).
double half_cotangent(const Kernel::Point_2& apex, const Kernel::Point_2& a, const Kernel::Point_2& b) {
  const double ux = a.x() - apex.x(), uy = a.y() - apex.y();
  const double vx = b.x() - apex.x(), vy = b.y() - apex.y();
  const double sine = std::abs(ux * vy - uy * vx);
  return sine > 1e-300 ? 0.5 * (ux * vx + uy * vy) / sine : 0.0;
}

struct WeightedEdge {
  int a, b;
  double weight;
};

// The graph the harmonic equation lives on. Cotangent weights are non-negative on a Delaunay
// triangulation; a small floor keeps co-circular configurations connected. Handles on a line
// (exactly, or up to rounding, where CGAL's exact predicates still see slivers whose
// cotangents are noise) are chained in order along it with weights 1/length.
std::vector<WeightedEdge> handle_graph(const Delaunay& triangulation, int nodes) {
  std::vector<Kernel::Point_2> point(nodes);
  for (auto v = triangulation.finite_vertices_begin(); v != triangulation.finite_vertices_end(); ++v)
    point[v->info()] = v->point();

  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& p : point) mean += Eigen::Vector2d(p.x(), p.y());
  mean /= nodes;
  Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
  for (const auto& p : point) {
    const Eigen::Vector2d d = Eigen::Vector2d(p.x(), p.y()) - mean;
    scatter += d * d.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> axes(scatter);
  const bool on_a_line = triangulation.dimension() < 2 || axes.eigenvalues()[0] <= 1e-18 * axes.eigenvalues()[1];

  std::vector<WeightedEdge> edges;
  if (on_a_line) {
    const Eigen::Vector2d along = axes.eigenvectors().col(1);
    std::vector<int> order(nodes);
    for (int node = 0; node < nodes; ++node) order[node] = node;
    const auto position = [&](int node) { return along.dot(Eigen::Vector2d(point[node].x(), point[node].y())); };
    std::sort(order.begin(), order.end(), [&](int a, int b) { return position(a) < position(b); });
    for (int k = 0; k + 1 < nodes; ++k)
      edges.push_back({order[k], order[k + 1],
                       1.0 / std::max(std::sqrt(CGAL::squared_distance(point[order[k]], point[order[k + 1]])), 1e-12)});
    return edges;
  }
  for (auto edge = triangulation.finite_edges_begin(); edge != triangulation.finite_edges_end(); ++edge) {
    const auto face = edge->first;
    const int index = edge->second;
    const auto a = face->vertex(Delaunay::cw(index));
    const auto b = face->vertex(Delaunay::ccw(index));
    double weight = 0.0;
    if (!triangulation.is_infinite(face)) weight += half_cotangent(face->vertex(index)->point(), a->point(), b->point());
    const auto opposite = face->neighbor(index);
    if (!triangulation.is_infinite(opposite))
      weight += half_cotangent(opposite->vertex(opposite->index(face))->point(), a->point(), b->point());
    edges.push_back({a->info(), b->info(), std::max(weight, 1e-6)});
  }
  return edges;
}

}  // namespace

Eigen::VectorXd harmonic_movements(const Vertices& positions, const std::vector<int>& back,
                                   const std::vector<int>& attaching) {
  Eigen::VectorXd movement = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(back.size()));
  if (back.empty() || attaching.empty()) return movement;

  // Nodes: attaching points first, then back handles; coincident points share a node.
  Delaunay triangulation;
  std::vector<int> handles(attaching);
  handles.insert(handles.end(), back.begin(), back.end());
  std::vector<int> node_of(handles.size());
  int nodes = 0;
  for (size_t h = 0; h < handles.size(); ++h) {
    const auto before = triangulation.number_of_vertices();
    const auto vertex = triangulation.insert(
        Kernel::Point_2(positions(handles[h], 0), positions(handles[h], 1)));
    if (triangulation.number_of_vertices() > before) vertex->info() = nodes++;
    node_of[h] = vertex->info();
  }

  // Fixed nodes carry the attaching points' movements (the mean, if several share a node).
  std::vector<double> fixed_sum(nodes, 0.0);
  std::vector<int> fixed_count(nodes, 0);
  for (size_t h = 0; h < attaching.size(); ++h) {
    fixed_sum[node_of[h]] += -positions(attaching[h], 2);
    ++fixed_count[node_of[h]];
  }
  std::vector<int> unknown_of(nodes, -1);
  int unknowns = 0;
  for (int node = 0; node < nodes; ++node)
    if (fixed_count[node] == 0) unknown_of[node] = unknowns++;

  Eigen::VectorXd node_movement(nodes);
  for (int node = 0; node < nodes; ++node)
    node_movement[node] = fixed_count[node] > 0 ? fixed_sum[node] / fixed_count[node] : 0.0;

  if (unknowns > 0) {
    std::vector<Eigen::Triplet<double>> entries;
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(unknowns);
    for (const WeightedEdge& edge : handle_graph(triangulation, nodes)) {
      for (const auto& [row, other] : {std::pair{edge.a, edge.b}, std::pair{edge.b, edge.a}}) {
        const int i = unknown_of[row];
        if (i < 0) continue;
        entries.emplace_back(i, i, edge.weight);
        const int j = unknown_of[other];
        if (j >= 0) entries.emplace_back(i, j, -edge.weight);
        else rhs[i] += edge.weight * node_movement[other];
      }
    }
    Eigen::SparseMatrix<double> laplacian(unknowns, unknowns);
    laplacian.setFromTriplets(entries.begin(), entries.end());
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(laplacian);
    if (solver.info() != Eigen::Success) throw std::runtime_error("harmonic handle-target system could not be factored");
    const Eigen::VectorXd solved = solver.solve(rhs);
    for (int node = 0; node < nodes; ++node)
      if (unknown_of[node] >= 0) node_movement[node] = solved[unknown_of[node]];
  }

  for (size_t h = 0; h < back.size(); ++h) movement[h] = node_movement[node_of[attaching.size() + h]];
  return movement;
}

}  // namespace rilievo
