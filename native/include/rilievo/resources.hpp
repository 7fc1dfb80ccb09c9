#pragma once
// What a run will need, known before it starts: a mesh too large for the machine is refused up
// front with the estimate, not after minutes of work or by the kernel's OOM killer.
#include <string>

namespace rilievo {

struct RunEstimate {
  long long vertices = 0;
  double peak_bytes = 0.0;  // the benchmark's peak memory per vertex, with headroom
  double seconds = 0.0;     // on a machine like the benchmark's (2 cores)
};

RunEstimate estimate_run(long long vertices);

// "1.23 GB": a size as the messages give it.
std::string gigabytes(double bytes);

// MemAvailable from /proc/meminfo (physical memory where that is missing).
double available_memory_bytes();

// Throws InputError naming the estimate when it exceeds `limit_bytes` (0: what is available now).
void check_memory(const RunEstimate& estimate, double limit_bytes = 0.0);

// How many vertices a mesh file holds, from its header (binary STL whose size agrees with its
// count, PLY, OFF) without reading the rest; −1 when the header does not say (OBJ, ASCII STL).
// Throws InputError when a count cannot be true: beyond 64 bits or a mesh index, or more than
// the file's bytes can hold.
long long vertex_count_hint(const std::string& path);

}  // namespace rilievo
