#pragma once
// Ready to make: a relief at an exact depth and a physical size, fused with a base plate into one
// closed solid, and a 16-bit height map for CNC software.
#include <rilievo/relief.hpp>
#include <rilievo/resources.hpp>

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

// What the solid makes of the relief's overhangs.
enum class Undercuts {
  Keep,  // the relief itself, its surface above the plane as it is: for printing
  Fill,  // its front envelope, filled down to the plane: for a three-axis mill, as the height map
};

struct PrintParams {
  // The relief's height above the plane, in output units: millimetres when a size is given,
  // input units otherwise.
  std::optional<double> depth;
  // The relief's front-view extent in millimetres (any subset; the aspect is kept, and with both
  // the relief fits inside them). Without either, one input unit is one millimetre.
  std::optional<double> width_mm, height_mm;
  double base_mm = 0.0;    // plate thickness behind the plane; a solid needs one
  // The plate's reach beyond the relief's outline; a kept solid's reaches at least as far as
  // its undercuts need (plate_margin_mm).
  double margin_mm = 0.0;
  Outline outline = Outline::Rectangle;
  // Sampling of the solid's front surface and of the height map: dots per inch, or samples along
  // the longer side (default 512).
  std::optional<double> dpi;
  std::optional<int> samples;
  Undercuts undercuts = Undercuts::Keep;
  // The printer's resolution: the kept solid's voxel, and parts thinner than it
  // are thickened to it; the filled front deviates from its samples by at most a tenth of it.
  double resolution_mm = 0.1;
};

void validate_print_params(const PrintParams& params);

// The margin a plate has: the one given, or for a solid that keeps the undercuts at least three
// voxels and three front samples (spaced as over the relief alone: the plate's own are a margin's
// worth wider), which reaches a voxel past every undercut wherever the outline's samples fall
// (about a millimetre at the default resolution and sampling).
double plate_margin_mm(const Mesh& relief_mm, const PrintParams& params);

// The area of the faces of a relief (millimetres, relief frame) that reach above the plane: the
// surface a kept solid's voxels cover, which its time and memory follow.
double area_above_plane(const Mesh& relief_mm);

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

// How the solid was made, for the report.
struct SolidFigures {
  double seconds = 0.0;
  std::vector<StageTime> steps;  // the seconds of each of its steps (volume, meshing, simplifying, ...)
  double voxel_mm = 0.0;       // keep: the level set's voxel
  double area_mm2 = 0.0;       // keep: the relief's surface above the plane, which the voxels cover
  long long voxels = 0;        // keep: its active voxels
  long long faces_voxelized = 0;  // keep: the faces meshed from them, before the simplification
  int simplified_tiles = 0;    // keep: tiles of the plane simplified (both passes)
  int tiles_restored = 0;      // keep: of those, left unsimplified because no simplification passed its checks
  long long frozen_vertices = 0;  // keep: vertices a failed check kept where they were
  int holes_closed = 0;        // keep: boundary loops of the relief closed before its inside was taken
  int thin_faces = 0;          // keep: faces of the relief in parts thinner than the resolution, thickened
  double thin_area_mm2 = 0.0;
  double top_scale = 1.0;      // keep: the heights' scale that puts the solid's top at the relief's
  int front_points = 0;        // fill: the samples the adaptive front kept
  double front_error_mm = 0.0; // fill: its largest deviation from the samples
};

struct Printable {
  Relief result;  // the pipeline's own result and report (relief frame, input units, before the depth fit's scale)
  Mesh relief;    // the relief in millimetres, relief frame (plane z = 0), at the exact depth
  Mesh solid;   // relief fused with the plate: closed, manifold, no self-intersections; empty without a base
  SolidFigures solid_figures;
  HeightMap height_map;
  double mm_per_unit = 1.0;
  double depth_mm = 0.0;              // the relief's height above the plane
  double width_mm = 0.0, height_mm = 0.0;  // the relief's front-view extent
  double margin_mm = 0.0;                  // the plate's reach beyond it, as plate_margin_mm gives it
  std::optional<DepthFit> fit;
};

// What make_printable with these parameters would need: the relief's estimate and, with a base,
// the solid's, the relief taken as the model seen from the view at its size with its depth
// compressed to the relief's (--dry-run, rilievo.estimate). Throws InputError for bad input.
RunEstimate estimate_printable(const Mesh& mesh, const ReliefParams& relief_params, const PrintParams& print_params);

// The whole way from a mesh: relief (ReliefParams, relief frame), exact depth, size, plate,
// solid and height map; its result's total_seconds the whole way's. Throws InputError for bad
// combinations, and, before any work, again before the solid and once more when the solid's thin
// parts are known, when the estimate (estimate_printable) needs more memory than
// relief_params.solve.memory_limit_bytes allows (0: what the machine has free), naming for a kept
// solid the resolution that would fit.
Printable make_printable(const Mesh& mesh, const ReliefParams& relief_params, const PrintParams& print_params,
                         const std::optional<HandleSets>& handles = std::nullopt, const ProgressFn& progress = {});

// The report's "print" section: size, scale, the depth fit, the solid and the height map.
nlohmann::json print_report(const Printable& printable, const PrintParams& params);

// The solid and the height map from a relief already in millimetres (relief frame). `progress`
// hears the "plate" stage's steps on the way (not its start and end) and may stop it there;
// `check` the kept solid's estimate once its thin parts are known, and may refuse it there.
Mesh plate_solid(const Mesh& relief_mm, const PrintParams& params, HeightMap* height_map,
                 SolidFigures* figures = nullptr, const ProgressFn& progress = {}, const SolidCheck& check = {});

// Writes a solid as 3MF (lib3mf: millimetres, one object) or as any mesh file write_mesh_atomic
// writes, atomically: the file is whole or not there. Throws InputError for an unknown extension.
void write_solid_atomic(const std::string& path, const Mesh& solid);
bool is_supported_solid_path(const std::string& path);

// Writes the height map as a 16-bit grayscale PNG, atomically. Throws std::runtime_error.
void write_height_map(const std::string& path, const HeightMap& map);
// Reads one back (any grayscale PNG; pixel_mm is not stored in it and stays 0). Throws InputError.
HeightMap read_height_map(const std::string& path);

}  // namespace rilievo
