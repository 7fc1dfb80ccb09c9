#include "attachment_system.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace rilievo {

Eigen::VectorXd AttachmentSystem::rhs(const Eigen::VectorXd& divergence) const {
  return first_order ? divergence : bilaplacian_rhs(stiffness, mass, divergence, gradient_weight);
}

AttachmentSystem attachment_system(const Surface& surface, Method method, double gradient_weight) {
  AttachmentSystem system;
  system.first_order = method == Method::Laplacian;
  system.gradient_weight = gradient_weight;
  system.stiffness = cotangent_stiffness(surface.normalized, surface.faces(), surface.adjacency);
  system.mass = lumped_mass(surface.normalized, surface.faces());
  system.matrix = system.first_order ? system.stiffness : bilaplacian(system.stiffness, system.mass, gradient_weight);
  Eigen::VectorXd row_sums = Eigen::VectorXd::Zero(system.matrix.rows());
  for (Eigen::Index c = 0; c < system.matrix.outerSize(); ++c)
    for (SparseMatrix::InnerIterator it(system.matrix, c); it; ++it) row_sums[it.row()] += std::abs(it.value());
  system.norm = row_sums.size() > 0 ? row_sums.maxCoeff() : 0.0;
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

Eigen::VectorXd bilaplacian_rhs(const SparseMatrix& stiffness, const Eigen::VectorXd& mass,
                                const Eigen::VectorXd& divergence, double gradient_weight) {
  return stiffness * divergence.cwiseQuotient(mass) + gradient_weight * divergence;
}

}  // namespace rilievo
