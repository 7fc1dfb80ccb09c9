#include "base/threads.hpp"

#include <sched.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

extern "C" {
void openblas_set_num_threads(int threads) __attribute__((weak));
int openblas_get_num_threads() __attribute__((weak));
}

namespace rilievo {

namespace {

// OpenBLAS's own calls, null where another BLAS is loaded. They are weak references resolved when
// the library is loaded, among its own dependencies: a lookup in the process's global symbols
// would miss them when Python loads the module with its dependencies kept local.
const auto set_openblas_threads = &openblas_set_num_threads;
const auto get_openblas_threads = &openblas_get_num_threads;

}  // namespace

int usable_cores() {
  cpu_set_t mask;
  if (sched_getaffinity(0, sizeof mask, &mask) == 0) return std::max(CPU_COUNT(&mask), 1);
  return static_cast<int>(std::max(std::thread::hardware_concurrency(), 1u));
}

int cores_free(const std::string& loadavg, int own_running, int cores) {
  std::istringstream fields(loadavg);
  double one, five, fifteen;
  long running = 0;
  char slash = 0;
  if (!(fields >> one >> five >> fifteen >> running >> slash) || slash != '/') return std::max(cores, 1);
  const long others = std::max(running - std::max(own_running, 1), 0L);
  return static_cast<int>(std::clamp<long>(cores - others, 1, std::max(cores, 1)));
}

namespace {

std::string file_text(const std::filesystem::path& path) {
  std::ifstream file(path);
  std::stringstream text;
  text << file.rdbuf();
  return text.str();
}

// This process's threads the kernel has running or ready to run (state R in their stat).
int own_running() {
  int running = 0;
  std::error_code error;
  for (const auto& task : std::filesystem::directory_iterator("/proc/self/task", error)) {
    const std::string stat = file_text(task.path() / "stat");
    const auto name_end = stat.rfind(')');  // the name may hold spaces and parentheses
    if (name_end != std::string::npos && name_end + 2 < stat.size() && stat[name_end + 2] == 'R') ++running;
  }
  return running;
}

}  // namespace

int cores_free_now() {
  const int cores = usable_cores();
  int free = 1;
  for (int look = 0; look < 3; ++look) {
    if (look > 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    const std::string loadavg = file_text("/proc/loadavg");
    free = std::max(free, cores_free(loadavg, own_running(), cores));
  }
  return free;
}

int blas_threads() { return set_openblas_threads && get_openblas_threads ? get_openblas_threads() : 0; }

void set_blas_threads(int threads) {
  if (set_openblas_threads && get_openblas_threads) set_openblas_threads(threads);
}

ThreadBudget::ThreadBudget(int threads) : threads_(threads > 0 ? threads : cores_free_now()) {
#ifdef _OPENMP
  loops_before_ = omp_get_max_threads();
  if (threads <= 0) threads_ = std::min(threads_, loops_before_);  // OMP_NUM_THREADS, or the caller's
  omp_set_num_threads(threads_);
#endif
  // OpenBLAS never gets more than it had (OPENBLAS_NUM_THREADS): its pool was made that size.
  blas_before_ = blas_threads();
  if (blas_before_ > 0) set_blas_threads(std::min(threads_, blas_before_));
}

ThreadBudget::~ThreadBudget() {
#ifdef _OPENMP
  omp_set_num_threads(loops_before_);
#endif
  if (blas_before_ > 0) set_blas_threads(blas_before_);
}

}  // namespace rilievo
