#include <rilievo/errors.hpp>
#include <rilievo/resources.hpp>

#include <new>

namespace rilievo {

OutOfMemoryError::OutOfMemoryError(const std::string& activity, double needed_bytes, double free_bytes)
    : std::runtime_error("out of memory while " + activity + " (" +
                         (needed_bytes > 0.0 ? "about " + gigabytes(needed_bytes) + " needed, " : std::string()) +
                         gigabytes(free_bytes) + " free)") {}

StageError::StageError(const std::string& activity, const std::string& why)
    : std::runtime_error(activity + " failed: " + why) {}

Cancelled::Cancelled(const std::string& when) : std::runtime_error("cancelled " + when) {}

void rethrow_named(const std::string& activity, double needed_bytes) {
  try {
    throw;
  } catch (const InputError&) {
    throw;
  } catch (const OutOfMemoryError&) {
    throw;
  } catch (const StageError&) {
    throw;
  } catch (const Cancelled&) {
    throw;
  } catch (const std::bad_alloc&) {
    throw OutOfMemoryError(activity, needed_bytes, available_memory_bytes());
  } catch (const std::exception& error) {
    throw StageError(activity, error.what());
  }
}

}  // namespace rilievo
