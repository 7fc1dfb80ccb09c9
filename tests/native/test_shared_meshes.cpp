// The real meshes of ../shared/meshes, through the command line, each seen from its front.
// They are not part of the repository: when the folder is absent these tests skip and say so.
#include "cli_run.hpp"
#include "fixtures.hpp"

#include <rilievo/mesh_io.hpp>
#include <rilievo/relief.hpp>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <Eigen/Geometry>

#include <filesystem>
#include <fstream>
#include <string>

namespace rilievo {
namespace {

namespace fs = std::filesystem;

struct SharedMesh {
  const char* file;
  Eigen::Vector3d view;  // chosen by looking at each model: the side a relief would show
};

// The single-part meshes of shared/meshes/MANIFEST.tsv (components = 1).
const SharedMesh single_part[] = {
    {"armadillo-libigl.obj", {0, 0, -1}}, {"armadillo-oded.obj", {0, 0, -1}},
    {"bunny-oded.obj", {0, 0, -1}},       {"cow.obj", {0, 0, -1}},
    {"decimated-knight.off", {0, 0, 1}},  {"demosthenes-low-res.obj", {0, 0, -1}},
    {"fertility.off", {0, 0, -1}},        {"goathead.obj", {1, 0, 0}},
    {"horse.ply", {-1, 0, 0}},            {"human-man-smpl.obj", {0, 0, -1}},
    {"igea.ply", {0, 0, -1}},             {"max-planck-decimated.obj", {0, 0, 1}},
    {"npm-bunny.obj", {0, 0, -1}},        {"spot.obj", {0, 0, 1}},
    {"stanford-bunny.obj", {0, 0, -1}},
};

fs::path shared_meshes() { return fs::path(RILIEVO_SHARED_MESHES); }

class SharedSinglePart : public ::testing::TestWithParam<SharedMesh> {};

TEST_P(SharedSinglePart, FrontReliefKeepsTheInvariants) {
  const SharedMesh& mesh = GetParam();
  const fs::path input = shared_meshes() / mesh.file;
  if (!fs::exists(input)) GTEST_SKIP() << "shared meshes absent: " << input << " not found, test skipped";

  const fs::path folder = testing::scratch_folder(std::string("shared_") + mesh.file);
  const fs::path output = folder / "relief.obj", report_path = folder / "report.json";
  const std::string command = std::string(RILIEVO_CLI) + " " + input.string() + " " + output.string() +
                              " --quiet --report " + report_path.string() + " --view " +
                              std::to_string(mesh.view.x()) + " " + std::to_string(mesh.view.y()) + " " +
                              std::to_string(mesh.view.z());
  ASSERT_EQ(std::system(command.c_str()), 0) << command;

  const Mesh original = read_mesh(input.string());
  const Mesh relief = read_mesh(output.string());
  const nlohmann::json report = nlohmann::json::parse(std::ifstream(report_path));
  fs::remove_all(folder);

  EXPECT_EQ(relief.vertices.rows(), original.vertices.rows());
  EXPECT_EQ(relief.faces.rows(), original.faces.rows());
  EXPECT_EQ(relief.faces, original.faces);
  EXPECT_EQ(report["input"]["parts"], 1);

  const double diagonal = (relief.vertices.colwise().maxCoeff() - relief.vertices.colwise().minCoeff()).norm();
  const auto attaching = report["handles"]["attaching"].get<std::vector<int>>();
  for (const int v : attaching) EXPECT_LE(std::abs(relief.vertices(v, 2)), 1e-6 * diagonal) << v;
  if (original.vertices.rows() > 1000) EXPECT_GE(attaching.size(), 4u);
  EXPECT_EQ(report["quality"]["front_cut"], 0.0);

  // x and y: the input rotated so the view runs along −z (up +y), about its bounding-box centre,
  // to the precision of the files (OpenMesh's readers keep single-precision coordinates).
  const Eigen::Vector3d toward_viewer = -mesh.view.normalized();
  const Eigen::Vector3d up = Eigen::Vector3d::UnitY();
  const Eigen::Vector3d x_axis = up.cross(toward_viewer);
  const Eigen::RowVector3d centre =
      0.5 * (original.vertices.colwise().minCoeff() + original.vertices.colwise().maxCoeff());
  double worst = 0.0;
  for (Eigen::Index v = 0; v < original.vertices.rows(); ++v) {
    const Eigen::Vector3d p = (original.vertices.row(v) - centre).transpose();
    worst = std::max({worst, std::abs(relief.vertices(v, 0) - x_axis.dot(p)), std::abs(relief.vertices(v, 1) - up.dot(p))});
  }
  EXPECT_LE(worst, 1e-6 * diagonal);
}

INSTANTIATE_TEST_SUITE_P(Meshes, SharedSinglePart, ::testing::ValuesIn(single_part),
                         [](const ::testing::TestParamInfo<SharedMesh>& info) { return testing::test_name_of(info.param.file); });

}  // namespace
}  // namespace rilievo

namespace rilievo {
namespace {

TEST(SharedReference, GuardRoundsOnAKeptFactorizationAgreeWithTheReferenceBackend) {
  // igea's run pins front-visible vertices in two rounds, each a Schur update of the first
  // round's factorization by sparse forward solves: the reference factors each afresh.
  const fs::path input = shared_meshes() / "igea.ply";
  if (!fs::exists(input)) GTEST_SKIP() << "shared meshes absent: " << input << " not found, test skipped";
  const Mesh mesh = read_mesh(input.string());
  ReliefParams params;
  params.frame.view = Eigen::Vector3d(0, 0, -1);
  const ReliefSolver fast(mesh, params);
  params.solve.backend = SolveBackend::Reference;
  const Relief reference = make_relief(mesh, params);
  ASSERT_GT(fast.relief().guard_rounds, 0);
  EXPECT_LT(fast.factorizations(), 1 + fast.relief().guard_rounds) << "a round factored again: no update was tested";
  EXPECT_EQ(fast.relief().guards, reference.guards);
  EXPECT_LT((fast.relief().depth - reference.depth).cwiseAbs().maxCoeff(),
            1e-8 * (1.0 + reference.depth.cwiseAbs().maxCoeff()));
}

}  // namespace
}  // namespace rilievo
