// Exact depth, physical size, the plate solid and the height map.
//
// The solid is the relief over the plate's outline, closed by vertical walls and a flat back at
// −T, and closed, manifold and free of self-intersections whatever the relief's own mesh is (open,
// multi-part, overlapping parts), which a Boolean union of the raw relief with a slab cannot
// promise. Kept undercuts: the relief itself through a level set (undercuts.cpp). Filled: its
// front envelope, the highest surface above each point of the plane, sampled and triangulated
// within a bound (terrain.cpp), what a three-axis mill makes of it. The plate: solid_plate.cpp.
#include "stages/depth_fit.hpp"
#include "stages/frame.hpp"
#include "mesh/png_image.hpp"
#include "mesh/raster.hpp"
#include "print/solid_plate.hpp"
#include "base/stage.hpp"
#include "base/threads.hpp"
#include "print/terrain.hpp"
#include "mesh/topology.hpp"
#include "print/undercuts.hpp"

#include <rilievo/parameters.hpp>
#include <rilievo/printable.hpp>
#include <rilievo/resources.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace rilievo {

namespace {

std::string number(double value) {
  std::ostringstream text;
  text.precision(4);
  text << value;
  return text.str();
}

void require(bool ok, const std::string& message) {
  if (!ok) throw InputError(message);
}

// A depth (input units) no more than the model's own along the view.
void require_within_model(double depth, double own) {
  require(depth <= own, "a depth of " + number(depth) + " is more than the model's own depth (" + number(own) +
                            " along the view): a relief cannot be deeper than its model");
}

// The solid's figures, those of the way it was made; only its size where none was made (no base).
nlohmann::json solid_report(const Printable& p, Undercuts undercuts) {
  const SolidFigures& f = p.solid_figures;
  nlohmann::json solid = {{"vertices", p.solid.vertices.rows()}, {"faces", p.solid.faces.rows()}};
  if (p.solid.faces.rows() == 0) return solid;
  solid["seconds"] = f.seconds;
  nlohmann::json steps = nlohmann::json::object();
  for (const StageTime& step : f.steps) steps[step.stage] = step.seconds;
  solid["step_seconds"] = steps;
  if (undercuts == Undercuts::Keep)
    solid.update({{"voxel_mm", f.voxel_mm}, {"area_mm2", f.area_mm2}, {"voxels", f.voxels}, {"faces_voxelized", f.faces_voxelized},
                  {"simplified_tiles", f.simplified_tiles}, {"tiles_restored", f.tiles_restored},
                  {"frozen_vertices", f.frozen_vertices},
                  {"holes_closed", f.holes_closed},
                  {"thin_faces", f.thin_faces}, {"thin_area_mm2", f.thin_area_mm2}, {"top_scale", f.top_scale}});
  else
    solid.update({{"front_points", f.front_points}, {"front_error_mm", f.front_error_mm}});
  return solid;
}

}  // namespace

void validate_print_params(const PrintParams& p) {
  check_parameters({{}, p}, ParameterScope::Print);
  require(!(p.dpi && p.samples), "give dpi or a sample count, not both");
}

namespace {

// The front's sample spacing for a plate `width` × `height` mm.
double sample_step(double width, double height, const PrintParams& params) {
  return params.dpi ? 25.4 / *params.dpi : std::max(width, height) / (params.samples.value_or(512) - 1);
}

}  // namespace

double area_above_plane(const Mesh& relief_mm) {
  double area = 0.0;
  for (Eigen::Index f = 0; f < relief_mm.faces.rows(); ++f) {
    const Eigen::Vector3d a = relief_mm.vertices.row(relief_mm.faces(f, 0)), b = relief_mm.vertices.row(relief_mm.faces(f, 1)),
                          c = relief_mm.vertices.row(relief_mm.faces(f, 2));
    if (a.z() > 0.0 || b.z() > 0.0 || c.z() > 0.0) area += 0.5 * (b - a).cross(c - a).norm();
  }
  return area;
}

double plate_margin_mm(const Mesh& relief_mm, const PrintParams& params) {
  if (params.undercuts != Undercuts::Keep || params.base_mm <= 0.0) return params.margin_mm;
  const Eigen::Vector3d extent = relief_mm.vertices.colwise().maxCoeff() - relief_mm.vertices.colwise().minCoeff();
  return std::max(params.margin_mm, 3.0 * params.resolution_mm + 3.0 * sample_step(extent.x(), extent.y(), params));
}

DepthFit fit_depth(ReliefSolver& solver, double depth) {
  require(std::isfinite(depth) && depth > 0.0, "the depth must be a positive number");
  if (solver.relief().params.output_frame != OutputFrame::Relief)
    throw std::logic_error("fit_depth needs a relief in the relief frame");
  require_within_model(depth, solver.relief().input.depth_extent);
  const std::optional<double> beta = solver.relief().params.enhance.beta;
  const auto height = [](const Relief& r) { return r.vertices.col(2).maxCoeff(); };

  // Each re-solve fits its own depth to its α already (unless α only compresses), so the height
  // is nearly proportional to α and the search ends in a step or two.
  DepthSearchParams search_params;
  search_params.tolerance = 5e-4;
  search_params.max_solves = 16;
  search_params.max_compression = 1.0;  // the most the model gives
  const double start = solver.relief().params.locate.alpha;
  const DepthSearch search = search_compression(
      [&](double alpha) { return height(solver.resolve_alpha(alpha, beta, Measure::ReliefOnly)); }, start,
      height(solver.relief()), depth, search_params);
  DepthFit fit;
  fit.solves = search.solves;
  const double alpha = search.compression, h = search.height;
  fit.correction = depth / h;
  require(fit.correction < 1.05, "the relief rises at most " + number(h) + " above the plane (at alpha = 1); a depth of " +
                                     number(depth) + " would exaggerate it");
  fit.alpha = alpha;
  solver.measure_quality();  // of the relief found, not of every step on the way
  fit.vertices = solver.relief().vertices;
  const std::optional<Eigen::Vector3d>& eye = solver.relief().eye;
  for (Eigen::Index v = 0; v < fit.vertices.rows(); ++v) {
    const double z = fit.vertices(v, 2);
    // Seen from an eye, the height changes along the vertex's ray, which keeps it where it is seen.
    if (eye) fit.vertices.row(v) = eye->transpose() + (fit.vertices.row(v) - eye->transpose()) * ((eye->z() - fit.correction * z) / (eye->z() - z));
    else fit.vertices(v, 2) = fit.correction * z;
  }
  return fit;
}

namespace {

// The front envelope sampled on the plate's grid: sample (i, j) at (x[i], y[j]).
struct FrontSamples {
  int nx = 0, ny = 0;
  std::vector<double> x, y;
  std::vector<double> height;     // above the plane, 0 where nothing of the relief is
  std::vector<std::uint8_t> above;  // the relief covers this sample at or above the plane
  double step = 0.0;
  double margin = 0.0;  // the plate's reach beyond the relief
  size_t at(int i, int j) const { return static_cast<size_t>(j) * nx + i; }
};

FrontSamples sample_front(const Mesh& relief, const PrintParams& params) {
  const Eigen::Vector3d lo = relief.vertices.colwise().minCoeff(), hi = relief.vertices.colwise().maxCoeff();
  FrontSamples s;
  s.margin = plate_margin_mm(relief, params);
  const double margin = s.margin;
  const double width = hi.x() - lo.x() + 2.0 * margin, height = hi.y() - lo.y() + 2.0 * margin;
  require(width > 0.0 && height > 0.0, "the relief has no extent across the view to build a plate on");
  s.step = sample_step(width, height, params);
  const double nx = std::ceil(width / s.step - 1e-9) + 1.0, ny = std::ceil(height / s.step - 1e-9) + 1.0;
  require(nx * ny <= 64e6, "the plate needs " + number(nx * ny) + " samples at this resolution, more than 64 million: "
                           "lower the dpi");
  s.nx = static_cast<int>(nx);
  s.ny = static_cast<int>(ny);
  for (int i = 0; i < s.nx; ++i) s.x.push_back(lo.x() - margin + i * s.step);
  for (int j = 0; j < s.ny; ++j) s.y.push_back(lo.y() - margin + j * s.step);

  RasterGrid grid;
  grid.x0 = lo.x() - margin - 0.5 * s.step;
  grid.y0 = lo.y() - margin - 0.5 * s.step;
  grid.pixel = s.step;
  grid.width = s.nx;
  grid.height = s.ny;
  const DepthBuffer buffer = rasterize(relief.vertices, relief.faces, grid, Facing::Front);
  s.height.assign(static_cast<size_t>(s.nx) * s.ny, 0.0);
  s.above.assign(s.height.size(), 0);
  for (size_t p = 0; p < s.height.size(); ++p)
    if (buffer.face[p] >= 0 && buffer.depth[p] >= 0.0) s.height[p] = buffer.depth[p], s.above[p] = 1;
  // Each vertex above the plane into its sample too: peaks narrower than a sample still count,
  // and the highest sample is the relief's highest point.
  for (Eigen::Index v = 0; v < relief.vertices.rows(); ++v) {
    const double z = relief.vertices(v, 2);
    if (!(z >= 0.0)) continue;
    const int i = std::clamp(static_cast<int>(std::lround((relief.vertices(v, 0) - s.x[0]) / s.step)), 0, s.nx - 1);
    const int j = std::clamp(static_cast<int>(std::lround((relief.vertices(v, 1) - s.y[0]) / s.step)), 0, s.ny - 1);
    s.height[s.at(i, j)] = std::max(s.height[s.at(i, j)], z);
    s.above[s.at(i, j)] = 1;
  }
  // The outermost samples onto the plate's exact edge: its size is the relief's plus the margins.
  s.x.back() = hi.x() + margin;
  s.y.back() = hi.y() + margin;
  return s;
}

// Cells (between four samples) the plate covers, with no two meeting at a corner only (that
// corner would be a non-manifold vertex of the solid).
std::vector<std::uint8_t> plate_cells(const FrontSamples& s, const PrintParams& params) {
  const int cx = s.nx - 1, cy = s.ny - 1;
  std::vector<std::uint8_t> cell(static_cast<size_t>(cx) * cy, 1);
  if (params.outline == Outline::Silhouette) {
    // Chamfer distance (steps of 1 and √2 samples) to the nearest sample the relief covers.
    constexpr double far = 1e300;
    std::vector<double> distance(s.height.size(), far);
    for (size_t p = 0; p < distance.size(); ++p)
      if (s.above[p]) distance[p] = 0.0;
    const double diagonal = std::sqrt(2.0);
    const auto relax = [&](int i, int j, int di, int dj, double cost) {
      const int a = i + di, b = j + dj;
      if (a >= 0 && b >= 0 && a < s.nx && b < s.ny)
        distance[s.at(i, j)] = std::min(distance[s.at(i, j)], distance[s.at(a, b)] + cost);
    };
    for (int j = 0; j < s.ny; ++j)
      for (int i = 0; i < s.nx; ++i)
        relax(i, j, -1, 0, 1.0), relax(i, j, 0, -1, 1.0), relax(i, j, -1, -1, diagonal), relax(i, j, 1, -1, diagonal);
    for (int j = s.ny - 1; j >= 0; --j)
      for (int i = s.nx - 1; i >= 0; --i)
        relax(i, j, 1, 0, 1.0), relax(i, j, 0, 1, 1.0), relax(i, j, 1, 1, diagonal), relax(i, j, -1, 1, diagonal);
    const auto inside = [&](int i, int j) { return distance[s.at(i, j)] * s.step <= s.margin + 1e-9 * s.step; };
    for (int j = 0; j < cy; ++j)
      for (int i = 0; i < cx; ++i)
        cell[static_cast<size_t>(j) * cx + i] = inside(i, j) && inside(i + 1, j) && inside(i, j + 1) && inside(i + 1, j + 1);
    const auto in = [&](int i, int j) { return i >= 0 && j >= 0 && i < cx && j < cy && cell[static_cast<size_t>(j) * cx + i]; };
    for (bool changed = true; changed;) {
      changed = false;
      for (int j = 0; j <= cy; ++j)
        for (int i = 0; i <= cx; ++i) {
          const bool a = in(i - 1, j - 1), b = in(i, j - 1), c = in(i - 1, j), d = in(i, j);
          if ((a && d && !b && !c) || (b && c && !a && !d)) {
            for (const auto& [ci, cj] : {std::pair{i - 1, j - 1}, {i, j - 1}, {i - 1, j}, {i, j}})
              if (ci >= 0 && cj >= 0 && ci < cx && cj < cy) cell[static_cast<size_t>(cj) * cx + ci] = 1;
            changed = true;
          }
        }
    }
  }
  // One solid: the plate must be one piece.
  DisjointSets joined(static_cast<int>(cell.size()));
  for (int j = 0; j < cy; ++j)
    for (int i = 0; i < cx; ++i) {
      const int c = j * cx + i;
      if (!cell[c]) continue;
      if (i + 1 < cx && cell[c + 1]) joined.join(c, c + 1);
      if (j + 1 < cy && cell[c + cx]) joined.join(c, c + cx);
    }
  int pieces = 0;
  for (int c = 0; c < static_cast<int>(cell.size()); ++c)
    if (cell[c] && joined.root(c) == c) ++pieces;
  require(pieces > 0, "nothing of the relief is above the plane: there is no plate to build");
  require(pieces == 1, "the silhouette outline falls into " + std::to_string(pieces) +
                           " pieces: raise the margin or use the rectangle outline");
  return cell;
}

}  // namespace

Mesh plate_solid(const Mesh& relief_mm, const PrintParams& params, HeightMap* height_map, SolidFigures* figures,
                 const ProgressFn& progress, const SolidCheck& check) {
  validate_print_params(params);
  validate_mesh(relief_mm);
  const auto start = std::chrono::steady_clock::now();
  StepClock clock(stage_steps("plate", progress));
  const StepFn step = clock.step();
  step("sampling the front", 0.0);
  const FrontSamples s = sample_front(relief_mm, params);
  if (height_map) {
    const double top = *std::max_element(s.height.begin(), s.height.end());
    height_map->width = s.nx;
    height_map->height = s.ny;
    height_map->pixel_mm = s.step;
    height_map->pixels.assign(s.height.size(), 0);
    for (int j = 0; j < s.ny; ++j)
      for (int i = 0; i < s.nx; ++i) {
        const double h = top > 0.0 ? s.height[s.at(i, j)] / top : 0.0;
        height_map->pixels[static_cast<size_t>(s.ny - 1 - j) * s.nx + i] =
            static_cast<std::uint16_t>(std::lround(65535.0 * std::clamp(h, 0.0, 1.0)));
      }
  }
  if (params.base_mm <= 0.0) return {};

  SolidFigures made;
  const std::vector<std::uint8_t> cell = plate_cells(s, params);
  Mesh top;
  if (params.undercuts == Undercuts::Keep) {
    const KeptSurface kept = kept_surface(relief_mm, params.resolution_mm, step_range(step, 0.0, 0.95), check);
    made.voxel_mm = kept.voxel_mm;
    made.area_mm2 = area_above_plane(relief_mm);
    made.voxels = kept.active_voxels;
    made.faces_voxelized = kept.faces_voxelized;
    made.simplified_tiles = kept.lean.tiles;
    made.tiles_restored = kept.lean.tiles_restored;
    made.frozen_vertices = kept.lean.frozen_vertices;
    made.holes_closed = kept.holes_closed;
    made.thin_faces = kept.thin_faces;
    made.thin_area_mm2 = kept.thin_area_mm2;
    top = kept_top(kept, cell, s.x, s.y);
    // The kept surface's top is the relief's (kept_surface scaled it there), unless the
    // simplification took its highest vertex: then scaled again, by less than its tolerance.
    made.top_scale = kept.top_scale;
    const double highest = top.vertices.col(2).maxCoeff(), wanted = relief_mm.vertices.col(2).maxCoeff();
    if (highest != wanted) {
      const double again = wanted / highest;
      made.top_scale *= again;
      top.vertices.col(2) *= again;
    }
  } else {
    const Terrain front = adaptive_front(s.x, s.y, s.height, cell, 0.1 * params.resolution_mm);
    made.front_points = front.points;
    made.front_error_mm = front.error;
    top = front.top;
  }
  step("closing with the plate", 0.95);
  const Mesh solid = close_with_plate(top, params.base_mm);
  made.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  made.steps = clock.finish();
  if (figures) *figures = made;
  return solid;
}

namespace {

// The solid's estimate from a relief in millimetres, as it will be made.
SolidEstimate solid_estimate(const Mesh& relief_mm, const PrintParams& params) {
  if (params.undercuts == Undercuts::Fill) {
    const Eigen::Vector3d extent = relief_mm.vertices.colwise().maxCoeff() - relief_mm.vertices.colwise().minCoeff();
    const double margin = plate_margin_mm(relief_mm, params), width = extent.x() + 2.0 * margin,
                 height = extent.y() + 2.0 * margin, step = sample_step(width, height, params);
    return estimate_filled_solid((width / step + 1.0) * (height / step + 1.0));
  }
  return estimate_kept_solid(area_above_plane(relief_mm), params.resolution_mm);
}

}  // namespace

RunEstimate estimate_printable(const Mesh& mesh, const ReliefParams& relief_params, const PrintParams& print_params) {
  validate_print_params(print_params);
  const RunEstimate relief = estimate_run(mesh.vertices.rows());
  if (!(print_params.base_mm > 0.0)) return relief;
  // The relief before it is made: the model seen from the view at the size asked, its depth
  // compressed as the relief's will be (its across-view extent is the model's; the attachment
  // only bends it further), which is what the voxels will cover, give or take its hidden side.
  const ReliefFrame frame = make_frame(mesh.vertices, relief_params.frame);
  Vertices seen = to_normalized(frame, mesh.vertices) / frame.scale;  // in the view's frame, input units
  const Eigen::Vector3d extent = seen.colwise().maxCoeff() - seen.colwise().minCoeff();
  double mm_per_unit = 1.0;
  if (print_params.width_mm || print_params.height_mm) {
    mm_per_unit = std::numeric_limits<double>::infinity();
    if (print_params.width_mm && extent.x() > 0.0) mm_per_unit = std::min(mm_per_unit, *print_params.width_mm / extent.x());
    if (print_params.height_mm && extent.y() > 0.0) mm_per_unit = std::min(mm_per_unit, *print_params.height_mm / extent.y());
    if (!std::isfinite(mm_per_unit)) return relief;  // no extent to scale: the run refuses it
  }
  if (print_params.depth) require_within_model(*print_params.depth / mm_per_unit, extent.z());
  const double depth = print_params.depth ? *print_params.depth / mm_per_unit : relief_params.locate.alpha * extent.z();
  seen.col(2) *= extent.z() > 0.0 ? std::min(1.0, depth / extent.z()) : 1.0;
  seen.col(2).array() -= seen.col(2).minCoeff();
  const Mesh model_mm{seen * mm_per_unit, mesh.faces};
  return with_solid(relief, solid_estimate(model_mm, print_params));
}

Printable make_printable(const Mesh& mesh, const ReliefParams& relief_params, const PrintParams& print_params,
                         const std::optional<HandleSets>& handles, const ProgressFn& progress) {
  validate_print_params(print_params);
  validate_mesh(mesh);
  validate_params(relief_params);
  // Refused before any work when the estimate outgrows the memory, again before the solid from
  // the relief as made, and once more when the solid's thin parts are known.
  check_memory(estimate_printable(mesh, relief_params, print_params), relief_params.solve.memory_limit_bytes);
  const auto started = std::chrono::steady_clock::now();
  const ThreadBudget budget(relief_params.solve.threads);  // the relief's and the solid's
  ReliefParams params = relief_params;
  params.output_frame = OutputFrame::Relief;
  params.solve.threads = budget.threads();
  ReliefSolver solver(mesh, params, handles, progress);
  const Vertices& first = solver.relief().vertices;
  const double width = first.col(0).maxCoeff() - first.col(0).minCoeff();
  const double height = first.col(1).maxCoeff() - first.col(1).minCoeff();

  Printable out;
  if (print_params.width_mm || print_params.height_mm) {
    double scale = std::numeric_limits<double>::infinity();
    if (print_params.width_mm) {
      require(width > 0.0, "the relief has no width across the view to scale to " + number(*print_params.width_mm) + " mm");
      scale = std::min(scale, *print_params.width_mm / width);
    }
    if (print_params.height_mm) {
      require(height > 0.0, "the relief has no height across the view to scale to " + number(*print_params.height_mm) + " mm");
      scale = std::min(scale, *print_params.height_mm / height);
    }
    out.mm_per_unit = scale;
  }
  Vertices relief_vertices = first;
  if (print_params.depth) {
    out.fit = fit_depth(solver, *print_params.depth / out.mm_per_unit);
    relief_vertices = out.fit->vertices;
  }
  out.relief.vertices = relief_vertices * out.mm_per_unit;
  out.relief.faces = mesh.faces;
  out.depth_mm = std::max(0.0, out.relief.vertices.col(2).maxCoeff());
  out.width_mm = width * out.mm_per_unit;
  out.height_mm = height * out.mm_per_unit;
  out.margin_mm = plate_margin_mm(out.relief, print_params);
  out.result = solver.relief();
  const auto check = [&](const SolidEstimate& solid) {
    check_memory(with_solid(estimate_run(mesh.vertices.rows()), solid), relief_params.solve.memory_limit_bytes);
  };
  if (print_params.base_mm > 0.0) check(solid_estimate(out.relief, print_params));
  run_stage("plate", progress, 0.0, out.result.seconds, [&] {
    out.solid = plate_solid(out.relief, print_params, &out.height_map, &out.solid_figures, progress, check);
  });
  out.result.total_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return out;
}

nlohmann::json print_report(const Printable& p, const PrintParams& params) {
  nlohmann::json report = {{"mm_per_unit", p.mm_per_unit},
                           {"depth_mm", p.depth_mm},
                           {"width_mm", p.width_mm},
                           {"height_mm", p.height_mm},
                           {"base_mm", params.base_mm},
                           {"margin_mm", p.margin_mm},
                           {"outline", params.outline == Outline::Rectangle ? "rectangle" : "silhouette"},
                           {"undercuts", params.undercuts == Undercuts::Keep ? "keep" : "fill"},
                           {"resolution_mm", params.resolution_mm},
                           {"solid", solid_report(p, params.undercuts)},
                           {"height_map", {{"width", p.height_map.width}, {"height", p.height_map.height},
                                           {"pixel_mm", p.height_map.pixel_mm}}}};
  if (p.fit)
    report["depth_fit"] = {{"alpha", p.fit->alpha}, {"solves", p.fit->solves}, {"correction", p.fit->correction}};
  return report;
}

void write_height_map(const std::string& path, const HeightMap& map) {
  write_png_gray16(path, map.width, map.height, map.pixels);
}

HeightMap read_height_map(const std::string& path) {
  GrayImage16 image = read_png_gray16(path);
  HeightMap map;
  map.width = image.width;
  map.height = image.height;
  map.pixels = std::move(image.pixels);
  return map;
}

}  // namespace rilievo
