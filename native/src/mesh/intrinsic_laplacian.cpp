// The tufted cover as halfedges: 3 per side of a face, a face's own three in order (next), each
// glued to one other (twin), with lengths per edge only; an intrinsic flip rewires a quad's two
// faces and gives the diagonal its length in the quad laid out flat. Self-loops and several edges
// between the same two vertices are allowed, as an intrinsic triangulation needs.
#include <rilievo/errors.hpp>
#include <rilievo/laplacian.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cstdint>
#include <cmath>
#include <deque>
#include <numeric>
#include <unordered_map>
#include <vector>

namespace rilievo {

namespace {

// Flipped when the cotangent weight is below this (Sharp & Crane's tolerance): no endless flips
// of a quad whose four corners lie on one circle.
constexpr double kDelaunayTolerance = 1e-6;

double area_of(double a, double b, double c) {
  const double s = 0.5 * (a + b + c);
  return std::sqrt(std::max(0.0, s * (s - a) * (s - b) * (s - c)));
}

// The cotangent of the corner opposite `a` in the triangle of sides a, b, c.
double cotangent(double a, double b, double c) { return (b * b + c * c - a * a) / (4.0 * area_of(a, b, c)); }

// The third corner of a triangle on the base from (0, 0) to (base, 0), `to_start` from the first
// end and `to_end` from the second, on the side `side` (+1 above, −1 below).
Eigen::Vector2d apex(double base, double to_start, double to_end, double side) {
  const double along = (base * base - to_end * to_end + to_start * to_start) / (2.0 * base);
  return {along, side * 2.0 * area_of(base, to_start, to_end) / base};
}

struct Cover {
  std::vector<int> next, twin, tail, edge;  // per halfedge
  std::vector<double> length;               // per edge
  std::vector<int> halfedge;                // per edge: one of its two

  double length_of(int h) const { return length[edge[h]]; }

  // The weight of an edge: half the cotangents of the two corners across it.
  double weight(int e) const {
    double w = 0.0;
    for (const int h : {halfedge[e], twin[halfedge[e]]}) {
      const int h1 = next[h], h2 = next[h1];
      w += 0.5 * cotangent(length_of(h), length_of(h1), length_of(h2));
    }
    return w;
  }

  // The quad's other diagonal, or false where there is none (a vertex of degree one inside it).
  bool flip(int e) {
    const int ha = halfedge[e], hb = twin[ha];
    if (next[ha] == hb || next[hb] == ha) return false;
    const int ha1 = next[ha], ha2 = next[ha1], hb1 = next[hb], hb2 = next[hb1];
    // i = tail(ha) at (0, 0), j = tail(hb) at (l_ij, 0); k (face of ha) above, l (face of hb) below.
    const double ij = length[e];
    const Eigen::Vector2d k = apex(ij, length_of(ha2), length_of(ha1), 1.0);
    const Eigen::Vector2d l = apex(ij, length_of(hb1), length_of(hb2), -1.0);
    const double diagonal = (k - l).norm();
    if (!std::isfinite(diagonal) || !(diagonal > 0.0)) return false;
    const int vertex_k = tail[ha2], vertex_l = tail[hb2];
    next[ha] = ha2, next[ha2] = hb1, next[hb1] = ha, tail[ha] = vertex_l;
    next[hb] = hb2, next[hb2] = ha1, next[ha1] = hb, tail[hb] = vertex_k;
    length[e] = diagonal;
    return true;
  }
};

// The unit vectors across an edge's direction from which the faces about it are turned.
std::array<Eigen::Vector3d, 2> across(const Eigen::Vector3d& along) {
  Eigen::Vector3d test = std::abs(along.x()) > 0.9 ? Eigen::Vector3d::UnitY() : Eigen::Vector3d::UnitX();
  const Eigen::Vector3d first = test.cross(along).normalized();
  return {first, along.cross(first).normalized()};
}

}  // namespace

Laplacian intrinsic_laplacian(const Vertices& vertices, const Faces& faces, double mollify_factor) {
  if (!(mollify_factor > 0.0) || !std::isfinite(mollify_factor))
    throw InputError("the mollification factor must be positive and finite");
  if (!vertices.allFinite()) throw InputError("a vertex coordinate is not finite");
  const int n = static_cast<int>(vertices.rows());
  std::vector<Eigen::Vector3i> kept;
  for (Eigen::Index f = 0; f < faces.rows(); ++f) {
    const Eigen::Vector3i t = faces.row(f).transpose();
    if (t.minCoeff() < 0 || t.maxCoeff() >= n) throw InputError("a face's vertex index is out of range");
    if (t[0] != t[1] && t[1] != t[2] && t[2] != t[0]) kept.push_back(t);
  }
  const auto position = [&](int v) -> Eigen::Vector3d { return vertices.row(v).transpose(); };

  // The mesh's edges, each with the faces on it in the order its first face runs it.
  struct OnEdge {
    int face, corner;  // the face's side k runs corner k → k + 1
  };
  std::unordered_map<std::uint64_t, int> edge_of;
  std::vector<std::array<int, 2>> ends;  // per mesh edge: its direction, as its first face runs it
  std::vector<std::vector<OnEdge>> on_edge;
  std::vector<std::array<int, 3>> edges_of(kept.size());  // per face: the edge of each side
  for (int f = 0; f < static_cast<int>(kept.size()); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = kept[f][k], b = kept[f][(k + 1) % 3];
      const std::uint64_t key = static_cast<std::uint64_t>(std::min(a, b)) << 32 | static_cast<std::uint32_t>(std::max(a, b));
      const auto [found, added] = edge_of.try_emplace(key, static_cast<int>(ends.size()));
      if (added) ends.push_back({a, b}), on_edge.emplace_back();
      on_edge[found->second].push_back({f, k});
      edges_of[f][k] = found->second;
    }

  // Mollified lengths: every triangle at least δ away from flat, by the same ε on every edge.
  std::vector<double> mesh_length(ends.size());
  double total = 0.0;
  for (size_t e = 0; e < ends.size(); ++e) total += mesh_length[e] = (position(ends[e][1]) - position(ends[e][0])).norm();
  const double delta = ends.empty() ? 0.0 : mollify_factor * total / static_cast<double>(ends.size());
  double epsilon = 0.0;
  for (int f = 0; f < static_cast<int>(kept.size()); ++f) {
    std::array<double, 3> side{};
    for (int k = 0; k < 3; ++k) side[k] = mesh_length[edges_of[f][k]];
    for (int k = 0; k < 3; ++k) epsilon = std::max(epsilon, side[k] - side[(k + 1) % 3] - side[(k + 2) % 3] + delta);
  }

  // The cover: face f's front is cover face 2f (its own order), its back 2f + 1 (reversed).
  Cover cover;
  cover.next.resize(6 * kept.size());
  cover.twin.assign(cover.next.size(), -1);
  cover.tail.resize(cover.next.size());
  cover.edge.assign(cover.next.size(), -1);
  for (int f = 0; f < static_cast<int>(kept.size()); ++f) {
    const std::array<Eigen::Vector3i, 2> sides = {kept[f], Eigen::Vector3i(kept[f][0], kept[f][2], kept[f][1])};
    for (int s = 0; s < 2; ++s)
      for (int k = 0; k < 3; ++k) {
        const int h = 3 * (2 * f + s) + k;
        cover.next[h] = 3 * (2 * f + s) + (k + 1) % 3;
        cover.tail[h] = sides[s][k];
      }
  }
  // The halfedge of face f's side that runs its corner k → k + 1 (front) or k + 1 → k (back).
  const auto front_halfedge = [](int f, int k) { return 3 * (2 * f) + k; };
  const auto back_halfedge = [](int f, int k) {
    // The back (a, c, b) runs b → a as its side 2 and c → b as its side 1 and a → c as its side 0.
    return 3 * (2 * f + 1) + (k == 0 ? 2 : k == 1 ? 1 : 0);
  };
  const auto glue = [&](int h, int g, double length) {
    const int e = static_cast<int>(cover.length.size());
    cover.length.push_back(length);
    cover.halfedge.push_back(h);
    cover.twin[h] = g, cover.twin[g] = h;
    cover.edge[h] = cover.edge[g] = e;
  };
  std::vector<std::pair<double, int>> turned;
  for (size_t e = 0; e < ends.size(); ++e) {
    const int u = ends[e][0], v = ends[e][1];
    const Eigen::Vector3d along = (position(v) - position(u)).normalized();
    const std::array<Eigen::Vector3d, 2> basis = across(along);
    turned.clear();
    for (size_t i = 0; i < on_edge[e].size(); ++i) {
      const OnEdge& at = on_edge[e][i];
      const Eigen::Vector3d out = (position(kept[at.face][(at.corner + 2) % 3]) - position(u)).normalized();
      turned.emplace_back(std::atan2(basis[1].dot(out), basis[0].dot(out)), static_cast<int>(i));
    }
    // Descending angle, ties in the faces' order.
    std::stable_sort(turned.begin(), turned.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
    const double length = mesh_length[e] + epsilon;
    const size_t count = turned.size();
    for (size_t i = 0; i < count; ++i) {
      const OnEdge& here = on_edge[e][static_cast<size_t>(turned[i].second)];
      const OnEdge& there = on_edge[e][static_cast<size_t>(turned[(i + 1) % count].second)];
      // The side of `here` that runs v → u meets the side of `there` that runs u → v.
      const bool here_runs_uv = kept[here.face][here.corner] == u;
      const bool there_runs_uv = kept[there.face][there.corner] == u;
      const int from_here = here_runs_uv ? back_halfedge(here.face, here.corner) : front_halfedge(here.face, here.corner);
      const int from_there = there_runs_uv ? front_halfedge(there.face, there.corner) : back_halfedge(there.face, there.corner);
      glue(from_here, from_there, length);
    }
  }

  // Flipped to Delaunay: every edge once, then the four around each flip again.
  Laplacian result;
  result.mollified = epsilon;
  const int edges = static_cast<int>(cover.length.size());
  std::deque<int> queue(static_cast<size_t>(edges));
  std::iota(queue.begin(), queue.end(), 0);
  std::vector<std::uint8_t> queued(static_cast<size_t>(edges), 1);
  // Euclidean flips end (each lowers a bounded energy); the cap only stops rounding from cycling.
  const long long most_flips = 100LL * edges + 1000;
  while (!queue.empty() && result.flips < most_flips) {
    const int e = queue.front();
    queue.pop_front();
    queued[e] = 0;
    if (!(cover.weight(e) < -kDelaunayTolerance) || !cover.flip(e)) continue;
    ++result.flips;
    const int ha = cover.halfedge[e], hb = cover.twin[ha];
    for (const int h : {cover.next[ha], cover.next[cover.next[ha]], cover.next[hb], cover.next[cover.next[hb]]}) {
      const int around = cover.edge[h];
      if (!queued[around]) queued[around] = 1, queue.push_back(around);
    }
  }

  // Weights and areas of the cover, halved.
  std::vector<Eigen::Triplet<double>> entries;
  entries.reserve(4 * static_cast<size_t>(edges));
  for (int e = 0; e < edges; ++e) {
    const int i = cover.tail[cover.halfedge[e]], j = cover.tail[cover.twin[cover.halfedge[e]]];
    if (i == j) continue;  // a loop: u_i − u_i
    const double w = 0.5 * cover.weight(e);
    entries.emplace_back(i, i, w), entries.emplace_back(j, j, w);
    entries.emplace_back(i, j, -w), entries.emplace_back(j, i, -w);
  }
  result.stiffness.resize(n, n);
  result.stiffness.setFromTriplets(entries.begin(), entries.end());
  result.mass = Eigen::VectorXd::Zero(n);
  std::vector<std::uint8_t> counted(cover.next.size(), 0);  // flips move halfedges between faces
  for (int h = 0; h < static_cast<int>(cover.next.size()); ++h) {
    if (counted[h]) continue;
    const int h1 = cover.next[h], h2 = cover.next[h1];
    counted[h] = counted[h1] = counted[h2] = 1;
    const double third = area_of(cover.length_of(h), cover.length_of(h1), cover.length_of(h2)) / 3.0;
    for (const int corner : {h, h1, h2}) result.mass[cover.tail[corner]] += 0.5 * third;
  }
  double least = 0.0;
  for (int v = 0; v < n; ++v)
    if (result.mass[v] > 0.0 && (least == 0.0 || result.mass[v] < least)) least = result.mass[v];
  for (int v = 0; v < n; ++v)
    if (!(result.mass[v] > 0.0)) result.mass[v] = least > 0.0 ? least : 1.0;
  return result;
}

}  // namespace rilievo
