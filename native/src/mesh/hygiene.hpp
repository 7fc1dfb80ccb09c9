#pragma once
// The input's mesh, inspected before the pipeline: what it holds that a clean manifold would not,
// counted for the report. The welded surface is what is inspected for edges and fans,
// so seams that only repeat vertices do not count as holes.
#include "mesh/weld.hpp"

#include <rilievo/relief.hpp>

namespace rilievo {

// `welded` is the input's welded surface (weld.hpp).
MeshHygiene inspect_mesh(const Mesh& input, const Mesh& welded);

}  // namespace rilievo
