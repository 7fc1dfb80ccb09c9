#include "mesh_checks.hpp"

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

double available_memory_bytes() {
  std::ifstream meminfo("/proc/meminfo");
  std::string key;
  double kilobytes = 0.0;
  std::string unit;
  while (meminfo >> key >> kilobytes >> unit)
    if (key == "MemAvailable:") return kilobytes * 1024.0;
  return static_cast<double>(sysconf(_SC_PHYS_PAGES)) * static_cast<double>(sysconf(_SC_PAGESIZE));
}

void check_memory(const RunEstimate& estimate, double limit_bytes) {
  const bool given = limit_bytes > 0.0;
  const double limit = given ? limit_bytes : available_memory_bytes();
  if (estimate.peak_bytes <= limit) return;
  throw InputError("a mesh of " + std::to_string(estimate.vertices) + " vertices needs about " +
                   gigabytes(estimate.peak_bytes) + " of memory, more than the " + gigabytes(limit) +
                   (given ? " allowed" : " available") + ": simplify it first (--dry-run shows the estimate)");
}

long long vertex_count_hint(const std::string& path) {
  const HeaderCounts counts = checked_header_counts(path);
  if (counts.vertices) return *counts.vertices;
  // STL says only its triangles: a closed mesh has half as many vertices.
  if (counts.faces && lowercase_extension(path) == ".stl") return *counts.faces / 2 + 2;
  return -1;  // OBJ says nothing before its last line
}

}  // namespace rilievo
