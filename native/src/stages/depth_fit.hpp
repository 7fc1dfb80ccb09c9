#pragma once
// The compression whose relief rises to a given height: a search on re-solves. Used by every run
// (α sets the relief's depth to what `compress` gives at that α, whatever the attachment does)
// and by the exact depths of Ready to make.
#include <rilievo/params.hpp>

#include <functional>
#include <vector>

namespace rilievo {

struct DepthSearchParams {
  double tolerance = 0.01;  // relative: a height within this of the target ends the search
  int max_solves = 5;       // steps at most (and one more to return to the best of them)
  double max_compression = max_depth_fit_compression;  // the largest compression tried
};

struct DepthSample {
  double compression = 0.0;
  double height = 0.0;  // of the relief solved at that compression
};

struct DepthSearch {
  double compression = 0.0;  // the last one solved at
  double height = 0.0;       // its relief's height above the plane
  int solves = 0;            // re-solves it took
  std::vector<DepthSample> samples;  // the start's and every re-solve's, in the order solved
};

// Regula falsi with the Illinois step on f(c) = height(c) − target inside a bracket that falls
// back to bisection; before the bracket closes, a proportional step (the height is nearly
// proportional to the compression). `height(c)` re-solves at compression c and returns the
// relief's height; `start` and `start_height` are the solve already made. Height grows with the
// compression, though not strictly (the active set changes): the search stops at the tolerance,
// after max_solves, or when the largest compression still falls short, and ends solved at the
// compression whose height came nearest.
DepthSearch search_compression(const std::function<double(double)>& height, double start, double start_height,
                               double target, const DepthSearchParams& params);

// Where an earlier search's samples put `target`: linear between the first two of them, in order
// of compression, whose heights bracket it (the plane, height 0 at compression 0, is one), and in
// proportion to the highest beyond them all. A later search at another target starts there
// rather than from scratch.
double predict_compression(std::vector<DepthSample> samples, double target);

}  // namespace rilievo
