#include "stages/constraints.hpp"

#include "stages/parts.hpp"
#include "stages/targets.hpp"
#include "mesh/topology.hpp"

#include <algorithm>
#include <set>
#include <string>

namespace rilievo {

namespace {

// Each vertex in one set only, attaching before back before connection.
HandleSets disjoint(const HandleSets& given) {
  HandleSets clean;
  clean.attaching = sorted_unique(given.attaching);
  std::set<int> taken(clean.attaching.begin(), clean.attaching.end());
  for (const int v : sorted_unique(given.back))
    if (taken.insert(v).second) clean.back.push_back(v);
  for (const int v : sorted_unique(given.connection))
    if (taken.insert(v).second) clean.connection.push_back(v);
  return clean;
}

// Paired connection handles are lifted together, by what the deepest visible one of their
// cluster needs, so touching parts stay touching.
void lift_clusters(std::vector<std::pair<int, double>>& targets, const std::vector<int>& connection,
                   const std::vector<std::pair<int, int>>& pairs, const Visibility& visibility, int vertex_count) {
  std::vector<int> slot(static_cast<size_t>(vertex_count), -1);  // index in targets of connection handles
  for (size_t k = 0; k < targets.size(); ++k)
    if (std::binary_search(connection.begin(), connection.end(), targets[k].first))
      slot[targets[k].first] = static_cast<int>(k);
  DisjointSets clusters(static_cast<int>(targets.size()));
  for (const auto& [v, w] : pairs)
    if (slot[v] >= 0 && slot[w] >= 0) clusters.join(slot[v], slot[w]);
  std::vector<double> lift(targets.size(), 0.0);
  for (size_t k = 0; k < targets.size(); ++k)
    if (slot[targets[k].first] >= 0 && visibility.from_front[targets[k].first]) {
      double& cluster_lift = lift[clusters.root(static_cast<int>(k))];
      cluster_lift = std::max(cluster_lift, -targets[k].second);
    }
  for (size_t k = 0; k < targets.size(); ++k)
    if (slot[targets[k].first] >= 0) targets[k].second += lift[clusters.root(static_cast<int>(k))];
}

// Per vertex: whether it touches what the viewer sees, through the connection pairs (transitively:
// a cluster of touching vertices with one seen from the front).
std::vector<bool> touching_seen(const std::vector<std::pair<int, int>>& pairs, const std::vector<std::uint8_t>& front_visible) {
  const int n = static_cast<int>(front_visible.size());
  DisjointSets clusters(n);
  for (const auto& [v, w] : pairs) clusters.join(v, w);
  std::vector<bool> seen_cluster(static_cast<size_t>(n), false), touching(static_cast<size_t>(n), false);
  for (int v = 0; v < n; ++v)
    if (front_visible[v]) seen_cluster[clusters.root(v)] = true;
  for (int v = 0; v < n; ++v) touching[v] = seen_cluster[clusters.root(v)];
  return touching;
}

}  // namespace

Constraints handle_constraints(const Vertices& compressed, const HandleSets& handles, const SurfaceFacts& facts,
                               const std::vector<std::pair<int, int>>& pairs, const std::optional<PartLabels>& linked,
                               const Visibility& visibility, Method method) {
  Constraints constraints;
  constraints.groups = linked ? *linked : facts.pieces;
  const PartLabels& groups = constraints.groups;
  // A group of linked parts that no back handle or attaching point holds would float on its
  // links: its connection handles keep the paper's interpolated targets.
  std::vector<bool> held(static_cast<size_t>(groups.count), false);
  for (const auto* set : {&handles.attaching, &handles.back})
    for (const int v : *set)
      if (groups.part[v] >= 0) held[groups.part[v]] = true;

  const Eigen::VectorXd back_movement = harmonic_movements(compressed, handles.back, handles.attaching);

  // Every back handle's movement, attaching points included: the sources for interpolation.
  std::vector<int> sources(handles.attaching);
  sources.insert(sources.end(), handles.back.begin(), handles.back.end());
  Eigen::VectorXd source_movement(static_cast<Eigen::Index>(sources.size()));
  for (size_t k = 0; k < handles.attaching.size(); ++k) source_movement[k] = -compressed(handles.attaching[k], 2);
  source_movement.tail(static_cast<Eigen::Index>(handles.back.size())) = back_movement;

  std::vector<std::pair<int, double>> targets;
  for (const int v : handles.attaching) targets.emplace_back(v, 0.0);
  if (method != Method::AttachOnly) {
    for (size_t k = 0; k < handles.back.size(); ++k)
      targets.emplace_back(handles.back[k], compressed(handles.back[k], 2) + back_movement[k]);
    const Eigen::VectorXd connection_movement =
        interpolate_movements(compressed, handles.connection, sources, source_movement);
    for (size_t k = 0; k < handles.connection.size(); ++k) {
      const int v = handles.connection[k];
      if (!linked || groups.part[v] < 0 || !held[groups.part[v]])
        targets.emplace_back(v, compressed(v, 2) + connection_movement[k]);
    }
  }

  std::vector<bool> is_constrained(compressed.rows(), false);
  for (const auto& [v, depth] : targets) is_constrained[v] = true;
  constraints.anchors = fallback_anchors(compressed, groups, is_constrained);
  const Eigen::VectorXd anchor_movement =
      interpolate_movements(compressed, constraints.anchors, sources, source_movement);
  for (size_t k = 0; k < constraints.anchors.size(); ++k)
    targets.emplace_back(constraints.anchors[k], compressed(constraints.anchors[k], 2) + anchor_movement[k]);
  // Vertices on no face take no part in the surface: they stay where the location put them,
  // those on slivers only (left out of the solve, still faces a viewer sees) not behind the plane.
  for (size_t v = 0; v < facts.pieces.part.size(); ++v)
    if (facts.pieces.part[v] < 0 && !is_constrained[v])
      targets.emplace_back(static_cast<int>(v),
                           facts.on_input_face[v] ? std::max(compressed(v, 2), 0.0) : compressed(v, 2));
  lift_clusters(targets, handles.connection, pairs, visibility, static_cast<int>(compressed.rows()));
  // Nor what touches a seen vertex: a back handle behind the plane and its seen neighbour across
  // the contact, held on the plane, would end apart.
  const std::vector<bool> near_seen = touching_seen(pairs, visibility.from_front);
  for (auto& [v, depth] : targets)
    if (near_seen[v]) depth = std::max(depth, 0.0);

  std::sort(targets.begin(), targets.end());
  constraints.depths.resize(static_cast<Eigen::Index>(targets.size()));
  for (size_t k = 0; k < targets.size(); ++k) {
    constraints.vertices.push_back(targets[k].first);
    constraints.depths[static_cast<Eigen::Index>(k)] = targets[k].second;
  }
  return constraints;
}

PartSummary summarize_parts(const HandleSets& handles, const Constraints& constraints, const SurfaceFacts& facts,
                            Method method, const PieceCounts& piece_counts) {
  const PartLabels& input_parts = facts.input_parts;
  const PartLabels& pieces = constraints.groups;
  std::vector<bool> attached(input_parts.count, false), reached(pieces.count, false), anchored(pieces.count, false);
  const auto mark_attached = [&](const std::vector<int>& vertices) {
    for (const int v : vertices)
      if (input_parts.part[v] >= 0) attached[input_parts.part[v]] = true;
  };
  mark_attached(handles.attaching);
  if (method != Method::AttachOnly) mark_attached(handles.back);
  for (const int v : constraints.anchors) anchored[pieces.part[v]] = true;
  for (const int v : constraints.vertices)
    if (pieces.part[v] >= 0 && !anchored[pieces.part[v]]) reached[pieces.part[v]] = true;

  std::vector<int> piece_of(input_parts.count, -1);
  for (size_t v = 0; v < input_parts.part.size(); ++v)
    if (input_parts.part[v] >= 0) piece_of[input_parts.part[v]] = pieces.part[v];
  PartSummary summary{input_parts.count, 0, 0, 0, piece_counts.pieces, piece_counts.seen_from_back, piece_counts.short_of_minimum};
  for (int p = 0; p < input_parts.count; ++p) {
    if (attached[p]) ++summary.attached;
    else if (piece_of[p] >= 0 && reached[piece_of[p]]) ++summary.connected;
    else ++summary.fallback;
  }
  return summary;
}

HandleSets surface_handles(const HandleSets& given, const Surface& surface, int input_vertices) {
  const auto check = [&](const std::vector<int>& set, const char* name) {
    for (const int v : set)
      if (v < 0 || v >= input_vertices)
        throw InputError(std::string("handle ") + std::to_string(v) + " in '" + name +
                         "' does not exist (the mesh has " + std::to_string(input_vertices) + " vertices)");
  };
  check(given.attaching, "attaching");
  check(given.back, "back");
  check(given.connection, "connection");
  const HandleSets clean = disjoint(given);
  const auto on_surface = [&](const std::vector<int>& vertices) {
    std::vector<int> mapped;
    for (const int v : vertices) mapped.push_back(surface.weld.representative[v]);
    return mapped;
  };
  return disjoint({on_surface(clean.back), on_surface(clean.attaching), on_surface(clean.connection)});
}

}  // namespace rilievo
