#include "topology.hpp"

#include <algorithm>

namespace rilievo {

bool Adjacency::adjacent(int a, int b) const {
  return std::find(begin(a), end(a), b) != end(a);
}

Adjacency vertex_adjacency(int vertex_count, const Faces& faces) {
  std::vector<std::pair<int, int>> edges;
  edges.reserve(static_cast<size_t>(faces.rows()) * 6);
  for (Eigen::Index f = 0; f < faces.rows(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const int a = faces(f, k), b = faces(f, (k + 1) % 3);
      if (a == b) continue;
      edges.emplace_back(a, b);
      edges.emplace_back(b, a);
    }
  }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());

  Adjacency adjacency;
  adjacency.offsets.assign(vertex_count + 1, 0);
  for (const auto& [a, b] : edges) ++adjacency.offsets[a + 1];
  for (int v = 0; v < vertex_count; ++v) adjacency.offsets[v + 1] += adjacency.offsets[v];
  adjacency.neighbors.resize(edges.size());
  for (size_t e = 0; e < edges.size(); ++e) adjacency.neighbors[e] = edges[e].second;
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

}  // namespace rilievo
