// Stage 4: harmonic handle targets (targets.hpp).
#include "stages/targets.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

namespace rilievo {
namespace {

// A point set with a role per point: attaching points carry δd = −z.
struct HandleScene {
  Vertices positions;
  std::vector<int> back, attaching;
};

// Movement a linear function of x and y, given to the boundary as depth z = −movement.
double linear_movement(double x, double y) { return 0.3 + 1.7 * x - 0.9 * y; }

// Rows of `columns` points, `spacing` apart; rows are offset by half a spacing and
// spacing·√3/2 apart when `triangular`, so every triangle is equilateral.
HandleScene lattice(int columns, int rows, double spacing, bool triangular) {
  HandleScene scene;
  scene.positions.resize(columns * rows, 3);
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < columns; ++i) {
      const int v = j * columns + i;
      const double x = spacing * (i + (triangular && j % 2 ? 0.5 : 0.0));
      const double y = spacing * j * (triangular ? std::sqrt(3.0) / 2.0 : 1.0);
      const bool boundary = i == 0 || j == 0 || i == columns - 1 || j == rows - 1;
      // Interior depths are arbitrary: only the attaching points' depths drive the result.
      scene.positions.row(v) << x, y, boundary ? -linear_movement(x, y) : 0.37 * std::sin(11.0 * v);
      (boundary ? scene.attaching : scene.back).push_back(v);
    }
  return scene;
}

void expect_linear_reproduced(const HandleScene& scene, double tolerance) {
  const Eigen::VectorXd movement = harmonic_movements(scene.positions, scene.back, scene.attaching);
  ASSERT_EQ(movement.size(), static_cast<Eigen::Index>(scene.back.size()));
  for (size_t k = 0; k < scene.back.size(); ++k) {
    const int v = scene.back[k];
    EXPECT_NEAR(movement[k], linear_movement(scene.positions(v, 0), scene.positions(v, 1)), tolerance)
        << "handle " << v;
  }
}

TEST(StageTargets, TriangularLatticeReproducesLinearMovement) {
  expect_linear_reproduced(lattice(9, 9, 0.05, true), 1e-9);
}

TEST(StageTargets, SquareGridReproducesLinearMovement) {
  // Each square's corners are co-circular: whichever diagonal Delaunay picks has cotangent weight 0.
  expect_linear_reproduced(lattice(8, 7, 0.05, false), 1e-9);
}

TEST(StageTargets, OrderOfHandlesDoesNotMatter) {
  HandleScene scene = lattice(7, 7, 0.1, true);
  const Eigen::VectorXd forward = harmonic_movements(scene.positions, scene.back, scene.attaching);
  std::vector<int> reversed(scene.back.rbegin(), scene.back.rend());
  const Eigen::VectorXd backward = harmonic_movements(scene.positions, reversed, scene.attaching);
  for (size_t k = 0; k < reversed.size(); ++k)
    EXPECT_NEAR(backward[static_cast<Eigen::Index>(k)], forward[static_cast<Eigen::Index>(reversed.size() - 1 - k)], 1e-12);
}

TEST(StageTargets, MaximumPrinciple) {
  // Harmonic values lie within the range of the fixed ones.
  HandleScene scene = lattice(8, 8, 0.1, true);
  for (size_t k = 0; k < scene.attaching.size(); ++k) scene.positions(scene.attaching[k], 2) = std::cos(3.0 * k);
  const Eigen::VectorXd movement = harmonic_movements(scene.positions, scene.back, scene.attaching);
  double low = INFINITY, high = -INFINITY;
  for (const int v : scene.attaching) {
    low = std::min(low, -scene.positions(v, 2));
    high = std::max(high, -scene.positions(v, 2));
  }
  EXPECT_GE(movement.minCoeff(), low - 1e-12);
  EXPECT_LE(movement.maxCoeff(), high + 1e-12);
}

TEST(StageTargets, NoAttachingPointMeansNoMovement) {
  const HandleScene scene = lattice(5, 5, 0.1, true);
  std::vector<int> all(scene.back);
  all.insert(all.end(), scene.attaching.begin(), scene.attaching.end());
  const Eigen::VectorXd movement = harmonic_movements(scene.positions, all, {});
  ASSERT_EQ(movement.size(), static_cast<Eigen::Index>(all.size()));
  EXPECT_EQ(movement.cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(harmonic_movements(scene.positions, {}, scene.attaching).size(), 0);
}

// On a line, harmonic means linear in arc length: the movement at s is 0.2 − 0.8·s/length,
// the ends carrying 0.2 and −0.6. `point(s)` places the handle at arc length s in [0, 1].
void expect_line_interpolation(const std::function<Eigen::Vector2d(double)>& point, double tolerance) {
  const std::vector<double> arc = {0.0, 1.0 / 16, 2.0 / 16, 5.0 / 16, 9.0 / 16, 14.0 / 16, 1.0};
  Vertices positions(static_cast<Eigen::Index>(arc.size()), 3);
  for (size_t k = 0; k < arc.size(); ++k) {
    const Eigen::Vector2d p = point(arc[k]);
    positions.row(static_cast<Eigen::Index>(k)) << p.x(), p.y(), 0.5;
  }
  positions(0, 2) = -0.2;
  positions(6, 2) = 0.6;
  const std::vector<int> back = {3, 1, 5, 2, 4};
  const Eigen::VectorXd movement = harmonic_movements(positions, back, {0, 6});
  for (size_t k = 0; k < back.size(); ++k)
    EXPECT_NEAR(movement[static_cast<Eigen::Index>(k)], 0.2 - 0.8 * arc[back[k]], tolerance) << "handle " << back[k];
}

TEST(StageTargets, CollinearHandlesOnAnAxis) {
  expect_line_interpolation([](double s) { return Eigen::Vector2d(0.3 + s, -0.2); }, 1e-9);
}

TEST(StageTargets, CollinearHandlesOnADiagonal) {
  // Direction (3, 4) with binary-exact coordinates (s is a multiple of 1/16): exactly collinear.
  expect_line_interpolation([](double s) { return Eigen::Vector2d(0.25 + 0.75 * s, -0.125 + s); }, 1e-9);
}

// Shows a core defect (see the report): on the same line, but with coordinates that floating
// point rounds off it by 1e-17, the movements are rounding noise instead of the line's
// interpolation.
TEST(StageTargets, CollinearHandlesUpToRounding) {
  const Eigen::Vector2d start(0.2, -0.1), direction(0.6, 0.8);
  expect_line_interpolation([&](double s) { return Eigen::Vector2d(start + s * direction); }, 1e-6);
}

TEST(StageTargets, CoincidentHandlesShareAMovement) {
  HandleScene scene = lattice(6, 6, 0.1, true);
  // Two more back handles stacked on interior handle 14, at other depths.
  const int stacked = 14;
  ASSERT_TRUE(std::find(scene.back.begin(), scene.back.end(), stacked) != scene.back.end());
  const Eigen::Index n = scene.positions.rows();
  scene.positions.conservativeResize(n + 2, 3);
  scene.positions.row(n) << scene.positions(stacked, 0), scene.positions(stacked, 1), 0.9;
  scene.positions.row(n + 1) << scene.positions(stacked, 0), scene.positions(stacked, 1), -0.4;
  std::vector<int> back = scene.back;
  back.push_back(static_cast<int>(n));
  back.push_back(static_cast<int>(n + 1));
  const Eigen::VectorXd movement = harmonic_movements(scene.positions, back, scene.attaching);
  const auto index = std::find(back.begin(), back.end(), stacked) - back.begin();
  EXPECT_EQ(movement[static_cast<Eigen::Index>(back.size()) - 2], movement[index]);
  EXPECT_EQ(movement[static_cast<Eigen::Index>(back.size()) - 1], movement[index]);
  // The extra points add no node: the others move as before.
  const Eigen::VectorXd before = harmonic_movements(scene.positions, scene.back, scene.attaching);
  EXPECT_LT((movement.head(before.size()) - before).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(StageTargets, BackHandleOnAnAttachingPointTakesItsMovement) {
  HandleScene scene = lattice(5, 5, 0.1, true);
  const int anchor = scene.attaching[3];
  const Eigen::Index n = scene.positions.rows();
  scene.positions.conservativeResize(n + 1, 3);
  scene.positions.row(n) << scene.positions(anchor, 0), scene.positions(anchor, 1), 0.8;
  std::vector<int> back = scene.back;
  back.push_back(static_cast<int>(n));
  const Eigen::VectorXd movement = harmonic_movements(scene.positions, back, scene.attaching);
  EXPECT_DOUBLE_EQ(movement[movement.size() - 1], -scene.positions(anchor, 2));
}

TEST(StageTargets, CoincidentAttachingPointsAverage) {
  // Two attaching points at one place with movements 1 and 3 (their node carries the mean, 2),
  // another at distance 1 with movement 0: the back handle midway on the line moves by 1.
  Vertices positions(4, 3);
  positions << 0.0, 0.0, -1.0,
               0.0, 0.0, -3.0,
               1.0, 0.0, 0.0,
               0.5, 0.0, 0.25;
  const Eigen::VectorXd movement = harmonic_movements(positions, {3}, {0, 1, 2});
  EXPECT_NEAR(movement[0], 1.0, 1e-12);
}

}  // namespace
}  // namespace rilievo
