// Preloaded (LD_PRELOAD) by the out-of-memory tests: an allocation larger than
// RILIEVO_FAIL_ALLOCATIONS_ABOVE_MB megabytes fails, as it does on a machine without that much
// memory, so the tests see what a user sees then. With the variable unset, nothing changes.
#include <cerrno>
#include <cstddef>
#include <cstdlib>

extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* block, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);

namespace {
bool too_large(std::size_t size) {
  const char* limit = std::getenv("RILIEVO_FAIL_ALLOCATIONS_ABOVE_MB");
  if (!limit || size <= static_cast<std::size_t>(std::atol(limit)) << 20) return false;
  errno = ENOMEM;
  return true;
}
}  // namespace

void* malloc(std::size_t size) { return too_large(size) ? nullptr : __libc_malloc(size); }
void* calloc(std::size_t count, std::size_t size) {
  return count != 0 && size > static_cast<std::size_t>(-1) / count ? nullptr
         : too_large(count * size)                                  ? nullptr
                                                                    : __libc_calloc(count, size);
}
void* realloc(void* block, std::size_t size) { return too_large(size) ? nullptr : __libc_realloc(block, size); }
void* memalign(std::size_t alignment, std::size_t size) {
  return too_large(size) ? nullptr : __libc_memalign(alignment, size);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) { return memalign(alignment, size); }
int posix_memalign(void** block, std::size_t alignment, std::size_t size) {
  if (too_large(size)) return ENOMEM;
  *block = __libc_memalign(alignment, size);
  return *block ? 0 : ENOMEM;
}
}
