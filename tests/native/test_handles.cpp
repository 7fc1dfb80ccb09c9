// Stages 2 and 3: back handles and attaching points (back_handles.hpp, attach.hpp).
#include "stages/attach.hpp"
#include "stages/back_handles.hpp"
#include "stages/constraints.hpp"
#include "stages/locate.hpp"
#include "mesh/operators.hpp"
#include "mesh/topology.hpp"

#include <rilievo/shapes.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <random>
#include <set>
#include <vector>

namespace rilievo {
namespace {

// The stage inputs the pipeline computes for a located mesh.
struct Located {
  Mesh mesh;
  Vertices normals;
  Eigen::VectorXd curvature;
  Visibility visibility;
};

Located prepare(const Mesh& mesh) {
  Located located{mesh, vertex_normals(mesh.vertices, mesh.faces), {}, {}};
  located.curvature = mean_curvature(mesh.vertices, cotangent_stiffness(mesh.vertices, mesh.faces),
                                     lumped_mass(mesh.vertices, mesh.faces), located.normals);
  const double edge = mean_edge_length(mesh.vertices, mesh.faces);
  located.visibility =
      compute_visibility(mesh.vertices, mesh.faces, visibility_resolution(edge), visibility_tolerance(edge));
  return located;
}

std::vector<int> candidates_of(const Located& located, const BackHandleParams& params = {}) {
  return back_handle_candidates(located.mesh.vertices, located.normals, located.curvature,
                                located.visibility.from_back, params);
}

// A sphere one normalized unit across, wholly in front of the plane (z from 0.02 to 1.02).
const Eigen::Vector3d kCentre(0.0, 0.0, 0.52);
constexpr double kRadius = 0.5;

Mesh front_sphere() { return shapes::ellipsoid(5, Eigen::Vector3d::Constant(kRadius), kCentre); }

double angle_to_minus_z_deg(const Eigen::Vector3d& direction) {
  return std::acos(std::clamp(-direction.normalized().z(), -1.0, 1.0)) * 180.0 / M_PI;
}

TEST(StageBackHandles, CandidatesFormTheCapAroundTheBackPole) {
  const Located located = prepare(front_sphere());
  const BackHandleParams params;
  const std::vector<int> candidates = candidates_of(located, params);
  ASSERT_FALSE(candidates.empty());
  EXPECT_TRUE(std::is_sorted(candidates.begin(), candidates.end()));
  std::set<int> chosen(candidates.begin(), candidates.end());
  for (const int v : candidates) {
    EXPECT_LE(angle_to_minus_z_deg(located.normals.row(v)), params.theta_deg + 1e-9) << "vertex " << v;
    const Eigen::Vector3d radial = located.mesh.vertices.row(v).transpose() - kCentre;
    EXPECT_LE(angle_to_minus_z_deg(radial), params.theta_deg + 1.0) << "vertex " << v;
  }
  // Everything well inside the cap qualifies: seen from the back, convex, nothing behind the plane.
  int inside = 0;
  for (Eigen::Index v = 0; v < located.mesh.vertices.rows(); ++v) {
    if (angle_to_minus_z_deg(located.normals.row(v)) < params.theta_deg - 1.0) {
      EXPECT_TRUE(chosen.count(static_cast<int>(v))) << "vertex " << v << " inside the cap";
      ++inside;
    }
  }
  EXPECT_GT(inside, 20);
}

TEST(StageBackHandles, WiderAngleGivesMoreCandidates) {
  const Located located = prepare(front_sphere());
  BackHandleParams narrow, wide;
  narrow.theta_deg = 5.0;
  wide.theta_deg = 20.0;
  const std::vector<int> few = candidates_of(located, narrow), many = candidates_of(located, wide);
  EXPECT_TRUE(std::includes(many.begin(), many.end(), few.begin(), few.end()));
  EXPECT_GT(many.size(), few.size());
}

TEST(StageBackHandles, ConcaveVerticesAreNoCandidates) {
  // The same sphere turned inside out: its bottom faces −z but is concave.
  Located located = prepare(front_sphere());
  located.curvature = -located.curvature;
  EXPECT_TRUE(candidates_of(located).empty());
}

TEST(StageBackHandles, VerticesHiddenFromTheBackAreNoCandidates) {
  Located located = prepare(front_sphere());
  std::fill(located.visibility.from_back.begin(), located.visibility.from_back.end(), 0);
  EXPECT_TRUE(candidates_of(located).empty());
}

TEST(StageBackHandles, KeepAwayFromVerticesBehindThePlane) {
  const Mesh big = front_sphere();
  // A small ball behind the plane, beside the cap (so it does not hide the cap from the back)
  // and closer than v_d to part of it.
  const Mesh small = shapes::ellipsoid(3, Eigen::Vector3d::Constant(0.03), {0.13, 0.0, -0.04});
  const Mesh scene = join_meshes({big, small});
  const Located alone = prepare(big), together = prepare(scene);
  const BackHandleParams params;
  const std::vector<int> lone = candidates_of(alone, params), near = candidates_of(together, params);

  const auto distance_behind = [&](int v) {
    double nearest = INFINITY;
    for (Eigen::Index w = 0; w < scene.vertices.rows(); ++w)
      if (scene.vertices(w, 2) < 0.0) nearest = std::min(nearest, (scene.vertices.row(w) - scene.vertices.row(v)).norm());
    return nearest;
  };
  std::vector<int> expected;
  int excluded = 0;
  for (const int v : lone) {
    if (distance_behind(v) > params.vd) expected.push_back(v);
    else ++excluded;
  }
  EXPECT_GT(excluded, 0);        // the ball does reach the cap...
  EXPECT_FALSE(expected.empty());  // ...but not all of it
  EXPECT_EQ(near, expected);
  for (const int v : near) EXPECT_GT(distance_behind(v), params.vd);
}

TEST(StageBackHandles, ClusterKeepsOnePerVoxelNearestItsCentre) {
  const Located located = prepare(front_sphere());
  BackHandleParams params;
  params.theta_deg = 25.0;  // a wider cap spreads candidates over many voxels
  const std::vector<int> candidates = candidates_of(located, params);
  const Vertices& positions = located.mesh.vertices;
  const std::vector<int> handles = cluster_in_voxels(positions, candidates, params.grid);

  // Voxels of side 1/N from the mesh's minimum corner.
  const Eigen::Vector3d origin = positions.colwise().minCoeff().transpose();
  const double cell = 1.0 / params.grid;
  const auto voxel_of = [&](int v) {
    const Eigen::Vector3d p = positions.row(v).transpose() - origin;
    return std::array<int, 3>{static_cast<int>(std::floor(p.x() / cell)), static_cast<int>(std::floor(p.y() / cell)),
                              static_cast<int>(std::floor(p.z() / cell))};
  };
  const auto centre_distance = [&](int v) {
    const std::array<int, 3> c = voxel_of(v);
    const Eigen::Vector3d centre = origin + cell * Eigen::Vector3d(c[0] + 0.5, c[1] + 0.5, c[2] + 0.5);
    return (positions.row(v).transpose() - centre).norm();
  };

  std::map<std::array<int, 3>, std::vector<int>> by_voxel;
  for (const int v : candidates) by_voxel[voxel_of(v)].push_back(v);
  EXPECT_GT(by_voxel.size(), 4u);
  EXPECT_EQ(handles.size(), by_voxel.size());  // one per non-empty voxel
  EXPECT_TRUE(std::is_sorted(handles.begin(), handles.end()));
  std::set<std::array<int, 3>> seen;
  for (const int h : handles) {
    EXPECT_TRUE(std::binary_search(candidates.begin(), candidates.end(), h));
    EXPECT_TRUE(seen.insert(voxel_of(h)).second) << "two handles in one voxel";
    for (const int other : by_voxel[voxel_of(h)]) EXPECT_LE(centre_distance(h), centre_distance(other));
  }
}

TEST(StageBackHandles, ClusterHandMadePoints) {
  // The mesh spans the unit cube from the origin; voxels are 0.1 wide.
  Vertices positions(6, 3);
  positions << 0.0, 0.0, 0.0,
               1.0, 1.0, 1.0,
               0.01, 0.01, 0.01,   // voxel (0,0,0), far from its centre (0.05, 0.05, 0.05)
               0.06, 0.04, 0.05,   // voxel (0,0,0), near its centre
               0.52, 0.31, 0.07,   // voxel (5,3,0), alone
               0.04, 0.06, 0.052;  // voxel (0,0,0), a hair farther from the centre than 3
  const std::vector<int> handles = cluster_in_voxels(positions, {2, 3, 4, 5}, 10);
  EXPECT_EQ(handles, (std::vector<int>{3, 4}));
}

HandleSets attach(const Vertices& positions, const std::vector<int>& handles, double t, int groups) {
  AttachParams params;
  params.t = t;
  params.groups = groups;
  return select_attaching(positions, handles, params);
}

// Depths 0..1 (already normalized), x from 0 to 1 in two groups split at x = 0.5.
Vertices hand_made_handles() {
  Vertices positions(9, 3);
  positions << 0.0, 0.0, 0.0,    // 0: group 0, depth 0
               0.1, 0.5, 0.2,    // 1: group 0, highest
               0.2, -0.3, 0.4,   // 2: group 0, lowest
               0.3, 0.1, 1.0,    // 3: too deep
               0.6, 0.2, 0.1,    // 4: group 1, neither
               0.8, 0.9, 0.3,    // 5: group 1, highest
               1.0, -0.5, 0.45,  // 6: group 1, lowest
               0.45, 0.0, 0.8,   // 7: too deep
               5.0, 5.0, -3.0;   // 8: not a back handle, ignored
  return positions;
}

TEST(StageAttach, ThresholdGroupsTopAndBottom) {
  const HandleSets sets = attach(hand_made_handles(), {0, 1, 2, 3, 4, 5, 6, 7}, 0.5, 2);
  EXPECT_EQ(sets.attaching, (std::vector<int>{1, 2, 5, 6}));
  EXPECT_EQ(sets.back, (std::vector<int>{0, 3, 4, 7}));
  EXPECT_TRUE(sets.connection.empty());
}

TEST(StageAttach, DepthIsNormalizedOverTheHandles) {
  // The same handles lifted and stretched in depth: only normalized depth counts.
  Vertices positions = hand_made_handles();
  positions.col(2) = 3.0 * positions.col(2).array() + 0.7;
  const HandleSets sets = attach(positions, {0, 1, 2, 3, 4, 5, 6, 7}, 0.5, 2);
  EXPECT_EQ(sets.attaching, (std::vector<int>{1, 2, 5, 6}));
}

TEST(StageAttach, ZeroThresholdKeepsOnlyTheShallowest) {
  Vertices positions = hand_made_handles();
  const HandleSets one = attach(positions, {0, 1, 2, 3, 4, 5, 6, 7}, 0.0, 2);
  EXPECT_EQ(one.attaching, (std::vector<int>{0}));
  positions(5, 2) = 0.0;  // a second handle at the least depth
  const HandleSets two = attach(positions, {0, 1, 2, 3, 4, 5, 6, 7}, 0.0, 2);
  EXPECT_EQ(two.attaching, (std::vector<int>{0, 5}));
}

TEST(StageAttach, OneGroupKeepsTheExtremes) {
  const HandleSets sets = attach(hand_made_handles(), {0, 1, 2, 3, 4, 5, 6, 7}, 1.0, 1);
  EXPECT_EQ(sets.attaching, (std::vector<int>{5, 6}));  // max y = 0.9, min y = −0.5 over all
}

TEST(StageAttach, EmptyInputGivesEmptySets) {
  const HandleSets sets = attach(hand_made_handles(), {}, 0.7, 10);
  EXPECT_TRUE(sets.attaching.empty());
  EXPECT_TRUE(sets.back.empty());
}

TEST(StageAttach, PartitionOfTheHandles) {
  std::mt19937 random(11);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int trial = 0; trial < 40; ++trial) {
    const int n = 5 + trial * 3;
    Vertices positions(n, 3);
    for (int v = 0; v < n; ++v) positions.row(v) << unit(random), unit(random), unit(random);
    std::vector<int> handles;
    for (int v = 0; v < n; ++v)
      if (unit(random) < 0.7) handles.push_back(v);
    if (handles.empty()) continue;
    const double t = unit(random);
    const int groups = 1 + trial % 12;
    const HandleSets sets = attach(positions, handles, t, groups);

    std::vector<int> all(sets.attaching);
    all.insert(all.end(), sets.back.begin(), sets.back.end());
    std::sort(all.begin(), all.end());
    EXPECT_EQ(all, handles) << "trial " << trial;  // union is the input, no index twice
    EXPECT_FALSE(sets.attaching.empty());
    EXPECT_LE(sets.attaching.size(), static_cast<size_t>(2 * groups));

    double low = INFINITY, high = -INFINITY;
    for (const int v : handles) {
      low = std::min(low, positions(v, 2));
      high = std::max(high, positions(v, 2));
    }
    for (const int v : sets.attaching) EXPECT_LE((positions(v, 2) - low) / (high - low), t + 1e-12);
  }
}


// Back handles on a unit square held at four corners: every handle moves back by 0.2 (the corners'
// movement), so those 0.1 in front of the plane are sent 0.1 behind it; vertex 5 touches handle 4
// and is seen by the viewer, vertex 8 touches 5 and handle 7, vertex 6 touches nothing.
TEST(StageConstraints, WhatTouchesASeenVertexIsNotSentBehindThePlane) {
  Vertices positions(9, 3);
  positions << 0, 0, 0.2, 1, 0, 0.2, 0, 1, 0.2, 1, 1, 0.2,  // attaching points
      0.5, 0.5, 0.1,                                         // 4: back handle
      0.5, 0.5, 0.1,                                         // 5: seen, touching 4
      0.3, 0.6, 0.1,                                         // 6: back handle
      0.7, 0.4, 0.1,                                         // 7: back handle
      0.7, 0.4, 0.1;                                         // 8: touching 7 and 5
  HandleSets handles;
  handles.attaching = {0, 1, 2, 3};
  handles.back = {4, 6, 7};
  SurfaceFacts facts;
  facts.pieces = {std::vector<int>(9, 0), 1};
  facts.input_parts = facts.pieces;
  facts.on_input_face.assign(9, true);
  Visibility visibility{std::vector<std::uint8_t>(9, 1), std::vector<std::uint8_t>(9, 0)};
  visibility.from_back[5] = 0, visibility.from_front[5] = 1;
  const auto target_of = [](const Constraints& constraints, int v) {
    const auto at = std::lower_bound(constraints.vertices.begin(), constraints.vertices.end(), v);
    EXPECT_TRUE(at != constraints.vertices.end() && *at == v) << v;
    return constraints.depths[at - constraints.vertices.begin()];
  };
  const Constraints apart = handle_constraints(positions, handles, facts, {}, std::nullopt, visibility, Method::Paper);
  for (const int v : handles.back) EXPECT_NEAR(target_of(apart, v), -0.1, 1e-12) << v;
  const Constraints touching =
      handle_constraints(positions, handles, facts, {{4, 5}, {5, 4}, {5, 8}, {7, 8}}, std::nullopt, visibility, Method::Paper);
  EXPECT_EQ(target_of(touching, 4), 0.0);
  EXPECT_EQ(target_of(touching, 7), 0.0);  // through vertex 8
  EXPECT_NEAR(target_of(touching, 6), -0.1, 1e-12);
  for (const int v : handles.attaching) EXPECT_EQ(target_of(touching, v), 0.0);
}

}  // namespace
}  // namespace rilievo
