#pragma once
// What kept arrays hold, in bytes, for ReliefSolver::memory_bytes(): a dense array's entries, a
// vector's capacity, a sparse matrix's values, indices and column starts.
#include <Eigen/Core>
#include <Eigen/SparseCore>

#include <vector>

namespace rilievo {

template <typename Derived>
double bytes_of(const Eigen::PlainObjectBase<Derived>& array) {
  return static_cast<double>(array.size()) * sizeof(typename Derived::Scalar);
}

template <typename T>
double bytes_of(const std::vector<T>& values) {
  return static_cast<double>(values.capacity()) * sizeof(T);
}

inline double bytes_of(const std::vector<bool>& bits) { return static_cast<double>(bits.capacity()) / 8.0; }

template <typename Scalar, int Options, typename Index>
double bytes_of(const Eigen::SparseMatrix<Scalar, Options, Index>& matrix) {
  return static_cast<double>(matrix.data().allocatedSize()) * (sizeof(Scalar) + sizeof(Index)) +
         static_cast<double>(matrix.outerSize() + 1) * sizeof(Index);
}

}  // namespace rilievo
