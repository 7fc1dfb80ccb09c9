// The meshes people actually have, through the command line: one row per kind of bad input,
// each what the bad-input table of docs/reliability.md says Rilievo does with it. A refusal is
// one line, exit 2 (1 when the computation itself fails) and no file; a repair or a tolerance
// makes a relief whose report counts what was found.
#include "cli_run.hpp"

#include <rilievo/mesh_io.hpp>
#include <rilievo/relief.hpp>
#include <rilievo/shapes.hpp>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>


#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>

namespace rilievo {
namespace {

namespace fs = std::filesystem;

struct Outcome {
  int exit_code = -1;
  std::string message;
  double peak_mb = 0.0;
  nlohmann::json report;  // when the run succeeded
};

// One bad input: `make` writes it into the folder and returns the arguments after INPUT OUTPUT.
struct BadInput {
  std::string name;
  std::string file;  // the input's name in the folder
  std::function<std::string(const fs::path& folder)> make;
  std::function<void(const Outcome&)> check;
};

std::string obj_of(const Mesh& mesh) {
  std::ostringstream text;
  text.precision(17);
  for (Eigen::Index v = 0; v < mesh.vertices.rows(); ++v)
    text << "v " << mesh.vertices(v, 0) << " " << mesh.vertices(v, 1) << " " << mesh.vertices(v, 2) << "\n";
  for (Eigen::Index f = 0; f < mesh.faces.rows(); ++f)
    text << "f " << mesh.faces(f, 0) + 1 << " " << mesh.faces(f, 1) + 1 << " " << mesh.faces(f, 2) + 1 << "\n";
  return text.str();
}

void write(const fs::path& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

const auto refused = [](const std::string& words, int code = 2) {
  return [words, code](const Outcome& o) {
    EXPECT_EQ(o.exit_code, code) << o.message;
    // A refusal costs next to nothing, whatever the file claims.
    EXPECT_LT(o.peak_mb, 100.0) << o.message;
    EXPECT_EQ(o.message.rfind("rilievo: error: ", 0), 0u) << o.message;
    EXPECT_EQ(std::count(o.message.begin(), o.message.end(), '\n'), 1) << o.message;
    EXPECT_NE(o.message.find(words), std::string::npos) << o.message;
  };
};

// Made a relief: finite, and the report's hygiene says what `expect` names.
const auto made = [](std::map<std::string, int> expect = {}) {
  return [expect](const Outcome& o) {
    ASSERT_EQ(o.exit_code, 0) << o.message;
    EXPECT_GT(o.peak_mb, 5.0) << "the peak memory a refusal is held under is measured";
    EXPECT_EQ(o.report["quality"]["front_cut"], 0.0);
    EXPECT_LE(o.report["solve"]["residual"].get<double>(), 1e-8);
    for (const auto& [key, count] : expect) {
      if (count < 0) EXPECT_GT(o.report["input"]["hygiene"][key].get<int>(), 0) << key;
      else EXPECT_EQ(o.report["input"]["hygiene"][key].get<int>(), count) << key;
    }
  };
};

// A binary PLY whose header claims `vertices` and `faces` and whose data holds `vertex_records`
// vertices (three floats) and `face_bytes` bytes of faces (an empty list of each corner's int).
std::string binary_ply(const std::string& vertices, const std::string& faces, int vertex_records, int face_bytes,
                       const std::string& count_type = "uchar") {
  std::string bytes = "ply\nformat binary_little_endian 1.0\nelement vertex " + vertices +
                      "\nproperty float x\nproperty float y\nproperty float z\nelement face " + faces +
                      "\nproperty list " + count_type + " int vertex_indices\nend_header\n";
  for (int v = 0; v < vertex_records; ++v) {
    const float corner[3] = {static_cast<float>(v % 2), static_cast<float>(v / 2), 0.0f};
    bytes.append(reinterpret_cast<const char*>(corner), sizeof corner);
  }
  bytes.append(static_cast<size_t>(face_bytes), '\0');
  return bytes;
}

Mesh with_face(Mesh mesh, Eigen::Vector3i face) {
  mesh.faces.conservativeResize(mesh.faces.rows() + 1, 3);
  mesh.faces.row(mesh.faces.rows() - 1) = face;
  return mesh;
}

std::vector<BadInput> cases() {
  const Mesh sphere = shapes::icosphere(3);
  std::vector<BadInput> rows;
  rows.push_back({"NanCoordinate", "nan.obj", [=](const fs::path& d) {
                    Mesh m = sphere;
                    m.vertices(5, 1) = std::nan("");
                    write(d / "nan.obj", obj_of(m));
                    return std::string();
                  },
                  refused("non-finite")});
  rows.push_back({"InfinityInABinaryPly", "inf.ply", [=](const fs::path& d) {
                    std::string bytes =
                        "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                        "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
                    const float corners[9] = {0, 0, 0, 1, 0, std::numeric_limits<float>::infinity(), 0, 1, 0};
                    bytes.append(reinterpret_cast<const char*>(corners), sizeof corners);
                    const std::uint8_t count = 3;
                    const std::int32_t face[3] = {0, 1, 2};
                    bytes.append(reinterpret_cast<const char*>(&count), 1);
                    bytes.append(reinterpret_cast<const char*>(face), sizeof face);
                    write(d / "inf.ply", bytes);
                    return std::string();
                  },
                  refused("non-finite coordinate")});
  rows.push_back({"CoordinatesBeyondSinglePrecision", "huge.obj", [=](const fs::path& d) {
                    Mesh m = sphere;
                    m.vertices *= 1e300;
                    write(d / "huge.obj", obj_of(m));
                    return std::string();
                  },
                  refused("beyond single precision")});
  rows.push_back({"LargeCoordinates", "large.obj", [=](const fs::path& d) {
                    Mesh m = sphere;
                    m.vertices *= 1e35;
                    write(d / "large.obj", obj_of(m));
                    return std::string();
                  },
                  made()});
  rows.push_back({"TinyCoordinates", "tiny.obj", [=](const fs::path& d) {
                    Mesh m = sphere;
                    m.vertices *= 1e-30;
                    write(d / "tiny.obj", obj_of(m));
                    return std::string();
                  },
                  made()});
  rows.push_back({"EmptyFile", "empty.obj", [](const fs::path& d) {
                    write(d / "empty.obj", "");
                    return std::string();
                  },
                  refused("no triangles")});
  rows.push_back({"VerticesWithoutFaces", "points.obj", [](const fs::path& d) {
                    write(d / "points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
                    return std::string();
                  },
                  refused("no triangles")});
  rows.push_back({"SingleTriangle", "one.obj", [](const fs::path& d) {
                    write(d / "one.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0.2\nf 1 2 3\n");
                    return std::string();
                  },
                  made({{"boundary_edges", 3}, {"holes", 1}})});
  rows.push_back({"AllVerticesCollinear", "line.obj", [](const fs::path& d) {
                    write(d / "line.obj", "v 0 0 0\nv 1 1 1\nv 2 2 2\nv 3 3 3\nf 1 2 3\nf 2 3 4\n");
                    return std::string();
                  },
                  refused("no area")});
  rows.push_back({"MeshThatIsAllBack", "back.obj", [](const fs::path& d) {
                    // A sheet facing away from the viewer: the viewer sees its back side only.
                    Mesh m = shapes::height_field(12, [](double x, double y) { return 0.1 * x * y; });
                    for (Eigen::Index f = 0; f < m.faces.rows(); ++f) std::swap(m.faces(f, 1), m.faces(f, 2));
                    write(d / "back.obj", obj_of(m));
                    return std::string();
                  },
                  made({{"holes", 1}})});
  rows.push_back({"TwoCoincidentCopies", "twice.obj", [=](const fs::path& d) {
                    write(d / "twice.obj", obj_of(join_meshes({sphere, sphere})));
                    return std::string();
                  },
                  made({{"non_manifold_edges", -1}})});
  rows.push_back({"TenThousandLooseTriangles", "loose.obj", [](const fs::path& d) {
                    std::ostringstream text;
                    for (int k = 0; k < 10000; ++k) {
                      const double x = k % 100, y = k / 100, z = 0.3 * std::sin(0.1 * k);
                      text << "v " << x << " " << y << " " << z << "\nv " << x + 0.8 << " " << y << " " << z
                           << "\nv " << x << " " << y + 0.8 << " " << z + 0.1 << "\n";
                    }
                    for (int k = 0; k < 10000; ++k) text << "f " << 3 * k + 1 << " " << 3 * k + 2 << " " << 3 * k + 3 << "\n";
                    write(d / "loose.obj", text.str());
                    return std::string();
                  },
                  [](const Outcome& o) {
                    made({{"holes", 10000}})(o);
                    EXPECT_EQ(o.report["input"]["parts"], 10000);
                  }});
  rows.push_back({"TwoGigabyteFile", "huge.stl", [](const fs::path& d) {
                    // A binary STL whose header and size agree on 42.9 million triangles; sparse on disk.
                    const std::uint32_t triangles = 42949672;
                    std::string header(80, ' ');
                    header.append(reinterpret_cast<const char*>(&triangles), 4);
                    write(d / "huge.stl", header);
                    fs::resize_file(d / "huge.stl", 84 + 50ull * triangles);
                    return std::string();
                  },
                  refused("of memory")});
  rows.push_back({"MemoryLimitBelowTheEstimate", "sphere.obj", [=](const fs::path& d) {
                    write(d / "sphere.obj", obj_of(sphere));
                    return std::string(" --memory-limit-gb 0.01");
                  },
                  refused("more than the 0.01 GB allowed")});
  rows.push_back({"TruncatedPly", "cut.ply", [=](const fs::path& d) {
                    write_mesh_atomic((d / "whole.ply").string(), sphere);
                    std::ifstream whole(d / "whole.ply", std::ios::binary);
                    std::string bytes((std::istreambuf_iterator<char>(whole)), {});
                    write(d / "cut.ply", bytes.substr(0, bytes.size() / 2));
                    fs::remove(d / "whole.ply");
                    return std::string();
                  },
                  refused("cut.ply")});
  rows.push_back({"TruncatedBinaryStl", "cut.stl", [=](const fs::path& d) {
                    write_mesh_atomic((d / "whole.stl").string(), sphere);
                    std::ifstream whole(d / "whole.stl", std::ios::binary);
                    std::string bytes((std::istreambuf_iterator<char>(whole)), {});
                    write(d / "cut.stl", bytes.substr(0, bytes.size() - 77));
                    fs::remove(d / "whole.stl");
                    return std::string();
                  },
                  refused("cut.stl")});
  rows.push_back({"ObjWithNegativeIndices", "relative.obj", [=](const fs::path& d) {
                    // OBJ's relative indices: −1 is the last vertex so far.
                    write(d / "relative.obj",
                          "v 0 0 0\nv 1 0 0\nv 0 1 0.3\nf -3 -2 -1\nv 1 1 0.1\nf -3 -2 -1\nv 0.5 0.5 0.6\nf -4 -3 -1\n");
                    return std::string();
                  },
                  [](const Outcome& o) {
                    made()(o);
                    EXPECT_EQ(o.report["input"]["faces"], 3);
                    EXPECT_EQ(o.report["input"]["hygiene"]["unreferenced_vertices"], 0);
                  }});
  rows.push_back({"FaceWithRepeatedVertices", "repeated.obj", [=](const fs::path& d) {
                    write(d / "repeated.obj", obj_of(with_face(sphere, {3, 3, 5})));
                    return std::string();
                  },
                  [faces = sphere.faces.rows()](const Outcome& o) {
                    made()(o);
                    // OpenMesh's reader already drops it; arrays from Python or Blender count it here.
                    EXPECT_EQ(o.report["input"]["faces"].get<int>() - o.report["input"]["hygiene"]["degenerate_faces"].get<int>(),
                              faces);
                  }});
  rows.push_back({"FaceNamingAMissingVertex", "missing.obj", [=](const fs::path& d) {
                    write(d / "missing.obj", obj_of(sphere) + "f 1 2 99999\n");
                    return std::string();
                  },
                  refused("does not exist")});
  rows.push_back({"UnreferencedVertices", "extra.obj", [=](const fs::path& d) {
                    // Two vertices no face names, before the sphere's own.
                    Mesh m;
                    m.vertices.resize(sphere.vertices.rows() + 2, 3);
                    m.vertices << Eigen::RowVector3d(5, 5, 5), Eigen::RowVector3d(-5, -5, -5), sphere.vertices;
                    m.faces = sphere.faces.array() + 2;
                    write(d / "extra.obj", obj_of(m));
                    return std::string();
                  },
                  made({{"unreferenced_vertices", 2}})});
  rows.push_back({"NonManifoldEdge", "fin.obj", [=](const fs::path& d) {
                    // A fin: a third face on one of the sphere's edges.
                    Mesh m = sphere;
                    m.vertices.conservativeResize(m.vertices.rows() + 1, 3);
                    m.vertices.row(m.vertices.rows() - 1) = 2.0 * sphere.vertices.row(sphere.faces(0, 0));
                    write(d / "fin.obj", obj_of(with_face(m, {sphere.faces(0, 0), sphere.faces(0, 1),
                                                             static_cast<int>(m.vertices.rows() - 1)})));
                    return std::string();
                  },
                  made({{"non_manifold_edges", 1}})});
  rows.push_back({"NonManifoldVertex", "bowtie.obj", [](const fs::path& d) {
                    write(d / "bowtie.obj", "v 0 0 0\nv 1 0 0.1\nv 1 1 0.2\nv -1 0 0.1\nv -1 -1 0.2\nf 1 2 3\nf 1 4 5\n");
                    return std::string();
                  },
                  made({{"non_manifold_vertices", 1}})});
  rows.push_back({"InconsistentOrientation", "flipped.obj", [=](const fs::path& d) {
                    Mesh m = sphere;
                    for (Eigen::Index f = 0; f < m.faces.rows(); f += 2) std::swap(m.faces(f, 1), m.faces(f, 2));
                    write(d / "flipped.obj", obj_of(m));
                    return std::string();
                  },
                  made({{"inconsistent_edges", -1}})});
  rows.push_back({"HolesInAScan", "holes.obj", [=](const fs::path& d) {
                    Mesh m = sphere;
                    Faces kept(m.faces.rows() - 3, 3);
                    for (Eigen::Index f = 0, k = 0; f < m.faces.rows(); ++f)
                      if (f != 10 && f != 200 && f != 700) kept.row(k++) = m.faces.row(f);
                    m.faces = kept;
                    write(d / "holes.obj", obj_of(m));
                    return std::string();
                  },
                  made({{"holes", 3}})});
  rows.push_back({"SliversAndNeedles", "slivers.obj", [=](const fs::path& d) {
                    // A strip whose cells have a corner a hair above their bottom edge: needles (0.1°)
                    // in even cells, slivers (1e-7°) in odd ones.
                    std::ostringstream text;
                    text.precision(17);
                    for (int i = 0; i <= 20; ++i) text << "v " << i << " 0 0\nv " << i << " 1 " << 0.05 * i << "\n";
                    for (int i = 0; i < 20; ++i) text << "v " << i + 0.5 << " " << (i % 2 ? 1e-9 : 1e-3) << " 0\n";
                    for (int i = 0; i < 20; ++i) {
                      const int a = 2 * i + 1, b = 2 * i + 3, c = 2 * i + 4, e = 2 * i + 2, m = 43 + i;
                      text << "f " << a << " " << b << " " << m << "\nf " << a << " " << m << " " << e << "\nf " << m << " "
                           << b << " " << c << "\nf " << m << " " << c << " " << e << "\n";
                    }
                    write(d / "slivers.obj", text.str());
                    return std::string();
                  },
                  made({{"needle_faces", -1}, {"slivers_left_out", 10}})});
  rows.push_back({"ZeroAreaFaces", "flatfaces.obj", [=](const fs::path& d) {
                    // A sphere and, beside it, a face whose corners lie on a line.
                    Mesh m = sphere;
                    const Eigen::Index n = m.vertices.rows();
                    m.vertices.conservativeResize(n + 3, 3);
                    m.vertices.row(n) << 3, 0, 0;
                    m.vertices.row(n + 1) << 3.5, 0, 0;
                    m.vertices.row(n + 2) << 4, 0, 0;
                    write(d / "flatfaces.obj", obj_of(with_face(m, {static_cast<int>(n), static_cast<int>(n + 1),
                                                                   static_cast<int>(n + 2)})));
                    return std::string();
                  },
                  made({{"zero_area_faces", 1}, {"slivers_left_out", 1}})});
  // Found by the fuzzer: each of these hung, aborted or exhausted OpenMesh's readers.
  rows.push_back({"PlyHeaderThatNeverEnds", "endless.ply", [=](const fs::path& d) {
                    write(d / "endless.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
                                             "pror int vertex_indices\ne0 1header\n");
                    return std::string();
                  },
                  refused("not a valid PLY file")});
  rows.push_back({"AsciiPlyListLengthOutOfRange", "long.ply", [=](const fs::path& d) {
                    write(d / "long.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                                          "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                                          "end_header\n0 0 0\n1 0 0\n0 1 0\n22222222222222222222 0 1 2\n");
                    return std::string();
                  },
                  refused("is not a uchar")});
  rows.push_back({"PlyEndHeaderLineGoesOn", "goes_on.ply", [=](const fs::path& d) {
                    // Found by the fuzzer: OpenMesh read "1111111111" as the first face's corner count.
                    write(d / "goes_on.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                                             "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                                             "end_header 1111111111\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
                    return std::string();
                  },
                  refused("its end_header line holds more than end_header")});
  rows.push_back({"AsciiPlyEndsInsideItsFaces", "short.ply", [=](const fs::path& d) {
                    write(d / "short.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                                           "property float z\nelement face 2\nproperty list uchar int vertex_indices\n"
                                           "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0\n");
                    return std::string();
                  },
                  refused("data ends inside element 2")});
  rows.push_back({"ObjFaceCornerWithoutAVertex", "corner.obj", [=](const fs::path& d) {
                    write(d / "corner.obj", "v 1 1 0\nv 0 2 0\nv 0 5 0\nf 1 2 3\n f /-1 -2 -3\n");
                    return std::string();
                  },
                  refused("face corner OBJ does not define")});
  rows.push_back({"OffWithANegativeCount", "negative.off", [=](const fs::path& d) {
                    write(d / "negative.off", "OFF\n-4 2 0\n0 0 0\n1 0 0\n0 1 0\n1 1 1\n3 0 1 2\n3 1 3 2\n");
                    return std::string();
                  },
                  refused("not a valid OFF file")});
  // Headers are claims: a count beyond 64 bits, beyond a mesh index or beyond the file's bytes.
  rows.push_back({"BinaryPlyClaimingFacesBeyond64Bits", "claims.ply", [](const fs::path& d) {
                    // Like the 263 bytes the reader fuzzer found, which OpenMesh grew to 19 GB reading.
                    write(d / "claims.ply", binary_ply("3", "66666666666666666661", 3, 21));
                    return std::string();
                  },
                  refused("claims 66666666666666666661 faces, a count beyond 64 bits")});
  rows.push_back({"PlyClaimingMoreVerticesThanAnIndexHolds", "index.ply", [](const fs::path& d) {
                    write(d / "index.ply", binary_ply("4000000000", "1", 3, 1));
                    return std::string();
                  },
                  refused("claims 4000000000 vertices, more than a mesh index can number")});
  rows.push_back({"PlyClaimingMoreVerticesThanItsBytesHold", "many.ply", [](const fs::path& d) {
                    write(d / "many.ply", binary_ply("2000000000", "1", 3, 1));
                    return std::string();
                  },
                  refused("claims 2000000000 vertices, but the")});
  rows.push_back({"BinaryPlyFaceListBeyondAFace", "list.ply", [](const fs::path& d) {
                    std::string bytes = binary_ply("3", "1", 3, 0, "int");
                    const std::int32_t corners = 5000;
                    bytes.append(reinterpret_cast<const char*>(&corners), 4);
                    write(d / "list.ply", bytes);
                    return std::string();
                  },
                  refused("holds a list of 5000 values")});
  rows.push_back({"StlWhoseTriangleCountOutrunsTheFile", "outrun.stl", [](const fs::path& d) {
                    const std::uint32_t triangles = 100000000;
                    std::string bytes(80, '\0');
                    bytes.append(reinterpret_cast<const char*>(&triangles), 4);
                    bytes.append(50, '\0');
                    write(d / "outrun.stl", bytes);
                    return std::string();
                  },
                  refused("claims 100000000 triangles")});
  rows.push_back({"ObjIndexBeyond64Bits", "index.obj", [](const fs::path& d) {
                    write(d / "index.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 123456789012345678901234\n");
                    return std::string();
                  },
                  refused("line 4: the face corner '123456789012345678901234' names an index beyond 64 bits")});
  rows.push_back({"OffCountBeyondAnIndex", "many.off", [](const fs::path& d) {
                    write(d / "many.off", "OFF\n3000000000 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
                    return std::string();
                  },
                  refused("claims 3000000000 vertices, more than a mesh index can number")});
  rows.push_back({"BinaryStlWhoseHeaderSaysSolid", "solid.stl", [=](const fs::path& d) {
                    // Binary STLs from some CAD programs start their 80-byte header with "solid".
                    write_mesh_atomic((d / "plain.stl").string(), sphere);
                    std::ifstream plain(d / "plain.stl", std::ios::binary);
                    std::string bytes((std::istreambuf_iterator<char>(plain)), {});
                    bytes.replace(0, 12, "solid export");
                    write(d / "solid.stl", bytes);
                    fs::remove(d / "plain.stl");
                    return std::string();
                  },
                  made()});
  rows.push_back({"UnsupportedFormat", "model.fbx", [](const fs::path& d) {
                    write(d / "model.fbx", "Kaydara FBX Binary");
                    return std::string();
                  },
                  refused("not a mesh file")});
  rows.push_back({"ZeroViewVector", "sphere.obj", [=](const fs::path& d) {
                    write(d / "sphere.obj", obj_of(sphere));
                    return std::string(" --view 0 0 0");
                  },
                  refused("view vector")});
  rows.push_back({"NanParameter", "sphere.obj", [=](const fs::path& d) {
                    write(d / "sphere.obj", obj_of(sphere));
                    return std::string(" --alpha nan");
                  },
                  refused("alpha")});
  return rows;
}

void PrintTo(const BadInput& row, std::ostream* out) { *out << row.name; }

class BadInputs : public ::testing::TestWithParam<BadInput> {};

TEST_P(BadInputs, AreHandledAsTheReliabilityTableSays) {
  const BadInput& row = GetParam();
  const fs::path folder = testing::scratch_folder("bad_" + row.name);
  const std::string extra = row.make(folder);
  const fs::path out = folder / "out.obj", report = folder / "report.json", log = folder / "log.txt";
  const testing::CliRun run = testing::run_cli(
      (folder / row.file).string() + " " + out.string() + " --report " + report.string() + " --quiet" + extra, log);
  Outcome outcome;
  outcome.exit_code = run.exit_code;
  outcome.message = run.stderr_text;
  outcome.peak_mb = run.peak_mb;
  if (outcome.exit_code == 0) {
    outcome.report = nlohmann::json::parse(std::ifstream(report));
    EXPECT_TRUE(read_mesh(out.string()).vertices.allFinite());
  } else {
    EXPECT_FALSE(fs::exists(out)) << "a refused run left its output";
    EXPECT_FALSE(fs::exists(report)) << "a refused run left its report";
  }
  row.check(outcome);
  fs::remove_all(folder);
}

INSTANTIATE_TEST_SUITE_P(Reliability, BadInputs, ::testing::ValuesIn(cases()),
                         [](const ::testing::TestParamInfo<BadInput>& info) { return info.param.name; });

TEST(Hygiene, RepeatedCornersFromArraysAreCountedAndLeftOut) {
  // Arrays from Python or Blender reach the core as they are, repeated corners included.
  const Mesh mesh = with_face(with_face(shapes::icosphere(2), {3, 3, 5}), {7, 8, 7});
  const Relief relief = make_relief(mesh, ReliefParams{});
  EXPECT_EQ(relief.input.hygiene.degenerate_faces, 2);
  EXPECT_EQ(relief.input.faces, mesh.faces.rows());
  EXPECT_TRUE(relief.vertices.allFinite());
  EXPECT_EQ(relief.input.hygiene.holes, 0);
  EXPECT_EQ(relief.input.hygiene.non_manifold_edges, 0);
}

TEST(DryRun, PrintsWhatTheRunWouldNeedAndWritesNothing) {
  const fs::path folder = testing::scratch_folder("dry_run");
  write(folder / "sphere.obj", obj_of(shapes::icosphere(3)));
  const std::string out = (folder / "out.obj").string(), printed = (folder / "printed.json").string();
  const testing::CliRun run =
      testing::run_cli((folder / "sphere.obj").string() + " " + out + " --dry-run > " + printed, folder / "log.txt");
  ASSERT_EQ(run.exit_code, 0) << run.stderr_text;
  const nlohmann::json plan = nlohmann::json::parse(std::ifstream(printed));
  EXPECT_EQ(plan["input"]["vertices"], shapes::icosphere(3).vertices.rows());
  EXPECT_EQ(plan["input"]["hygiene"]["holes"], 0);
  EXPECT_GT(plan["estimate"]["peak_bytes"].get<double>(), 0.0);
  EXPECT_TRUE(plan["estimate"]["fits"].get<bool>());
  EXPECT_FALSE(fs::exists(out));
  fs::remove_all(folder);
}

}  // namespace
}  // namespace rilievo
