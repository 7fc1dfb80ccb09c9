#include "mesh/topology.hpp"

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <unordered_set>

namespace rilievo {

bool Adjacency::adjacent(int a, int b) const {
  return std::find(begin(a), end(a), b) != end(a);
}

// Each vertex's neighbours gathered into its own row, then sorted and made unique row by row:
// rows are short, so this is much faster than sorting all edges at once.
Adjacency vertex_adjacency(int vertex_count, const Faces& faces) {
  std::vector<int> start(static_cast<size_t>(vertex_count) + 1, 0);
  const auto each_edge = [&](auto&& use) {
    for (Eigen::Index f = 0; f < faces.rows(); ++f)
      for (int k = 0; k < 3; ++k) {
        const int a = faces(f, k), b = faces(f, (k + 1) % 3);
        if (a != b) use(a, b), use(b, a);
      }
  };
  each_edge([&](int a, int) { ++start[a + 1]; });
  for (int v = 0; v < vertex_count; ++v) start[v + 1] += start[v];
  std::vector<int> gathered(static_cast<size_t>(start[vertex_count]));
  std::vector<int> fill(start.begin(), start.end() - 1);
  each_edge([&](int a, int b) { gathered[fill[a]++] = b; });

  Adjacency adjacency;
  adjacency.offsets.assign(static_cast<size_t>(vertex_count) + 1, 0);
  adjacency.neighbors.reserve(gathered.size() / 2);
  for (int v = 0; v < vertex_count; ++v) {
    int* row = gathered.data() + start[v];
    int* row_end = gathered.data() + start[v + 1];
    std::sort(row, row_end);
    adjacency.neighbors.insert(adjacency.neighbors.end(), row, std::unique(row, row_end));
    adjacency.offsets[v + 1] = static_cast<int>(adjacency.neighbors.size());
  }
  return adjacency;
}

DisjointSets::DisjointSets(int n) : parent_(static_cast<size_t>(n)) { std::iota(parent_.begin(), parent_.end(), 0); }

int DisjointSets::root(int k) {
  while (parent_[k] != k) k = parent_[k] = parent_[parent_[k]];
  return k;
}

void DisjointSets::join(int a, int b) {
  const int ra = root(a), rb = root(b);
  if (ra != rb) parent_[std::max(ra, rb)] = std::min(ra, rb);
}

namespace {

// Labels the sets that hold a member, in the order of their smallest member.
PartLabels labels_of(DisjointSets& sets, const std::vector<bool>& member) {
  PartLabels labels;
  labels.part.assign(member.size(), -1);
  for (int v = 0; v < static_cast<int>(member.size()); ++v) {
    if (!member[v]) continue;
    const int r = sets.root(v);
    labels.part[v] = r == v ? labels.count++ : labels.part[r];
  }
  return labels;
}

}  // namespace

PartLabels label_parts(int vertex_count, const Faces& faces) {
  DisjointSets sets(vertex_count);
  std::vector<bool> on_edge(static_cast<size_t>(vertex_count), false);
  for (Eigen::Index f = 0; f < faces.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = faces(f, k), b = faces(f, (k + 1) % 3);
      if (a == b) continue;
      on_edge[a] = on_edge[b] = true;
      sets.join(a, b);
    }
  return labels_of(sets, on_edge);
}

std::vector<std::array<int, 2>> boundary_edges(const Faces& faces) {
  const auto pack = [](int a, int b) { return static_cast<std::uint64_t>(a) << 32 | static_cast<std::uint32_t>(b); };
  std::unordered_set<std::uint64_t> half_edges;
  half_edges.reserve(3 * static_cast<size_t>(faces.rows()));
  for (Eigen::Index f = 0; f < faces.rows(); ++f)
    for (int k = 0; k < 3; ++k) half_edges.insert(pack(faces(f, k), faces(f, (k + 1) % 3)));
  std::vector<std::array<int, 2>> boundary;
  for (Eigen::Index f = 0; f < faces.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = faces(f, k), b = faces(f, (k + 1) % 3);
      if (!half_edges.count(pack(b, a))) boundary.push_back({a, b});
    }
  return boundary;
}

std::vector<int> sorted_unique(std::vector<int> indices) {
  std::sort(indices.begin(), indices.end());
  indices.erase(std::unique(indices.begin(), indices.end()), indices.end());
  return indices;
}

}  // namespace rilievo
