#pragma once
// The kept surface with as few faces as a tolerance allows (meshoptimizer's edge collapse, every
// result checked).
#include "base/stage.hpp"

#include <Eigen/Core>

#include <vector>

namespace rilievo {

using Triangles = std::vector<Eigen::Vector3i>;

struct LeanFigures {
  long long faces_before = 0, faces_after = 0;
  int tiles = 0;                  // tiles simplified, over both passes
  int rounds = 0;                 // the most simplifications one tile took: 1 when the first passed
  long long frozen_vertices = 0;  // vertices a failed check kept as they were, with their faces
  int tiles_restored = 0;         // tiles whose checks never passed, left as they were
};

// `faces` on `points` — a voxel surface (`voxel` wide): oriented, manifold, embedded, its border
// the edges on the plane z = 0 and the rest above it — simplified, and still all of that: every
// vertex it removes within `tolerance` of the result, the border and the faces along it as they
// were, pieces of fewer than 64 faces as they were, no point moved (the points left are renumbered
// in their order). `step` hears how far it is.
LeanFigures simplify_within(std::vector<Eigen::Vector3d>& points, Triangles& faces, double tolerance, double voxel,
                            const StepFn& step);

// Drops every connected piece of `faces` whose vertices all lie at z <= `height` (a skin on the
// plane thinner than the resolution) and renumbers the points the others use.
void drop_specks(std::vector<Eigen::Vector3d>& points, Triangles& faces, double height);

}  // namespace rilievo
