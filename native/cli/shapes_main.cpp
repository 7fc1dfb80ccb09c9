// rilievo_shapes: writes one of the generated meshes (sphere, blob, figure, skeleton).
#include <rilievo/mesh_io.hpp>
#include <rilievo/shapes.hpp>

#include <CLI/CLI.hpp>

#include <iostream>

int main(int argc, char** argv) {
  CLI::App app{"Write a generated mesh for Rilievo's samples, tests and benchmarks."};
  std::string shape, output;
  int subdivisions = 4;
  app.add_option("SHAPE", shape, "sphere, blob, figure, skeleton or ring")
      ->required()
      ->check(CLI::IsMember({"sphere", "blob", "figure", "skeleton", "ring"}));
  app.add_option("OUTPUT", output, "mesh file (.obj, .ply, .off, .stl)")->required();
  app.add_option("--subdivisions", subdivisions, "icosphere subdivisions (vertices grow 4x a step)")
      ->default_val(4)
      ->check(CLI::Range(0, 9));
  CLI11_PARSE(app, argc, argv);

  try {
    using namespace rilievo::shapes;
    const rilievo::Mesh mesh = shape == "sphere" ? icosphere(subdivisions)
                               : shape == "blob" ? blob(subdivisions)
                               : shape == "figure" ? figure(subdivisions)
                               : shape == "ring"   ? ring(8 << subdivisions, 1.0, 0.35, 0.12)
                                                   : skeleton(subdivisions);
    rilievo::write_mesh_atomic(output, mesh);
    std::cerr << "rilievo_shapes: " << shape << ": " << mesh.vertices.rows() << " vertices, " << mesh.faces.rows()
              << " faces -> " << output << "\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "rilievo_shapes: error: " << e.what() << "\n";
    return 1;
  }
}
