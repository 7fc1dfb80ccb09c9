// What a user hears when a run cannot go on: memory that runs out, a stage that fails, a run the
// caller stops. No raw exception text, the stage named, nothing written.
#include "cli_run.hpp"

#include <rilievo/errors.hpp>
#include <rilievo/mesh_io.hpp>
#include <rilievo/relief.hpp>
#include <rilievo/shapes.hpp>

#include "base/stage.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <regex>
#include <vector>

namespace rilievo {
namespace {

namespace fs = std::filesystem;

TEST(Errors, WhatEscapesIsNamedByItsActivity) {
  const auto named = [](auto&& throwing) -> std::string {
    try {
      try {
        throwing();
      } catch (...) {
        rethrow_named("solving the attachment", 3.2e9);
      }
    } catch (const OutOfMemoryError& error) {
      return std::string("memory: ") + error.what();
    } catch (const InputError& error) {
      return std::string("input: ") + error.what();
    } catch (const StageError& error) {
      return std::string("stage: ") + error.what();
    }
    return "nothing";
  };
  EXPECT_TRUE(std::regex_match(named([] { throw std::bad_alloc(); }),
                               std::regex(R"(memory: out of memory while solving the attachment \(about 3\.2 GB needed, [0-9.e+]+ GB free\))")))
      << named([] { throw std::bad_alloc(); });
  EXPECT_EQ(named([] { throw std::runtime_error("the residual is 1"); }),
            "stage: solving the attachment failed: the residual is 1");
  EXPECT_EQ(named([] { throw InputError("alpha must be in (0, 1]"); }), "input: alpha must be in (0, 1]");
  // Named once, by the innermost activity: an outer one passes it on as it is.
  EXPECT_EQ(named([] {
              try {
                throw std::runtime_error("no");
              } catch (...) {
                rethrow_named("reading 'x.ply'");
              }
            }),
            "stage: reading 'x.ply' failed: no");
}

TEST(Progress, HearsEveryStageStartAndEndInOrder) {
  std::vector<StageEvent> events;
  const Relief relief = make_relief(shapes::skeleton(2), ReliefParams{}, std::nullopt, [&](const StageEvent& event) {
    events.push_back(event);
    return true;
  });
  // The skeleton's parts, t left to the run: the stages after locate run twice (at two t), and
  // each stage's seconds are its runs' added, in the order the stages first ran.
  ASSERT_EQ(events.size() % 2, 0u);
  std::vector<StageTime> heard;
  for (size_t k = 0; k < events.size(); k += 2) {
    EXPECT_EQ(events[k].stage, events[k + 1].stage);
    EXPECT_FALSE(events[k].seconds.has_value());
    ASSERT_TRUE(events[k + 1].seconds.has_value());
    const auto same = std::find_if(heard.begin(), heard.end(), [&](const StageTime& t) { return t.stage == events[k].stage; });
    if (same == heard.end()) heard.push_back({events[k].stage, *events[k + 1].seconds});
    else same->seconds += *events[k + 1].seconds;
  }
  EXPECT_GT(events.size(), 2 * relief.seconds.size());
  ASSERT_EQ(heard.size(), relief.seconds.size());
  for (size_t k = 0; k < heard.size(); ++k) {
    EXPECT_EQ(heard[k].stage, relief.seconds[k].stage);
    EXPECT_DOUBLE_EQ(heard[k].seconds, relief.seconds[k].seconds);
  }
  EXPECT_EQ(relief.seconds.front().stage, "frame");
  EXPECT_EQ(relief.seconds.back().stage, "quality");
}

TEST(Progress, ReturningFalseStopsTheRunAtThatStageBoundary) {
  std::vector<std::string> started;
  const auto stop_at_enhance = [&](const StageEvent& event) {
    if (!event.seconds) started.push_back(event.stage);
    return event.stage != "enhance";
  };
  try {
    make_relief(shapes::skeleton(2), ReliefParams{}, std::nullopt, stop_at_enhance);
    FAIL() << "the run went on";
  } catch (const Cancelled& cancelled) {
    EXPECT_STREQ(cancelled.what(), "cancelled before enhancing detail");
  }
  // Nothing after the stage that was refused started.
  ASSERT_FALSE(started.empty());
  EXPECT_EQ(started.back(), "enhance");
  EXPECT_EQ(std::count(started.begin(), started.end(), "solve"), 0);
}

TEST(OutOfMemory, TheCliNamesTheStageAndWritesNothing) {
#ifdef RILIEVO_ADDRESS_SANITIZER
  GTEST_SKIP() << "AddressSanitizer's allocator aborts where malloc would fail; the main suite runs this";
#endif
  const fs::path folder = testing::scratch_folder("out_of_memory");
  write_mesh_atomic((folder / "blob.obj").string(), shapes::blob_with_vertices(40000));
  const fs::path out = folder / "out.obj", report = folder / "report.json";
  // Every allocation above 8 MB fails, as on a machine without the memory the solve needs.
  const testing::CliRun run = testing::run_cli(
      (folder / "blob.obj").string() + " " + out.string() + " --report " + report.string() + " --quiet",
      folder / "log.txt",
      std::string("LD_PRELOAD=") + RILIEVO_LARGE_ALLOCATIONS_FAIL + " RILIEVO_FAIL_ALLOCATIONS_ABOVE_MB=8");
  EXPECT_EQ(run.exit_code, 1) << run.stderr_text;
  EXPECT_TRUE(std::regex_match(run.stderr_text,
                               std::regex(R"(rilievo: error: out of memory while [a-z' ]+ \(about [0-9.]+ GB needed, [0-9.e+]+ GB free\)\n)")))
      << run.stderr_text;
  EXPECT_EQ(run.stderr_text.find("bad_alloc"), std::string::npos);
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(report));
  fs::remove_all(folder);
}

}  // namespace
}  // namespace rilievo
