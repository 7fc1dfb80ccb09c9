#pragma once
// Stage 3: attaching points [paper 3.2]. Back handles whose depth, normalized to [0, 1] over
// the back handles, is at most t; split into m uniform groups along x, keeping in each group
// the highest and the lowest (largest and smallest y).
#include "stages/locate.hpp"
#include "mesh/topology.hpp"

#include <rilievo/handles.hpp>
#include <rilievo/mesh.hpp>
#include <rilievo/params.hpp>

#include <cstdint>
#include <vector>

namespace rilievo {

// Splits `back_handles` into attaching points and the back handles that remain.
HandleSets select_attaching(const Vertices& positions, const std::vector<int>& back_handles,
                            const AttachParams& params);

// Where the paper's criteria leave a part with fewer than `params.minimum_per_part` attaching
// points (a head seen in profile, whose every back vertex is within v_d of the plane), more of
// its back vertices, those nearest the plane, chosen as the paper chooses among back handles:
// normalized |depth| over the part's back vertices at most t, then the highest and the lowest
// of as few groups along x as give the points missing (two for four); then, while still short, the nearest to the plane of the rest, and then of its
// vertices seen from neither side (a part with fewer such vertices gets what it has). Parts
// with no vertex seen from the back get none. Returns the added vertices, ascending (none in
// `taken`, ascending: the handles already chosen).
std::vector<int> fallback_attaching(const Vertices& positions, const std::vector<int>& part, int part_count,
                                    const std::vector<std::uint8_t>& back_visible,
                                    const std::vector<std::uint8_t>& front_visible, const std::vector<int>& attaching,
                                    const std::vector<int>& taken, const AttachParams& params);

// What the connect stage found of the pieces that must stand on their own.
struct PieceCounts {
  int pieces = 0;            // parts, those that touch joined when connection handles are on
  int seen_from_back = 0;    // of them, those with a vertex seen from the back
  int short_of_minimum = 0;  // of those, the ones still with fewer than the minimum attaching points
};

// Every piece of `pieces` seen from the back is given `params.minimum_per_part` attaching points
// at least (fallback_attaching), added to `handles.attaching`; `back_handles` are the candidates
// the paper's criteria found.
PieceCounts attach_every_piece(const Vertices& positions, const PartLabels& pieces, const Visibility& visibility,
                               const std::vector<int>& back_handles, const AttachParams& params, HandleSets& handles);

}  // namespace rilievo
