#pragma once
// What a handle set holds fixed in the attachment solve: the back handles' harmonic targets and
// the attaching points on the plane [paper 3.2], the connection handles' interpolated movements
// [3.3] (only where linked parts are held by no handle: links keep the rest together), an anchor
// for each group of parts no handle reaches, and the vertices on no face where the location put
// them. Nothing the viewer sees is sent behind the plane, not even by a target, nor anything that
// touches it.
#include "stages/attach.hpp"
#include "stages/locate.hpp"
#include "stages/surface.hpp"

#include <rilievo/handles.hpp>
#include <rilievo/relief.hpp>

#include <optional>
#include <utility>
#include <vector>

namespace rilievo {

struct Constraints {
  std::vector<int> vertices;  // ascending: the handles in use, the anchors, the vertices on no face
  Eigen::VectorXd depths;     // their target depths, in the same order
  std::vector<int> anchors;   // per group without a handle, the vertex that fixes its depth
  PartLabels groups;          // the pieces of the surface, those joined by links as one
};

// `handles` and `pairs` (the connection pairs, parts.hpp) in surface vertices; `compressed` the
// located surface. `linked` (when parts are linked: parts.hpp's linked_groups) joins pieces into
// groups; a connection handle whose group a back handle or attaching point holds is left to its
// links. The attach-only baseline holds the attaching points alone.
Constraints handle_constraints(const Vertices& compressed, const HandleSets& handles, const SurfaceFacts& facts,
                               const std::vector<std::pair<int, int>>& pairs, const std::optional<PartLabels>& linked,
                               const Visibility& visibility, Method method);

// Per part of the input: attached when it has a back handle or attaching point of its own,
// connected when its group is held through connection handles, links or shared vertices,
// fallback when only an anchor holds that group. The piece counts are the connect stage's.
PartSummary summarize_parts(const HandleSets& handles, const Constraints& constraints, const SurfaceFacts& facts,
                            Method method, const PieceCounts& pieces);

// An artist's sets, in input vertices, as surface vertices: in range (InputError naming the first
// that is not), each vertex in one set only (attaching before back before connection, the order
// in which a vertex's target is most specific).
HandleSets surface_handles(const HandleSets& given, const Surface& surface, int input_vertices);

}  // namespace rilievo
