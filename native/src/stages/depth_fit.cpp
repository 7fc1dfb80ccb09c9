#include "stages/depth_fit.hpp"

#include <algorithm>
#include <cmath>
#include <optional>

namespace rilievo {

DepthSearch search_compression(const std::function<double(double)>& height, double start, double start_height,
                               double target, const DepthSearchParams& params) {
  DepthSearch search{start, start_height, 0, {{start, start_height}}};
  double c = start, f = start_height - target;
  double low = 0.0, f_low = -target, high = params.max_compression;
  std::optional<double> f_high;
  int kept_side = 0;  // which end the last step replaced: −1 low, +1 high
  double best_c = c, best_f = f;
  while (search.solves < params.max_solves && std::abs(f) > params.tolerance * target) {
    const double c_below = low, f_below = f_low;  // the last solve below the target, or the plane
    if (f < 0.0) {
      if (c >= params.max_compression) break;  // the most it may give
      low = c, f_low = f;
      if (kept_side == -1 && f_high) *f_high *= 0.5;
      kept_side = -1;
    } else {
      high = c, f_high = f;
      if (kept_side == 1) f_low *= 0.5;
      kept_side = 1;
    }
    // Before the bracket closes, every solve fell short: the secant through the last two of them
    // (the plane first), as the height is nearly affine in the compression, with an offset that
    // makes a step in proportion far too short (a blob of 164k vertices: 94 %, 94.0 %, 94.3 % of
    // the height at compressions 1.07, 1.14, 1.21).
    const double slope = (f - f_below) / (c - c_below);
    double next = f_high ? low - f_low * (high - low) / (*f_high - f_low)
                         : std::min(params.max_compression, slope > 0.0 ? c - f / slope : params.max_compression);
    if (!(next > low && (next < high || (!f_high && next == params.max_compression)))) next = 0.5 * (low + high);
    c = next;
    f = height(c) - target;
    ++search.solves;
    search.samples.push_back({c, f + target});
    if (std::abs(f) < std::abs(best_f)) best_c = c, best_f = f;
  }
  // Where the active set makes the height jump, the last step may be farther than an earlier one.
  if (best_c != c) {
    f = height(best_c) - target;
    ++search.solves;
    search.samples.push_back({best_c, f + target});
    c = best_c;
  }
  search.compression = c;
  search.height = f + target;
  return search;
}

double predict_compression(std::vector<DepthSample> samples, double target) {
  samples.push_back({0.0, 0.0});
  std::sort(samples.begin(), samples.end(), [](const DepthSample& a, const DepthSample& b) { return a.compression < b.compression; });
  for (size_t k = 0; k + 1 < samples.size(); ++k) {
    const DepthSample &low = samples[k], &high = samples[k + 1];
    if (low.height <= target && target <= high.height && high.height > low.height)
      return low.compression + (target - low.height) * (high.compression - low.compression) / (high.height - low.height);
  }
  const DepthSample& highest = *std::max_element(
      samples.begin(), samples.end(), [](const DepthSample& a, const DepthSample& b) { return a.height < b.height; });
  return highest.height > 0.0 ? highest.compression * target / highest.height : 0.0;
}

}  // namespace rilievo
