#include "stages/attach.hpp"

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
  const double t = params.t.value_or(paper_attach_threshold);
  std::vector<int> near_plane;
  for (const int v : back_handles) {
    const double normalized = range > 0.0 ? (positions(v, 2) - low) / range : 0.0;
    if (normalized <= t) near_plane.push_back(v);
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
  sets.attaching = sorted_unique(std::move(sets.attaching));
  for (const int v : back_handles)
    if (!std::binary_search(sets.attaching.begin(), sets.attaching.end(), v)) sets.back.push_back(v);
  return sets;
}

std::vector<int> fallback_attaching(const Vertices& positions, const std::vector<int>& part, int part_count,
                                    const std::vector<std::uint8_t>& back_visible,
                                    const std::vector<std::uint8_t>& front_visible, const std::vector<int>& attaching,
                                    const std::vector<int>& taken, const AttachParams& params) {
  std::vector<int> count(static_cast<size_t>(part_count), 0);
  for (const int v : attaching)
    if (part[v] >= 0) ++count[part[v]];
  std::vector<std::vector<int>> back(static_cast<size_t>(part_count)), unseen(static_cast<size_t>(part_count));
  std::vector<bool> has_back(static_cast<size_t>(part_count), false);
  for (size_t v = 0; v < part.size(); ++v) {
    if (part[v] < 0) continue;
    if (back_visible[v]) has_back[part[v]] = true;
    if (count[part[v]] >= params.minimum_per_part || std::binary_search(taken.begin(), taken.end(), static_cast<int>(v)))
      continue;
    if (back_visible[v]) back[part[v]].push_back(static_cast<int>(v));
    else if (!front_visible[v]) unseen[part[v]].push_back(static_cast<int>(v));
  }

  std::vector<int> added;
  for (int p = 0; p < part_count; ++p) {
    std::vector<int>& candidates = back[p];
    if (!has_back[p] || count[p] >= params.minimum_per_part) continue;
    // The paper's rule on the part's back vertices by their distance to the plane: normalized
    // distance at most t, then the highest and the lowest of as few groups along x as give the
    // points missing (two for four): the fewest points that hold the piece, top and bottom.
    Vertices by_distance(static_cast<Eigen::Index>(candidates.size()), 3);
    for (size_t k = 0; k < candidates.size(); ++k) {
      by_distance.row(static_cast<Eigen::Index>(k)) = positions.row(candidates[k]);
      by_distance(static_cast<Eigen::Index>(k), 2) = std::abs(positions(candidates[k], 2));
    }
    std::vector<int> all(candidates.size());
    for (size_t k = 0; k < all.size(); ++k) all[k] = static_cast<int>(k);
    AttachParams few = params;
    few.groups = std::max(1, (params.minimum_per_part - count[p] + 1) / 2);
    std::vector<int> chosen;
    for (const int k : select_attaching(by_distance, all, few).attaching) chosen.push_back(candidates[k]);
    std::vector<int> local(candidates.size());
    for (size_t k = 0; k < local.size(); ++k) local[k] = static_cast<int>(k);
    const auto distance = [&](int k) { return std::abs(positions(candidates[k], 2)); };
    // Still short (a small part): the nearest to the plane of the rest, then of its vertices
    // that no viewer sees from the front either (what is seen is not pinned onto the plane).
    std::sort(local.begin(), local.end(), [&](int a, int b) { return distance(a) < distance(b); });
    std::vector<int> rest;
    for (const int k : local) rest.push_back(candidates[k]);
    std::vector<int> hidden = unseen[p];
    std::sort(hidden.begin(), hidden.end(),
              [&](int a, int b) { return std::abs(positions(a, 2)) < std::abs(positions(b, 2)); });
    rest.insert(rest.end(), hidden.begin(), hidden.end());
    for (const int v : rest) {
      if (count[p] + static_cast<int>(chosen.size()) >= params.minimum_per_part) break;
      if (std::find(chosen.begin(), chosen.end(), v) == chosen.end()) chosen.push_back(v);
    }
    added.insert(added.end(), chosen.begin(), chosen.end());
  }
  std::sort(added.begin(), added.end());
  return added;
}

PieceCounts attach_every_piece(const Vertices& positions, const PartLabels& pieces, const Visibility& visibility,
                               const std::vector<int>& back_handles, const AttachParams& params, HandleSets& handles) {
  std::vector<int> attaching = handles.attaching;
  const std::vector<int> added = fallback_attaching(positions, pieces.part, pieces.count, visibility.from_back,
                                                    visibility.from_front, handles.attaching,
                                                    sorted_unique(back_handles), params);
  attaching.insert(attaching.end(), added.begin(), added.end());
  handles.attaching = sorted_unique(std::move(attaching));

  std::vector<bool> seen_from_back(static_cast<size_t>(pieces.count), false);
  std::vector<int> attached(static_cast<size_t>(pieces.count), 0);
  for (size_t v = 0; v < pieces.part.size(); ++v)
    if (pieces.part[v] >= 0 && visibility.from_back[v]) seen_from_back[pieces.part[v]] = true;
  for (const int v : handles.attaching)
    if (pieces.part[v] >= 0) ++attached[pieces.part[v]];
  PieceCounts counts;
  counts.pieces = pieces.count;
  for (int p = 0; p < pieces.count; ++p)
    if (seen_from_back[p]) {
      ++counts.seen_from_back;
      if (attached[p] < params.minimum_per_part) ++counts.short_of_minimum;
    }
  return counts;
}

}  // namespace rilievo
