#pragma once
// Vertex adjacency and part labels: the combinatorial facts every stage shares.
#include <rilievo/mesh.hpp>

#include <array>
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

// Disjoint sets over 0..n−1 (union by the smaller index, path halving): the one component
// labelling every stage uses.
class DisjointSets {
 public:
  explicit DisjointSets(int n);
  int root(int k);
  // Joins the sets of a and b; the smaller root becomes the root of both, so a set's root is its
  // smallest member.
  void join(int a, int b);

 private:
  std::vector<int> parent_;
};

// Labels 0..count-1 of the connected parts, in the order of their first vertex. Vertices on no
// edge (unreferenced ones) belong to no part: their label is −1 and they are not counted.
struct PartLabels {
  std::vector<int> part;
  int count = 0;
};

PartLabels label_parts(int vertex_count, const Faces& faces);

// The edges no other face runs back along, each as its face runs it (a to b), in the order of the
// faces: a surface's boundary, where a solid's walls and plate meet it.
std::vector<std::array<int, 2>> boundary_edges(const Faces& faces);

// The indices sorted, each once: how every stage keeps a vertex set.
std::vector<int> sorted_unique(std::vector<int> indices);

}  // namespace rilievo
