#pragma once
// Vertex adjacency and part labels: the combinatorial facts every stage shares.
#include <rilievo/mesh.hpp>

#include <vector>

namespace rilievo {

// Compressed rows: the neighbours of vertex v are neighbors[offsets[v] .. offsets[v + 1]).
struct Adjacency {
  std::vector<int> offsets;
  std::vector<int> neighbors;

  int degree(int v) const { return offsets[v + 1] - offsets[v]; }
  const int* begin(int v) const { return neighbors.data() + offsets[v]; }
  const int* end(int v) const { return neighbors.data() + offsets[v + 1]; }
  bool adjacent(int a, int b) const;
};

Adjacency vertex_adjacency(int vertex_count, const Faces& faces);

// Labels 0..count-1 by flood fill over edges. Vertices on no edge (unreferenced ones) belong
// to no part: their label is −1 and they are not counted.
struct PartLabels {
  std::vector<int> part;
  int count = 0;
};

PartLabels label_parts(const Adjacency& adjacency);
// The same labels, from the faces alone (no adjacency needed).
PartLabels label_parts(int vertex_count, const Faces& faces);

}  // namespace rilievo
