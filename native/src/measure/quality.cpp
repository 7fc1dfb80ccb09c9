#include "measure/quality.hpp"

#include "base/memory_size.hpp"
#include "mesh/raster.hpp"
#include "mesh/topology.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <future>

namespace rilievo {

std::vector<Eigen::Vector3f> normal_map(const Vertices& positions, const Faces& faces,
                                        const Vertices& vertex_normals, const RasterGrid& grid) {
  const DepthBuffer buffer = rasterize(positions, faces, grid, Facing::Front);
  std::vector<Eigen::Vector3f> pixels(buffer.face.size(), Eigen::Vector3f::Constant(-1.0f));
  for (int j = 0; j < grid.height; ++j) {
    for (int i = 0; i < grid.width; ++i) {
      const size_t pixel = static_cast<size_t>(j) * grid.width + i;
      const int f = buffer.face[pixel];
      if (f < 0) continue;
      const Eigen::Vector3d w = barycentric_xy(positions, faces, f, grid.x0 + (i + 0.5) * grid.pixel,
                                               grid.y0 + (j + 0.5) * grid.pixel);
      Eigen::Vector3d n = w[0] * vertex_normals.row(faces(f, 0)) + w[1] * vertex_normals.row(faces(f, 1)) +
                          w[2] * vertex_normals.row(faces(f, 2));
      if (n.norm() > 1e-12) n.normalize();
      pixels[pixel] = (0.5 * (n + Eigen::Vector3d::Ones())).cast<float>();
    }
  }
  return pixels;
}

QualityReference quality_reference(const Vertices& reference, const Faces& faces, std::vector<std::uint8_t> front_visible,
                                   std::shared_ptr<const FaceGrid> cells, const Vertices* seen) {
  if (!cells) cells = std::make_shared<const FaceGrid>(face_grid(reference, faces));
  if (front_visible.empty()) front_visible = visible_by_rays(reference, faces, ray_offset, Facing::Front, *cells);
  QualityReference made{angle_weighted_normals(reference, faces), std::move(front_visible), make_grid(reference, 512), {},
                        std::move(cells), vertex_adjacency(static_cast<int>(reference.rows()), faces)};
  made.normal_map = normal_map(reference, faces, made.normals, made.grid);
  if (seen) made.seen_normals = angle_weighted_normals(*seen, faces);
  return made;
}

double QualityReference::bytes() const {
  return bytes_of(normals) + bytes_of(seen_normals) + bytes_of(front_visible) + bytes_of(normal_map) + (cells ? cells->bytes() : 0.0) +
         bytes_of(adjacency.offsets) + bytes_of(adjacency.neighbors);
}

Quality measure_quality(const QualityInputs& in, const QualityReference& reference) {
  Quality quality;
  const Vertices relief_normals = angle_weighted_normals(in.relief, in.faces);
  const Vertices seen_relief_normals = in.seen_relief ? angle_weighted_normals(*in.seen_relief, in.faces) : Vertices();
  const Vertices& reference_normals = in.seen_relief ? reference.seen_normals : reference.normals;
  const Vertices& relief_angle_normals = in.seen_relief ? seen_relief_normals : relief_normals;
  // The two rasterizations of the relief are independent: one runs on the other core. Only the
  // viewer's side of its visibility is measured.
  auto front_visible_task =
      std::async(std::launch::async, [&] {
        return visible_by_rays(in.relief_for_rays ? *in.relief_for_rays : in.relief, in.faces, ray_offset, Facing::Front, *reference.cells);
      });
  const auto relief_map = normal_map(in.relief, in.faces, relief_normals, reference.grid);
  const std::vector<std::uint8_t> relief_front_visible = front_visible_task.get();
  const auto& reference_map = reference.normal_map;
  const Eigen::Vector3d lo = in.reference.colwise().minCoeff(), hi = in.reference.colwise().maxCoeff();
  const double cut_depth = -1e-3 * (hi - lo).norm();

  double angle_sum = 0.0;
  int visible = 0, angled = 0, kept = 0, cut = 0;
  for (Eigen::Index v = 0; v < in.reference.rows(); ++v) {
    if (!reference.front_visible[v]) continue;
    ++visible;
    // A vertex whose faces have no normal (all degenerate) has no angle to measure.
    if (reference_normals.row(v).squaredNorm() > 0.5 && relief_angle_normals.row(v).squaredNorm() > 0.5) {
      angle_sum += std::acos(std::clamp(reference_normals.row(v).dot(relief_angle_normals.row(v)), -1.0, 1.0));
      ++angled;
    }
    kept += relief_front_visible[v];
    cut += in.uncut_depth[v] < cut_depth;
  }
  if (visible > 0) {
    quality.mna_deg = angled > 0 ? angle_sum / angled * 180.0 / M_PI : 0.0;
    quality.front_visible_kept = static_cast<double>(kept) / visible;
    quality.front_cut = static_cast<double>(cut) / visible;
  }

  double squared = 0.0;
  long covered = 0;
  for (size_t p = 0; p < reference_map.size(); ++p) {
    if (reference_map[p].x() < 0.0f) continue;
    const Eigen::Vector3f relief_pixel = relief_map[p].x() < 0.0f ? Eigen::Vector3f::Zero() : relief_map[p];
    squared += (reference_map[p] - relief_pixel).cast<double>().squaredNorm() / 3.0;
    ++covered;
  }
  constexpr double psnr_cap = 100.0;  // identical maps: a finite number JSON can carry
  const double mse = covered > 0 ? squared / covered : 0.0;
  quality.normal_psnr_db = mse > 0.0 ? std::min(psnr_cap, 10.0 * std::log10(1.0 / mse)) : psnr_cap;

  const double extent = hi.z() - lo.z();
  quality.depth_ratio = extent > 0.0 ? in.relief.col(2).maxCoeff() / extent : 0.0;
  quality.spikes = count_spikes(in.relief, in.reference, reference.adjacency);
  return quality;
}

int count_spikes(const Vertices& positions, const Vertices& reference, const Adjacency& adjacency, double reach) {
  int spikes = 0;
#pragma omp parallel for schedule(static) reduction(+ : spikes)
  for (Eigen::Index v = 0; v < positions.rows(); ++v) {
    const int degree = adjacency.degree(static_cast<int>(v));
    if (degree < 3) continue;
    double edges = 0.0;
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    for (const int* w = adjacency.begin(static_cast<int>(v)); w != adjacency.end(static_cast<int>(v)); ++w) {
      edges += (reference.row(*w) - reference.row(v)).norm();
      centre += positions.row(*w).transpose();
    }
    const double limit = reach * edges / degree;
    centre /= degree;
    Eigen::Matrix3d spread = Eigen::Matrix3d::Zero();
    for (const int* w = adjacency.begin(static_cast<int>(v)); w != adjacency.end(static_cast<int>(v)); ++w) {
      const Eigen::Vector3d d = positions.row(*w).transpose() - centre;
      spread += d * d.transpose();
    }
    // The plane's normal: the direction the neighbours spread least along.
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> axes(spread);
    const Eigen::Vector3d normal = axes.eigenvectors().col(0);
    if (std::abs(normal.dot(positions.row(v).transpose() - centre)) > limit) ++spikes;
  }
  return spikes;
}

double cusp_share(const SparseMatrix& stiffness, const Eigen::VectorXd& divergence, const Eigen::VectorXd& depth,
                  const std::vector<int>& fixed) {
  // Mass-weighted, |M⁻¹·r| is |r| itself.
  const Eigen::VectorXd residual = (stiffness * depth - divergence).cwiseAbs();
  const double total = residual.sum();
  if (!(total > 0.0)) return 0.0;
  double on_fixed = 0.0;
  for (const int v : fixed) on_fixed += residual[v];
  return on_fixed / total;
}

double connection_stretch(const Vertices& relief, const std::vector<std::pair<int, int>>& pairs, double epsilon) {
  double farthest = 0.0;
  for (const auto& [v, w] : pairs) farthest = std::max(farthest, (relief.row(v) - relief.row(w)).norm());
  return epsilon > 0.0 ? farthest / epsilon : 0.0;
}

}  // namespace rilievo
