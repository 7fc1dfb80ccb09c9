// The relief kept as it is: its solid above the plane, undercuts and all.
//
// Deformed multi-part reliefs self-intersect, overlap, have holes and non-manifold edges, so a
// Boolean of their meshes is not to be had; their volume is. The relief is cut a little below
// the plane, every boundary loop (the cut's, a scan's holes) is closed by a fan, and OpenVDB
// turns that into a narrow-band signed distance (its sign comes from a flood fill of the outside,
// so overlaps and self-intersections are a union). Faces whose both sides are outside a
// resolution away are in parts thinner than it: an unsigned distance around them, less half the
// resolution, thickens them to it. The solid is that field intersected with z >= 0, meshed by
// marching tetrahedra: every vertex on a grid edge, every face inside one tetrahedron, so the
// surface is closed, manifold and free of self-intersections by construction, and its faces on
// the plane lie exactly on it (the grid is offset half a voxel in z) to be replaced by the plate.
#include "print/undercuts.hpp"

#include "print/lean_surface.hpp"
#include "mesh/topology.hpp"

#include <rilievo/errors.hpp>
#include <rilievo/printable.hpp>

#include <Eigen/Geometry>
#include <openvdb/openvdb.h>
#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/MeshToVolume.h>
#include <openvdb/util/NullInterrupter.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <exception>
#include <cmath>
#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <thread>
#include <unordered_map>

namespace rilievo {

namespace {

using Grid = openvdb::FloatGrid;

// The relief cut at z = `floor`: faces wholly below dropped, faces across split, the new
// vertices shared between the faces along each cut edge.
struct Soup {
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector3i> faces;
};

Soup cut_below(const Mesh& relief, double floor) {
  Soup soup;
  const Eigen::Index n = relief.vertices.rows();
  for (Eigen::Index v = 0; v < n; ++v) soup.points.push_back(relief.vertices.row(v).transpose());
  std::map<std::pair<int, int>, int> cut_points;
  const auto on_cut = [&](int a, int b) {
    const std::pair<int, int> key{std::min(a, b), std::max(a, b)};
    const auto found = cut_points.find(key);
    if (found != cut_points.end()) return found->second;
    const Eigen::Vector3d &p = soup.points[key.first], &q = soup.points[key.second];
    const double t = (floor - p.z()) / (q.z() - p.z());
    Eigen::Vector3d x = p + t * (q - p);
    x.z() = floor;
    soup.points.push_back(x);
    return cut_points[key] = static_cast<int>(soup.points.size()) - 1;
  };
  for (Eigen::Index f = 0; f < relief.faces.rows(); ++f) {
    const int corner[3] = {relief.faces(f, 0), relief.faces(f, 1), relief.faces(f, 2)};
    int above = 0;
    for (const int c : corner) above += soup.points[c].z() >= floor;
    if (above == 3) {
      soup.faces.emplace_back(corner[0], corner[1], corner[2]);
      continue;
    }
    if (above == 0) continue;
    std::vector<int> polygon;  // the part of the triangle at or above the cut, in its order
    for (int k = 0; k < 3; ++k) {
      const int a = corner[k], b = corner[(k + 1) % 3];
      const bool a_in = soup.points[a].z() >= floor, b_in = soup.points[b].z() >= floor;
      if (a_in) polygon.push_back(a);
      if (a_in != b_in) polygon.push_back(on_cut(a, b));
    }
    for (size_t k = 1; k + 1 < polygon.size(); ++k) soup.faces.emplace_back(polygon[0], polygon[k], polygon[k + 1]);
  }
  return soup;
}

// Every chain of boundary edges (edges of one face) closed by a fan from its centroid: the
// relief's holes and the cut, so that the flood fill finds the inside. Returns the chains closed.
int close_boundaries(Soup& soup) {
  std::vector<std::pair<int, int>> edges;
  edges.reserve(3 * soup.faces.size());
  for (const Eigen::Vector3i& f : soup.faces)
    for (int k = 0; k < 3; ++k) {
      const int a = f[k], b = f[(k + 1) % 3];
      edges.emplace_back(std::min(a, b), std::max(a, b));
    }
  std::sort(edges.begin(), edges.end());
  std::map<int, std::vector<int>> next;
  for (size_t i = 0; i < edges.size();) {
    size_t j = i + 1;
    while (j < edges.size() && edges[j] == edges[i]) ++j;
    if (j - i == 1) next[edges[i].first].push_back(edges[i].second), next[edges[i].second].push_back(edges[i].first);
    i = j;
  }
  std::set<std::pair<int, int>> used;
  const auto take = [&](int a, int b) { return used.insert({std::min(a, b), std::max(a, b)}).second; };
  int chains = 0;
  for (const auto& [start, neighbours] : next) {
    for (const int first : neighbours) {
      if (!take(start, first)) continue;
      std::vector<int> chain{start, first};
      for (int at = first; at != start;) {
        int step = -1;
        for (const int candidate : next[at])
          if (take(at, candidate)) {
            step = candidate;
            break;
          }
        if (step < 0) break;
        chain.push_back(step);
        at = step;
      }
      if (chain.back() != start) chain.push_back(start);
      if (chain.size() < 4) continue;  // a lone edge back and forth: nothing to close
      Eigen::Vector3d centre = Eigen::Vector3d::Zero();
      for (size_t k = 0; k + 1 < chain.size(); ++k) centre += soup.points[chain[k]];
      centre /= static_cast<double>(chain.size() - 1);
      soup.points.push_back(centre);
      const int c = static_cast<int>(soup.points.size()) - 1;
      for (size_t k = 0; k + 1 < chain.size(); ++k) soup.faces.emplace_back(c, chain[k + 1], chain[k]);
      ++chains;
    }
  }
  return chains;
}

// Index space: world / h, shifted half a voxel in z so that z = 0 lies between grid layers.
openvdb::Vec3s to_index(const Eigen::Vector3d& p, double h) {
  return openvdb::Vec3s(static_cast<float>(p.x() / h), static_cast<float>(p.y() / h), static_cast<float>(p.z() / h - 0.5));
}

// OpenVDB's interrupter for a StepFn: asks it on the thread that made it (where the ProgressFn
// may be called), and its worker threads read the answer.
class StepInterrupter : public openvdb::util::NullInterrupter {
 public:
  StepInterrupter(const StepFn& step, const char* name) : step_(step), name_(name), owner_(std::this_thread::get_id()) {}
  bool wasInterrupted(int percent = -1) override {
    if (percent >= 0) fraction_ = percent / 100.0;
    if (!stopped_ && std::this_thread::get_id() == owner_) {
      try {
        step_(name_, fraction_);
      } catch (...) {
        stop_ = std::current_exception();
        stopped_ = true;
      }
    }
    return stopped_;
  }
  // After the work: what the StepFn threw (Cancelled), if it threw.
  void rethrow() const {
    if (stopped_) std::rethrow_exception(stop_);
  }

 private:
  StepFn step_;
  const char* name_;
  std::thread::id owner_;
  std::atomic<double> fraction_{0.0};
  std::atomic<bool> stopped_{false};
  std::exception_ptr stop_;
};

Grid::Ptr distance_field(const Soup& soup, const std::vector<int>& faces, const openvdb::math::Transform& transform,
                         double h, int flags, float band, const StepFn& step, const char* name) {
  std::vector<openvdb::Vec3s> points;
  points.reserve(soup.points.size());
  for (const Eigen::Vector3d& p : soup.points) points.push_back(to_index(p, h));
  std::vector<openvdb::Vec3I> triangles;
  triangles.reserve(faces.size());
  for (const int f : faces) {
    const Eigen::Vector3i& t = soup.faces[f];
    triangles.emplace_back(t[0], t[1], t[2]);
  }
  openvdb::tools::QuadAndTriangleDataAdapter<openvdb::Vec3s, openvdb::Vec3I> adapter(points, triangles);
  StepInterrupter interrupter(step, name);
  Grid::Ptr field = openvdb::tools::meshToVolume<Grid>(interrupter, adapter, transform, band, band, flags);
  interrupter.rethrow();
  return field;
}

// The six tetrahedra of a cube around its diagonal 0–7 (corner bits: x 1, y 2, z 4); every cube
// splits its faces along the same diagonals, so neighbours' tetrahedra meet face to face.
constexpr int kTets[6][4] = {{0, 1, 3, 7}, {0, 3, 2, 7}, {0, 2, 6, 7}, {0, 6, 4, 7}, {0, 4, 5, 7}, {0, 5, 1, 7}};

// The directed edges of `faces` with both ends on the plane z = 0: once the plane is opened
// (open_at_plane), the surface's border, where the plate meets it.
std::vector<std::array<int, 2>> edges_on_plane(const std::vector<Eigen::Vector3d>& points, const Triangles& faces) {
  std::vector<std::array<int, 2>> edges;
  for (const Eigen::Vector3i& f : faces)
    for (int k = 0; k < 3; ++k)
      if (points[f[k]].z() == 0.0 && points[f[(k + 1) % 3]].z() == 0.0) edges.push_back({f[k], f[(k + 1) % 3]});
  return edges;
}

// The field's surface by marching tetrahedra over the active voxels of `cells`: the relief's
// `field`, less half a resolution around the thin parts' `shell`, cut at z >= 0; every vertex on
// a grid edge, shared by the faces around it. Faces on the plane are left out.
void march(const Grid& field, const Grid* shell, const openvdb::MaskGrid& cells, double h, double thick,
           std::vector<Eigen::Vector3d>& points, Triangles& faces, const StepFn& step) {
  Grid::ConstAccessor field_at = field.getConstAccessor();
  std::optional<Grid::ConstAccessor> shell_at;
  if (shell) shell_at.emplace(shell->getConstAccessor());
  // No value nearer zero than a thousandth of a voxel: a vertex nearer a grid point than that would
  // be within a float's step (STL, 3MF) of its neighbours on the other edges there.
  const double least = 1e-3 * h;
  const auto value = [&](const openvdb::Coord& p) {
    double v = field_at.getValue(p);
    if (shell_at) v = std::min(v, static_cast<double>(shell_at->getValue(p)) - thick);
    v = std::max(v, -h * (p.z() + 0.5));  // z >= 0
    // Inside on the first layer above the plane: as deep as the plane makes it, so that every
    // vertex between that layer and the one below is at z = 0 exactly, none a hair above it.
    if (p.z() == 0 && v < 0.0) v = -0.5 * h;
    return std::abs(v) < least ? (v < 0.0 ? -least : least) : v;
  };

  std::unordered_map<std::uint64_t, int> on_edge;
  constexpr std::int64_t offset = 1 << 19;
  const auto key = [&](const openvdb::Coord& p, int direction) {
    return (static_cast<std::uint64_t>(p.x() + offset) << 43) | (static_cast<std::uint64_t>(p.y() + offset) << 23) |
           (static_cast<std::uint64_t>(p.z() + offset) << 3) | static_cast<std::uint64_t>(direction);
  };
  // The grid's points, each moved across the plane by a thousandth of a voxel at most, the same
  // way on every run: a level surface crosses the voxels in whole rows of points on one line, and
  // the simplifier's collapses onto such a line leave faces of no area. So little keeps every
  // tetrahedron the right way out, so the surface stays closed, manifold and embedded, and every
  // layer at its height (the plane's vertices at z = 0).
  const auto lattice = [h](const openvdb::Coord& p) {
    std::uint64_t bits = (static_cast<std::uint64_t>(p.x() + offset) * 0x9e3779b97f4a7c15ull) ^
                         (static_cast<std::uint64_t>(p.y() + offset) * 0xc2b2ae3d27d4eb4full) ^
                         (static_cast<std::uint64_t>(p.z() + offset) * 0x165667b19e3779f9ull);
    bits ^= bits >> 29, bits *= 0xbf58476d1ce4e5b9ull, bits ^= bits >> 32;
    const double dx = 1e-3 * (static_cast<double>(bits & 0xffff) / 32767.5 - 1.0);
    const double dy = 1e-3 * (static_cast<double>((bits >> 16) & 0xffff) / 32767.5 - 1.0);
    return Eigen::Vector3d(h * (p.x() + dx), h * (p.y() + dy), h * (p.z() + 0.5));
  };
  const auto vertex = [&](const openvdb::Coord& p, double vp, const openvdb::Coord& q, double vq) {
    const bool p_first = p < q;
    const openvdb::Coord& low = p_first ? p : q;
    const openvdb::Coord d = (p_first ? q : p) - low;
    const auto [found, added] = on_edge.try_emplace(key(low, d.x() | d.y() << 1 | d.z() << 2), static_cast<int>(points.size()));
    if (added) {
      const double v_low = p_first ? vp : vq, v_high = p_first ? vq : vp;
      const double t = v_low / (v_low - v_high);
      const Eigen::Vector3d a = lattice(low), b = lattice(low + d);
      points.push_back(a + t * (b - a));
    }
    return found->second;
  };
  const double voxels = static_cast<double>(cells.activeVoxelCount());
  on_edge.reserve(static_cast<size_t>(voxels / 2));

  long long visited = 0;
  for (auto voxel = cells.cbeginValueOn(); voxel; ++voxel) {
    if ((++visited & 0xffff) == 0) step("meshing", visited / voxels);
    const openvdb::Coord base = voxel.getCoord();
    if (base.z() < -1) continue;  // wholly below the plane
    std::array<openvdb::Coord, 8> corner;
    std::array<double, 8> v;
    bool inside = false, outside = false;
    for (int c = 0; c < 8; ++c) {
      corner[c] = base.offsetBy(c & 1, (c >> 1) & 1, (c >> 2) & 1);
      v[c] = value(corner[c]);
      (v[c] < 0.0 ? inside : outside) = true;
    }
    if (!inside || !outside) continue;
    for (const auto& tet : kTets) {
      std::array<int, 4> in{}, out{};
      int n_in = 0, n_out = 0;
      for (const int c : tet) (v[c] < 0.0 ? in[n_in++] : out[n_out++]) = c;
      if (n_in == 0 || n_out == 0) continue;
      Eigen::Vector3d in_centre = Eigen::Vector3d::Zero(), out_centre = Eigen::Vector3d::Zero();
      for (int k = 0; k < n_in; ++k) in_centre += Eigen::Vector3d(corner[in[k]].x(), corner[in[k]].y(), corner[in[k]].z());
      for (int k = 0; k < n_out; ++k) out_centre += Eigen::Vector3d(corner[out[k]].x(), corner[out[k]].y(), corner[out[k]].z());
      const Eigen::Vector3d outward = out_centre / n_out - in_centre / n_in;
      const auto emit = [&](int a, int b, int c) {
        // The faces on the plane give way to the plate; what bounds them stays, at z = 0 exactly.
        if (points[a].z() == 0.0 && points[b].z() == 0.0 && points[c].z() == 0.0) return;
        const Eigen::Vector3d normal = (points[b] - points[a]).cross(points[c] - points[a]);
        if (normal.dot(outward) < 0.0) std::swap(b, c);
        faces.emplace_back(a, b, c);
      };
      const auto cut = [&](int a, int b) { return vertex(corner[a], v[a], corner[b], v[b]); };
      if (n_in == 1 || n_out == 1) {
        const int apex = n_in == 1 ? in[0] : out[0];
        const std::array<int, 4>& others = n_in == 1 ? out : in;
        emit(cut(apex, others[0]), cut(apex, others[1]), cut(apex, others[2]));
      } else {
        // Two and two: the quad in0–out0, in0–out1, in1–out1, in1–out0, split along its shorter diagonal.
        const int q0 = cut(in[0], out[0]), q1 = cut(in[0], out[1]), q2 = cut(in[1], out[1]), q3 = cut(in[1], out[0]);
        if ((points[q0] - points[q2]).squaredNorm() <= (points[q1] - points[q3]).squaredNorm())
          emit(q0, q1, q2), emit(q0, q2, q3);
        else
          emit(q0, q1, q3), emit(q1, q2, q3);
      }
    }
  }
  step("meshing", 1.0);
}

// Where the solid touches the plane from above, along an edge of faces kept on both sides or at a
// vertex that bounds none of the faces left out, it would touch the plate: such an edge gets a
// midpoint and such a vertex is lifted, by `lift`. Afterwards every edge on the plane is the border.
void open_at_plane(std::vector<Eigen::Vector3d>& points, Triangles& faces, double lift) {
  struct OnPlane {
    std::uint64_t edge;  // a << 32 | b, as its face runs it
    int face, corner;
  };
  std::vector<OnPlane> on_plane;
  for (int f = 0; f < static_cast<int>(faces.size()); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = faces[f][k], b = faces[f][(k + 1) % 3];
      if (points[a].z() == 0.0 && points[b].z() == 0.0)
        on_plane.push_back({static_cast<std::uint64_t>(a) << 32 | static_cast<std::uint32_t>(b), f, k});
    }
  std::sort(on_plane.begin(), on_plane.end(), [](const OnPlane& x, const OnPlane& y) { return x.edge < y.edge; });
  const auto has = [&](std::uint64_t edge) {
    const auto found = std::lower_bound(on_plane.begin(), on_plane.end(), edge,
                                        [](const OnPlane& x, std::uint64_t e) { return x.edge < e; });
    return found != on_plane.end() && found->edge == edge;
  };
  std::vector<std::uint8_t> bounding(points.size(), 0);
  std::map<std::pair<int, int>, int> midpoint;
  for (const OnPlane& e : on_plane) {
    const int a = static_cast<int>(e.edge >> 32), b = static_cast<int>(e.edge & 0xffffffffu);
    if (!has(static_cast<std::uint64_t>(b) << 32 | static_cast<std::uint32_t>(a))) {
      bounding[a] = bounding[b] = 1;
      continue;
    }
    // Kept on both sides: split, each face into two (a face has at most one such edge: three
    // vertices on the plane would have left it out).
    const auto [found, added] = midpoint.try_emplace({std::min(a, b), std::max(a, b)}, static_cast<int>(points.size()));
    if (added) {
      Eigen::Vector3d m = 0.5 * (points[a] + points[b]);
      m.z() = lift;
      points.push_back(m);
    }
    const int c = faces[e.face][(e.corner + 2) % 3];
    faces[e.face] = Eigen::Vector3i(a, found->second, c);
    faces.emplace_back(found->second, b, c);
  }
  for (size_t v = 0; v < bounding.size(); ++v)
    if (points[v].z() == 0.0 && !bounding[v]) points[v].z() = lift;
}

// Where the border passes through a vertex twice (two parts of the footprint meeting at a point),
// the plate's faces there would pinch the solid: each fan of faces around it gets a vertex of its
// own, moved `shift` in the plane towards that fan, so the footprints no longer touch.
void unpinch(std::vector<Eigen::Vector3d>& points, Triangles& faces, double shift) {
  std::vector<std::uint8_t> leaving(points.size(), 0);  // border edges that start at each vertex, up to 2
  for (const auto& [a, b] : edges_on_plane(points, faces)) leaving[a] = static_cast<std::uint8_t>(std::min(2, leaving[a] + 1));
  std::unordered_map<int, std::vector<int>> around;
  for (int f = 0; f < static_cast<int>(faces.size()); ++f)
    for (int k = 0; k < 3; ++k)
      if (leaving[faces[f][k]] > 1) around[faces[f][k]].push_back(f);
  for (const auto& [v, incident] : around) {
    // Fans: faces around v joined across the edges from v they share.
    DisjointSets fans(static_cast<int>(incident.size()));
    std::unordered_map<int, int> by_neighbour;
    for (int i = 0; i < static_cast<int>(incident.size()); ++i)
      for (int k = 0; k < 3; ++k) {
        const int w = faces[incident[i]][k];
        if (w == v) continue;
        const auto [found, added] = by_neighbour.emplace(w, i);
        if (!added) fans.join(found->second, i);
      }
    std::map<int, std::pair<Eigen::Vector3d, int>> towards;  // each fan's corners' sum, count
    for (int i = 0; i < static_cast<int>(incident.size()); ++i)
      for (int k = 0; k < 3; ++k) {
        auto& [sum, count] = towards[fans.root(i)];
        if (count == 0) sum.setZero();
        sum += points[faces[incident[i]][k]], ++count;
      }
    const Eigen::Vector3d at = points[v];
    bool first = true;  // the first fan keeps v itself: no vertex is left without a face
    for (auto& [fan, direction] : towards) {
      Eigen::Vector3d away = direction.first / direction.second - at;
      away.z() = 0.0;
      if (first) {
        points[v] = at + shift * away.normalized();
        first = false;
        continue;
      }
      points.push_back(at + shift * away.normalized());
      const int copy = static_cast<int>(points.size()) - 1;
      for (int i = 0; i < static_cast<int>(incident.size()); ++i)
        if (fans.root(i) == fan)
          for (int k = 0; k < 3; ++k)
            if (faces[incident[i]][k] == v) faces[incident[i]][k] = copy;
    }
  }
}

}  // namespace

KeptSurface kept_surface(const Mesh& relief_mm, double resolution_mm, const StepFn& step, const SolidCheck& check) {
  static std::once_flag initialised;
  std::call_once(initialised, [] { openvdb::initialize(); });
  KeptSurface out;
  // Voxels of the resolution: half of it measured no closer to the relief (the simplification's
  // tolerance dominates) and made four times the faces to collapse.
  const double h = resolution_mm, thick = 0.5 * resolution_mm;
  out.voxel_mm = h;
  if (!(relief_mm.vertices.col(2).maxCoeff() > 0.0))
    throw InputError("nothing of the relief is above the plane: there is no solid to build");

  step("volume", 0.0);
  Soup soup = cut_below(relief_mm, -1.5 * h);
  const int relief_faces = static_cast<int>(soup.faces.size());
  out.holes_closed = close_boundaries(soup);
  openvdb::math::Transform::Ptr transform = openvdb::math::Transform::createLinearTransform(h);
  transform->postTranslate(openvdb::Vec3d(0.0, 0.0, 0.5 * h));
  std::vector<int> all(soup.faces.size());
  for (size_t f = 0; f < all.size(); ++f) all[f] = static_cast<int>(f);
  const Grid::Ptr field = distance_field(soup, all, *transform, h, 0, 3.0f, step_range(step, 0.0, 0.17), "volume");

  // Thin parts: faces with the outside on both sides a resolution away.
  step("thin parts", 0.17);
  std::vector<int> thin;
  {
    openvdb::tools::GridSampler<Grid, openvdb::tools::BoxSampler> sample(*field);
    for (int f = 0; f < relief_faces; ++f) {
      const Eigen::Vector3i& t = soup.faces[f];
      const Eigen::Vector3d a = soup.points[t[0]], b = soup.points[t[1]], c = soup.points[t[2]];
      const Eigen::Vector3d cross = (b - a).cross(c - a);
      const double area2 = cross.norm();
      if (!(area2 > 0.0)) continue;
      const Eigen::Vector3d centre = (a + b + c) / 3.0, offset = 0.9 * resolution_mm * cross / area2;
      const auto at = [&](const Eigen::Vector3d& p) { return sample.wsSample(openvdb::Vec3d(p.x(), p.y(), p.z())); };
      if (at(centre + offset) > 0.0f && at(centre - offset) > 0.0f && centre.z() > 0.0) {
        thin.push_back(f);
        out.thin_area_mm2 += 0.5 * area2;
      }
    }
    out.thin_faces = static_cast<int>(thin.size());
  }
  // Thickened, a thin part's voxels cover both its sides: more faces than the estimate before
  // the volume could know of, and the meshing and simplifying are most of the memory.
  if (check && !thin.empty()) check(estimate_kept_solid(area_above_plane(relief_mm), resolution_mm, out.thin_area_mm2));
  Grid::Ptr shell;
  if (!thin.empty())
    shell = distance_field(soup, thin, *transform, h, openvdb::tools::UNSIGNED_DISTANCE_FIELD,
                           static_cast<float>(thick / h + 2.0), step_range(step, 0.17, 0.18), "thin parts");
  soup = {};

  openvdb::MaskGrid cells(false);
  cells.topologyUnion(*field);
  if (shell) cells.topologyUnion(*shell);
  cells.tree().voxelizeActiveTiles();
  out.active_voxels = static_cast<long long>(cells.activeVoxelCount());

  std::vector<Eigen::Vector3d> points;
  Triangles faces;
  march(*field, shell.get(), cells, h, thick, points, faces, step_range(step, 0.18, 0.33));
  step("opening the plane", 0.33);
  open_at_plane(points, faces, 0.01 * h);
  drop_specks(points, faces, 0.5 * h);
  if (faces.empty()) throw InputError("nothing of the relief is above the plane: there is no solid to build");
  // Unpinched before the simplification, which needs a manifold (no vertex two fans share).
  unpinch(points, faces, 0.01 * h);
  out.faces_voxelized = static_cast<long long>(faces.size());
  // The level set rounds the highest point off by up to a voxel: the heights scaled back (the
  // plane stays where it is) put the top at the relief's. Before the simplification, whose
  // checks then see the coordinates the solid keeps: scaled after them, two faces that touched
  // within a rounding could cross by one (DamagedHelmet at 120 mm).
  // The highest points are put at the relief's top exactly, which the scale alone may miss by a
  // rounding: plate_solid then has nothing to scale again.
  double highest = 0.0;
  for (const Eigen::Vector3d& p : points) highest = std::max(highest, p.z());
  const double wanted = relief_mm.vertices.col(2).maxCoeff();
  out.top_scale = wanted / highest;
  for (Eigen::Vector3d& p : points) p.z() = p.z() == highest ? wanted : p.z() * out.top_scale;
  out.lean = simplify_within(points, faces, 0.25 * resolution_mm, h, step_range(step, 0.42, 1.0));
  out.surface = {vertices_from_rows(points), faces_from_rows(faces)};
  return out;
}

Mesh kept_top(const KeptSurface& kept, const std::vector<std::uint8_t>& cells, const std::vector<double>& x,
              const std::vector<double>& y) {
  const int cx = static_cast<int>(x.size()) - 1, cy = static_cast<int>(y.size()) - 1;
  const auto in_plate = [&](double px, double py) {
    if (!(px > x.front() && px < x.back() && py > y.front() && py < y.back())) return false;
    const int i = static_cast<int>(std::upper_bound(x.begin(), x.end(), px) - x.begin()) - 1;
    const int j = static_cast<int>(std::upper_bound(y.begin(), y.end(), py) - y.begin()) - 1;
    return cells[static_cast<size_t>(std::min(j, cy - 1)) * cx + std::min(i, cx - 1)] != 0;
  };
  const Mesh& surface = kept.surface;
  // The plane's points: where the kept surface meets it, then the outline's corners.
  std::vector<Eigen::Vector2d> points;
  std::vector<int> surface_vertex;
  std::unordered_map<int, int> local;
  const auto point_of = [&](int v) {
    const auto [found, added] = local.emplace(v, static_cast<int>(points.size()));
    if (added) {
      const double px = surface.vertices(v, 0), py = surface.vertices(v, 1), reach = kept.voxel_mm;
      if (!(in_plate(px - reach, py - reach) && in_plate(px + reach, py - reach) && in_plate(px - reach, py + reach) &&
            in_plate(px + reach, py + reach)))
        throw InputError("the relief reaches the plate's edge, where its undercuts cannot be kept: raise the margin "
                         "(--margin-mm), or fill them (--undercuts fill)");
      points.emplace_back(px, py);
      surface_vertex.push_back(v);
    }
    return found->second;
  };
  // The edges that bounded the faces left out, where the plane takes over, as the kept faces run along them.
  std::vector<std::array<int, 2>> edges;
  for (const auto& [a, b] : boundary_edges(surface.faces)) edges.push_back({point_of(a), point_of(b)});
  const int first_corner = static_cast<int>(points.size());
  for (const Loop& loop : cell_outline(cells, x, y)) {
    const int start = static_cast<int>(points.size());
    for (const Eigen::Vector2d& corner : loop) points.push_back(corner);
    for (int k = start; k < static_cast<int>(points.size()); ++k)
      edges.push_back({k, k + 1 < static_cast<int>(points.size()) ? k + 1 : start});
  }
  const Eigen::Index n = surface.vertices.rows();
  Vertices vertices(n + static_cast<Eigen::Index>(points.size()) - first_corner, 3);
  vertices.topRows(n) = surface.vertices;
  for (int k = first_corner; k < static_cast<int>(points.size()); ++k)
    vertices.row(n + k - first_corner) << points[k].x(), points[k].y(), 0.0;
  const auto index = [&](int p) { return p < first_corner ? surface_vertex[p] : static_cast<int>(n) + p - first_corner; };
  std::vector<Eigen::Vector3i> faces;
  for (Eigen::Index f = 0; f < surface.faces.rows(); ++f) faces.emplace_back(surface.faces.row(f).transpose());
  for (const Eigen::Vector3i& t : triangulate_region(points, edges)) faces.emplace_back(index(t[0]), index(t[1]), index(t[2]));
  return {vertices, faces_from_rows(faces)};
}

}  // namespace rilievo
