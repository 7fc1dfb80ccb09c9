// The two solids, keep and fill: printable (CGAL), at the size asked, the undercuts kept, thin
// parts thickened, lean, and as files (3MF read back by lib3mf, STL by admesh) that PrusaSlicer
// slices.
#include "cli_run.hpp"
#include "fixtures.hpp"
#include "solid_checks.hpp"

#include <rilievo/mesh_io.hpp>
#include <rilievo/printable.hpp>
#include <rilievo/shapes.hpp>

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <Model/COM/NMR_DLLInterfaces.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

namespace rilievo {
namespace {

using testing::Kernel;
using Triangles = std::vector<Kernel::Triangle_3>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, CGAL::AABB_triangle_primitive<Kernel, Triangles::const_iterator>>>;

Triangles triangles_of(const Mesh& mesh) {
  Triangles triangles;
  const auto point = [&](int v) { return Kernel::Point_3(mesh.vertices(v, 0), mesh.vertices(v, 1), mesh.vertices(v, 2)); };
  for (Eigen::Index f = 0; f < mesh.faces.rows(); ++f) {
    Kernel::Triangle_3 t(point(mesh.faces(f, 0)), point(mesh.faces(f, 1)), point(mesh.faces(f, 2)));
    if (!t.is_degenerate()) triangles.push_back(t);
  }
  return triangles;
}

using testing::along_minus_z;

PrintParams small_print(Undercuts undercuts) {
  PrintParams print;
  print.width_mm = 40.0;
  print.depth = 3.0;
  print.base_mm = 2.0;
  print.margin_mm = 3.0;
  print.samples = 160;
  print.resolution_mm = 0.4;
  print.undercuts = undercuts;
  return print;
}

// The solid's size as asked: back flat at −T, top at the depth, the plate the relief's extent
// and its margins, each within 0.1 %.
void expect_dimensions(const Printable& made, const PrintParams& print) {
  const Vertices& v = made.solid.vertices;
  EXPECT_EQ(v.col(2).minCoeff(), -print.base_mm);
  for (Eigen::Index k = 0; k < v.rows(); ++k)
    if (v(k, 2) < 0.0) ASSERT_EQ(v(k, 2), -print.base_mm) << "the back is not flat";
  EXPECT_NEAR(v.col(2).maxCoeff(), *print.depth, 1e-3 * *print.depth);
  EXPECT_EQ(made.margin_mm, print.margin_mm);
  const double width = made.width_mm + 2.0 * made.margin_mm, height = made.height_mm + 2.0 * made.margin_mm;
  EXPECT_NEAR(v.col(0).maxCoeff() - v.col(0).minCoeff(), width, 1e-3 * width);
  EXPECT_NEAR(v.col(1).maxCoeff() - v.col(1).minCoeff(), height, 1e-3 * height);
  EXPECT_NEAR(made.width_mm, *print.width_mm, 1e-3 * *print.width_mm);
}

TEST(Solids, KeepAndFillArePrintableAtTheirSizeOnTheSampleAndAMultiPartFigure) {
  for (const auto& [name, mesh] : {std::pair{"skeleton", shapes::skeleton(2)}, {"figure", shapes::figure(3)}})
    for (const Undercuts undercuts : {Undercuts::Keep, Undercuts::Fill}) {
      SCOPED_TRACE(std::string(name) + (undercuts == Undercuts::Keep ? " keep" : " fill"));
      const PrintParams print = small_print(undercuts);
      const Printable made = make_printable(mesh, along_minus_z(), print);
      testing::expect_printable_solid(made.solid);
      expect_dimensions(made, print);
      const SolidFigures& f = made.solid_figures;
      if (undercuts == Undercuts::Fill) {
        EXPECT_LE(f.front_error_mm, 0.1 * print.resolution_mm);
        // One quad per sample was 4 facets per cell; the adaptive front needs far fewer.
        EXPECT_LT(made.solid.faces.rows(), 4 * 159 * 100 / 5);
      } else {
        EXPECT_NEAR(f.voxel_mm, print.resolution_mm, 1e-12);
        EXPECT_NEAR(f.top_scale, 1.0, 0.05);
      }
    }
}

// How much of the relief above the plane lies within `within` of the solid's surface, by area:
// the part seen from the front (a ray up meets nothing) and the part hidden under the relief.
struct Kept {
  double visible = 0.0, hidden = 0.0, worst_visible = 0.0;
};

Kept surface_kept(const Mesh& relief, const Mesh& solid, double within) {
  const Triangles relief_triangles = triangles_of(relief), solid_triangles = triangles_of(solid);
  const Tree relief_tree(relief_triangles.begin(), relief_triangles.end());
  Tree solid_tree(solid_triangles.begin(), solid_triangles.end());
  solid_tree.accelerate_distance_queries();
  double visible_area = 0.0, hidden_area = 0.0;
  Kept kept;
  for (const Kernel::Triangle_3& t : relief_triangles) {
    const Kernel::Point_3 centre = CGAL::centroid(t);
    if (!(centre.z() > 0.0)) continue;
    const double area = std::sqrt(t.squared_area());
    const bool seen = !relief_tree.do_intersect(Kernel::Ray_3(centre + Kernel::Vector_3(0, 0, 1e-4), Kernel::Vector_3(0, 0, 1)));
    const double distance = std::sqrt(CGAL::to_double(solid_tree.squared_distance(centre)));
    (seen ? visible_area : hidden_area) += area;
    if (distance <= within) (seen ? kept.visible : kept.hidden) += area;
    if (seen) kept.worst_visible = std::max(kept.worst_visible, distance);
  }
  kept.visible /= visible_area;
  kept.hidden /= hidden_area;
  return kept;
}

TEST(Solids, KeepHoldsTheHiddenSurfaceOfOneClosedPartAndFillDoesNot) {
  const Mesh blob = shapes::blob(3);  // one closed part; its relief overhangs the plane at its sides
  PrintParams print = small_print(Undercuts::Keep);
  const Printable kept = make_printable(blob, along_minus_z(), print);
  print.undercuts = Undercuts::Fill;
  const Printable filled = make_printable(blob, along_minus_z(), print);
  const Kept keep = surface_kept(kept.relief, kept.solid, print.resolution_mm);
  const Kept fill = surface_kept(filled.relief, filled.solid, print.resolution_mm);
  std::cout << "hidden surface kept within " << print.resolution_mm << " mm: keep " << 100 * keep.hidden << " %, fill "
            << 100 * fill.hidden << " %; visible: keep " << 100 * keep.visible << " % (worst " << keep.worst_visible
            << " mm), fill " << 100 * fill.visible << " %\n";
  EXPECT_GE(keep.hidden, 0.95);
  EXPECT_EQ(keep.visible, 1.0) << "a visible point is " << keep.worst_visible << " mm from the solid";
  EXPECT_LT(fill.hidden, 0.8) << "the filled solid kept the undercuts: the measure cannot tell them apart";
}

TEST(Solids, ThinPartsAreThickenedToTheResolutionAndReported) {
  // A fin of no thickness standing through the plane: one open sheet.
  Mesh fin;
  fin.vertices = Vertices(4, 3);
  fin.vertices << 0, 0, -1, 10, 0, -1, 10, 0, 4, 0, 0, 4;
  fin.faces = Faces(2, 3);
  fin.faces << 0, 1, 2, 0, 2, 3;
  PrintParams print;
  print.base_mm = 1.0;
  print.margin_mm = 2.0;
  print.samples = 64;
  print.resolution_mm = 0.4;
  SolidFigures figures;
  const Mesh solid = plate_solid(fin, print, nullptr, &figures);
  testing::expect_printable_solid(solid);
  EXPECT_GT(figures.thin_faces, 0);
  EXPECT_GE(figures.thin_area_mm2, 40.0);  // all of it above the plane
  // Across the fin, halfway up, the solid is the resolution thick.
  const Triangles triangles = triangles_of(solid);
  const Tree tree(triangles.begin(), triangles.end());
  std::vector<Tree::Intersection_and_primitive_id<Kernel::Segment_3>::Type> hits;
  tree.all_intersections(Kernel::Segment_3({5, -1, 2}, {5, 1, 2}), std::back_inserter(hits));
  std::vector<double> ys;
  for (const auto& hit : hits)
    if (const auto* p = boost::get<Kernel::Point_3>(&hit.first)) ys.push_back(p->y());
  ASSERT_EQ(ys.size(), 2u);
  EXPECT_NEAR(std::abs(ys[0] - ys[1]), print.resolution_mm, 0.25 * print.resolution_mm);
}

TEST(Solids, KeepCopesWithHolesAndNonManifoldEdges) {
  PrintParams print = small_print(Undercuts::Keep);
  const Printable made = make_printable(shapes::blob(3), along_minus_z(), print);
  // A scan's holes: every seventh face above the plane gone; and a fin on one edge, which
  // makes it an edge of three faces.
  Mesh scan = made.relief;
  std::vector<Eigen::Vector3i> faces;
  for (Eigen::Index f = 0; f < scan.faces.rows(); ++f)
    if (f % 7 != 0 || scan.vertices(scan.faces(f, 0), 2) < 0.5) faces.emplace_back(scan.faces.row(f).transpose());
  const Eigen::Vector3i& shared = faces.front();
  Vertices vertices(scan.vertices.rows() + 1, 3);
  vertices.topRows(scan.vertices.rows()) = scan.vertices;
  vertices.row(scan.vertices.rows()) = scan.vertices.row(shared[0]) + Eigen::RowVector3d(0.0, 0.0, 2.0);
  faces.emplace_back(shared[0], shared[1], static_cast<int>(scan.vertices.rows()));
  scan = {vertices, faces_from_rows(faces)};
  SolidFigures figures;
  const Mesh solid = plate_solid(scan, print, nullptr, &figures);
  testing::expect_printable_solid(solid);
  EXPECT_GT(figures.holes_closed, 10);
}

TEST(Solids, AKeptSolidsMarginReachesPastItsUndercuts) {
  for (const Outline outline : {Outline::Rectangle, Outline::Silhouette}) {
    SCOPED_TRACE(outline == Outline::Rectangle ? "rectangle" : "silhouette");
    PrintParams print = small_print(Undercuts::Keep);
    print.margin_mm = 0.0;
    print.outline = outline;
    const Printable made = make_printable(shapes::figure(3), along_minus_z(), print);
    testing::expect_printable_solid(made.solid);
    // 3 voxels and 3 samples, the samples' spacing that of the relief's longer side.
    const double step = std::max(made.width_mm, made.height_mm) / (*print.samples - 1);
    EXPECT_NEAR(made.margin_mm, 3.0 * print.resolution_mm + 3.0 * step, 1e-9);
    EXPECT_EQ(print_report(made, print)["margin_mm"], made.margin_mm);
    if (outline == Outline::Rectangle) {  // a silhouette's plate lies within
      print.margin_mm = made.margin_mm;
      expect_dimensions(made, print);
    }
  }
  // Filled, or with no solid: the margin asked, none here.
  PrintParams print = small_print(Undercuts::Fill);
  print.margin_mm = 0.0;
  const Printable filled = make_printable(shapes::blob(2), along_minus_z(), print);
  EXPECT_EQ(filled.margin_mm, 0.0);
  testing::expect_printable_solid(filled.solid);
  print.undercuts = Undercuts::Keep;
  print.base_mm = 0.0;
  EXPECT_EQ(make_printable(shapes::blob(2), along_minus_z(), print).margin_mm, 0.0);
}

// A command's exit code and what it printed.
int shell(const std::string& command, std::string* output) {
  const std::string log = (testing::scratch_folder("shell_log") / "log.txt").string();
  const int status = std::system((command + " >" + log + " 2>&1").c_str());
  std::ifstream text(log);
  output->assign(std::istreambuf_iterator<char>(text), {});
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

struct ThreeMF {
  int unit = -1, objects = 0;
  unsigned vertices = 0, triangles = 0;
};

ThreeMF read_3mf(const std::string& path) {
  using namespace NMR;
  ThreeMF read;
  PLib3MFModel* model = nullptr;
  PLib3MFModelReader* reader = nullptr;
  PLib3MFModelResourceIterator* objects = nullptr;
  EXPECT_EQ(lib3mf_createmodel(&model), LIB3MF_OK);
  EXPECT_EQ(lib3mf_model_queryreader(model, "3mf", &reader), LIB3MF_OK);
  EXPECT_EQ(lib3mf_reader_readfromfileutf8(reader, path.c_str()), LIB3MF_OK);
  DWORD unit = 0;
  lib3mf_model_getunit(model, &unit);
  read.unit = static_cast<int>(unit);
  EXPECT_EQ(lib3mf_model_getmeshobjects(model, &objects), LIB3MF_OK);
  BOOL more = false;
  while (lib3mf_resourceiterator_movenext(objects, &more) == LIB3MF_OK && more) {
    PLib3MFModelResource* object = nullptr;
    lib3mf_resourceiterator_getcurrent(objects, &object);
    DWORD count = 0;
    lib3mf_meshobject_getvertexcount(object, &count);
    read.vertices += count;
    lib3mf_meshobject_gettrianglecount(object, &count);
    read.triangles += count;
    ++read.objects;
    lib3mf_release(object);
  }
  lib3mf_release(objects);
  lib3mf_release(reader);
  lib3mf_release(model);
  return read;
}

TEST(Solids, CommandLineWrites3MFAndSTLThatPrusaSlicerSlices) {
  const auto folder = testing::scratch_folder("solids_cli");
  for (const auto& [name, mesh] : {std::pair{"skeleton", shapes::skeleton(2)}, {"figure", shapes::figure(3)}}) {
    const std::string input = (folder / (std::string(name) + ".obj")).string();
    write_mesh_atomic(input, mesh);
    for (const std::string undercuts : {"keep", "fill"})
      for (const std::string ext : {".3mf", ".stl"}) {
        SCOPED_TRACE(std::string(name) + " " + undercuts + " " + ext);
        const std::string solid = (folder / (std::string(name) + "_" + undercuts + ext)).string();
        const std::string report = (folder / "report.json").string();
        const testing::CliRun run = testing::run_cli(
            input + " " + (folder / "relief.obj").string() + " --width-mm 40 --depth-mm 3 --base-mm 1.5 --margin-mm 2 " +
                "--samples 120 --resolution-mm 0.4 --undercuts " + undercuts + " --solid " + solid + " --report " + report +
                " --quiet",
            folder / "log.txt");
        ASSERT_EQ(run.exit_code, 0) << run.stderr_text;
        const nlohmann::json printed = nlohmann::json::parse(std::ifstream(report))["print"];
        EXPECT_EQ(printed["undercuts"], undercuts);
        const long faces = printed["solid"]["faces"].get<long>();
        if (ext == ".3mf") {
          const ThreeMF read = read_3mf(solid);
          EXPECT_EQ(read.unit, static_cast<int>(NMR::MODELUNIT_MILLIMETER));
          EXPECT_EQ(read.objects, 1);
          EXPECT_EQ(static_cast<long>(read.triangles), faces);
        } else {
          std::string said;
          ASSERT_EQ(shell("admesh " + solid, &said), 0) << said;
          for (const char* clean : {"Number of parts       :     1", "Degenerate facets     :     0",
                                    "Edges fixed           :     0", "Facets removed        :     0",
                                    "Facets added          :     0", "Backwards edges       :     0"})
            EXPECT_NE(said.find(clean), std::string::npos) << clean << " not in:\n" << said;
        }
        std::string sliced;
        const std::string gcode = solid + ".gcode";
        ASSERT_EQ(shell("prusa-slicer --export-gcode --layer-height 0.3 --first-layer-height 0.3 --output " + gcode + " " + solid,
                        &sliced),
                  0)
            << sliced;
        std::ifstream text(gcode);
        const std::string code((std::istreambuf_iterator<char>(text)), {});
        long layers = 0;
        for (size_t at = code.find(";LAYER_CHANGE"); at != std::string::npos; at = code.find(";LAYER_CHANGE", at + 1)) ++layers;
        EXPECT_GE(layers, static_cast<long>(4.5 / 0.3) - 1) << "PrusaSlicer sliced fewer layers than the solid is tall";
      }
  }
  // Bad input: one line, exit 2, no file.
  const std::string input = (folder / "figure.obj").string(), bad = (folder / "bad.3mf").string();
  for (const std::string& arguments : {std::string(" --undercuts carve"), std::string(" --resolution-mm 0"),
                                       std::string(" --resolution-mm 20")}) {
    const testing::CliRun run = testing::run_cli(input + " " + (folder / "bad.obj").string() + " --width-mm 30 --base-mm 1 " +
                                                     arguments + " --solid " + bad + " --quiet",
                                                 folder / "log.txt");
    EXPECT_EQ(run.exit_code, 2) << arguments << ": " << run.stderr_text;
    EXPECT_EQ(std::count(run.stderr_text.begin(), run.stderr_text.end(), '\n'), 1) << run.stderr_text;
    EXPECT_FALSE(std::filesystem::exists(bad)) << arguments;
  }
  std::filesystem::remove_all(folder);
}

}  // namespace
}  // namespace rilievo

namespace rilievo {
namespace {

// A scan, a many-part model, thin-limbed figures, CAD-like assemblies from ../shared/meshes (not in
// the repository: skipped, saying so, when absent): their kept solids printable at 120 mm.
struct SharedSolid {
  const char* file;
  Eigen::Vector3d view;
};

class SharedSolids : public ::testing::TestWithParam<SharedSolid> {};

TEST_P(SharedSolids, KeptAt120MmArePrintable) {
  const std::filesystem::path input = std::filesystem::path(RILIEVO_SHARED_MESHES) / GetParam().file;
  if (!std::filesystem::exists(input)) GTEST_SKIP() << "shared meshes absent: " << input << " not found, test skipped";
  ReliefParams params;
  params.frame.view = GetParam().view;
  PrintParams print;
  print.width_mm = 120.0;
  print.depth = 12.0;
  print.base_mm = 3.0;
  print.resolution_mm = 0.4;
  const Printable made = make_printable(read_mesh(input.string()), params, print);
  testing::expect_printable_solid(made.solid);
  const SolidFigures& f = made.solid_figures;
  std::cout << GetParam().file << ": " << f.faces_voxelized << " voxel faces to " << made.solid.faces.rows() << ", "
            << f.tiles_restored << " of " << f.simplified_tiles << " tiles left as they were\n";
  // A tile no simplification of which passed its checks is left as it was: sound, if not lean.
  EXPECT_LE(f.tiles_restored, f.simplified_tiles / 50);
  EXPECT_LT(made.solid.faces.rows(), f.faces_voxelized / 4) << "the voxels' faces were hardly simplified";
}

INSTANTIATE_TEST_SUITE_P(Meshes, SharedSolids,
                         ::testing::Values(SharedSolid{"armadillo-oded.obj", {0, 0, -1}}, SharedSolid{"spider.obj", {0, -1, 0}},
                                           SharedSolid{"truck.obj", {0, 0, -1}},
                                           SharedSolid{"human-neutral-smplx.obj", {0, 0, -1}},
                                           SharedSolid{"DamagedHelmet.obj", {0, 0, 1}}),
                         [](const ::testing::TestParamInfo<SharedSolid>& info) { return testing::test_name_of(info.param.file); });

}  // namespace
}  // namespace rilievo
