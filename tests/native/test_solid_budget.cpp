// What a printable solid will need, known before it is made: the estimate against the run as it
// goes (its area, its faces, the peak memory the command line reaches), a run over the memory
// limit refused before any work with a resolution that fits, and the plate stage telling its steps
// on the way and stopping at one.
#include "cli_run.hpp"
#include "fixtures.hpp"

#include <rilievo/mesh_io.hpp>
#include <rilievo/printable.hpp>
#include <rilievo/report.hpp>
#include <rilievo/shapes.hpp>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>

namespace rilievo {
namespace {

using testing::along_minus_z;

PrintParams kept(double resolution_mm) {
  PrintParams print;
  print.width_mm = 60.0;
  print.depth = 6.0;
  print.base_mm = 2.0;
  print.margin_mm = 2.0;
  print.resolution_mm = resolution_mm;
  return print;
}

TEST(SolidBudget, TheEstimateKnowsTheSolidBeforeItIsMade) {
  const Mesh mesh = shapes::skeleton(2);
  for (const double resolution : {0.4, 0.2}) {
    SCOPED_TRACE(resolution);
    const PrintParams print = kept(resolution);
    const RunEstimate estimate = estimate_printable(mesh, along_minus_z(), print);
    ASSERT_TRUE(estimate.solid);
    EXPECT_TRUE(estimate.solid->kept);
    const Printable made = make_printable(mesh, along_minus_z(), print);
    const SolidFigures& f = made.solid_figures;
    std::cout << "at " << resolution << " mm: area " << estimate.solid->area_mm2 << " mm² estimated, " << f.area_mm2
              << " made; faces " << estimate.solid->faces << " estimated, " << f.faces_voxelized << " made\n";
    // The model compressed as the relief will be covers about the relief's surface above the plane.
    EXPECT_NEAR(estimate.solid->area_mm2, f.area_mm2, 0.25 * f.area_mm2);
    EXPECT_NEAR(estimate.solid->faces, static_cast<double>(f.faces_voxelized), 0.35 * static_cast<double>(f.faces_voxelized));
    EXPECT_GT(estimate.peak_bytes, estimate.solid->peak_bytes) << "the relief's own memory is left out";
  }
  // A filled solid is estimated by its samples.
  PrintParams filled = kept(0.2);
  filled.undercuts = Undercuts::Fill;
  filled.samples = 200;
  const RunEstimate estimate = estimate_printable(mesh, along_minus_z(), filled);
  ASSERT_TRUE(estimate.solid);
  EXPECT_FALSE(estimate.solid->kept);
  EXPECT_GT(estimate.solid->samples, 200.0 * 100.0);
}

TEST(SolidBudget, ARunOverTheLimitIsRefusedBeforeAnyWorkWithAResolutionThatFits) {
  const Mesh mesh = shapes::skeleton(2);
  const PrintParams print = kept(0.05);
  ReliefParams params = along_minus_z();
  const RunEstimate estimate = estimate_printable(mesh, params, print);
  params.solve.memory_limit_bytes = 0.5 * estimate.peak_bytes;
  bool heard = false;
  std::string refusal;
  try {
    make_printable(mesh, params, print, std::nullopt, [&](const StageEvent&) { return heard = true; });
  } catch (const InputError& e) {
    refusal = e.what();
  }
  EXPECT_FALSE(heard) << "a stage started before the refusal";
  std::smatch found;
  ASSERT_TRUE(std::regex_search(refusal, found, std::regex("choose a resolution of at least ([0-9.]+) mm"))) << refusal;
  const double fits = std::stod(found[1]);
  EXPECT_GT(fits, print.resolution_mm);
  PrintParams coarser = print;
  coarser.resolution_mm = fits;
  EXPECT_LE(estimate_printable(mesh, params, coarser).peak_bytes, params.solve.memory_limit_bytes);
  coarser.resolution_mm = fits - 0.01;
  EXPECT_GT(estimate_printable(mesh, params, coarser).peak_bytes, params.solve.memory_limit_bytes)
      << "a finer resolution would have fitted";
  // The dry run says the same.
  const nlohmann::json dry = estimate_json(estimate, params.solve.memory_limit_bytes);
  EXPECT_FALSE(dry["fits"].get<bool>());
  EXPECT_EQ(dry["refusal"], refusal);
  EXPECT_EQ(dry["solid"]["finest_resolution_mm"].get<double>(), fits);
}

// Sheets are thin: thickened, their voxels cover both their sides, twice the faces their area
// alone gives. The estimate learns of them once the volume is made, and refuses there, before the
// meshing, a solid whose thin parts take it over the limit.
TEST(SolidBudget, ThinPartsCountAgainAndCanRefuseTheSolidBeforeItIsMeshed) {
  // Louvres: flat slats tilted to the view, apart. A slat is a plane, so the fan that closes its
  // border lies in it too, and so does its relief.
  std::vector<Mesh> slats;
  for (int k = 0; k < 4; ++k) {
    Mesh slat = shapes::height_field(12, [](double, double) { return 0.0; });
    for (Eigen::Index v = 0; v < slat.vertices.rows(); ++v) {
      const double across = 0.5 * (slat.vertices(v, 0) + 1.0), along = slat.vertices(v, 1);
      slat.vertices.row(v) << 0.6 * k + 0.3 * across, along, 0.3 * across;
    }
    slats.push_back(slat);
  }
  const Mesh sheet = join_meshes(slats);
  const PrintParams print = kept(0.2);
  const Printable made = make_printable(sheet, along_minus_z(), print);
  const SolidFigures& f = made.solid_figures;
  ASSERT_GT(f.thin_area_mm2, 0.5 * f.area_mm2) << "the slats are not found thin";
  const SolidEstimate without = estimate_kept_solid(f.area_mm2, print.resolution_mm);
  const SolidEstimate with = estimate_kept_solid(f.area_mm2, print.resolution_mm, f.thin_area_mm2);
  std::cout << "faces: " << f.faces_voxelized << " made, " << without.faces << " estimated from the area, " << with.faces
            << " with the thin parts\n";
  const double voxelized = static_cast<double>(f.faces_voxelized);
  EXPECT_NEAR(with.faces, voxelized, 0.25 * voxelized);
  EXPECT_LT(without.faces, 0.7 * voxelized) << "the area alone would have been enough";

  ReliefParams params = along_minus_z();
  params.solve.memory_limit_bytes =
      estimate_run(sheet.vertices.rows()).peak_bytes + 0.5 * (without.peak_bytes + with.peak_bytes);
  std::vector<std::string> steps;
  std::string refusal;
  try {
    make_printable(sheet, params, print, std::nullopt, [&](const StageEvent& event) {
      if (event.fraction && (steps.empty() || steps.back() != event.step)) steps.push_back(event.step);
      return true;
    });
  } catch (const InputError& e) {
    refusal = e.what();
  }
  std::smatch found;
  ASSERT_TRUE(std::regex_search(refusal, found, std::regex("choose a resolution of at least ([0-9.]+) mm"))) << refusal;
  ASSERT_FALSE(steps.empty());
  EXPECT_EQ(steps.back(), "thin parts") << "refused elsewhere than before the meshing";
  // The resolution it names fits, thin parts and all.
  const double fits = std::stod(found[1]);
  EXPECT_GT(fits, print.resolution_mm);
  EXPECT_LE(estimate_run(sheet.vertices.rows()).peak_bytes +
                estimate_kept_solid(f.area_mm2, fits, f.thin_area_mm2).peak_bytes,
            params.solve.memory_limit_bytes);
}

TEST(SolidBudget, ThePlateStageTellsItsStepsAndStopsAtOne) {
  const Mesh mesh = shapes::skeleton(2);
  std::vector<std::pair<std::string, double>> steps;
  const Printable made = make_printable(mesh, along_minus_z(), kept(0.4), std::nullopt, [&](const StageEvent& event) {
    if (event.fraction) {
      EXPECT_EQ(event.stage, "plate");
      EXPECT_FALSE(event.seconds);
      steps.emplace_back(event.step, *event.fraction);
    }
    return true;
  });
  ASSERT_FALSE(steps.empty());
  std::vector<std::string> names;
  for (size_t k = 0; k < steps.size(); ++k) {
    EXPECT_GE(steps[k].second, 0.0);
    EXPECT_LE(steps[k].second, 1.0);
    if (k > 0) EXPECT_GE(steps[k].second, steps[k - 1].second) << steps[k].first << " goes back";
    if (names.empty() || names.back() != steps[k].first) names.push_back(steps[k].first);
  }
  const std::vector<std::string> expected = {"sampling the front", "volume",      "thin parts",
                                             "meshing",            "opening the plane", "simplifying",
                                             "simplifying the seams", "closing with the plate"};
  EXPECT_EQ(names, expected);
  // The report times each step, and they add up to the stage.
  double sum = 0.0;
  for (const StageTime& step : made.solid_figures.steps) sum += step.seconds;
  EXPECT_EQ(made.solid_figures.steps.size(), expected.size());
  EXPECT_LE(sum, made.solid_figures.seconds * 1.001);
  EXPECT_GT(sum, 0.5 * made.solid_figures.seconds);

  // Told to stop as it meshes, it stops there.
  try {
    make_printable(mesh, along_minus_z(), kept(0.4), std::nullopt,
                   [](const StageEvent& event) { return event.step != "meshing"; });
    FAIL() << "it did not stop";
  } catch (const Cancelled& stopped) {
    EXPECT_NE(std::string(stopped.what()).find("meshing"), std::string::npos) << stopped.what();
  }
}

TEST(SolidBudget, TheCommandLineRefusesAnOverLimitSolidAndItsTotalIsTheWholeRun) {
  const auto folder = testing::scratch_folder("solid_budget");
  const std::string input = (folder / "skeleton.obj").string(), relief = (folder / "relief.obj").string(),
                    solid = (folder / "solid.3mf").string(), report = (folder / "report.json").string();
  write_mesh_atomic(input, shapes::skeleton(2));
  const std::string print = input + " " + relief + " --width-mm 60 --depth-mm 6 --base-mm 2 --margin-mm 2 --solid " + solid;

  // Its dry run: the solid's memory, and what the run would be refused with.
  const std::string dry = (folder / "dry.json").string();
  const testing::CliRun dry_run = testing::run_cli(print + " --resolution-mm 0.02 --memory-limit-gb 1 --dry-run >" + dry,
                                                   folder / "log.txt");
  ASSERT_EQ(dry_run.exit_code, 0) << dry_run.stderr_text;
  const nlohmann::json estimate = nlohmann::json::parse(std::ifstream(dry))["estimate"];
  EXPECT_FALSE(estimate["fits"].get<bool>());
  EXPECT_EQ(estimate["solid"]["undercuts"], "keep");
  const double finest = estimate["solid"]["finest_resolution_mm"].get<double>();
  EXPECT_GT(finest, 0.02);

  // Refused: exit 2, one line naming the resolution that fits, nothing written.
  const testing::CliRun refused =
      testing::run_cli(print + " --resolution-mm 0.02 --memory-limit-gb 1 --report " + report, folder / "log.txt");
  EXPECT_EQ(refused.exit_code, 2) << refused.stderr_text;
  EXPECT_EQ(std::count(refused.stderr_text.begin(), refused.stderr_text.end(), '\n'), 1) << refused.stderr_text;
  std::ostringstream fits;
  fits << "choose a resolution of at least " << finest << " mm";
  EXPECT_NE(refused.stderr_text.find(fits.str()), std::string::npos) << refused.stderr_text;
  for (const std::string& path : {relief, solid, report}) EXPECT_FALSE(std::filesystem::exists(path)) << path;

  // Made: the closing total is the whole run, the plate stage in it; the peak within the estimate.
  const testing::CliRun made = testing::run_cli(print + " --resolution-mm 0.3 --report " + report, folder / "log.txt");
  ASSERT_EQ(made.exit_code, 0) << made.stderr_text;
  std::smatch plate, total;
  ASSERT_TRUE(std::regex_search(made.stderr_text, plate, std::regex("rilievo: plate +([0-9.]+) s"))) << made.stderr_text;
  ASSERT_TRUE(std::regex_search(made.stderr_text, total, std::regex("rilievo: total +([0-9.]+) s"))) << made.stderr_text;
  EXPECT_GE(std::stod(total[1]), std::stod(plate[1]));
  const std::string dry_made = (folder / "dry_made.json").string();
  ASSERT_EQ(testing::run_cli(print + " --resolution-mm 0.3 --dry-run >" + dry_made, folder / "log.txt").exit_code, 0);
  const double estimated_mb = nlohmann::json::parse(std::ifstream(dry_made))["estimate"]["peak_bytes"].get<double>() / 1e6;
  std::cout << "peak " << made.peak_mb << " MB, estimated " << estimated_mb << " MB\n";
#ifndef RILIEVO_ADDRESS_SANITIZER  // its shadow memory and quarantine are not the run's; the main suite measures it
  EXPECT_LE(made.peak_mb, estimated_mb) << "the estimate is meant from above";
#endif
}

}  // namespace
}  // namespace rilievo
