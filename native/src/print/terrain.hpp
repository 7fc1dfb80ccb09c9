#pragma once
// The filled front as an adaptive height field: a Delaunay triangulation of the fewest samples
// that keeps every sample within a tolerance (greedy insertion, Garland and Heckbert 1995).
#include <rilievo/mesh.hpp>

#include <cstdint>
#include <vector>

namespace rilievo {

struct Terrain {
  Mesh top;             // facing up, its boundary the cells' outline
  int points = 0;       // the samples kept
  double error = 0.0;   // the largest height difference left between the samples and `top`
};

// The height field `height` (sample (i, j) at (x[i], y[j]), index j * x.size() + i) over the
// cells in the set (solid_plate.hpp's cell_outline), within `tolerance` of every sample in them;
// the highest sample is always kept, so the top is the relief's.
Terrain adaptive_front(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& height,
                       const std::vector<std::uint8_t>& cells, double tolerance);

}  // namespace rilievo
