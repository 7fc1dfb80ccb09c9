#pragma once
// Pictures of a relief beside its input, as PNG files (libpng), for people who would rather
// look than read.
#include <rilievo/relief.hpp>

#include <string>
#include <vector>

namespace rilievo {

struct PreviewParams {
  int pixels = 512;              // longest side of each panel
  double angle_range_deg = 60.0;  // the colour map's top
};

// Writes PREFIX_front.png (input | relief, shaded, seen by the viewer), PREFIX_side.png (input |
// relief seen from the side, the plane drawn as a line) and PREFIX_angle.png (the normal angle
// change per pixel, with a legend in degrees). Returns the paths written. Throws
// std::runtime_error when a file cannot be written.
std::vector<std::string> write_previews(const std::string& prefix, const Mesh& input, const Relief& relief,
                                        const PreviewParams& params = {});

}  // namespace rilievo
