#pragma once
// Handle sets: vertex indices that address input and output alike (topology never changes).
#include <optional>
#include <string>
#include <vector>

namespace rilievo {

struct HandleSets {
  std::vector<int> back;        // back handles that keep their interpolated target depth
  std::vector<int> attaching;   // handles moved onto the plane (target depth 0)
  std::vector<int> connection;  // handles that keep separate parts together
  // The compression the depth fit starts from (in (0, max_depth_fit_compression]): a relief made from these handles is
  // the one made where its search started, to rounding. None: a run predicts its start from α
  // (as a first run does), a re-solve of edited handles starts from the compression of the relief
  // it edits.
  std::optional<double> depth_fit_start;
};

// Reads handle sets from JSON: either a report (its "handles" object, and its solve's
// "depth_fit_start", so the relief it reports is made again) or the object itself (with
// "depth_fit_start" beside the sets, if given). Throws InputError for unreadable files, bad JSON,
// indices outside [0, vertex_count) and a start that is not a number.
HandleSets read_handles(const std::string& path, int vertex_count);

// Throws InputError when handles.depth_fit_start is given and not a compression in (0, max_depth_fit_compression]: every
// run and re-solve given handles checks it, wherever they came from (a file, Python).
void validate_depth_fit_start(const HandleSets& handles);

}  // namespace rilievo
