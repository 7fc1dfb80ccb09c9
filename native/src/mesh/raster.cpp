#include "mesh/raster.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace rilievo {

int RasterGrid::column(double x) const {
  return std::clamp(static_cast<int>(std::floor((x - x0) / pixel)), 0, width - 1);
}

int RasterGrid::row(double y) const {
  return std::clamp(static_cast<int>(std::floor((y - y0) / pixel)), 0, height - 1);
}

RasterGrid make_grid(const Vertices& positions, int longest_side) {
  const Eigen::Vector2d lo = positions.leftCols<2>().colwise().minCoeff();
  const Eigen::Vector2d hi = positions.leftCols<2>().colwise().maxCoeff();
  const double side = std::max({hi.x() - lo.x(), hi.y() - lo.y(), 1e-12});
  RasterGrid grid;
  grid.pixel = side / longest_side;
  grid.x0 = lo.x();
  grid.y0 = lo.y();
  grid.width = std::max(1, static_cast<int>(std::ceil((hi.x() - lo.x()) / grid.pixel)) + 1);
  grid.height = std::max(1, static_cast<int>(std::ceil((hi.y() - lo.y()) / grid.pixel)) + 1);
  return grid;
}

Eigen::Vector3d barycentric_xy(const Vertices& positions, const Faces& faces, int f, double x,
                               double y) {
  const Eigen::Vector2d a = positions.row(faces(f, 0)).head<2>();
  const Eigen::Vector2d b = positions.row(faces(f, 1)).head<2>();
  const Eigen::Vector2d c = positions.row(faces(f, 2)).head<2>();
  const double area = (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
  if (std::abs(area) < 1e-300) return Eigen::Vector3d::Constant(1.0 / 3.0);
  const Eigen::Vector2d p(x, y);
  const double wb = ((p - a).x() * (c - a).y() - (p - a).y() * (c - a).x()) / area;
  const double wc = ((b - a).x() * (p - a).y() - (b - a).y() * (p - a).x()) / area;
  return {1.0 - wb - wc, wb, wc};
}

DepthBuffer rasterize(const Vertices& positions, const Faces& faces, const RasterGrid& grid,
                      Facing facing) {
  DepthBuffer buffer;
  buffer.grid = grid;
  buffer.facing = facing;
  const double empty = facing == Facing::Front ? -std::numeric_limits<double>::infinity()
                                               : std::numeric_limits<double>::infinity();
  buffer.depth.assign(static_cast<size_t>(grid.width) * grid.height, empty);
  buffer.face.assign(buffer.depth.size(), -1);

  for (Eigen::Index f = 0; f < faces.rows(); ++f) {
    const Eigen::Vector3d a = positions.row(faces(f, 0));
    const Eigen::Vector3d b = positions.row(faces(f, 1));
    const Eigen::Vector3d c = positions.row(faces(f, 2));
    const double area = (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
    if (std::abs(area) < 1e-300) continue;  // seen edge-on: covers no pixel centre

    // Pixel centres sit at x0 + (i + 0.5)·pixel.
    const auto first = [&](double lo, double origin) {
      return std::max(0, static_cast<int>(std::ceil((lo - origin) / grid.pixel - 0.5)));
    };
    const auto last = [&](double hi, double origin, int count) {
      return std::min(count - 1, static_cast<int>(std::floor((hi - origin) / grid.pixel - 0.5)));
    };
    const int i0 = first(std::min({a.x(), b.x(), c.x()}), grid.x0);
    const int i1 = last(std::max({a.x(), b.x(), c.x()}), grid.x0, grid.width);
    const int j0 = first(std::min({a.y(), b.y(), c.y()}), grid.y0);
    const int j1 = last(std::max({a.y(), b.y(), c.y()}), grid.y0, grid.height);

    for (int j = j0; j <= j1; ++j) {
      const double y = grid.y0 + (j + 0.5) * grid.pixel;
      for (int i = i0; i <= i1; ++i) {
        const double x = grid.x0 + (i + 0.5) * grid.pixel;
        const double wb = ((x - a.x()) * (c - a).y() - (y - a.y()) * (c - a).x()) / area;
        const double wc = ((b - a).x() * (y - a.y()) - (b - a).y() * (x - a.x())) / area;
        const double wa = 1.0 - wb - wc;
        if (wa < 0.0 || wb < 0.0 || wc < 0.0) continue;
        const double z = wa * a.z() + wb * b.z() + wc * c.z();
        const size_t pixel = static_cast<size_t>(j) * grid.width + i;
        const bool nearer = facing == Facing::Front ? z > buffer.depth[pixel] : z < buffer.depth[pixel];
        if (nearer) {
          buffer.depth[pixel] = z;
          buffer.face[pixel] = static_cast<int>(f);
        }
      }
    }
  }
  return buffer;
}

std::vector<std::uint8_t> visible_vertices(const Vertices& positions, const Faces& faces,
                                           const DepthBuffer& buffer, double tolerance) {
  const Eigen::Index n = positions.rows();
  std::vector<std::uint8_t> visible(n, 1);
  const RasterGrid& grid = buffer.grid;
  constexpr double inside = -1e-9;  // barycentric slack: a vertex on a face's edge is covered
  for (Eigen::Index v = 0; v < n; ++v) {
    const double x = positions(v, 0), y = positions(v, 1), z = positions(v, 2);
    const int column = grid.column(x), row = grid.row(y);
    int tested[9];
    int count = 0;
    for (int dy = -1; dy <= 1 && visible[v]; ++dy) {
      for (int dx = -1; dx <= 1 && visible[v]; ++dx) {
        const int i = column + dx, j = row + dy;
        if (i < 0 || j < 0 || i >= grid.width || j >= grid.height) continue;
        const int f = buffer.face[static_cast<size_t>(j) * grid.width + i];
        if (f < 0 || std::find(tested, tested + count, f) != tested + count) continue;
        tested[count++] = f;
        if (faces(f, 0) == v || faces(f, 1) == v || faces(f, 2) == v) continue;
        const Eigen::Vector3d w = barycentric_xy(positions, faces, f, x, y);
        if (w.minCoeff() < inside) continue;
        const double covering_z = w[0] * positions(faces(f, 0), 2) + w[1] * positions(faces(f, 1), 2) +
                                  w[2] * positions(faces(f, 2), 2);
        const double in_front = buffer.facing == Facing::Front ? covering_z - z : z - covering_z;
        if (in_front > tolerance) visible[v] = 0;
      }
    }
  }
  return visible;
}

namespace {

// Grids of cells over the x–y bounding box, the finest with about one cell per face, each next
// one four times coarser: a face is listed in the first grid where its x–y box touches at most
// 4×4 cells, and a point tests the faces of its own cell in each grid. No face is listed more
// than 16 times, however large, and no face over a point is missed. Each cell lists its faces
// nearest the viewer first, so a query that knows how near a face must be to matter stops at the
// first one that is not: on a model of many stacked parts, a seen vertex tests the few faces
// around it rather than every one beneath.
class FaceCells {
 public:
  FaceCells(const Vertices& positions, const Faces& faces, Facing facing)
      : positions_(positions), faces_(faces), toward_viewer_(facing == Facing::Front ? 1.0 : -1.0) {
    nearest_.resize(faces.rows());
    for (Eigen::Index f = 0; f < faces.rows(); ++f) {
      double top = -std::numeric_limits<double>::infinity(), bottom = std::numeric_limits<double>::infinity();
      for (int k = 0; k < 3; ++k) {
        const double s = toward_viewer_ * positions(faces(f, k), 2);
        top = std::max(top, s), bottom = std::min(bottom, s);
      }
      // The barycentric slack lets a covering point pass its face's nearest corner by that much.
      nearest_[f] = top + 4e-9 * (top - bottom);
    }
    lo_ = positions.leftCols<2>().colwise().minCoeff();
    const Eigen::Vector2d hi = positions.leftCols<2>().colwise().maxCoeff();
    extent_ = (hi - lo_).cwiseMax(1e-12);
    const double side = std::sqrt(extent_.x() * extent_.y() / static_cast<double>(std::max<Eigen::Index>(faces.rows(), 1)));
    for (double cell = side;; cell *= 4.0) {
      const int width = std::clamp(static_cast<int>(extent_.x() / cell) + 1, 1, 1 << 14);
      const int height = std::clamp(static_cast<int>(extent_.y() / cell) + 1, 1, 1 << 14);
      grids_.push_back({width, height, extent_.x() / width, extent_.y() / height, {}, {}});
      if (width == 1 && height == 1) break;
    }
    std::vector<std::array<int, 5>> placed(static_cast<size_t>(faces.rows()));  // grid, i0, i1, j0, j1
    for (Grid& g : grids_) g.start.assign(static_cast<size_t>(g.width) * g.height + 1, 0);
    for (Eigen::Index f = 0; f < faces.rows(); ++f) {
      double x0 = positions(faces(f, 0), 0), x1 = x0, y0 = positions(faces(f, 0), 1), y1 = y0;
      for (int k = 1; k < 3; ++k) {
        x0 = std::min(x0, positions(faces(f, k), 0)), x1 = std::max(x1, positions(faces(f, k), 0));
        y0 = std::min(y0, positions(faces(f, k), 1)), y1 = std::max(y1, positions(faces(f, k), 1));
      }
      for (int level = 0; level < static_cast<int>(grids_.size()); ++level) {
        const Grid& g = grids_[level];
        const int i0 = column(g, x0), i1 = column(g, x1), j0 = row(g, y0), j1 = row(g, y1);
        if ((i1 - i0 < 4 && j1 - j0 < 4) || level + 1 == static_cast<int>(grids_.size())) {
          placed[f] = {level, i0, i1, j0, j1};
          break;
        }
      }
      Grid& g = grids_[placed[f][0]];
      for (int j = placed[f][3]; j <= placed[f][4]; ++j)
        for (int i = placed[f][1]; i <= placed[f][2]; ++i) ++g.start[static_cast<size_t>(j) * g.width + i + 1];
    }
    std::vector<std::vector<int>> filled;
    for (Grid& g : grids_) {
      for (size_t c = 1; c < g.start.size(); ++c) g.start[c] += g.start[c - 1];
      g.listed.resize(static_cast<size_t>(g.start.back()));
      filled.emplace_back(g.start.begin(), g.start.end() - 1);
    }
    for (Eigen::Index f = 0; f < faces.rows(); ++f) {
      Grid& g = grids_[placed[f][0]];
      for (int j = placed[f][3]; j <= placed[f][4]; ++j)
        for (int i = placed[f][1]; i <= placed[f][2]; ++i)
          g.listed[filled[placed[f][0]][static_cast<size_t>(j) * g.width + i]++] = static_cast<int>(f);
    }
    for (Grid& g : grids_)
      for (size_t c = 0; c + 1 < g.start.size(); ++c)
        std::sort(g.listed.begin() + g.start[c], g.listed.begin() + g.start[c + 1],
                  [&](int a, int b) { return nearest_[a] > nearest_[b] || (nearest_[a] == nearest_[b] && a < b); });
  }

  // Heights are measured towards the viewer: z from the front, −z from the back.
  double toward_viewer(double z) const { return toward_viewer_ * z; }

  // Calls visit(h, face) with the height towards the viewer at vertex v's x–y position of every
  // face over it that is not incident to it and may reach floor() (asked before each face,
  // so it may rise as faces are visited), until visit returns false.
  template <typename Floor, typename Visit>
  void over(Eigen::Index v, Floor&& floor, Visit&& visit) const {
    constexpr double inside = -1e-9;  // barycentric slack: a vertex on a face's edge is covered
    const double x = positions_(v, 0), y = positions_(v, 1);
    for (const Grid& g : grids_) {
      const size_t cell = static_cast<size_t>(row(g, y)) * g.width + column(g, x);
      for (int k = g.start[cell]; k < g.start[cell + 1]; ++k) {
        const int f = g.listed[k];
        if (nearest_[f] < floor()) break;
        if (faces_(f, 0) == v || faces_(f, 1) == v || faces_(f, 2) == v) continue;
        const Eigen::Vector2d a = positions_.row(faces_(f, 0)).head<2>(), b = positions_.row(faces_(f, 1)).head<2>(),
                              c = positions_.row(faces_(f, 2)).head<2>();
        const double twice = (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
        if (std::abs(twice) < 1e-300) continue;  // edge-on: a ray along the view passes it by
        const double wb = ((x - a.x()) * (c - a).y() - (y - a.y()) * (c - a).x()) / twice;
        const double wc = ((b - a).x() * (y - a.y()) - (b - a).y() * (x - a.x())) / twice;
        const double wa = 1.0 - wb - wc;
        if (wa < inside || wb < inside || wc < inside) continue;
        const double z = wa * positions_(faces_(f, 0), 2) + wb * positions_(faces_(f, 1), 2) + wc * positions_(faces_(f, 2), 2);
        if (!visit(toward_viewer_ * z, f)) return;
      }
    }
  }

 private:
  struct Grid {
    int width, height;
    double cell_x, cell_y;
    std::vector<int> start, listed;
  };
  int column(const Grid& g, double x) const {
    return std::clamp(static_cast<int>((x - lo_.x()) / g.cell_x), 0, g.width - 1);
  }
  int row(const Grid& g, double y) const { return std::clamp(static_cast<int>((y - lo_.y()) / g.cell_y), 0, g.height - 1); }

  const Vertices& positions_;
  const Faces& faces_;
  double toward_viewer_;
  std::vector<double> nearest_;  // per face: the most any point of it reaches towards the viewer
  Eigen::Vector2d lo_, extent_;
  std::vector<Grid> grids_;
};

std::vector<std::uint8_t> on_a_face(Eigen::Index n, const Faces& faces) {
  std::vector<std::uint8_t> on(static_cast<size_t>(n), 0);
  for (Eigen::Index f = 0; f < faces.rows(); ++f)
    for (int k = 0; k < 3; ++k) on[faces(f, k)] = 1;
  return on;
}

}  // namespace

std::vector<std::uint8_t> visible_by_rays(const Vertices& positions, const Faces& faces, double tolerance,
                                          Facing facing) {
  const Eigen::Index n = positions.rows();
  std::vector<std::uint8_t> visible = on_a_face(n, faces);
  if (n == 0 || faces.rows() == 0) return visible;
  const FaceCells cells(positions, faces, facing);
#pragma omp parallel for schedule(dynamic, 1024)
  for (Eigen::Index v = 0; v < n; ++v) {
    if (!visible[v]) continue;
    const double hidden_above = cells.toward_viewer(positions(v, 2)) + tolerance;
    cells.over(
        v, [&] { return hidden_above; },
        [&](double covering, int) {
          if (covering > hidden_above) visible[v] = 0;
          return visible[v] != 0;
        });
  }
  return visible;
}

Cover highest_cover(const Vertices& positions, const Faces& faces, const std::vector<std::uint8_t>& asked) {
  const Eigen::Index n = positions.rows();
  Cover cover{Eigen::VectorXd::Constant(n, -std::numeric_limits<double>::infinity()), std::vector<int>(n, -1)};
  if (n == 0 || faces.rows() == 0) return cover;
  const FaceCells cells(positions, faces, Facing::Front);
#pragma omp parallel for schedule(dynamic, 1024)
  for (Eigen::Index v = 0; v < n; ++v)
    if (asked[v])
      cells.over(
          v, [&] { return cover.height[v]; },
          [&](double covering, int f) {
            // Of faces at the same height (two sharing the edge over it), the one of lower index,
            // whichever grid lists it.
            if (covering > cover.height[v] || (covering == cover.height[v] && f < cover.face[v]))
              cover.height[v] = covering, cover.face[v] = f;
            return true;
          });
  return cover;
}

}  // namespace rilievo
