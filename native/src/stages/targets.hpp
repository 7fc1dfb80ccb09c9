#pragma once
// Stage 4: handle targets [paper 3.2]. The back handles are Delaunay-triangulated in the x–y
// plane (CGAL); with the attaching points' movements fixed at δd = −d, the harmonic equation
// L·δd = 0 on that triangulation gives the other back handles' movements.
#include <rilievo/mesh.hpp>

#include <Eigen/Core>

#include <vector>

namespace rilievo {

// Movement δd of every back handle, in the order of `back` (non-attaching handles). Handles at
// the same x–y share one triangulation vertex and one movement. With no attaching point the
// movements are zero.
Eigen::VectorXd harmonic_movements(const Vertices& positions, const std::vector<int>& back,
                                   const std::vector<int>& attaching);

}  // namespace rilievo
