#include "mesh/raster.hpp"

#include "base/threads.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>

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

int grid_column(const FaceGrid& grid, const FaceGrid::Level& level, double x) {
  return std::clamp(static_cast<int>((x - grid.lo.x()) / level.cell_x), 0, level.width - 1);
}

int grid_row(const FaceGrid& grid, const FaceGrid::Level& level, double y) {
  return std::clamp(static_cast<int>((y - grid.lo.y()) / level.cell_y), 0, level.height - 1);
}

}  // namespace

FaceGrid face_grid(const Vertices& positions, const Faces& faces) {
  FaceGrid grid;
  grid.vertices = positions.rows();
  grid.faces = faces.rows();
  if (positions.rows() == 0) return grid;
  grid.lo = positions.leftCols<2>().colwise().minCoeff();
  const Eigen::Vector2d hi = positions.leftCols<2>().colwise().maxCoeff();
  const Eigen::Vector2d extent = (hi - grid.lo).cwiseMax(1e-12);
  const double side = std::sqrt(extent.x() * extent.y() / static_cast<double>(std::max<Eigen::Index>(faces.rows(), 1)));
  for (double cell = side;; cell *= 4.0) {
    FaceGrid::Level level;
    level.width = std::clamp(static_cast<int>(extent.x() / cell) + 1, 1, 1 << 14);
    level.height = std::clamp(static_cast<int>(extent.y() / cell) + 1, 1, 1 << 14);
    level.cell_x = extent.x() / level.width, level.cell_y = extent.y() / level.height;
    level.start.assign(static_cast<size_t>(level.width) * level.height + 1, 0);
    grid.levels.push_back(std::move(level));
    if (grid.levels.back().width == 1 && grid.levels.back().height == 1) break;
  }
  std::vector<std::array<int, 5>> placed(static_cast<size_t>(faces.rows()));  // level, i0, i1, j0, j1
  for (Eigen::Index f = 0; f < faces.rows(); ++f) {
    double x0 = positions(faces(f, 0), 0), x1 = x0, y0 = positions(faces(f, 0), 1), y1 = y0;
    for (int k = 1; k < 3; ++k) {
      x0 = std::min(x0, positions(faces(f, k), 0)), x1 = std::max(x1, positions(faces(f, k), 0));
      y0 = std::min(y0, positions(faces(f, k), 1)), y1 = std::max(y1, positions(faces(f, k), 1));
    }
    for (int index = 0; index < static_cast<int>(grid.levels.size()); ++index) {
      const FaceGrid::Level& level = grid.levels[index];
      const int i0 = grid_column(grid, level, x0), i1 = grid_column(grid, level, x1);
      const int j0 = grid_row(grid, level, y0), j1 = grid_row(grid, level, y1);
      if ((i1 - i0 < 4 && j1 - j0 < 4) || index + 1 == static_cast<int>(grid.levels.size())) {
        placed[f] = {index, i0, i1, j0, j1};
        break;
      }
    }
    FaceGrid::Level& level = grid.levels[placed[f][0]];
    for (int j = placed[f][3]; j <= placed[f][4]; ++j)
      for (int i = placed[f][1]; i <= placed[f][2]; ++i) ++level.start[static_cast<size_t>(j) * level.width + i + 1];
  }
  std::vector<std::vector<int>> filled;
  for (FaceGrid::Level& level : grid.levels) {
    for (size_t c = 1; c < level.start.size(); ++c) level.start[c] += level.start[c - 1];
    level.listed.resize(static_cast<size_t>(level.start.back()));
    filled.emplace_back(level.start.begin(), level.start.end() - 1);
  }
  for (Eigen::Index f = 0; f < faces.rows(); ++f) {
    FaceGrid::Level& level = grid.levels[placed[f][0]];
    for (int j = placed[f][3]; j <= placed[f][4]; ++j)
      for (int i = placed[f][1]; i <= placed[f][2]; ++i)
        level.listed[filled[placed[f][0]][static_cast<size_t>(j) * level.width + i]++] = static_cast<int>(f);
  }
  return grid;
}

double FaceGrid::bytes() const {
  double total = 0.0;
  for (const Level& level : levels) total += sizeof(int) * static_cast<double>(level.start.size() + level.listed.size());
  return total;
}

namespace {

// The grid's cells with their faces nearest the viewer first, for one set of depths: a query that
// knows how near a face must be to matter stops at the first one that is not, so on a model of
// many stacked parts a seen vertex tests the few faces around it rather than every one beneath.
class FaceCells {
 public:
  FaceCells(const FaceGrid& grid, const Vertices& positions, const Faces& faces, Facing facing)
      : grid_(grid), positions_(positions), faces_(faces), toward_viewer_(facing == Facing::Front ? 1.0 : -1.0) {
    if (grid.vertices != positions.rows() || grid.faces != faces.rows())
      throw std::invalid_argument("the face grid was made for another mesh");
    nearest_.resize(faces.rows());
#pragma omp parallel for schedule(static) if (faces.rows() >= parallel_from)
    for (Eigen::Index f = 0; f < faces.rows(); ++f) {
      double top = -std::numeric_limits<double>::infinity(), bottom = std::numeric_limits<double>::infinity();
      for (int k = 0; k < 3; ++k) {
        const double s = toward_viewer_ * positions(faces(f, k), 2);
        top = std::max(top, s), bottom = std::min(bottom, s);
      }
      // The barycentric slack lets a covering point pass its face's nearest corner by that much.
      nearest_[f] = top + 4e-9 * (top - bottom);
    }
    for (const FaceGrid::Level& level : grid.levels) {
      std::vector<int> listed = level.listed;
      const auto cells = static_cast<Eigen::Index>(level.start.size()) - 1;
#pragma omp parallel for schedule(dynamic, 4096) if (faces.rows() >= parallel_from)
      for (Eigen::Index c = 0; c < cells; ++c)
        std::sort(listed.begin() + level.start[c], listed.begin() + level.start[c + 1],
                  [&](int a, int b) { return nearest_[a] > nearest_[b] || (nearest_[a] == nearest_[b] && a < b); });
      by_nearness_.push_back(std::move(listed));
    }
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
    for (size_t index = 0; index < grid_.levels.size(); ++index) {
      const FaceGrid::Level& level = grid_.levels[index];
      const std::vector<int>& listed = by_nearness_[index];
      const size_t cell = static_cast<size_t>(grid_row(grid_, level, y)) * level.width + grid_column(grid_, level, x);
      for (int k = level.start[cell]; k < level.start[cell + 1]; ++k) {
        const int f = listed[k];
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
  const FaceGrid& grid_;
  const Vertices& positions_;
  const Faces& faces_;
  double toward_viewer_;
  std::vector<double> nearest_;  // per face: the most any point of it reaches towards the viewer
  std::vector<std::vector<int>> by_nearness_;  // per level, its `listed` with each cell's nearest first
};

std::vector<std::uint8_t> on_a_face(Eigen::Index n, const Faces& faces) {
  std::vector<std::uint8_t> on(static_cast<size_t>(n), 0);
  for (Eigen::Index f = 0; f < faces.rows(); ++f)
    for (int k = 0; k < 3; ++k) on[faces(f, k)] = 1;
  return on;
}

}  // namespace

std::vector<std::uint8_t> visible_by_rays(const Vertices& positions, const Faces& faces, double tolerance,
                                          Facing facing, const FaceGrid& grid) {
  const Eigen::Index n = positions.rows();
  std::vector<std::uint8_t> visible = on_a_face(n, faces);
  if (n == 0 || faces.rows() == 0) return visible;
  const FaceCells cells(grid, positions, faces, facing);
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

Cover highest_cover(const Vertices& positions, const Faces& faces, const std::vector<std::uint8_t>& asked,
                    const FaceGrid& grid) {
  const Eigen::Index n = positions.rows();
  Cover cover{Eigen::VectorXd::Constant(n, -std::numeric_limits<double>::infinity()), std::vector<int>(n, -1)};
  if (n == 0 || faces.rows() == 0) return cover;
  const FaceCells cells(grid, positions, faces, Facing::Front);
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
