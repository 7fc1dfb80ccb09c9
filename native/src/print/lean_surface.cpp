// The voxels' surface has two to six faces per voxel it crosses, flat or not: at 0.1 mm that is
// millions. meshoptimizer's edge collapse (Garland–Heckbert quadrics; every vertex moved onto one
// of its neighbours, so every point stays a point of the voxels' surface) takes most of them back
// where the surface is flat, at millions of faces a second where CGAL's took minutes. It promises
// neither a manifold nor an embedded result (it does not test the link condition, and a collapse
// onto a line of vertices leaves a face of no area its test for faces turned over cannot see), so
// every simplification is checked — every edge run once each way, no vertex where more fans of
// faces meet than before, no two faces on the same vertices, no two faces crossing (CGAL's box
// intersection), every vertex it removed within the tolerance of what it left — and where a check
// fails, the faces around the vertices involved are frozen as they were and it runs again.
//
// It runs in tiles of the plane, both cores at once, each tile's border locked (meshoptimizer's
// LockBorder: frozen faces are left out of its input, so their vertices are on its border), so a
// tile that fails its checks is redone alone. A second pass over tiles shifted by half a tile
// takes back the seams the first left, and after each pass a check of the whole surface redoes,
// and at last restores, the tiles whose faces cross another tile's. The faces along the plane are
// frozen throughout: the boundary the plate meets stays where it was, and nothing comes down to
// the plate.
#include "print/lean_surface.hpp"

#include "mesh/topology.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/box_intersection_d.h>
#include <Eigen/Geometry>
#include <meshoptimizer.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <exception>
#include <iterator>
#include <limits>
#include <mutex>
#include <optional>
#ifdef _OPENMP
#include <omp.h>
#endif

namespace rilievo {

namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;

int thread_number() {
#ifdef _OPENMP
  return omp_get_thread_num();
#else
  return 0;
#endif
}

int most_threads() {
#ifdef _OPENMP
  return omp_get_max_threads();
#else
  return 1;
#endif
}

std::uint64_t pack(int a, int b) { return static_cast<std::uint64_t>(a) << 32 | static_cast<std::uint32_t>(b); }

// The faces at each vertex, compressed: those of v are faces[offsets[v] .. offsets[v + 1]).
struct FacesAt {
  std::vector<int> offsets, faces;
  FacesAt(const Triangles& triangles, int vertex_count) : offsets(static_cast<size_t>(vertex_count) + 1, 0) {
    for (const Eigen::Vector3i& f : triangles)
      for (const int v : f) ++offsets[v + 1];
    for (int v = 0; v < vertex_count; ++v) offsets[v + 1] += offsets[v];
    faces.resize(offsets.back());
    std::vector<int> at(offsets.begin(), offsets.end() - 1);
    for (int f = 0; f < static_cast<int>(triangles.size()); ++f)
      for (const int v : triangles[f]) faces[at[v]++] = f;
  }
  const int* begin(int v) const { return faces.data() + offsets[v]; }
  const int* end(int v) const { return faces.data() + offsets[v + 1]; }
};

int corner_of(const Eigen::Vector3i& f, int v) { return f[0] == v ? 0 : f[1] == v ? 1 : 2; }

// How faces meet. `fans`: per vertex, how many fans of faces joined across their shared edges
// meet there (1 where the surface is a disc or a half-disc around it; at most 255). `border`: the
// directed edges one face runs and none runs back, sorted. `wrong`: the faces on an edge two faces
// run the same way or three run at all, and the faces on three vertices another face has too.
struct Meeting {
  std::vector<std::uint8_t> fans;
  std::vector<std::uint64_t> border;
  std::vector<int> wrong;
};

Meeting how_faces_meet(const Triangles& faces, int vertex_count) {
  const FacesAt at(faces, vertex_count);
  Meeting meeting;
  DisjointSets fans(static_cast<int>(3 * faces.size()));  // corners at one vertex, joined across shared edges
  for (int f = 0; f < static_cast<int>(faces.size()); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = faces[f][k], b = faces[f][(k + 1) % 3], c = faces[f][(k + 2) % 3];
      int back = 0, same = 0, twin = -1;
      for (const int* g = at.begin(a); g != at.end(a); ++g) {
        if (*g == f) continue;
        const Eigen::Vector3i& other = faces[*g];
        const int i = corner_of(other, a);
        if (other[(i + 1) % 3] == b) ++same;
        if (other[(i + 2) % 3] == b) ++back, twin = *g;
        if (other[(i + 1) % 3] == b && other[(i + 2) % 3] == c) meeting.wrong.push_back(f);  // the same face twice
        if (other[(i + 2) % 3] == b && other[(i + 1) % 3] == c) meeting.wrong.push_back(f);  // a piece folded flat
      }
      if (same > 0 || back > 1) {
        meeting.wrong.push_back(f);
      } else if (back == 1) {
        fans.join(3 * f + k, 3 * twin + corner_of(faces[twin], a));
        fans.join(3 * f + (k + 1) % 3, 3 * twin + corner_of(faces[twin], b));
      } else {
        meeting.border.push_back(pack(a, b));
      }
    }
  meeting.fans.assign(static_cast<size_t>(vertex_count), 0);
  // A fan's root is its smallest corner: each fan is counted at its own root.
  for (int c = 0; c < static_cast<int>(3 * faces.size()); ++c)
    if (fans.root(c) == c) {
      std::uint8_t& count = meeting.fans[faces[c / 3][c % 3]];
      count = static_cast<std::uint8_t>(std::min(255, count + 1));
    }
  std::sort(meeting.border.begin(), meeting.border.end());
  meeting.wrong = sorted_unique(std::move(meeting.wrong));
  return meeting;
}

// The faces of a simplification that break the surface it was given (`before`): those
// how_faces_meet finds wrong, those along a border that is not the one given, and those at a
// vertex where more fans meet than did before.
std::vector<int> topology_defects(const Triangles& faces, int vertex_count, const Meeting& before) {
  const std::vector<std::uint64_t>& border = before.border;
  const std::vector<std::uint8_t>& fans_before = before.fans;
  Meeting meeting = how_faces_meet(faces, vertex_count);
  std::vector<std::uint8_t> bad(static_cast<size_t>(vertex_count), 0);
  for (int v = 0; v < vertex_count; ++v) bad[v] = meeting.fans[v] > fans_before[v];
  if (meeting.border != border) {
    std::vector<std::uint64_t> changed;
    std::set_symmetric_difference(meeting.border.begin(), meeting.border.end(), border.begin(), border.end(),
                                  std::back_inserter(changed));
    for (const std::uint64_t e : changed) bad[e >> 32] = bad[e & 0xffffffffu] = 1;
  }
  for (int f = 0; f < static_cast<int>(faces.size()); ++f)
    if (bad[faces[f][0]] || bad[faces[f][1]] || bad[faces[f][2]]) meeting.wrong.push_back(f);
  return sorted_unique(std::move(meeting.wrong));
}

// Faces some other face crosses (CGAL's test: faces sharing a vertex or an edge cross only if they
// overlap) and faces of no area, on one core or, `in_parallel`, on all. Two faces of one `group`
// at or above 0 are not tested against each other: they are of a surface already found free of
// crossings, and most of a check's boxes that meet are of such pairs.
std::vector<int> crossing_faces(const std::vector<Eigen::Vector3d>& points, const Triangles& faces,
                                const std::vector<int>& group, bool in_parallel = false) {
  using Surface = CGAL::Surface_mesh<Kernel::Point_3>;
  using Box = CGAL::Box_intersection_d::Box_with_info_d<double, 3, Surface::Face_index,
                                                        CGAL::Box_intersection_d::ID_FROM_BOX_ADDRESS>;
  Surface mesh;
  std::vector<int> local(points.size(), -1);
  std::vector<Surface::Vertex_index> vertex;
  for (const Eigen::Vector3i& f : faces)
    for (const int v : f)
      if (local[v] < 0) {
        local[v] = static_cast<int>(vertex.size());
        vertex.push_back(mesh.add_vertex(Kernel::Point_3(points[v].x(), points[v].y(), points[v].z())));
      }
  // The topology is checked first, so every face is added and a face's index is its place in `faces`.
  for (const Eigen::Vector3i& f : faces) mesh.add_face(vertex[local[f[0]]], vertex[local[f[1]]], vertex[local[f[2]]]);
  std::vector<int> crossing;
  std::vector<Box> boxes;
  boxes.reserve(faces.size());
  for (int f = 0; f < static_cast<int>(faces.size()); ++f) {
    const Kernel::Point_3 &a = mesh.point(vertex[local[faces[f][0]]]), &b = mesh.point(vertex[local[faces[f][1]]]),
                          &c = mesh.point(vertex[local[faces[f][2]]]);
    if (CGAL::collinear(a, b, c))
      crossing.push_back(f);
    else
      boxes.emplace_back(a.bbox() + b.bbox() + c.bbox(), Surface::Face_index(static_cast<Surface::size_type>(f)));
  }
  std::vector<const Box*> pointers;
  pointers.reserve(boxes.size());
  for (const Box& box : boxes) pointers.push_back(&box);
  // CGAL's own test of two faces for crossing (what self_intersections runs on each pair of
  // boxes that meet), not part of its documented interface; Debian's CGAL is 5.5.
  const Kernel kernel;
  const auto segment = kernel.construct_segment_3_object();
  const auto triangle = kernel.construct_triangle_3_object();
  const auto intersect = kernel.do_intersect_3_object();
  std::mutex found;
  const auto test = [&](const Box* x, const Box* y) {
    const int f = static_cast<int>(x->info()), g = static_cast<int>(y->info());
    if (group[f] >= 0 && group[f] == group[g]) return;
    if (CGAL::Polygon_mesh_processing::internal::do_faces_intersect<Kernel>(
            mesh.halfedge(x->info()), mesh.halfedge(y->info()), mesh, mesh.points(), segment, triangle, intersect)) {
      const std::lock_guard<std::mutex> lock(found);
      crossing.push_back(f), crossing.push_back(g);
    }
  };
  constexpr std::ptrdiff_t cutoff = 2000;  // self_intersections' own
  if (in_parallel)
    CGAL::box_self_intersection_d<CGAL::Parallel_if_available_tag>(pointers.begin(), pointers.end(), test, cutoff);
  else
    CGAL::box_self_intersection_d<CGAL::Sequential_tag>(pointers.begin(), pointers.end(), test, cutoff);
  return sorted_unique(std::move(crossing));
}

double squared_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  return CGAL::to_double(CGAL::squared_distance(Kernel::Point_3(p.x(), p.y(), p.z()),
                                                Kernel::Triangle_3(Kernel::Point_3(a.x(), a.y(), a.z()),
                                                                   Kernel::Point_3(b.x(), b.y(), b.z()),
                                                                   Kernel::Point_3(c.x(), c.y(), c.z()))));
}

// Faces binned by the cubes of a grid that their boxes, grown by `reach`, meet (compressed rows
// over the cubes of the faces' own box): every face within `reach` of a point is in the point's
// own cube.
class Bins {
 public:
  Bins(const std::vector<Eigen::Vector3d>& points, const Triangles& faces, double cell, double reach)
      : points_(points), faces_(faces), cell_(cell) {
    if (faces.empty()) return;
    low_ = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
    Eigen::Vector3d high = -low_;
    for (const Eigen::Vector3i& t : faces)
      for (const int v : t) low_ = low_.cwiseMin(points[v]), high = high.cwiseMax(points[v]);
    low_.array() -= reach;
    high.array() += reach;
    for (int k = 0; k < 3; ++k) cubes_[k] = static_cast<int>(std::floor((high[k] - low_[k]) / cell)) + 1;
    const auto each_cube = [&](const Eigen::Vector3i& t, auto&& visit) {
      const Eigen::Vector3d a = points[t[0]].cwiseMin(points[t[1]]).cwiseMin(points[t[2]]).array() - reach;
      const Eigen::Vector3d b = points[t[0]].cwiseMax(points[t[1]]).cwiseMax(points[t[2]]).array() + reach;
      const Eigen::Vector3i from = cube_of(a), to = cube_of(b);
      for (int i = from.x(); i <= to.x(); ++i)
        for (int j = from.y(); j <= to.y(); ++j)
          for (int k = from.z(); k <= to.z(); ++k) visit((static_cast<size_t>(k) * cubes_[1] + j) * cubes_[0] + i);
    };
    offsets_.assign(static_cast<size_t>(cubes_[0]) * cubes_[1] * cubes_[2] + 1, 0);
    for (const Eigen::Vector3i& t : faces) each_cube(t, [&](size_t c) { ++offsets_[c + 1]; });
    for (size_t c = 1; c < offsets_.size(); ++c) offsets_[c] += offsets_[c - 1];
    binned_.resize(offsets_.back());
    std::vector<int> at(offsets_.begin(), offsets_.end() - 1);
    for (int f = 0; f < static_cast<int>(faces.size()); ++f) each_cube(faces[f], [&](size_t c) { binned_[at[c]++] = f; });
  }

  // A face within sqrt(`squared`) <= reach of `p`, or −1.
  int near(const Eigen::Vector3d& p, double squared) const {
    if (offsets_.empty()) return -1;
    const Eigen::Vector3i c = cube_of(p);
    for (int k = 0; k < 3; ++k)
      if (c[k] < 0 || c[k] >= cubes_[k]) return -1;
    const size_t cube = (static_cast<size_t>(c.z()) * cubes_[1] + c.y()) * cubes_[0] + c.x();
    for (int i = offsets_[cube]; i < offsets_[cube + 1]; ++i) {
      const Eigen::Vector3i& t = faces_[binned_[i]];
      const Eigen::Vector3d &a = points_[t[0]], &b = points_[t[1]], &c3 = points_[t[2]];
      // Farther from the face's plane is farther from the face: most faces of a bin go at that.
      const Eigen::Vector3d normal = (b - a).cross(c3 - a);
      const double along = normal.dot(p - a), area2 = normal.squaredNorm();
      if (area2 > 0.0 && along * along > squared * area2) continue;
      if (squared_distance(p, a, b, c3) <= squared) return binned_[i];
    }
    return -1;
  }

  // As near, with the face `guess` (or −1) tried first: points met in turn along a surface mostly
  // find the same face.
  int near(const Eigen::Vector3d& p, double squared, int guess) const {
    if (guess >= 0) {
      const Eigen::Vector3i& t = faces_[guess];
      if (squared_distance(p, points_[t[0]], points_[t[1]], points_[t[2]]) <= squared) return guess;
    }
    return near(p, squared);
  }

 private:
  Eigen::Vector3i cube_of(const Eigen::Vector3d& p) const {
    return ((p - low_) / cell_).array().floor().cast<int>();
  }
  const std::vector<Eigen::Vector3d>& points_;
  const Triangles& faces_;
  double cell_;
  Eigen::Vector3d low_ = Eigen::Vector3d::Zero();
  int cubes_[3] = {0, 0, 0};
  std::vector<int> offsets_, binned_;
};

// Whether `stop` says so of the face's centre or of one of its edges' midpoints: where a face
// that bridges what it replaced is farthest from it.
template <typename Stop>
bool any_sample(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3i& face, Stop&& stop) {
  const Eigen::Vector3d &a = points[face[0]], &b = points[face[1]], &c = points[face[2]];
  return stop((a + b + c) / 3.0) || stop(0.5 * (a + b)) || stop(0.5 * (b + c)) || stop(0.5 * (c + a));
}

// Where a simplification of `given` strays farther than `tolerance` from it, either way: the
// vertices it left out that lie farther from it, with `sample_given` (faces larger than a voxel)
// the vertices of the given faces whose centre or an edge's midpoint does, and the vertices of its
// new faces (the last `made` of `simplified`) whose centre or an edge's midpoint lies farther from
// `given`. The bins are `voxel` multiples: about the size of the faces binned.
std::vector<int> far_vertices(const std::vector<Eigen::Vector3d>& points, const Triangles& given,
                              const Triangles& simplified, size_t made, double tolerance, double voxel,
                              bool sample_given) {
  const int n = static_cast<int>(points.size());
  std::vector<std::uint8_t> kept(static_cast<size_t>(n), 0);
  for (const Eigen::Vector3i& f : simplified) kept[f[0]] = kept[f[1]] = kept[f[2]] = 1;
  const double squared = tolerance * tolerance;
  std::vector<int> far;
  // Each given vertex's face of the simplification within the tolerance: where it went.
  std::vector<int> home(static_cast<size_t>(n), -1);
  {
    const Bins lean(points, simplified, 4.0 * voxel, tolerance);
    int last = -1;  // the face the last point found
    const auto strays = [&](const Eigen::Vector3d& p) {
      const int face = lean.near(p, squared, last);
      if (face >= 0) last = face;
      return face < 0;
    };
    std::vector<std::uint8_t> seen(static_cast<size_t>(n), 0);
    for (const Eigen::Vector3i& f : given) {
      for (const int v : f)
        if (!kept[v] && !seen[v]) {
          seen[v] = 1;
          home[v] = lean.near(points[v], squared, last);
          if (home[v] < 0)
            far.push_back(v);
          else
            last = home[v];
        }
      if (sample_given && any_sample(points, f, strays)) far.insert(far.end(), f.begin(), f.end());
    }
  }
  // A new face's samples against the given faces at the four nearest of the vertices that went to
  // it and of its corners first (where it came from), and only when none is near against all.
  const FacesAt given_at(given, n);
  std::vector<std::vector<int>> came(made);
  const size_t first_made = simplified.size() - made;
  for (int v = 0; v < n; ++v)
    if (home[v] >= static_cast<int>(first_made)) came[static_cast<size_t>(home[v]) - first_made].push_back(v);
  std::optional<Bins> all;
  for (size_t f = first_made; f < simplified.size(); ++f) {
    std::vector<int>& from = came[f - first_made];
    from.insert(from.end(), simplified[f].begin(), simplified[f].end());
    std::vector<std::pair<double, int>> by_distance;
    const auto near_where_it_came_from = [&](const Eigen::Vector3d& p) {
      by_distance.clear();
      for (const int v : from) by_distance.emplace_back((points[v] - p).squaredNorm(), v);
      const size_t nearest = std::min<size_t>(4, by_distance.size());
      std::partial_sort(by_distance.begin(), by_distance.begin() + static_cast<std::ptrdiff_t>(nearest), by_distance.end());
      for (size_t k = 0; k < nearest; ++k) {
        const int v = by_distance[k].second;
        for (const int* g = given_at.begin(v); g != given_at.end(v); ++g) {
          const Eigen::Vector3i& t = given[*g];
          if (squared_distance(p, points[t[0]], points[t[1]], points[t[2]]) <= squared) return true;
        }
      }
      return false;
    };
    const auto strays = [&](const Eigen::Vector3d& p) {
      if (near_where_it_came_from(p)) return false;
      if (!all) all.emplace(points, given, (sample_given ? 4.0 : 1.0) * voxel, tolerance);
      return all->near(p, squared) < 0;
    };
    if (any_sample(points, simplified[f], strays)) far.insert(far.end(), simplified[f].begin(), simplified[f].end());
  }
  return far;
}

std::array<long long, 2> square_of(const Eigen::Vector3d& p, double side, double shift) {
  return {static_cast<long long>(std::floor((p.x() + shift) / side)), static_cast<long long>(std::floor((p.y() + shift) / side))};
}

// A square of the plane and the faces whose centroids it holds, and which of them stay as they are.
struct Tile {
  Triangles faces;
  std::vector<std::uint8_t> fixed;
  // The square: (column, row) of squares `side` wide shifted by `shift`, as square_of numbers them.
  std::array<long long, 2> square{0, 0};
  double side = 1.0, shift = 0.0;
  bool voxels = true;  // its faces are the voxels' (a voxel across at most), not a simplification's
  bool holds(const Eigen::Vector3d& p) const { return square_of(p, side, shift) == square; }
};

// One tile: its faces simplified with their border locked, checked, and redone with the faces
// around each vertex a check named frozen, until the checks pass; the faces as given when they
// never do. Its `fixed` faces are never simplified; `freeze` names vertices to freeze around from
// the start. `local` is a table the size of `points`, all −1, that the tile borrows for its own
// numbering and gives back as it was.
struct TileResult {
  Triangles faces;
  int rounds = 0;
  long long frozen = 0;
  size_t as_given = 0;    // how many of `faces`, at their start, are as they were given
  bool restored = false;  // the checks never passed: the faces as given
};

TileResult simplify_tile(const std::vector<Eigen::Vector3d>& points, const Tile& tile, const std::vector<int>& freeze,
                         double tolerance, double voxel, std::vector<int>& local) {
  const Triangles& faces = tile.faces;
  // The tile's own numbering, so that meshoptimizer's per-vertex tables are the tile's size.
  std::vector<int> global;
  Triangles own(faces.size());
  for (size_t f = 0; f < faces.size(); ++f)
    for (int k = 0; k < 3; ++k) {
      int& l = local[faces[f][k]];
      if (l < 0) l = static_cast<int>(global.size()), global.push_back(faces[f][k]);
      own[f][k] = l;
    }
  TileResult result;
  std::vector<int> frozen_at;
  for (const int v : freeze)
    if (local[v] >= 0) frozen_at.push_back(local[v]);
  for (const int v : global) local[v] = -1;
  const int n = static_cast<int>(global.size());
  std::vector<Eigen::Vector3d> tile_points(static_cast<size_t>(n));
  std::vector<float> positions(3 * static_cast<size_t>(n));
  for (int v = 0; v < n; ++v) {
    tile_points[v] = points[global[v]];
    for (int k = 0; k < 3; ++k) positions[3 * static_cast<size_t>(v) + k] = static_cast<float>(tile_points[v][k]);
  }
  const Meeting given = how_faces_meet(own, n);
  const FacesAt at(own, n);
  std::vector<std::uint8_t> frozen = tile.fixed;
  const auto freeze_around = [&](int v) {
    for (const int* f = at.begin(v); f != at.end(v); ++f) frozen[*f] = 1;
    ++result.frozen;
  };
  for (const int v : frozen_at) freeze_around(v);
  // Two tiles joining the same two vertices of their border by an edge would meet four faces
  // there: a border vertex is the tile's whose square holds it, and every other tile keeps the
  // faces at it as they are, so no edge two tiles share can be made twice.
  for (const std::uint64_t e : given.border)
    for (const int v : {static_cast<int>(e >> 32), static_cast<int>(e & 0xffffffffu)})
      if (!tile.holds(tile_points[v]))
        for (const int* f = at.begin(v); f != at.end(v); ++f) frozen[*f] = 1;

  // meshoptimizer bounds the area-weighted mean of the squared distances to the planes a vertex
  // replaces, not the largest: asked for half the tolerance, few of its vertices end up beyond it.
  const float target = static_cast<float>(0.5 * tolerance / meshopt_simplifyScale(positions.data(), n, 3 * sizeof(float)));
  constexpr int most_rounds = 8;
  for (result.rounds = 1; result.rounds <= most_rounds; ++result.rounds) {
    std::vector<unsigned int> input;
    Triangles out;
    for (size_t f = 0; f < own.size(); ++f) {
      if (frozen[f])
        out.push_back(own[f]);
      else
        for (const int v : own[f]) input.push_back(static_cast<unsigned int>(v));
    }
    std::vector<unsigned int> simplified(input.size());
    const size_t count = meshopt_simplify(simplified.data(), input.data(), input.size(), positions.data(), n,
                                          3 * sizeof(float), 0, target, meshopt_SimplifyLockBorder, nullptr);
    const size_t frozen_count = out.size();
    for (size_t i = 0; i < count; i += 3)
      out.emplace_back(static_cast<int>(simplified[i]), static_cast<int>(simplified[i + 1]), static_cast<int>(simplified[i + 2]));

    std::vector<int> trouble;
    for (const int f : topology_defects(out, n, given)) trouble.insert(trouble.end(), out[f].begin(), out[f].end());
    if (trouble.empty()) {
      std::vector<int> group(out.size(), -1);  // the frozen faces, as given, one group
      std::fill(group.begin(), group.begin() + static_cast<std::ptrdiff_t>(frozen_count), 0);
      for (const int f : crossing_faces(tile_points, out, group)) trouble.insert(trouble.end(), out[f].begin(), out[f].end());
    }
    if (trouble.empty()) trouble = far_vertices(tile_points, own, out, count / 3, tolerance, voxel, !tile.voxels);
    if (trouble.empty()) {
      for (Eigen::Vector3i& f : out)
        for (int& v : f) v = global[v];
      result.faces = std::move(out);
      result.as_given = frozen_count;
      return result;
    }
    // A new try moves collapses elsewhere too; from the third on, the faces two rings around each
    // fault are frozen, so that it settles.
    trouble = sorted_unique(std::move(trouble));
    if (result.rounds >= 3) {
      std::vector<int> ring;
      for (const int v : trouble)
        for (const int* f = at.begin(v); f != at.end(v); ++f) ring.insert(ring.end(), own[*f].begin(), own[*f].end());
      trouble = sorted_unique(std::move(ring));
    }
    for (const int v : trouble) freeze_around(v);
  }
  result.rounds = most_rounds;
  result.restored = true;
  result.faces = faces;
  result.as_given = faces.size();
  return result;
}

// The faces by tile: squares `side` wide in the plane, shifted by `shift`, by their centroids.
std::vector<Tile> tiles_of(const std::vector<Eigen::Vector3d>& points, const Triangles& faces,
                           const std::vector<std::uint8_t>& fixed, double side, double shift) {
  std::vector<std::array<long long, 2>> square(faces.size());
  std::array<long long, 2> low{0, 0}, high{0, 0};
  for (size_t f = 0; f < faces.size(); ++f) {
    square[f] = square_of((points[faces[f][0]] + points[faces[f][1]] + points[faces[f][2]]) / 3.0, side, shift);
    for (int k = 0; k < 2; ++k) {
      low[k] = f == 0 ? square[f][k] : std::min(low[k], square[f][k]);
      high[k] = f == 0 ? square[f][k] : std::max(high[k], square[f][k]);
    }
  }
  const long long columns = high[0] - low[0] + 1;
  std::vector<Tile> grid(static_cast<size_t>(columns * (high[1] - low[1] + 1)));
  for (size_t f = 0; f < faces.size(); ++f) {
    Tile& tile = grid[static_cast<size_t>((square[f][1] - low[1]) * columns + square[f][0] - low[0])];
    tile.faces.push_back(faces[f]);
    tile.fixed.push_back(fixed[f]);
  }
  std::vector<Tile> tiles;
  for (size_t g = 0; g < grid.size(); ++g) {
    if (grid[g].faces.empty()) continue;
    Tile& tile = grid[g];
    tile.side = side;
    tile.shift = shift;
    tile.square = {low[0] + static_cast<long long>(g) % columns, low[1] + static_cast<long long>(g) / columns};
    tiles.push_back(std::move(tile));
  }
  return tiles;
}

// The faces of `faces` whose boxes come within `reach` of a seam between squares `side` wide
// shifted by `shift`: the only ones that can cross a face of another tile, when every tile's
// faces lie within `reach` of its square.
std::vector<int> near_seams(const std::vector<Eigen::Vector3d>& points, const Triangles& faces, double side, double shift,
                            double reach) {
  std::vector<int> near;
  for (int f = 0; f < static_cast<int>(faces.size()); ++f) {
    const Eigen::Vector3i& t = faces[f];
    const Eigen::Vector3d low = points[t[0]].cwiseMin(points[t[1]]).cwiseMin(points[t[2]]);
    const Eigen::Vector3d high = points[t[0]].cwiseMax(points[t[1]]).cwiseMax(points[t[2]]);
    for (int k = 0; k < 2; ++k)
      if (std::floor((low[k] - reach + shift) / side) != std::floor((high[k] + reach + shift) / side)) {
        near.push_back(f);
        break;
      }
  }
  return near;
}

}  // namespace

LeanFigures simplify_within(std::vector<Eigen::Vector3d>& points, Triangles& faces, double tolerance, double voxel,
                            const StepFn& step) {
  LeanFigures figures;
  figures.faces_before = static_cast<long long>(faces.size());
  const int n = static_cast<int>(points.size());
  std::vector<std::uint8_t> on_plane(static_cast<size_t>(n), 0);
  for (const Eigen::Vector3i& f : faces)
    for (int k = 0; k < 3; ++k)
      if (points[f[k]].z() == 0.0 && points[f[(k + 1) % 3]].z() == 0.0) on_plane[f[k]] = on_plane[f[(k + 1) % 3]] = 1;

  // Pieces of a few faces (a speck, a bubble) are left as they are: collapsed, they fold flat.
  DisjointSets pieces(n);
  for (const Eigen::Vector3i& f : faces) pieces.join(f[0], f[1]), pieces.join(f[0], f[2]);
  std::vector<int> piece_faces(static_cast<size_t>(n), 0);
  for (const Eigen::Vector3i& f : faces) ++piece_faces[pieces.root(f[0])];
  constexpr int fewest = 64;

  std::vector<std::vector<int>> locals(static_cast<size_t>(most_threads()));  // a numbering table per thread
  // Two passes of tiles 32 voxels wide (some ten thousand faces each), the second shifted by half
  // a tile; the faces along the plane and the small pieces stay as they are.
  const double side = 32.0 * voxel;
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<std::uint8_t> fixed(faces.size(), 0);
    double reach = 0.0;  // the largest face's extent: how far a tile's faces reach past its square
    for (size_t f = 0; f < faces.size(); ++f) {
      const Eigen::Vector3i& t = faces[f];
      fixed[f] = on_plane[t[0]] || on_plane[t[1]] || on_plane[t[2]] || piece_faces[pieces.root(t[0])] < fewest;
      const Eigen::Vector3d extent = points[t[0]].cwiseMax(points[t[1]]).cwiseMax(points[t[2]]) -
                                     points[t[0]].cwiseMin(points[t[1]]).cwiseMin(points[t[2]]);
      reach = std::max(reach, extent.maxCoeff());
    }
    // The voxels' surface is closed but on the plane and one fan at every vertex (unpinched);
    // the first pass's result is measured.
    Meeting before;
    if (pass == 0) {
      for (const Eigen::Vector3i& f : faces)
        for (int k = 0; k < 3; ++k)
          if (on_plane[f[k]] && on_plane[f[(k + 1) % 3]]) before.border.push_back(pack(f[k], f[(k + 1) % 3]));
      std::sort(before.border.begin(), before.border.end());
      before.fans.assign(static_cast<size_t>(n), 1);
    } else {
      before = how_faces_meet(faces, n);
    }
    const double shift = pass * 0.5 * side;
    std::vector<Tile> given = tiles_of(points, faces, fixed, side, shift);
    for (Tile& tile : given) tile.voxels = pass == 0;
    // Each pass measured against what it was given: the two shares of the tolerance add up to it.
    const double share = (pass == 0 ? 0.75 : 0.25) * tolerance;
    std::vector<TileResult> done(given.size());
    std::vector<std::vector<int>> freeze(given.size());
    std::vector<int> redone(given.size(), 0);
    std::vector<size_t> todo(given.size());
    for (size_t t = 0; t < given.size(); ++t) todo[t] = t;
    const char* name = pass == 0 ? "simplifying" : "simplifying the seams";
    // Each tile checks its own faces; where two tiles meet, the whole is checked, the tiles
    // involved redone with the crossing faces' vertices frozen, and after three tries restored
    // as they were given, which ends it: the given faces passed every check.
    for (bool first_round = true;; first_round = false) {
      // Thread 0 is the caller's: it alone tells `step`, whose Cancelled stops the others too.
      std::atomic<size_t> finished{0};
      std::atomic<bool> stop{false};
      std::vector<std::exception_ptr> failed(todo.size());
#pragma omp parallel for schedule(dynamic, 1)
      for (long long i = 0; i < static_cast<long long>(todo.size()); ++i) {
        if (stop) continue;
        const size_t t = todo[static_cast<size_t>(i)];
        try {  // nothing may leave a parallel loop: rethrown after it
          std::vector<int>& local = locals[static_cast<size_t>(thread_number())];
          if (local.empty()) local.assign(static_cast<size_t>(n), -1);
          done[t] = simplify_tile(points, given[t], freeze[t], share, voxel, local);
          const size_t count = ++finished;
          // The first pass is most of the work; a pass's later rounds redo a few tiles.
          const double through = first_round ? static_cast<double>(count) / static_cast<double>(todo.size()) : 1.0;
          if (thread_number() == 0) step(name, pass == 0 ? 0.85 * through : 0.85 + 0.15 * through);
        } catch (...) {
          failed[static_cast<size_t>(i)] = std::current_exception();
          stop = true;
        }
      }
      for (const std::exception_ptr& failure : failed)
        if (failure) std::rethrow_exception(failure);
      Triangles whole;
      std::vector<int> tile_of;
      // The faces as given, of every tile, one group: they passed the last check; a tile's
      // others, one group each: its own check passed them.
      // After the first round, the tiles not redone join them: the last check passed them too,
      // and only faces within reach of a redone tile's square can cross one of its faces.
      std::vector<std::uint8_t> redone_now(given.size(), first_round ? 1 : 0);
      std::vector<std::array<long long, 2>> redone_squares;
      if (!first_round)
        for (const size_t t : todo) redone_now[t] = 1, redone_squares.push_back(given[t].square);
      std::sort(redone_squares.begin(), redone_squares.end());
      std::vector<int> group;
      for (size_t t = 0; t < given.size(); ++t) {
        whole.insert(whole.end(), done[t].faces.begin(), done[t].faces.end());
        tile_of.insert(tile_of.end(), done[t].faces.size(), static_cast<int>(t));
        const size_t as_given = redone_now[t] ? done[t].as_given : done[t].faces.size();
        group.insert(group.end(), as_given, 0);
        group.insert(group.end(), done[t].faces.size() - as_given, 1 + static_cast<int>(t));
      }
      const auto near_redone = [&](const Eigen::Vector3i& t) {
        if (first_round) return true;
        const Eigen::Vector3d low = points[t[0]].cwiseMin(points[t[1]]).cwiseMin(points[t[2]]).array() - reach;
        const Eigen::Vector3d high = points[t[0]].cwiseMax(points[t[1]]).cwiseMax(points[t[2]]).array() + reach;
        const std::array<long long, 2> from = square_of(low, side, shift), to = square_of(high, side, shift);
        for (long long i = from[0]; i <= to[0]; ++i)
          for (long long j = from[1]; j <= to[1]; ++j)
            if (std::binary_search(redone_squares.begin(), redone_squares.end(), std::array<long long, 2>{i, j})) return true;
        return false;
      };
      std::vector<int> wrong = topology_defects(whole, n, before);
      if (wrong.empty()) {
        const std::vector<int> seams = near_seams(points, whole, side, shift, reach);
        Triangles near;
        std::vector<int> near_face, near_group;
        for (const int f : seams)
          if (near_redone(whole[f])) near.push_back(whole[f]), near_face.push_back(f), near_group.push_back(group[f]);
        for (const int f : crossing_faces(points, near, near_group, true)) wrong.push_back(near_face[f]);
      }
      std::vector<int> involved;
      for (const int f : wrong)
        if (!done[tile_of[f]].restored) {
          freeze[tile_of[f]].insert(freeze[tile_of[f]].end(), whole[f].begin(), whole[f].end());
          involved.push_back(tile_of[f]);
        }
      if (involved.empty()) {  // nothing wrong, or only among faces as they were given
        faces = std::move(whole);
        break;
      }
      todo.clear();
      for (const int t : sorted_unique(std::move(involved))) {
        if (++redone[t] <= 3) {
          todo.push_back(static_cast<size_t>(t));
        } else {
          done[t].faces = given[t].faces;
          done[t].as_given = given[t].faces.size();
          done[t].restored = true;
        }
      }
    }
    for (const TileResult& r : done) {
      figures.rounds = std::max(figures.rounds, r.rounds);
      figures.frozen_vertices += r.frozen;
      figures.tiles_restored += r.restored;
    }
    figures.tiles += static_cast<int>(given.size());
  }

  // The vertices the faces use, renumbered in their order.
  std::vector<int> renumbered(static_cast<size_t>(n), -1);
  std::vector<Eigen::Vector3d> used;
  for (Eigen::Vector3i& f : faces)
    for (int& v : f) {
      int& r = renumbered[v];
      if (r < 0) r = static_cast<int>(used.size()), used.push_back(points[v]);
      v = r;
    }
  points = std::move(used);
  figures.faces_after = static_cast<long long>(faces.size());
  return figures;
}

// A piece of the surface within half a voxel of the plane is relief lying on it, a skin thinner
// than the printer's resolution: left in, the plate closes it on its own, a second shell of the
// solid touching the plate without being fused to it. Such pieces go, and the plate covers where
// they were; the points the faces keep are renumbered.
void drop_specks(std::vector<Eigen::Vector3d>& points, Triangles& faces, double height) {
  DisjointSets pieces(static_cast<int>(points.size()));
  for (const Eigen::Vector3i& f : faces) pieces.join(f[0], f[1]), pieces.join(f[0], f[2]);
  std::vector<std::uint8_t> high(points.size(), 0);  // per piece's root: a vertex above `height`
  for (int v = 0; v < static_cast<int>(points.size()); ++v)
    if (points[v].z() > height) high[pieces.root(v)] = 1;
  Triangles kept;
  kept.reserve(faces.size());
  for (const Eigen::Vector3i& f : faces)
    if (high[pieces.root(f[0])]) kept.push_back(f);
  if (kept.size() == faces.size()) return;
  std::vector<int> renumbered(points.size(), -1);
  std::vector<Eigen::Vector3d> used;
  for (Eigen::Vector3i& f : kept)
    for (int& v : f) {
      if (renumbered[v] < 0) renumbered[v] = static_cast<int>(used.size()), used.push_back(points[v]);
      v = renumbered[v];
    }
  points = std::move(used);
  faces = std::move(kept);
}

}  // namespace rilievo
