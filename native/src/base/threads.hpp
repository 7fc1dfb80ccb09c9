#pragma once
// How many threads a run's parallel loops and CHOLMOD's BLAS take: as asked, or the cores free
// when it starts. A run that shares the machine with busy processes then takes its share of the
// cores: with more threads than free cores, each parallel loop waits at its end for the thread
// the scheduler put aside (AntiqueCamera with two busy processes on the 2 cores: 0.6 s alone,
// 1.3–5.3 s on both threads, 1.0–1.2 s on one).
#include <cstddef>
#include <string>

namespace rilievo {

// Below this many vertices or faces a parallel loop runs on one core: it takes a few milliseconds
// there, less than waking a second thread can cost when the other core is busy.
inline constexpr std::ptrdiff_t parallel_from = 50'000;

// The cores this process may run on (its affinity mask), at least 1.
int usable_cores();

// `cores` less the tasks of other processes running: /proc/loadavg's text, whose fourth field
// ("running/total") counts every task running, and `own_running`, this process's among them (the
// thread reading the file, and OpenBLAS's threads, which spin for a while after they start or
// finish). At least 1; `cores` when the text says nothing.
int cores_free(const std::string& loadavg, int own_running, int cores);

// The same now, from three looks a millisecond apart, counting the fewest other tasks: a task
// passing through does not take a core from the run, a busy process does.
int cores_free_now();

// OpenBLAS's thread count, and setting it; 0 and nothing where another BLAS is loaded, which has
// no such call.
int blas_threads();
void set_blas_threads(int threads);

// While it lives, the calling thread's parallel loops and the BLAS take `threads` (0: those
// cores_free_now() gives, at most what OpenMP would take, which OMP_NUM_THREADS may limit); the
// BLAS never more than it had (OPENBLAS_NUM_THREADS may limit it). Then they are as they were.
class ThreadBudget {
 public:
  explicit ThreadBudget(int threads);
  ~ThreadBudget();
  ThreadBudget(const ThreadBudget&) = delete;
  ThreadBudget& operator=(const ThreadBudget&) = delete;
  int threads() const { return threads_; }

 private:
  int threads_ = 1;
  int loops_before_ = 1;
  int blas_before_ = 0;
};

}  // namespace rilievo
