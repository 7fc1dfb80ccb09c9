// The parallel code gives what one thread gives: the enhancement's loops (from 50k vertices), the
// cotangents and the bi-Laplacian's blocks, the analysis beside the other stages, the sparse
// forward solves side by side. scripts/tsan.sh runs these under ThreadSanitizer as well.
#include <rilievo/relief.hpp>
#include <rilievo/shapes.hpp>

#include <gtest/gtest.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include <thread>

namespace rilievo {
namespace {

// Large enough that every parallel loop runs on more than one thread.
Mesh large_blob() { return shapes::blob_with_vertices(60000); }

TEST(Threads, ParallelStagesGiveWhatOneThreadGives) {
#ifndef _OPENMP
  GTEST_SKIP() << "built without OpenMP: every loop already runs on one thread";
#else
  const Mesh mesh = large_blob();
  const Relief parallel = make_relief(mesh, ReliefParams{});
  const int threads = omp_get_max_threads();
  ASSERT_GT(threads, 1) << "this machine runs one thread: nothing parallel to compare";
  omp_set_num_threads(1);
  const Relief serial = make_relief(mesh, ReliefParams{});
  omp_set_num_threads(threads);
  // Static schedules split the same sums the same way: only the order of reductions may differ.
  EXPECT_LT((parallel.vertices - serial.vertices).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_EQ(parallel.handles.attaching, serial.handles.attaching);
  EXPECT_EQ(parallel.guards, serial.guards);
#endif
}

TEST(Threads, SolversOnTwoThreadsAtOnceAgreeWithOneAlone) {
  // Two reliefs made at once on threads of their own (as two Blender jobs may run), then one
  // after the other: each thread's run is independent of the other's.
  const Mesh mesh = shapes::blob_with_vertices(20000);
  ReliefParams flatter;
  flatter.locate.alpha = 0.25;
  Relief first, second;
  std::thread a([&] { first = make_relief(mesh, ReliefParams{}); });
  std::thread b([&] {
    ReliefSolver solver(mesh, flatter);
    second = solver.resolve_beta(3.0);
  });
  a.join();
  b.join();
  const Relief alone = make_relief(mesh, ReliefParams{});
  ReliefSolver solver(mesh, flatter);
  const Relief second_alone = solver.resolve_beta(3.0);
  EXPECT_LT((first.vertices - alone.vertices).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((second.vertices - second_alone.vertices).cwiseAbs().maxCoeff(), 1e-9);
}

}  // namespace
}  // namespace rilievo
