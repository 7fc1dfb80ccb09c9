// Ready to make: exact depth, size in millimetres, the plate solid (checked with CGAL) and the
// 16-bit height map (read back with libpng).
#include "cli_run.hpp"
#include "fixtures.hpp"
#include "relief_checks.hpp"
#include "solid_checks.hpp"

#include <rilievo/mesh_io.hpp>
#include <rilievo/printable.hpp>
#include <rilievo/shapes.hpp>

#include <gtest/gtest.h>
#include <png.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

namespace rilievo {
namespace {

struct Gray16 {
  int width = 0, height = 0;
  std::vector<int> pixels;
};

Gray16 read_gray16(const std::string& path) {
  Gray16 image;
  FILE* file = std::fopen(path.c_str(), "rb");
  if (!file) return image;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    std::fclose(file);
    return {};
  }
  png_init_io(png, file);
  png_read_info(png, info);
  EXPECT_EQ(png_get_bit_depth(png, info), 16);
  EXPECT_EQ(png_get_color_type(png, info), PNG_COLOR_TYPE_GRAY);
  image.width = static_cast<int>(png_get_image_width(png, info));
  image.height = static_cast<int>(png_get_image_height(png, info));
  std::vector<png_byte> row(png_get_rowbytes(png, info));
  for (int y = 0; y < image.height; ++y) {
    png_read_row(png, row.data(), nullptr);
    for (int x = 0; x < image.width; ++x) image.pixels.push_back(row[2 * x] << 8 | row[2 * x + 1]);
  }
  png_destroy_read_struct(&png, &info, nullptr);
  std::fclose(file);
  return image;
}

using testing::along_minus_z;

TEST(Printable, SkeletonAtExactDepthAndWidthOnARectangularPlate) {
  const Mesh mesh = shapes::skeleton(2);
  PrintParams print;
  print.width_mm = 120.0;
  print.depth = 9.0;  // mm, with a size given
  print.base_mm = 3.0;
  print.margin_mm = 5.0;
  print.samples = 200;
  print.resolution_mm = 0.5;  // the kept solid's voxels: coarse, for a quick test
  const Printable made = make_printable(mesh, along_minus_z(), print);

  ASSERT_TRUE(made.fit);
  EXPECT_NEAR(made.depth_mm, 9.0, 9.0 * 1e-3);
  EXPECT_NEAR(made.fit->correction, 1.0, 5e-3) << "the depth came from α, not from scaling";
  EXPECT_NEAR(made.width_mm, 120.0, 120.0 * 1e-3);
  const Vertices& relief = made.relief.vertices;
  EXPECT_NEAR(relief.col(0).maxCoeff() - relief.col(0).minCoeff(), 120.0, 0.12);
  EXPECT_NEAR(relief.col(2).maxCoeff(), 9.0, 9e-3);
  for (const int v : made.result.handles.attaching) EXPECT_NEAR(relief(v, 2), 0.0, 1e-6) << "attaching point " << v;
  EXPECT_EQ(made.result.quality.front_cut, 0.0);

  const Mesh& solid = made.solid;
  testing::expect_printable_solid(solid);
  EXPECT_DOUBLE_EQ(solid.vertices.col(2).minCoeff(), -3.0);
  for (Eigen::Index v = 0; v < solid.vertices.rows(); ++v)
    if (solid.vertices(v, 2) < 0.0) EXPECT_EQ(solid.vertices(v, 2), -3.0) << "the back is not flat";
  EXPECT_NEAR(solid.vertices.col(2).maxCoeff(), 9.0, 9e-3);
  EXPECT_NEAR(solid.vertices.col(0).maxCoeff() - solid.vertices.col(0).minCoeff(), 130.0, 0.13);
  const double relief_height = relief.col(1).maxCoeff() - relief.col(1).minCoeff();
  EXPECT_NEAR(solid.vertices.col(1).maxCoeff() - solid.vertices.col(1).minCoeff(), relief_height + 10.0,
              (relief_height + 10.0) * 1e-3);
}

TEST(Printable, MultiPartFigureOnItsSilhouette) {
  const Mesh mesh = shapes::figure(3);  // separate, overlapping parts
  PrintParams print;
  print.height_mm = 80.0;
  print.base_mm = 2.0;
  print.margin_mm = 3.0;
  print.outline = Outline::Silhouette;
  print.samples = 160;
  print.resolution_mm = 0.5;
  const Printable made = make_printable(mesh, along_minus_z(), print);
  EXPECT_NEAR(made.height_mm, 80.0, 0.08);
  testing::expect_printable_solid(made.solid);
  EXPECT_DOUBLE_EQ(made.solid.vertices.col(2).minCoeff(), -2.0);
  // The silhouette plate is smaller than the rectangle around it.
  print.outline = Outline::Rectangle;
  const Printable boxed = make_printable(mesh, along_minus_z(), print);
  EXPECT_LT(CGAL::Polygon_mesh_processing::volume(testing::surface_mesh_of(made.solid)),
            CGAL::Polygon_mesh_processing::volume(testing::surface_mesh_of(boxed.solid)));
}

TEST(Printable, DepthInInputUnitsWithoutASize) {
  const Mesh mesh = shapes::skeleton(2);
  const Relief free = make_relief(mesh, along_minus_z());
  const double wanted = 0.5 * free.vertices.col(2).maxCoeff();
  PrintParams print;
  print.depth = wanted;
  const Printable made = make_printable(mesh, along_minus_z(), print);
  EXPECT_DOUBLE_EQ(made.mm_per_unit, 1.0);
  EXPECT_NEAR(made.relief.vertices.col(2).maxCoeff(), wanted, wanted * 1e-3);
  EXPECT_LT(made.fit->alpha, 0.4);  // flatter: a smaller α, not a squashed relief
  EXPECT_EQ(made.solid.faces.rows(), 0) << "no base, no solid";
}

TEST(Printable, HeightMapReadsBackWithItsPeakAndPlane) {
  const Mesh mesh = shapes::figure(3);
  PrintParams print;
  print.width_mm = 60.0;
  print.margin_mm = 4.0;
  print.dpi = 100.0;
  const Printable made = make_printable(mesh, along_minus_z(), print);
  const auto path = testing::scratch_folder("height_map") / "map.png";
  write_height_map(path.string(), made.height_map);
  const Gray16 image = read_gray16(path.string());
  std::filesystem::remove(path);
  ASSERT_EQ(image.width, made.height_map.width);
  ASSERT_EQ(image.height, made.height_map.height);
  EXPECT_NEAR(made.height_map.pixel_mm, 25.4 / 100.0, 1e-12);
  // The highest pixel is 65535, where the relief's highest vertex is.
  const auto peak = std::max_element(image.pixels.begin(), image.pixels.end());
  EXPECT_EQ(*peak, 65535);
  Eigen::Index top = 0;
  made.relief.vertices.col(2).maxCoeff(&top);
  const double x0 = made.relief.vertices.col(0).minCoeff() - 4.0, y1 = made.relief.vertices.col(1).maxCoeff() + 4.0;
  const int column = static_cast<int>(std::lround((made.relief.vertices(top, 0) - x0) / made.height_map.pixel_mm));
  const int row = static_cast<int>(std::lround((y1 - made.relief.vertices(top, 1)) / made.height_map.pixel_mm));
  ASSERT_TRUE(column >= 0 && row >= 0 && column < image.width && row < image.height);
  EXPECT_EQ(image.pixels[static_cast<size_t>(row) * image.width + column], 65535);  // ties (a symmetric peak) allowed
  // The margin is plane: 0 in every corner.
  for (const int corner : {0, image.width - 1, (image.height - 1) * image.width, image.height * image.width - 1})
    EXPECT_EQ(image.pixels[corner], 0);
  // The relief covers a good share of the plate, and the map is the solid's front: same grid.
  const long covered = std::count_if(image.pixels.begin(), image.pixels.end(), [](int p) { return p > 0; });
  EXPECT_GT(covered, static_cast<long>(image.pixels.size()) / 20) << "the relief covers hardly any pixel";
  EXPECT_GT(made.depth_mm, 0.0);
}

TEST(Printable, BadCombinationsAreRefused) {
  const Mesh mesh = shapes::skeleton(1);
  const auto refused = [&](PrintParams print, const std::string& words) {
    try {
      make_printable(mesh, along_minus_z(), print);
      ADD_FAILURE() << "accepted: " << words;
    } catch (const InputError& error) {
      EXPECT_NE(std::string(error.what()).find(words), std::string::npos) << error.what();
    }
  };
  PrintParams negative_base;
  negative_base.base_mm = -1.0;
  refused(negative_base, "base thickness");
  PrintParams zero_width;
  zero_width.width_mm = 0.0;
  refused(zero_width, "width");
  PrintParams too_deep;
  too_deep.depth = 1e6;
  refused(too_deep, "more than the model's own depth");
  PrintParams both;
  both.dpi = 100.0;
  both.samples = 100;
  refused(both, "not both");
  PrintParams fine;
  fine.samples = 4;
  refused(fine, "sample count");
}

// The CLI's exit code, its message in *message.
int run_cli(const std::string& arguments, std::string* message) {
  const testing::CliRun run =
      testing::run_cli(arguments, testing::scratch_folder("printable_cli_log") / "log.txt");
  *message = run.stderr_text;
  return run.exit_code;
}

TEST(Printable, CommandLineWritesASolidSTLThatReadsBackClosed) {
  const auto folder = testing::scratch_folder("printable_cli");
  const std::string input = (folder / "figure.obj").string();
  write_mesh_atomic(input, shapes::figure(3));
  const std::string out = (folder / "relief.obj").string(), solid = (folder / "solid.stl").string(),
                    map = (folder / "map.png").string(), report = (folder / "report.json").string();
  std::string message;
  ASSERT_EQ(run_cli(input + " " + out + " --width-mm 90 --depth-mm 8 --base-mm 2.5 --margin-mm 4 --samples 150 --undercuts fill --solid " +
                        solid + " --height-map " + map + " --report " + report + " --quiet",
                    &message),
            0)
      << message;
  const Mesh read_back = read_mesh(solid);  // binary STL, single precision
  testing::expect_printable_solid(read_back);
  EXPECT_NEAR(read_back.vertices.col(2).maxCoeff(), 8.0, 8e-3);
  EXPECT_NEAR(read_back.vertices.col(2).minCoeff(), -2.5, 1e-5);
  EXPECT_NEAR(read_back.vertices.col(0).maxCoeff() - read_back.vertices.col(0).minCoeff(), 98.0, 0.098);
  const nlohmann::json printed = nlohmann::json::parse(std::ifstream(report))["print"];
  EXPECT_NEAR(printed["width_mm"].get<double>(), 90.0, 0.09);
  EXPECT_NEAR(printed["depth_mm"].get<double>(), 8.0, 8e-3);
  EXPECT_EQ(read_gray16(map).width, printed["height_map"]["width"].get<int>());

  // Bad combinations: one line, exit 2, nothing written.
  for (const std::string& bad : std::vector<std::string>{" --solid " + solid + "2.stl", " --base-mm -1", " --width-mm 0",
                                " --depth 1e9", " --height-map " + map + ".jpg", " --outline round"}) {
    EXPECT_EQ(run_cli(input + " " + (folder / "bad.obj").string() + bad + " --quiet", &message), 2) << bad;
    EXPECT_EQ(std::count(message.begin(), message.end(), '\n'), 1) << message;
    EXPECT_FALSE(std::filesystem::exists(folder / "bad.obj")) << bad;
  }
  EXPECT_FALSE(std::filesystem::exists(solid + "2.stl"));
  std::filesystem::remove_all(folder);
}

}  // namespace
}  // namespace rilievo
