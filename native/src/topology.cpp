#include "topology.hpp"

#include <algorithm>
#include <numeric>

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

PartLabels label_parts(const Adjacency& adjacency) {
  const int n = static_cast<int>(adjacency.offsets.size()) - 1;
  PartLabels labels;
  labels.part.assign(n, -1);
  std::vector<int> stack;
  for (int seed = 0; seed < n; ++seed) {
    if (labels.part[seed] >= 0 || adjacency.degree(seed) == 0) continue;
    const int id = labels.count++;
    labels.part[seed] = id;
    stack.push_back(seed);
    while (!stack.empty()) {
      const int v = stack.back();
      stack.pop_back();
      for (const int* w = adjacency.begin(v); w != adjacency.end(v); ++w) {
        if (labels.part[*w] < 0) {
          labels.part[*w] = id;
          stack.push_back(*w);
        }
      }
    }
  }
  return labels;
}

PartLabels label_parts(int vertex_count, const Faces& faces) {
  std::vector<int> parent(static_cast<size_t>(vertex_count));
  std::iota(parent.begin(), parent.end(), 0);
  const auto root = [&](int v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  std::vector<bool> on_edge(static_cast<size_t>(vertex_count), false);
  for (Eigen::Index f = 0; f < faces.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = faces(f, k), b = faces(f, (k + 1) % 3);
      if (a == b) continue;
      on_edge[a] = on_edge[b] = true;
      const int ra = root(a), rb = root(b);
      // The smaller index becomes the root, so a part's label follows its first vertex, as the
      // flood fill's does.
      if (ra != rb) parent[std::max(ra, rb)] = std::min(ra, rb);
    }
  PartLabels labels;
  labels.part.assign(static_cast<size_t>(vertex_count), -1);
  for (int v = 0; v < vertex_count; ++v) {
    if (!on_edge[v]) continue;
    const int r = root(v);
    labels.part[v] = r == v ? labels.count++ : labels.part[r];
  }
  return labels;
}

}  // namespace rilievo
