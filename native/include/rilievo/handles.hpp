#pragma once
// Handle sets: vertex indices that address input and output alike (topology never changes).
#include <string>
#include <vector>

namespace rilievo {

struct HandleSets {
  std::vector<int> back;        // back handles that keep their interpolated target depth
  std::vector<int> attaching;   // handles moved onto the plane (target depth 0)
  std::vector<int> connection;  // handles that keep separate parts together
};

// Reads handle sets from JSON: either a report (its "handles" object) or the object itself.
// Throws InputError for unreadable files, bad JSON, and indices outside [0, vertex_count).
HandleSets read_handles(const std::string& path, int vertex_count);

}  // namespace rilievo
