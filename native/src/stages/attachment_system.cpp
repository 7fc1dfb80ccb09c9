#include "stages/attachment_system.hpp"

#include "stages/parts.hpp"

#include <algorithm>
#include <stdexcept>
#include <cmath>
#include <vector>

namespace rilievo {

namespace {

double infinity_norm(const SparseMatrix& matrix) {
  Eigen::VectorXd row_sums = Eigen::VectorXd::Zero(matrix.rows());
  for (Eigen::Index c = 0; c < matrix.outerSize(); ++c)
    for (SparseMatrix::InnerIterator it(matrix, c); it; ++it) row_sums[it.row()] += std::abs(it.value());
  return row_sums.size() > 0 ? row_sums.maxCoeff() : 0.0;
}

}  // namespace

Divergences AttachmentSystem::divergences(const Surface& surface, const FaceCorners& targets) const {
  Divergences divergences;
  divergences.plain = corner_divergence(surface.normalized, surface.faces(), targets);
  divergences.weighted = face_weight.empty() ? divergences.plain
                                             : corner_divergence(surface.normalized, surface.faces(), targets, face_weight);
  return divergences;
}

Eigen::VectorXd AttachmentSystem::rhs(const Divergences& divergences, const Eigen::VectorXd& located) const {
  Eigen::VectorXd b = first_order ? divergences.plain
                                  : Eigen::VectorXd(stiffness * divergences.plain.cwiseQuotient(mass) +
                                                    gradient_weight * divergences.weighted);
  if (!links.empty()) b += link_rhs(b.size(), links, link_weight, located);
  return b;
}

bool AttachmentSystem::set_link_weights(const std::vector<double>& weights) {
  if (weights == link_weight) return false;
  std::vector<double> change(links.size());
  for (size_t k = 0; k < links.size(); ++k) change[k] = weights[k] - link_weight[k];
  matrix += link_matrix(matrix.rows(), links, change);
  link_weight = weights;
  norm = infinity_norm(matrix);
  return true;
}

AttachmentSystem attachment_system(const Surface& surface, Method method, const SolveParams& params,
                                   const std::vector<std::uint8_t>& front_visible,
                                   std::vector<std::pair<int, int>> links) {
  AttachmentSystem system;
  system.first_order = method == Method::Laplacian;
  system.gradient_weight = params.gradient_weight;
  const Adjacency& adjacency = surface.system_adjacency();
  if (surface.intrinsic) {
    system.stiffness = surface.intrinsic->stiffness;
    system.mass = surface.intrinsic->mass;
  } else {
    system.stiffness = cotangent_stiffness(surface.normalized, surface.faces(), adjacency);
    system.mass = lumped_mass(surface.normalized, surface.faces());
  }
  if (system.first_order) {
    system.matrix = system.stiffness;
  } else {
    system.face_weight = seen_face_weights(surface.faces(), front_visible, params.hidden_weight);
    const SparseMatrix weighted = cotangent_stiffness(surface.normalized, surface.faces(), adjacency, system.face_weight);
    // The intrinsic K·M⁻¹·K need not hold an edge of the mesh the flips took away: added as matrices.
    system.matrix = surface.intrinsic ? SparseMatrix(bilaplacian(system.stiffness, system.mass, 0.0) + params.gradient_weight * weighted)
                                      : weighted_bilaplacian(system.stiffness, weighted, system.mass, params.gradient_weight);
  }
  system.diagonal = system.matrix.diagonal();
  system.links = std::move(links);
  system.link_weight.assign(system.links.size(), 0.0);
  if (!system.links.empty())  // in the pattern at weight 0, as the analysis has them
    system.matrix = SparseMatrix(system.matrix + link_matrix(system.matrix.rows(), system.links, system.link_weight));
  system.norm = infinity_norm(system.matrix);
  return system;
}

int system_rings(Method method) { return method == Method::Laplacian ? 1 : 2; }

LowerPattern ring_pattern(const Adjacency& adjacency, int rings) {
  const int n = static_cast<int>(adjacency.offsets.size()) - 1;
  // Blocks of columns gathered side by side on the cores, then joined in order.
  constexpr int block_count = 8;
  std::vector<std::vector<Eigen::Index>> block_rows(block_count);
  std::vector<Eigen::Index> column_size(static_cast<size_t>(n), 0);
#pragma omp parallel
  {
    std::vector<int> seen_by(static_cast<size_t>(n), -1);  // the column that last met each vertex
#pragma omp for schedule(static)
    for (int b = 0; b < block_count; ++b) {
      const int first_column = static_cast<int>(static_cast<long>(n) * b / block_count);
      const int end_column = static_cast<int>(static_cast<long>(n) * (b + 1) / block_count);
      std::vector<Eigen::Index>& rows = block_rows[b];
      rows.reserve(static_cast<size_t>(end_column - first_column) * (rings > 1 ? 10 : 4));  // a mesh's typical half rings
      for (int v = first_column; v < end_column; ++v) {
        if (adjacency.degree(v) == 0) continue;
        const size_t first = rows.size();
        const auto visit = [&](int w) {
          if (w >= v && seen_by[w] != v) seen_by[w] = v, rows.push_back(w);
        };
        visit(v);
        for (const int* w = adjacency.begin(v); w != adjacency.end(v); ++w) {
          visit(*w);
          if (rings > 1)
            for (const int* u = adjacency.begin(*w); u != adjacency.end(*w); ++u) visit(*u);
        }
        std::sort(rows.begin() + static_cast<long>(first), rows.end());
        column_size[v] = static_cast<Eigen::Index>(rows.size() - first);
      }
    }
  }
  LowerPattern pattern;
  pattern.size = n;
  pattern.column_start.resize(static_cast<size_t>(n) + 1, 0);
  for (int v = 0; v < n; ++v) pattern.column_start[v + 1] = pattern.column_start[v] + column_size[v];
  pattern.rows.reserve(static_cast<size_t>(pattern.column_start[n]));
  for (const auto& rows : block_rows) pattern.rows.insert(pattern.rows.end(), rows.begin(), rows.end());
  return pattern;
}

SparseMatrix bilaplacian(const SparseMatrix& stiffness, const Eigen::VectorXd& mass, double gradient_weight) {
  // K·M⁻¹·K + λ·K = K·(M⁻¹·K + λ·I): one product. M⁻¹·K scales each entry in place, where
  // Eigen's diagonal-times-sparse would copy the matrix row by row. λ·I adds into K's diagonal,
  // which every vertex on a face has; a vertex on none has no entry in K, nor in the product.
  SparseMatrix right = stiffness;
  for (Eigen::Index c = 0; c < right.outerSize(); ++c)
    for (SparseMatrix::InnerIterator it(right, c); it; ++it) {
      it.valueRef() /= mass[it.row()];
      if (it.row() == c) it.valueRef() += gradient_weight;
    }
  // The product by blocks of columns, spread over the cores: a block narrower than the matrix
  // is tall, and for a tall result Eigen's product inserts its entries sorted rather than sorting
  // them all by two transpositions.
  const Eigen::Index n = stiffness.rows();
  constexpr int block_count = 8;
  std::vector<SparseMatrix> blocks(static_cast<size_t>(block_count));
#pragma omp parallel for schedule(static)
  for (int b = 0; b < block_count; ++b) {
    const Eigen::Index first = n * b / block_count, last = n * (b + 1) / block_count;
    blocks[b] = stiffness * right.middleCols(first, last - first);
  }
  SparseMatrix product(n, n);
  Eigen::Index entries = 0;
  for (const SparseMatrix& block : blocks) entries += block.nonZeros();
  product.resizeNonZeros(entries);
  Eigen::Index offset = 0, column = 0;
  product.outerIndexPtr()[0] = 0;
  for (const SparseMatrix& block : blocks) {
    std::copy_n(block.valuePtr(), block.nonZeros(), product.valuePtr() + offset);
    std::copy_n(block.innerIndexPtr(), block.nonZeros(), product.innerIndexPtr() + offset);
    for (Eigen::Index c = 0; c < block.cols(); ++c)
      product.outerIndexPtr()[column + c + 1] = static_cast<int>(offset + block.outerIndexPtr()[c + 1]);
    offset += block.nonZeros();
    column += block.cols();
  }
  return product;
}

LowerPattern with_pairs(const LowerPattern& pattern, const std::vector<std::pair<int, int>>& pairs) {
  if (pairs.empty()) return pattern;
  std::vector<std::vector<Eigen::Index>> extra(static_cast<size_t>(pattern.size));
  for (const auto& [v, w] : pairs)
    if (v != w) extra[std::min(v, w)].push_back(std::max(v, w));
  LowerPattern merged;
  merged.size = pattern.size;
  merged.rows.reserve(pattern.rows.size() + pairs.size());
  for (Eigen::Index c = 0; c < pattern.size; ++c) {
    const size_t first = merged.rows.size();
    merged.rows.insert(merged.rows.end(), pattern.rows.begin() + pattern.column_start[c],
                       pattern.rows.begin() + pattern.column_start[c + 1]);
    if (!extra[c].empty()) {
      merged.rows.insert(merged.rows.end(), extra[c].begin(), extra[c].end());
      std::sort(merged.rows.begin() + static_cast<long>(first), merged.rows.end());
      merged.rows.erase(std::unique(merged.rows.begin() + static_cast<long>(first), merged.rows.end()), merged.rows.end());
    }
    merged.column_start.push_back(static_cast<Eigen::Index>(merged.rows.size()));
  }
  return merged;
}

SparseMatrix weighted_bilaplacian(const SparseMatrix& stiffness, const SparseMatrix& weighted_stiffness,
                                  const Eigen::VectorXd& mass, double gradient_weight) {
  // K_w's pattern is K's, which K·M⁻¹·K's holds: added in place, entry by entry, on the product's pattern.
  SparseMatrix system = bilaplacian(stiffness, mass, 0.0);
  bool missing = false;
#pragma omp parallel for schedule(static) reduction(|| : missing)
  for (Eigen::Index c = 0; c < weighted_stiffness.outerSize(); ++c) {
    const int* rows = system.innerIndexPtr() + system.outerIndexPtr()[c];
    const int* rows_end = system.innerIndexPtr() + system.outerIndexPtr()[c + 1];
    double* values = system.valuePtr() + system.outerIndexPtr()[c];
    for (SparseMatrix::InnerIterator it(weighted_stiffness, c); it; ++it) {
      const int* slot = std::lower_bound(rows, rows_end, static_cast<int>(it.row()));
      if (slot == rows_end || *slot != it.row()) {
        missing = true;
        continue;
      }
      values[slot - rows] += gradient_weight * it.value();
    }
  }
  if (missing) throw std::logic_error("the weighted stiffness has an entry the bi-Laplacian lacks");
  return system;
}

std::vector<double> seen_face_weights(const Faces& faces, const std::vector<std::uint8_t>& front_visible,
                                      double hidden) {
  std::vector<double> weights(static_cast<size_t>(faces.rows()), hidden);
  for (Eigen::Index f = 0; f < faces.rows(); ++f)
    if (front_visible[faces(f, 0)] || front_visible[faces(f, 1)] || front_visible[faces(f, 2)]) weights[f] = 1.0;
  return weights;
}

}  // namespace rilievo
