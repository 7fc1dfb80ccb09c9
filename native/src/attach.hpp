#pragma once
// Stage 3: attaching points [paper 3.2]. Back handles whose depth, normalized to [0, 1] over
// the back handles, is at most t; split into m uniform groups along x, keeping in each group
// the highest and the lowest (largest and smallest y).
#include <rilievo/handles.hpp>
#include <rilievo/mesh.hpp>
#include <rilievo/params.hpp>

#include <vector>

namespace rilievo {

// Splits `back_handles` into attaching points and the back handles that remain.
HandleSets select_attaching(const Vertices& positions, const std::vector<int>& back_handles,
                            const AttachParams& params);

}  // namespace rilievo
