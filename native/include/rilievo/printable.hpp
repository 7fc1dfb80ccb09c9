#pragma once
// Ready to make: a relief at an exact depth and a physical size, fused with a base plate into one
// closed solid, and a 16-bit height map for CNC software.
#include <rilievo/relief.hpp>

#include <nlohmann/json.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace rilievo {

enum class Outline {
  Rectangle,   // the relief's front-view bounding box, grown by the margin
  Silhouette,  // the relief's front-view silhouette, offset by the margin
};

struct PrintParams {
  // The relief's height above the plane, in output units: millimetres when a size is given,
  // input units otherwise.
  std::optional<double> depth;
  // The relief's front-view extent in millimetres (any subset; the aspect is kept, and with both
  // the relief fits inside them). Without either, one input unit is one millimetre.
  std::optional<double> width_mm, height_mm;
  double base_mm = 0.0;    // plate thickness behind the plane; a solid needs one
  double margin_mm = 0.0;  // plate beyond the relief's outline
  Outline outline = Outline::Rectangle;
  // Sampling of the solid's front surface and of the height map: dots per inch, or samples along
  // the longer side (default 512).
  std::optional<double> dpi;
  std::optional<int> samples;
};

void validate_print_params(const PrintParams& params);

// Re-solves `solver` on its kept factorizations for the α whose relief rises exactly `depth`
// input units above the plane: secant steps on α within its bracket, then the last < 0.05 % by
// scaling the depths (the plane and every attaching point stay at 0). Returns the relief's
// vertices in the relief frame, input units. Throws InputError when `depth` is more than the
// model's own depth extent or not positive.
struct DepthFit {
  Vertices vertices;   // relief frame, input units, maximum height exactly `depth`
  double alpha = 0.0;  // the α found
  int solves = 0;      // re-solves it took
  double correction = 1.0;  // the final scale of the depths
};
DepthFit fit_depth(ReliefSolver& solver, double depth);

// A 16-bit grayscale image over the plate, rows from the top (+y) down: 0 is the plane (and
// everything not above it), 65535 the relief's highest point.
struct HeightMap {
  int width = 0, height = 0;
  std::vector<std::uint16_t> pixels;
  double pixel_mm = 0.0;  // sample spacing
};

struct Printable {
  Relief result;  // the pipeline's own result and report (relief frame, input units, before the depth fit's scale)
  Mesh relief;    // the relief in millimetres, relief frame (plane z = 0), at the exact depth
  Mesh solid;   // relief fused with the plate: closed, manifold, no self-intersections; empty without a base
  HeightMap height_map;
  double mm_per_unit = 1.0;
  double depth_mm = 0.0;              // the relief's height above the plane
  double width_mm = 0.0, height_mm = 0.0;  // the relief's front-view extent
  std::optional<DepthFit> fit;
};

// The whole way from a mesh: relief (ReliefParams, relief frame), exact depth, size, plate,
// solid and height map. Throws InputError for bad combinations.
Printable make_printable(const Mesh& mesh, const ReliefParams& relief_params, const PrintParams& print_params,
                         const std::optional<HandleSets>& handles = std::nullopt, const ProgressFn& progress = {});

// The report's "print" section: size, scale, the depth fit, the solid and the height map.
nlohmann::json print_report(const Printable& printable, const PrintParams& params);

// The solid and the height map from a relief already in millimetres (relief frame).
Mesh plate_solid(const Mesh& relief_mm, const PrintParams& params, HeightMap* height_map);

// Writes the height map as a 16-bit grayscale PNG, atomically. Throws std::runtime_error.
void write_height_map(const std::string& path, const HeightMap& map);
// Reads one back (any grayscale PNG; pixel_mm is not stored in it and stays 0). Throws InputError.
HeightMap read_height_map(const std::string& path);

}  // namespace rilievo
