// The rilievo command line: results, reports, progress, and bad input that leaves nothing behind.
#include "cli_run.hpp"
#include "relief_checks.hpp"

#include <rilievo/mesh_io.hpp>
#include <rilievo/relief.hpp>
#include <rilievo/shapes.hpp>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

namespace rilievo {
namespace {

namespace fs = std::filesystem;

using testing::CliRun;

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    folder_ = testing::scratch_folder(std::string("cli_") + info->name());
    write_mesh_atomic(path("skeleton.obj"), shapes::skeleton(2));
  }
  void TearDown() override { fs::remove_all(folder_); }

  std::string path(const std::string& name) const { return (folder_ / name).string(); }

  CliRun run(const std::string& arguments) const { return testing::run_cli(arguments, path("stderr.txt")); }

  // The folder holds exactly these files: no partial output, no temporary left over.
  void expect_files(std::vector<std::string> names) const {
    std::vector<std::string> present;
    for (const auto& entry : fs::directory_iterator(folder_)) present.push_back(entry.path().filename().string());
    std::sort(present.begin(), present.end());
    std::sort(names.begin(), names.end());
    EXPECT_EQ(present, names);
  }

  void write_text(const std::string& name, const std::string& text) const { std::ofstream(path(name)) << text; }

  void expect_refused(const std::string& arguments, const std::string& reason_part) const {
    SCOPED_TRACE(arguments);
    const CliRun result = run(arguments);
    EXPECT_NE(result.exit_code, 0);
    EXPECT_EQ(result.stderr_text.rfind("rilievo: error: ", 0), 0u) << result.stderr_text;
    EXPECT_EQ(std::count(result.stderr_text.begin(), result.stderr_text.end(), '\n'), 1) << result.stderr_text;
    EXPECT_NE(result.stderr_text.find(reason_part), std::string::npos) << result.stderr_text;
    EXPECT_FALSE(fs::exists(path("out.obj")));
  }

  fs::path folder_;
};

TEST_F(Cli, WritesReliefAndReportWithProgressPerStage) {
  const CliRun result = run(path("skeleton.obj") + " " + path("out.ply") + " --report " + path("report.json"));
  ASSERT_EQ(result.exit_code, 0) << result.stderr_text;
  for (const char* stage : {"frame", "locate", "back_handles", "attach", "targets", "enhance", "solve", "quality", "total"})
    EXPECT_NE(result.stderr_text.find(std::string("rilievo: ") + stage), std::string::npos) << stage;

  const Mesh input = read_mesh(path("skeleton.obj"));
  const Mesh output = read_mesh(path("out.ply"));
  EXPECT_EQ(output.vertices.rows(), input.vertices.rows());
  EXPECT_EQ(output.faces, input.faces);

  const nlohmann::json report = nlohmann::json::parse(std::ifstream(path("report.json")));
  EXPECT_EQ(report["input"]["vertices"], input.vertices.rows());
  EXPECT_EQ(report["input"]["faces"], input.faces.rows());
  EXPECT_EQ(report["params"]["alpha"], 0.4);
  EXPECT_TRUE(report["params"]["t"] == 0.7 || report["params"]["t"] == 0.3) << report["params"]["t"];  // 23 parts
  EXPECT_EQ(report["params"]["t_auto"], true);
  EXPECT_EQ(report["params"]["grid"], 20);
  EXPECT_EQ(report["params"]["groups"], 10);
  EXPECT_EQ(report["quality"]["front_cut"], 0.0);
  const double diagonal = (output.vertices.colwise().maxCoeff() - output.vertices.colwise().minCoeff()).norm();
  for (const int v : report["handles"]["attaching"].get<std::vector<int>>())
    EXPECT_LE(std::abs(output.vertices(v, 2)), 1e-6 * diagonal);
  expect_files({"skeleton.obj", "out.ply", "report.json"});
}

TEST_F(Cli, HandlesFromAReportComeBackAsGiven) {
  ASSERT_EQ(run(path("skeleton.obj") + " " + path("first.obj") + " --quiet --report " + path("first.json")).exit_code, 0);
  nlohmann::json report = nlohmann::json::parse(std::ifstream(path("first.json")));
  auto attaching = report["handles"]["attaching"].get<std::vector<int>>();
  ASSERT_GE(attaching.size(), 4u);
  attaching.resize(attaching.size() / 2);
  attaching.push_back(0);
  nlohmann::json edited = {{"attaching", attaching}, {"back", report["handles"]["back"]}};
  write_text("edited.json", edited.dump());
  const CliRun result = run(path("skeleton.obj") + " " + path("second.obj") + " --quiet --handles " +
                         path("edited.json") + " --report " + path("second.json"));
  ASSERT_EQ(result.exit_code, 0) << result.stderr_text;
  const nlohmann::json second = nlohmann::json::parse(std::ifstream(path("second.json")));
  auto expected = attaching;
  std::sort(expected.begin(), expected.end());
  EXPECT_EQ(second["handles"]["attaching"].get<std::vector<int>>(), expected);
  const Mesh output = read_mesh(path("second.obj"));
  for (const int v : attaching) EXPECT_NEAR(output.vertices(v, 2), 0.0, 1e-9);
}

TEST_F(Cli, SeveralInputsMakeOneReliefWrittenIntoAFolder) {
  write_mesh_atomic(path("blob.ply"), shapes::blob_with_vertices(800));
  fs::create_directories(path("out"));
  const CliRun result = run(path("skeleton.obj") + " " + path("blob.ply") + " -o " + path("out") +
                            " --quiet --eye 0.2 0.1 6 --report " + path("out/report.json"));
  ASSERT_EQ(result.exit_code, 0) << result.stderr_text;
  const Mesh skeleton = read_mesh(path("skeleton.obj")), blob = read_mesh(path("blob.ply"));
  const Mesh made_skeleton = read_mesh(path("out/skeleton.obj")), made_blob = read_mesh(path("out/blob.ply"));
  EXPECT_EQ(made_skeleton.faces, skeleton.faces);
  EXPECT_EQ(made_blob.faces, blob.faces);
  const nlohmann::json report = nlohmann::json::parse(std::ifstream(path("out/report.json")));
  EXPECT_EQ(report["input"]["vertices"], skeleton.vertices.rows() + blob.vertices.rows());
  EXPECT_EQ(report["frame"]["projection"], "perspective");
  // One relief: Python's of the two meshes joined, the same vertices in turn.
  ReliefParams params;
  params.frame.eye = Eigen::Vector3d(0.2, 0.1, 6.0);
  const Relief joined = make_relief(join_meshes({skeleton, blob}), params);
  const Vertices written = join_meshes({made_skeleton, made_blob}).vertices;
  EXPECT_LT((written - joined.vertices).cwiseAbs().maxCoeff(), 1e-5 * testing::bounding_diagonal(joined.vertices));
  // Its attaching points, of both meshes, are on one plane.
  const std::vector<int> attaching = report["handles"]["attaching"].get<std::vector<int>>();
  ASSERT_FALSE(attaching.empty());
  EXPECT_TRUE(std::any_of(attaching.begin(), attaching.end(), [&](int v) { return v >= skeleton.vertices.rows(); }));
  for (const int v : attaching) EXPECT_NEAR(written(v, 2), 0.0, 1e-5);
}

TEST_F(Cli, SeveralInputsAreRefusedWhereTheirOutputsWouldClash) {
  fs::create_directories(path("out"));
  fs::create_directories(path("other"));
  write_mesh_atomic(path("other/skeleton.obj"), shapes::skeleton(1));
  const auto refused = [&](const std::string& arguments, const std::string& reason) {
    SCOPED_TRACE(arguments);
    const CliRun result = run(arguments);
    EXPECT_EQ(result.exit_code, 2) << result.stderr_text;
    EXPECT_EQ(std::count(result.stderr_text.begin(), result.stderr_text.end(), '\n'), 1) << result.stderr_text;
    EXPECT_NE(result.stderr_text.find(reason), std::string::npos) << result.stderr_text;
    EXPECT_TRUE(fs::is_empty(path("out")));
  };
  refused(path("skeleton.obj") + " " + path("other/skeleton.obj") + " -o " + path("out"), "two inputs are named");
  refused(path("skeleton.obj") + " -o " + path("missing"), "does not exist");
  refused(path("skeleton.obj") + " " + path("skeleton.obj") + " " + path("out/a.obj"), "INPUT OUTPUT");
  refused(path("skeleton.obj") + " -o " + folder_.string(), "over its own input");
  refused(path("skeleton.obj") + " " + path("out/a.obj") + " --eye 0 0 0", "in front of the eye");
}

TEST_F(Cli, InputFrameMapsBackToTheModelsPlace) {
  ASSERT_EQ(run(path("skeleton.obj") + " " + path("out.obj") + " --quiet --frame input").exit_code, 0);
  const Mesh input = read_mesh(path("skeleton.obj"));
  const Mesh output = read_mesh(path("out.obj"));
  // The default view is along −z: x and y stay exactly, only z moves.
  EXPECT_LT((output.vertices.leftCols<2>() - input.vertices.leftCols<2>()).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_GT((output.vertices.col(2) - input.vertices.col(2)).cwiseAbs().maxCoeff(), 1e-3);
}

TEST_F(Cli, BadArgumentsAreRefusedWithOneLineAndNoFile) {
  const std::string io = path("skeleton.obj") + " " + path("out.obj");
  expect_refused(io + " --alpha 0", "alpha");
  expect_refused(io + " --alpha 1.5", "alpha");
  expect_refused(io + " --t 2", "t must be");
  expect_refused(io + " --t -0.5", "t must be");
  expect_refused(io + " --grid 0", "grid");
  expect_refused(io + " --groups 0", "groups");
  expect_refused(io + " --theta -5", "theta");
  expect_refused(io + " --beta much", "beta");
  expect_refused(io + " --beta -1", "beta");
  expect_refused(io + " --view 0 0 0", "view vector");
  expect_refused(io + " --up 0 0 0", "up vector");
  expect_refused(io + " --view 0 1 0 --up 0 -2 0", "parallel");
  expect_refused(io + " --method magic", "unknown method");
  expect_refused(io + " --frame sideways", "frame");
  expect_refused(path("skeleton.obj") + " " + path("out.xyz"), "not a mesh file");
  expect_files({"skeleton.obj"});
}

TEST_F(Cli, BadMeshesAreRefusedWithOneLineAndNoFile) {
  expect_refused(path("missing.obj") + " " + path("out.obj"), "no such file");
  write_text("empty.obj", "# nothing here\n");
  expect_refused(path("empty.obj") + " " + path("out.obj"), "no triangles");
  write_text("points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
  expect_refused(path("points.obj") + " " + path("out.obj"), "no triangles");
  write_text("nan.obj", "v 0 0 0\nv 1 0 nan\nv 0 1 0\nf 1 2 3\n");
  expect_refused(path("nan.obj") + " " + path("out.obj"), "non-finite");
  write_text("inf.off", "OFF\n3 1 0\n0 0 0\n1 0 inf\n0 1 0\n3 0 1 2\n");
  expect_refused(path("inf.off") + " " + path("out.obj"), "non-finite");
  {
    // Binary PLY carries NaN as it is: the reader keeps it and validation names it.
    std::ofstream ply(path("nan.ply"), std::ios::binary);
    ply << "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
           "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
    const float coordinates[9] = {0, 0, 0, 1, 0, std::nanf(""), 0, 1, 0};
    ply.write(reinterpret_cast<const char*>(coordinates), sizeof coordinates);
    const unsigned char corners = 3;
    const int face[3] = {0, 1, 2};
    ply.write(reinterpret_cast<const char*>(&corners), 1);
    ply.write(reinterpret_cast<const char*>(face), sizeof face);
  }
  expect_refused(path("nan.ply") + " " + path("out.obj"), "non-finite coordinate");
  write_text("noise.ply", "this is not a ply file\n");
  expect_refused(path("noise.ply") + " " + path("out.obj"), "noise.ply");
  write_text("flat.obj", "v 0 0 0\nv 0 0 0\nv 0 0 0\nf 1 2 3\n");
  expect_refused(path("flat.obj") + " " + path("out.obj"), "no extent");
}

TEST_F(Cli, HandleFilesNamingMissingVerticesAreRefused) {
  const std::string io = path("skeleton.obj") + " " + path("out.obj");
  write_text("far.json", R"({"attaching": [0, 99999999]})");
  expect_refused(io + " --handles " + path("far.json"), "does not exist");
  write_text("negative.json", R"({"handles": {"back": [-1]}})");
  expect_refused(io + " --handles " + path("negative.json"), "does not exist");
  write_text("broken.json", R"({"attaching": [0, )");
  expect_refused(io + " --handles " + path("broken.json"), "not valid JSON");
  write_text("none.json", R"({"something": []})");
  expect_refused(io + " --handles " + path("none.json"), "none of");
  expect_refused(io + " --handles " + path("absent.json"), "cannot open");
  for (const char* start : {"0", "-0.5", "4.5", "\"far\"", "1e300"}) {
    write_text("start.json", std::string(R"({"attaching": [0], "depth_fit_start": )") + start + "}");
    expect_refused(io + " --handles " + path("start.json"), "depth_fit_start");
  }
}

// A report's handles make its relief again, wherever its depth fit started (a Live re-solve's or
// an edit's start is not α): `--handles REPORT` starts where the report says.
TEST_F(Cli, AReportsHandlesStartTheDepthFitWhereItsStarted) {
  ASSERT_EQ(run(path("skeleton.obj") + " " + path("first.obj") + " --quiet --report " + path("first.json")).exit_code, 0);
  nlohmann::json report = nlohmann::json::parse(std::ifstream(path("first.json")));
  // Where a run given this file as its handles started its depth fit.
  const auto started_with = [&](const nlohmann::json& handles) {
    write_text("given.json", handles.dump());
    const CliRun result = run(path("skeleton.obj") + " " + path("again.obj") + " --quiet --handles " + path("given.json") +
                              " --report " + path("again.json"));
    EXPECT_EQ(result.exit_code, 0) << result.stderr_text;
    return nlohmann::json::parse(std::ifstream(path("again.json")))["solve"]["depth_fit_start"].get<double>();
  };
  // A first run's: the compression the search on its first fixed set predicted from α.
  const double predicted = report["solve"]["depth_fit_start"].get<double>();
  EXPECT_GT(predicted, 0.4);
  EXPECT_GT(report["solve"]["depth_predictions"].get<int>(), 0);
  EXPECT_EQ(started_with(report), predicted);
  report["solve"]["depth_fit_start"] = 0.9;
  EXPECT_EQ(started_with(report), 0.9);
  // Its own handles object may say it too; without a start, a run predicts one from α, as the
  // first run did (to rounding: the threads the two runs took may differ).
  nlohmann::json sets = report["handles"];
  sets["depth_fit_start"] = 1.1;
  EXPECT_EQ(started_with(sets), 1.1);
  sets.erase("depth_fit_start");
  EXPECT_NEAR(started_with(sets), predicted, 1e-9 * predicted);
}

TEST_F(Cli, FailureLeavesAnExistingOutputUntouched) {
  write_text("out.obj", "keep me\n");
  const CliRun result = run(path("skeleton.obj") + " " + path("out.obj") + " --alpha 7");
  EXPECT_EQ(result.exit_code, 2);
  std::ifstream file(path("out.obj"));
  std::string line;
  std::getline(file, line);
  EXPECT_EQ(line, "keep me");
}

TEST_F(Cli, EveryFormatRoundTrips) {
  // A single blob: STL keeps no vertex identity, so only a mesh without coincident vertices
  // comes back with the same faces.
  const Mesh blob = shapes::blob(3);
  write_mesh_atomic(path("blob.obj"), blob);
  for (const char* ext : {".obj", ".ply", ".off", ".stl"}) {
    SCOPED_TRACE(ext);
    const std::string out = path(std::string("out") + ext);
    ASSERT_EQ(run(path("blob.obj") + " " + out + " --quiet").exit_code, 0);
    const Mesh output = read_mesh(out);
    EXPECT_EQ(output.vertices.rows(), blob.vertices.rows());
    EXPECT_EQ(output.faces.rows(), blob.faces.rows());
    fs::remove(out);
  }
}

}  // namespace
}  // namespace rilievo

namespace rilievo {
namespace {

// Reads a PNG's width and height from its header (the signature and IHDR, as libpng wrote them).
std::pair<int, int> png_size(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  unsigned char header[24] = {};
  file.read(reinterpret_cast<char*>(header), sizeof header);
  const unsigned char signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (!file || !std::equal(signature, signature + 8, header)) return {0, 0};
  const auto big_endian = [&](int at) { return (header[at] << 24) | (header[at + 1] << 16) | (header[at + 2] << 8) | header[at + 3]; };
  return {big_endian(16), big_endian(20)};
}

TEST_F(Cli, PreviewWritesThreePictures) {
  const CliRun result = run(path("skeleton.obj") + " " + path("out.obj") + " --preview " + path("look"));
  ASSERT_EQ(result.exit_code, 0) << result.stderr_text;
  for (const char* name : {"look_front.png", "look_side.png", "look_angle.png"}) {
    SCOPED_TRACE(name);
    const auto [width, height] = png_size(path(name));
    EXPECT_GE(std::max(width, height), 512);  // 512 px panels, side by side or with a legend
    EXPECT_GT(std::min(width, height), 10);
  }
  expect_files({"skeleton.obj", "out.obj", "look_front.png", "look_side.png", "look_angle.png"});
}

}  // namespace
}  // namespace rilievo
