// The front as few triangles as its tolerance allows. One quad per sample made a 120 mm plate's
// front a million facets, most of them flat; inserting, one at a time, the sample farthest from
// the triangulation so far puts points where the relief bends and none where it is flat. Each
// insertion re-triangulates (Delaunay, constrained by the outline) only around the new point, so
// only its new faces are measured again; older faces' entries in the queue are found stale by
// asking whether their three corners still make a face.
#include "print/terrain.hpp"

#include "print/solid_plate.hpp"

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <algorithm>
#include <queue>
#include <stdexcept>
#include <tuple>
#include <unordered_map>

namespace rilievo {

namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using VertexBase = CGAL::Triangulation_vertex_base_with_info_2<int, Kernel>;  // the sample it is
using Triangulation = CGAL::Constrained_Delaunay_triangulation_2<
    Kernel, CGAL::Triangulation_data_structure_2<VertexBase, CGAL::Constrained_triangulation_face_base_2<Kernel>>,
    CGAL::No_constraint_intersection_requiring_constructions_tag>;  // a sample on the outline splits it
using Vertex = Triangulation::Vertex_handle;

struct Worst {
  double error = 0.0;
  int sample = -1;
  Vertex a, b, c;
  bool operator<(const Worst& other) const { return error < other.error; }
};

}  // namespace

Terrain adaptive_front(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& height,
                       const std::vector<std::uint8_t>& cells, double tolerance) {
  const int nx = static_cast<int>(x.size()), ny = static_cast<int>(y.size());
  const auto column = [&](double at) { return static_cast<int>(std::lower_bound(x.begin(), x.end(), at) - x.begin()); };
  const auto row = [&](double at) { return static_cast<int>(std::lower_bound(y.begin(), y.end(), at) - y.begin()); };
  Triangulation triangulation;
  const auto insert = [&](int sample, Triangulation::Face_handle hint) {
    const Vertex v = triangulation.insert({x[sample % nx], y[sample / nx]}, hint);
    v->info() = sample;
    return v;
  };
  for (const Loop& loop : cell_outline(cells, x, y)) {
    std::vector<Vertex> corners;
    for (const Eigen::Vector2d& p : loop) corners.push_back(insert(row(p.y()) * nx + column(p.x()), {}));
    for (size_t k = 0; k < corners.size(); ++k) triangulation.insert_constraint(corners[k], corners[(k + 1) % corners.size()]);
  }
  const int cx = nx - 1, cy = ny - 1;
  // Every face lies wholly inside the outline or wholly outside it: the cell under its centroid says which.
  const auto inside = [&](const Triangulation::Face_handle face) {
    if (triangulation.is_infinite(face)) return false;
    const Kernel::Point_2 centre = CGAL::centroid(face->vertex(0)->point(), face->vertex(1)->point(), face->vertex(2)->point());
    const int i = std::clamp(static_cast<int>(std::upper_bound(x.begin(), x.end(), centre.x()) - x.begin()) - 1, 0, cx - 1);
    const int j = std::clamp(static_cast<int>(std::upper_bound(y.begin(), y.end(), centre.y()) - y.begin()) - 1, 0, cy - 1);
    return cells[static_cast<size_t>(j) * cx + i] != 0;
  };
  const auto worst = [&](const Triangulation::Face_handle face) {
    Worst w{0.0, -1, face->vertex(0), face->vertex(1), face->vertex(2)};
    const Kernel::Point_2 &p = w.a->point(), &q = w.b->point(), &r = w.c->point();
    const double hp = height[w.a->info()], hq = height[w.b->info()], hr = height[w.c->info()];
    const double area = (q.x() - p.x()) * (r.y() - p.y()) - (r.x() - p.x()) * (q.y() - p.y());
    const double slack = -1e-12 * std::abs(area);
    const int i0 = column(std::min({p.x(), q.x(), r.x()})), i1 = column(std::max({p.x(), q.x(), r.x()}));
    const int j0 = row(std::min({p.y(), q.y(), r.y()})), j1 = row(std::max({p.y(), q.y(), r.y()}));
    for (int j = j0; j <= std::min(j1, ny - 1); ++j)
      for (int i = i0; i <= std::min(i1, nx - 1); ++i) {
        const double wp = (q.x() - x[i]) * (r.y() - y[j]) - (r.x() - x[i]) * (q.y() - y[j]);
        const double wq = (r.x() - x[i]) * (p.y() - y[j]) - (p.x() - x[i]) * (r.y() - y[j]);
        const double wr = area - wp - wq;
        if (wp < slack || wq < slack || wr < slack) continue;
        const double error = std::abs(height[static_cast<size_t>(j) * nx + i] - (wp * hp + wq * hq + wr * hr) / area);
        if (error > w.error) w.error = error, w.sample = j * nx + i;
      }
    return w;
  };
  std::priority_queue<Worst> queue;
  const auto measure = [&](const Triangulation::Face_handle face) {
    if (!inside(face)) return;
    const Worst w = worst(face);
    if (w.error > tolerance) queue.push(w);
  };
  // The highest sample first: the solid's top is exactly the relief's.
  insert(static_cast<int>(std::max_element(height.begin(), height.end()) - height.begin()), {});
  for (const Triangulation::Face_handle face : triangulation.finite_face_handles()) measure(face);

  Terrain terrain;
  while (!queue.empty()) {
    const Worst w = queue.top();
    queue.pop();
    Triangulation::Face_handle face;
    if (!triangulation.is_face(w.a, w.b, w.c, face)) continue;  // re-triangulated since
    const Vertex v = insert(w.sample, face);
    Triangulation::Face_circulator around = triangulation.incident_faces(v), first = around;
    do measure(around);
    while (++around != first);
  }
  // Every face's worst sample is now within the tolerance; the report says how close.
  std::unordered_map<int, int> index;
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector3i> faces;
  const auto vertex = [&](const Vertex v) {
    const auto [found, added] = index.emplace(v->info(), static_cast<int>(points.size()));
    if (added) points.emplace_back(x[v->info() % nx], y[v->info() / nx], height[v->info()]);
    return found->second;
  };
  for (const Triangulation::Face_handle face : triangulation.finite_face_handles()) {
    if (!inside(face)) continue;
    terrain.error = std::max(terrain.error, worst(face).error);
    faces.emplace_back(vertex(face->vertex(0)), vertex(face->vertex(1)), vertex(face->vertex(2)));
  }
  if (faces.empty()) throw std::logic_error("the front's outline encloses no face");
  terrain.points = static_cast<int>(points.size());
  terrain.top = {vertices_from_rows(points), faces_from_rows(faces)};
  return terrain;
}

}  // namespace rilievo
