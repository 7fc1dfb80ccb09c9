#include "raster.hpp"

#include <algorithm>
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

}  // namespace rilievo
