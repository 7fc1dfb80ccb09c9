#pragma once
// Vertices at exactly the same position become one vertex for the solve. Files often store a
// model as patches whose seams repeat their vertices (the Utah teapot does, and so do exports
// with split normals or UVs); left apart, each seam is a crack the solve can open.
#include <rilievo/mesh.hpp>

#include <vector>

namespace rilievo {

struct Welding {
  Mesh surface;                     // one vertex per position; faces that collapse are dropped
  std::vector<int> representative;  // input vertex -> surface vertex
  std::vector<int> first;           // surface vertex -> the first input vertex at its position
  int merged = 0;                   // input vertices that joined an earlier one
};

Welding weld_coincident(const Mesh& mesh);

// Leaves out of `surface` the faces so thin (an angle under 1e-5 rad, zero area included) that
// their cotangent weights would be unbounded: bounding them instead would make the stiffness
// indefinite. A vertex on such faces only is then on no face and keeps its located depth.
// Returns how many were left out.
int leave_out_slivers(Mesh& surface);

}  // namespace rilievo
