#include "attach.hpp"

#include <algorithm>
#include <cmath>

namespace rilievo {

HandleSets select_attaching(const Vertices& positions, const std::vector<int>& back_handles,
                            const AttachParams& params) {
  HandleSets sets;
  if (back_handles.empty()) return sets;

  double low = positions(back_handles.front(), 2), high = low;
  for (const int v : back_handles) {
    low = std::min(low, positions(v, 2));
    high = std::max(high, positions(v, 2));
  }
  const double range = high - low;
  std::vector<int> near_plane;
  for (const int v : back_handles) {
    const double normalized = range > 0.0 ? (positions(v, 2) - low) / range : 0.0;
    if (normalized <= params.t) near_plane.push_back(v);
  }

  double x_low = positions(near_plane.front(), 0), x_high = x_low;
  for (const int v : near_plane) {
    x_low = std::min(x_low, positions(v, 0));
    x_high = std::max(x_high, positions(v, 0));
  }
  const double width = x_high - x_low;
  std::vector<int> top(params.groups, -1), bottom(params.groups, -1);
  for (const int v : near_plane) {
    const int group = width > 0.0 ? std::min(params.groups - 1, static_cast<int>(
                                                 std::floor((positions(v, 0) - x_low) / width * params.groups)))
                                  : 0;
    if (top[group] < 0 || positions(v, 1) > positions(top[group], 1)) top[group] = v;
    if (bottom[group] < 0 || positions(v, 1) < positions(bottom[group], 1)) bottom[group] = v;
  }
  for (int g = 0; g < params.groups; ++g) {
    if (top[g] >= 0) sets.attaching.push_back(top[g]);
    if (bottom[g] >= 0) sets.attaching.push_back(bottom[g]);
  }
  std::sort(sets.attaching.begin(), sets.attaching.end());
  sets.attaching.erase(std::unique(sets.attaching.begin(), sets.attaching.end()), sets.attaching.end());
  for (const int v : back_handles)
    if (!std::binary_search(sets.attaching.begin(), sets.attaching.end(), v)) sets.back.push_back(v);
  return sets;
}

}  // namespace rilievo
