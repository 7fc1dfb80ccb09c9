#include <rilievo/errors.hpp>
#include <rilievo/mesh.hpp>
#include <rilievo/resources.hpp>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <cstdint>
#include <sstream>

namespace rilievo {

std::string gigabytes(double bytes) {
  std::ostringstream text;
  text.precision(3);
  text << bytes / 1e9 << " GB";
  return text.str();
}

RunEstimate estimate_run(long long vertices) {
  // Fitted from above to the benchmark's peaks and times (docs/speed.md), the time for a slow
  // hour on a machine like the benchmark's.
  RunEstimate estimate;
  estimate.vertices = vertices;
  estimate.peak_bytes = 60e6 + 7.0e3 * static_cast<double>(vertices);
  estimate.seconds = 3.0 * std::pow(static_cast<double>(vertices) / 1e5, 1.2);
  return estimate;
}

namespace {

// The kept solid: its voxels' faces before they are simplified, per square millimetre of surface
// at a voxel of 1 mm; the bytes and seconds each of those faces costs (its points, the field
// around it, its share of the simplification), and what the stage needs whatever its size.
constexpr double kFacesPerSquareVoxel = 8.5;
// A thin part's other side, thickened: a sheet's rim and both sides bent alike make more (the
// truck's shells and the tests' slats).
constexpr double kThinFacesPerSquareVoxel = 10.5;
constexpr double kBytesPerFace = 105.0, kBaseBytes = 120e6;
constexpr double kSecondsPerFace = 3.5e-6, kBaseSeconds = 0.5;
// The filled front: per sample, its heights, cells and triangulation.
constexpr double kBytesPerSample = 120.0, kSecondsPerSample = 2e-7;

// A kept solid's faces at a voxel of 1 mm: from its area and from its thin parts' other side.
double faces_per_unit_resolution(double area_mm2, double thin_area_mm2) {
  return kFacesPerSquareVoxel * area_mm2 + kThinFacesPerSquareVoxel * thin_area_mm2;
}

std::string millimetres(double mm) {
  std::ostringstream text;
  text.precision(3);
  text << mm << " mm";
  return text.str();
}

}  // namespace

SolidEstimate estimate_kept_solid(double area_mm2, double resolution_mm, double thin_area_mm2) {
  SolidEstimate estimate;
  estimate.resolution_mm = resolution_mm;
  estimate.area_mm2 = area_mm2;
  estimate.thin_area_mm2 = thin_area_mm2;
  estimate.faces = faces_per_unit_resolution(area_mm2, thin_area_mm2) / (resolution_mm * resolution_mm);
  estimate.peak_bytes = kBaseBytes + kBytesPerFace * estimate.faces;
  estimate.seconds = kBaseSeconds + kSecondsPerFace * estimate.faces;
  return estimate;
}

SolidEstimate estimate_filled_solid(double samples) {
  SolidEstimate estimate;
  estimate.kept = false;
  estimate.samples = samples;
  estimate.peak_bytes = kBaseBytes / 4.0 + kBytesPerSample * samples;
  estimate.seconds = 0.1 + kSecondsPerSample * samples;
  return estimate;
}

RunEstimate with_solid(RunEstimate run, const SolidEstimate& solid) {
  run.peak_bytes += solid.peak_bytes;
  run.seconds += solid.seconds;
  run.solid = solid;
  return run;
}

double finest_kept_resolution(double area_mm2, double thin_area_mm2, double bytes) {
  if (!(bytes > kBaseBytes)) return 0.0;
  const double faces = (bytes - kBaseBytes) / kBytesPerFace;
  const double resolution =
      std::ceil(100.0 * std::sqrt(faces_per_unit_resolution(area_mm2, thin_area_mm2) / faces)) / 100.0;
  return resolution <= 10.0 ? std::max(resolution, 0.01) : 0.0;
}

double available_memory_bytes() {
  std::ifstream meminfo("/proc/meminfo");
  std::string key;
  double kilobytes = 0.0;
  std::string unit;
  while (meminfo >> key >> kilobytes >> unit)
    if (key == "MemAvailable:") return kilobytes * 1024.0;
  return static_cast<double>(sysconf(_SC_PHYS_PAGES)) * static_cast<double>(sysconf(_SC_PAGESIZE));
}

double resident_memory_bytes() {
  std::ifstream statm("/proc/self/statm");
  double pages = 0.0, resident = 0.0;
  if (!(statm >> pages >> resident)) return 0.0;
  return resident * static_cast<double>(sysconf(_SC_PAGESIZE));
}

void check_memory(const RunEstimate& estimate, double limit_bytes) {
  const bool given = limit_bytes > 0.0;
  const double limit = given ? limit_bytes : available_memory_bytes();
  if (estimate.peak_bytes <= limit) return;
  const std::string allowed = gigabytes(limit) + (given ? " allowed" : " available");
  if (estimate.solid && estimate.solid->kept && estimate.peak_bytes - estimate.solid->peak_bytes <= limit) {
    const SolidEstimate& solid = *estimate.solid;
    const double finest = finest_kept_resolution(solid.area_mm2, solid.thin_area_mm2, limit - (estimate.peak_bytes - solid.peak_bytes));
    throw InputError("keeping the undercuts at a resolution of " + millimetres(solid.resolution_mm) + " needs about " +
                     gigabytes(estimate.peak_bytes) + " of memory, more than the " + allowed + ": " +
                     (finest > 0.0 ? "choose a resolution of at least " + millimetres(finest) + " (--resolution-mm), " : "") +
                     "make it smaller, or fill the undercuts (--undercuts fill)");
  }
  throw InputError("a mesh of " + std::to_string(estimate.vertices) + " vertices needs about " +
                   gigabytes(estimate.peak_bytes) + " of memory, more than the " + gigabytes(limit) +
                   (given ? " allowed" : " available") + ": simplify it first (--dry-run shows the estimate)");
}

}  // namespace rilievo
