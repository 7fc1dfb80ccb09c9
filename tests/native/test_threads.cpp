// The parallel code gives what one thread gives: the enhancement's loops (from 50k vertices), the
// cotangents and the bi-Laplacian's blocks, the analysis beside the other stages, the sparse
// forward solves side by side. scripts/tsan.sh runs these under ThreadSanitizer as well. And a run
// takes the cores free, not those busy processes run on.
#include "base/threads.hpp"

#include <rilievo/relief.hpp>
#include <rilievo/shapes.hpp>

#include <gtest/gtest.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <thread>
#include <vector>

namespace rilievo {
namespace {

// Large enough that every parallel loop runs on more than one thread.
Mesh large_blob() { return shapes::blob_with_vertices(60000); }

TEST(Threads, ParallelStagesGiveWhatOneThreadGives) {
#ifndef _OPENMP
  GTEST_SKIP() << "built without OpenMP: every loop already runs on one thread";
#else
  const Mesh mesh = large_blob();
  ReliefParams params;
  params.solve.threads = std::max(usable_cores(), 2);
  const Relief parallel = make_relief(mesh, params);
  EXPECT_EQ(parallel.threads, params.solve.threads);
  params.solve.threads = 1;
  const Relief serial = make_relief(mesh, params);
  EXPECT_EQ(serial.threads, 1);
  // Static schedules split the same sums the same way: only the order of reductions may differ.
  EXPECT_LT((parallel.vertices - serial.vertices).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_EQ(parallel.handles.attaching, serial.handles.attaching);
  EXPECT_EQ(parallel.guards, serial.guards);
#endif
}

TEST(Threads, SolversOnTwoThreadsAtOnceAgreeWithOneAlone) {
  // Two reliefs made at once on threads of their own (as two Blender jobs may run), then one
  // after the other: each thread's run is independent of the other's. Each run is held to one
  // thread: left to the cores free, a run beside another (or beside ctest's other tests) may take
  // fewer threads than it takes alone, and a different sum order moves the depth fit's steps by
  // a rounding, which is not what this test is about.
  const Mesh mesh = shapes::blob_with_vertices(20000);
  ReliefParams params;
  params.solve.threads = 1;
  ReliefParams flatter = params;
  flatter.locate.alpha = 0.25;
  Relief first, second;
  std::thread a([&] { first = make_relief(mesh, params); });
  std::thread b([&] {
    ReliefSolver solver(mesh, flatter);
    second = solver.resolve_beta(3.0);
  });
  a.join();
  b.join();
  const Relief alone = make_relief(mesh, params);
  ReliefSolver solver(mesh, flatter);
  const Relief second_alone = solver.resolve_beta(3.0);
  EXPECT_EQ(first.threads, 1);
  EXPECT_EQ(second.threads, 1);
  EXPECT_LT((first.vertices - alone.vertices).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((second.vertices - second_alone.vertices).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Threads, CoresFreeAreTheCoresLessWhatOtherProcessesRun) {
  // /proc/loadavg's running count holds this process's running threads too.
  EXPECT_EQ(cores_free("0.02 0.10 0.12 1/126 3061\n", 1, 2), 2);
  EXPECT_EQ(cores_free("2.44 2.98 2.48 3/130 3149\n", 1, 2), 1);  // two busy processes
  EXPECT_EQ(cores_free("2.44 2.98 2.48 4/130 3149\n", 3, 4), 3);  // two of ours spinning, one other
  EXPECT_EQ(cores_free("9.00 9.00 9.00 12/300 3149\n", 1, 8), 1);  // never none
  EXPECT_EQ(cores_free("0.00 0.00 0.00 1/90 77\n", 0, 4), 4);      // the reader is one of ours
  EXPECT_EQ(cores_free("", 1, 4), 4);  // a text that says nothing takes nothing away
  EXPECT_EQ(cores_free("load", 1, 0), 1);
}

#ifdef _OPENMP
TEST(Threads, BusyProcessesLeaveARunTheCoresTheyDoNotTake) {
  // As many processes spinning as this process may use cores: the run takes one thread, and
  // its budget leaves the thread counts as they were.
  std::vector<pid_t> busy;
  for (int k = 0; k < usable_cores(); ++k) {
    const pid_t child = fork();
    ASSERT_GE(child, 0);
    if (child == 0)
      for (volatile unsigned long spin = 0;; spin = spin + 1) {
      }
    busy.push_back(child);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(50));  // the children are scheduled
  const int free = cores_free_now();
  const int before = omp_get_max_threads();
  const Relief relief = make_relief(shapes::blob_with_vertices(2000), ReliefParams{});
  const int after = omp_get_max_threads();
  for (const pid_t child : busy) kill(child, SIGKILL);
  for (const pid_t child : busy) waitpid(child, nullptr, 0);
  EXPECT_EQ(free, 1);
  EXPECT_EQ(relief.threads, 1);
  EXPECT_EQ(after, before);
  const int blas_before = blas_threads();
  {
    const ThreadBudget budget(3);
    EXPECT_EQ(budget.threads(), 3);
    EXPECT_EQ(omp_get_max_threads(), 3);
    EXPECT_LE(blas_threads(), std::max(blas_before, 0));  // OpenBLAS's pool is never outgrown
  }
  EXPECT_EQ(omp_get_max_threads(), before);
  EXPECT_EQ(blas_threads(), blas_before);
  // Where OpenMP was held to one thread (OMP_NUM_THREADS=1, or by the caller), the cores free
  // do not raise it.
  omp_set_num_threads(1);
  EXPECT_EQ(ThreadBudget(0).threads(), 1);
  omp_set_num_threads(before);
}
#endif

}  // namespace
}  // namespace rilievo
