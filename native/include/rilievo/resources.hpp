#pragma once
// What a run will need, known before it starts: a mesh too large for the machine is refused up
// front with the estimate, not after minutes of work or by the kernel's OOM killer.
#include <functional>
#include <optional>
#include <string>

namespace rilievo {

// What making a solid will need (the plate stage alone), known before it is made.
struct SolidEstimate {
  bool kept = true;            // the undercuts kept (a level set) or filled (a height field)
  double resolution_mm = 0.0;  // kept: its voxel
  double area_mm2 = 0.0;       // kept: the relief's surface above the plane, which the voxels cover
  // kept: the part of it thinner than the resolution, known once the volume is (0 before): its
  // voxels cover both its sides.
  double thin_area_mm2 = 0.0;
  double samples = 0.0;        // filled: the front's samples
  double faces = 0.0;          // kept: the faces its voxels make before they are simplified
  double peak_bytes = 0.0;
  double seconds = 0.0;        // on a machine like the benchmark's (2 cores)
};

struct RunEstimate {
  long long vertices = 0;
  double peak_bytes = 0.0;  // the benchmark's peak memory per vertex, with headroom; a solid's included
  double seconds = 0.0;     // on a machine like the benchmark's (2 cores); a solid's included
  std::optional<SolidEstimate> solid;  // when the run makes one
};

RunEstimate estimate_run(long long vertices);

// Fitted from above to the measured runs of docs/printing.md: memory and time follow the faces
// the voxels make, about 8.5 per square voxel of surface and 10.5 more per square voxel of it that
// is thin (its other side).
SolidEstimate estimate_kept_solid(double area_mm2, double resolution_mm, double thin_area_mm2 = 0.0);
SolidEstimate estimate_filled_solid(double samples);
// `run` with `solid` added: its memory on top of the relief's (the relief's solver is still held
// while the solid is made), its time after.
RunEstimate with_solid(RunEstimate run, const SolidEstimate& solid);

// The finest resolution, in hundredths of a millimetre, at which a kept solid of `area_mm2`, with
// `thin_area_mm2` of it thin, needs at most `bytes`; 0 when even 10 mm needs more.
double finest_kept_resolution(double area_mm2, double thin_area_mm2, double bytes);

// Told a solid's estimate as it becomes better known on the way (a kept solid's, once its thin
// parts are found, before it is meshed); throws to refuse it.
using SolidCheck = std::function<void(const SolidEstimate&)>;

// "1.23 GB": a size as the messages give it.
std::string gigabytes(double bytes);

// MemAvailable from /proc/meminfo (physical memory where that is missing).
double available_memory_bytes();

// This process's resident memory now, from /proc/self/statm (0 where that is missing).
double resident_memory_bytes();

// Throws InputError naming the estimate when it exceeds `limit_bytes` (0: what is available now);
// for a kept solid that does not fit, with the resolution that would.
void check_memory(const RunEstimate& estimate, double limit_bytes = 0.0);

// How many vertices a mesh file holds, from its header (binary STL whose size agrees with its
// count, PLY, OFF) without reading the rest; −1 when the header does not say (OBJ, ASCII STL).
// Throws InputError when a count cannot be true: beyond 64 bits or a mesh index, or more than
// the file's bytes can hold.
long long vertex_count_hint(const std::string& path);

}  // namespace rilievo
