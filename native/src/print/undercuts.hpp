#pragma once
// The relief kept as it is, undercuts and all: its solid above the plane as a narrow-band level
// set (OpenVDB), meshed by marching tetrahedra. What the plate builder fuses with the plate.
#include "print/lean_surface.hpp"
#include "print/solid_plate.hpp"

#include <rilievo/mesh.hpp>
#include <rilievo/resources.hpp>

#include <array>
#include <vector>

namespace rilievo {

struct KeptSurface {
  // The relief's solid above the plane z = 0, its surface closed everywhere but on the plane:
  // the faces it had there are left out, and the edges that bounded them lie at z = 0 exactly.
  // Outward, manifold, no vertex where two footprints meet, every vertex at z >= 0; simplified
  // within a quarter of the resolution.
  Mesh surface;
  long long faces_voxelized = 0;  // before the simplification
  LeanFigures lean;               // the simplification's own
  double voxel_mm = 0.0;
  long long active_voxels = 0;
  int thin_faces = 0;        // faces of the relief in parts thinner than the resolution: thickened
  double thin_area_mm2 = 0.0;
  int holes_closed = 0;      // boundary loops of the relief closed before the sign was taken
  double top_scale = 1.0;    // the heights' scale that put the level set's top at the relief's
};

// The relief (millimetres, relief frame) at `resolution_mm`: voxels of that, parts thinner
// than it thickened to it. `step` hears its steps (volume, thin parts, meshing, simplifying) as
// fractions of it; `check`, when there are thin parts, the estimate with them before the meshing.
// Throws InputError when nothing of the relief is above the plane.
KeptSurface kept_surface(const Mesh& relief_mm, double resolution_mm, const StepFn& step, const SolidCheck& check = {});

// The kept surface and the plane around it inside the plate's `outline` (cell_outline of
// `cells` on the samples x, y): one surface facing up whose boundary is the outline, ready for
// close_with_plate. Throws InputError when the kept surface reaches past the outline.
Mesh kept_top(const KeptSurface& kept, const std::vector<std::uint8_t>& cells, const std::vector<double>& x,
              const std::vector<double>& y);

}  // namespace rilievo
