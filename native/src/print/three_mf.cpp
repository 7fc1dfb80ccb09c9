// Solids to files: 3MF through lib3mf (the printers' own format: units in the file, one object),
// everything else through the mesh writers.
#include "mesh/mesh_checks.hpp"

#include <rilievo/mesh_io.hpp>
#include <rilievo/printable.hpp>

#include <Model/COM/NMR_DLLInterfaces.h>

#include <clocale>
#include <stdexcept>
#include <vector>

namespace rilievo {

namespace {

// lib3mf's objects are reference counted by hand: each one released however the writing ends.
struct Released {
  NMR::PLib3MFBase* object = nullptr;
  ~Released() {
    if (object) NMR::lib3mf_release(object);
  }
};

// lib3mf's writer sets the process's locale to "C" (for its numbers) and leaves it so: Python
// then decodes every subprocess's output as ASCII, and Blender's UI text changes with it.
struct LocaleKept {
  std::string saved = std::setlocale(LC_ALL, nullptr);
  ~LocaleKept() { std::setlocale(LC_ALL, saved.c_str()); }
};

void check(LIB3MFRESULT result, const char* doing) {
  if (result != LIB3MF_OK) throw std::runtime_error(std::string("lib3mf failed to ") + doing);
}

std::string three_mf_bytes(const Mesh& solid) {
  using namespace NMR;
  const LocaleKept locale;
  PLib3MFModel* model = nullptr;
  check(lib3mf_createmodel(&model), "create a model");
  const Released model_kept{model};
  check(lib3mf_model_setunit(model, MODELUNIT_MILLIMETER), "set its unit");
  PLib3MFModelMeshObject* object = nullptr;
  check(lib3mf_model_addmeshobject(model, &object), "add the solid");
  const Released object_kept{object};
  check(lib3mf_object_setnameutf8(object, "rilievo relief"), "name the solid");
  std::vector<MODELMESHVERTEX> vertices(static_cast<size_t>(solid.vertices.rows()));
  for (size_t v = 0; v < vertices.size(); ++v)
    for (int k = 0; k < 3; ++k) vertices[v].m_fPosition[k] = static_cast<FLOAT>(solid.vertices(static_cast<Eigen::Index>(v), k));
  std::vector<MODELMESHTRIANGLE> triangles(static_cast<size_t>(solid.faces.rows()));
  for (size_t f = 0; f < triangles.size(); ++f)
    for (int k = 0; k < 3; ++k) triangles[f].m_nIndices[k] = static_cast<DWORD>(solid.faces(static_cast<Eigen::Index>(f), k));
  check(lib3mf_meshobject_setgeometry(object, vertices.data(), static_cast<DWORD>(vertices.size()), triangles.data(),
                                      static_cast<DWORD>(triangles.size())),
        "store the solid's geometry");
  PLib3MFModelBuildItem* item = nullptr;
  check(lib3mf_model_addbuilditem(model, object, nullptr, &item), "place the solid");
  const Released item_kept{item};
  PLib3MFModelWriter* writer = nullptr;
  check(lib3mf_model_querywriter(model, "3mf", &writer), "make a writer");
  const Released writer_kept{writer};
  ULONG64 size = 0;
  check(lib3mf_writer_getstreamsize(writer, &size), "measure the file");
  std::string bytes(size, '\0');
  check(lib3mf_writer_writetobuffer(writer, reinterpret_cast<BYTE*>(bytes.data()), size), "write the file");
  return bytes;
}

}  // namespace

bool is_supported_solid_path(const std::string& path) {
  return lowercase_extension(path) == ".3mf" || is_supported_mesh_path(path);
}

void write_solid_atomic(const std::string& path, const Mesh& solid) {
  if (!is_supported_solid_path(path))
    throw InputError("'" + path + "' is not a solid file Rilievo writes (.3mf, .stl, .obj, .ply, .off)");
  validate_mesh(solid);
  if (lowercase_extension(path) != ".3mf") return write_mesh_atomic(path, solid);
  write_text_atomic(path, three_mf_bytes(solid));
}

}  // namespace rilievo
