// The depth fit's search and the start it gives a later search (depth_fit.hpp).
#include "stages/depth_fit.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace rilievo {
namespace {

// A height that grows in proportion below 0.9 and steeply above it, as the horse's does where its
// back leaves the guard set.
double kinked(double c) { return c < 0.9 ? c : 0.9 + 0.4 * (c - 0.9); }

TEST(DepthFit, TheSearchEndsWithinItsToleranceAndKeepsItsSamples) {
  const double target = 1.05;
  int calls = 0;
  const DepthSearch search = search_compression([&](double c) { ++calls; return kinked(c); }, 0.4, kinked(0.4), target,
                                                DepthSearchParams{});
  EXPECT_LE(std::abs(search.height - target), 0.01 * target);
  EXPECT_EQ(search.solves, calls);
  ASSERT_EQ(search.samples.size(), static_cast<size_t>(calls) + 1);  // and the start's
  EXPECT_EQ(search.samples.front().compression, 0.4);
  for (const DepthSample& sample : search.samples) EXPECT_DOUBLE_EQ(sample.height, kinked(sample.compression));
}

TEST(DepthFit, ShortOfTheTargetTheSearchStepsAlongTheSecant) {
  // A height affine in the compression, with the offset a blob's attachment gives it: after the
  // first step (in proportion, the plane being the other sample) the secant through the two
  // solves lands on the target, where steps in proportion would creep towards it.
  const auto affine = [](double c) { return 0.6 + 0.3 * c; };
  const double target = 1.05;
  const DepthSearch search = search_compression(affine, 0.4, affine(0.4), target, DepthSearchParams{});
  EXPECT_EQ(search.solves, 2);
  EXPECT_NEAR(search.compression, 1.5, 1e-12);
  EXPECT_NEAR(search.height, target, 1e-12);
  // Where the height falls with the compression (the active set), the next step goes to the most
  // it may give.
  const auto falling = [](double c) { return c < 0.5 ? c : 0.35; };
  const DepthSearch fell = search_compression(falling, 0.4, falling(0.4), 0.8, DepthSearchParams{});
  EXPECT_EQ(fell.samples[2].compression, DepthSearchParams{}.max_compression);
}

TEST(DepthFit, AnotherTargetStartsWhereTheSamplesPutIt) {
  const std::vector<DepthSample> samples{{0.4, kinked(0.4)}, {1.3, kinked(1.3)}, {1.4, kinked(1.4)}};
  // Between two samples: linear between them, not in proportion to the last one.
  EXPECT_NEAR(predict_compression(samples, 0.8), 0.4 + (0.8 - 0.4) * 0.9 / (kinked(1.3) - 0.4), 1e-12);
  EXPECT_LT(std::abs(predict_compression(samples, 0.8) - 0.8), std::abs(1.4 * 0.8 / kinked(1.4) - 0.8));
  // Below them all: between the plane and the lowest.
  EXPECT_NEAR(predict_compression(samples, 0.2), 0.2, 1e-12);
  // Above them all: in proportion to the highest.
  EXPECT_NEAR(predict_compression(samples, 1.2), 1.4 * 1.2 / kinked(1.4), 1e-12);
  // A sample the active set made lower than one before it is stepped over, not divided by.
  EXPECT_NEAR(predict_compression({{0.5, 0.5}, {0.6, 0.45}, {1.0, 0.9}}, 0.7), 0.6 + 0.25 * 0.4 / 0.45, 1e-12);
}

}  // namespace
}  // namespace rilievo
