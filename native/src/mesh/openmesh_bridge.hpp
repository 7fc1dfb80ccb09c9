#pragma once
// OpenMesh's readers and writers on plain arrays. OpenMesh's own mesh types refuse
// non-manifold faces (and its importer then duplicates vertices), which would break the
// promise that the relief keeps the input's vertices and faces exactly; these adapters
// hand the readers' and writers' data straight to and from rilievo::Mesh.
#include <rilievo/mesh.hpp>

#include <OpenMesh/Core/IO/exporter/BaseExporter.hh>
#include <OpenMesh/Core/IO/importer/BaseImporter.hh>
#include <OpenMesh/Core/Mesh/BaseKernel.hh>

#include <array>
#include <vector>

namespace rilievo {

class ArrayImporter : public OpenMesh::IO::BaseImporter {
 public:
  using Vec2f = OpenMesh::Vec2f;
  using Vec3d = OpenMesh::Vec3d;
  using Vec3f = OpenMesh::Vec3f;
  using Vec3uc = OpenMesh::Vec3uc;
  using Vec4f = OpenMesh::Vec4f;
  using Vec4uc = OpenMesh::Vec4uc;
  using VertexHandle = OpenMesh::VertexHandle;
  using FaceHandle = OpenMesh::FaceHandle;
  using HalfedgeHandle = OpenMesh::HalfedgeHandle;
  using EdgeHandle = OpenMesh::EdgeHandle;
  using StatusInfo = OpenMesh::Attributes::StatusInfo;

  // A reader that yields more than its file's bytes can hold (at least 3 bytes a vertex, 1 a
  // triangle, in any format) is reading past the file's end: a damaged file OpenMesh believed.
  struct Overrun {};

  explicit ArrayImporter(long long file_bytes) : file_bytes(file_bytes) {}

  const long long file_bytes;
  std::vector<std::array<double, 3>> points;
  std::vector<std::array<int, 3>> triangles;  // polygons fanned from their first corner
  int polygons = 0;

  VertexHandle add_vertex(const Vec3f& p) override { return add_vertex(Vec3d(p[0], p[1], p[2])); }
  VertexHandle add_vertex(const Vec3d& p) override {
    if (static_cast<long long>(points.size()) >= file_bytes / 3 + 1) throw Overrun{};
    points.push_back({p[0], p[1], p[2]});
    return VertexHandle(static_cast<int>(points.size()) - 1);
  }
  VertexHandle add_vertex() override { return add_vertex(Vec3d(0, 0, 0)); }
  FaceHandle add_face(const VHandles& corners) override;
  void set_point(VertexHandle v, const Vec3f& p) override {
    if (v.is_valid() && static_cast<size_t>(v.idx()) < points.size()) points[v.idx()] = {p[0], p[1], p[2]};
  }
  size_t n_vertices() const override { return points.size(); }
  size_t n_faces() const override { return static_cast<size_t>(polygons); }
  size_t n_edges() const override { return 0; }

  // What a relief does not use: connectivity built by the reader, normals, colours, textures.
  HalfedgeHandle add_edge(VertexHandle, VertexHandle) override { return HalfedgeHandle(); }
  FaceHandle add_face(HalfedgeHandle) override { return FaceHandle(); }
  void add_face_texcoords(FaceHandle, VertexHandle, const std::vector<Vec2f>&) override {}
  void add_face_texcoords(FaceHandle, VertexHandle, const std::vector<Vec3f>&) override {}
  void set_face_texindex(FaceHandle, int) override {}
  void set_halfedge(VertexHandle, HalfedgeHandle) override {}
  void set_normal(VertexHandle, const Vec3f&) override {}
  void set_normal(VertexHandle, const Vec3d&) override {}
  void set_color(VertexHandle, const Vec3uc&) override {}
  void set_color(VertexHandle, const Vec4uc&) override {}
  void set_color(VertexHandle, const Vec3f&) override {}
  void set_color(VertexHandle, const Vec4f&) override {}
  void set_texcoord(VertexHandle, const Vec2f&) override {}
  void set_status(VertexHandle, const StatusInfo&) override {}
  void set_next(HalfedgeHandle, HalfedgeHandle) override {}
  void set_face(HalfedgeHandle, FaceHandle) override {}
  void request_face_texcoords2D() override {}
  void set_texcoord(HalfedgeHandle, const Vec2f&) override {}
  void set_texcoord(VertexHandle, const Vec3f&) override {}
  void set_texcoord(HalfedgeHandle, const Vec3f&) override {}
  void set_status(HalfedgeHandle, const StatusInfo&) override {}
  void set_color(EdgeHandle, const Vec3uc&) override {}
  void set_color(EdgeHandle, const Vec4uc&) override {}
  void set_color(EdgeHandle, const Vec3f&) override {}
  void set_color(EdgeHandle, const Vec4f&) override {}
  void set_status(EdgeHandle, const StatusInfo&) override {}
  void set_normal(FaceHandle, const Vec3f&) override {}
  void set_normal(FaceHandle, const Vec3d&) override {}
  void set_color(FaceHandle, const Vec3uc&) override {}
  void set_color(FaceHandle, const Vec4uc&) override {}
  void set_color(FaceHandle, const Vec3f&) override {}
  void set_color(FaceHandle, const Vec4f&) override {}
  void set_status(FaceHandle, const StatusInfo&) override {}
  void add_texture_information(int, std::string) override {}
};

class ArrayExporter : public OpenMesh::IO::BaseExporter {
 public:
  using Vec2f = OpenMesh::Vec2f;
  using Vec3d = OpenMesh::Vec3d;
  using Vec3f = OpenMesh::Vec3f;
  using Vec3ui = OpenMesh::Vec3ui;
  using Vec3uc = OpenMesh::Vec3uc;
  using Vec4f = OpenMesh::Vec4f;
  using Vec4ui = OpenMesh::Vec4ui;
  using Vec4uc = OpenMesh::Vec4uc;
  using VertexHandle = OpenMesh::VertexHandle;
  using FaceHandle = OpenMesh::FaceHandle;
  using HalfedgeHandle = OpenMesh::HalfedgeHandle;
  using EdgeHandle = OpenMesh::EdgeHandle;
  using StatusInfo = OpenMesh::Attributes::StatusInfo;

  explicit ArrayExporter(const Mesh& mesh);

  Vec3f point(VertexHandle v) const override { return Vec3f(pointd(v)); }
  Vec3d pointd(VertexHandle v) const override {
    return Vec3d(mesh_.vertices(v.idx(), 0), mesh_.vertices(v.idx(), 1), mesh_.vertices(v.idx(), 2));
  }
  bool is_point_double() const override { return true; }
  unsigned int get_vhandles(FaceHandle f, std::vector<VertexHandle>& corners) const override {
    corners = {VertexHandle(mesh_.faces(f.idx(), 0)), VertexHandle(mesh_.faces(f.idx(), 1)),
               VertexHandle(mesh_.faces(f.idx(), 2))};
    return 3;
  }
  Vec3f normal(FaceHandle f) const override { return Vec3f(normald(f)); }
  Vec3d normald(FaceHandle f) const override { return face_normals_[f.idx()]; }
  bool has_face_normals() const override { return true; }
  size_t n_vertices() const override { return static_cast<size_t>(mesh_.vertices.rows()); }
  size_t n_faces() const override { return static_cast<size_t>(mesh_.faces.rows()); }
  size_t n_edges() const override { return 0; }
  bool is_triangle_mesh() const override { return true; }

  // Neither normals per vertex, colours, textures nor halfedge data are written.
  Vec3f normal(VertexHandle) const override { return Vec3f(0, 0, 0); }
  Vec3d normald(VertexHandle) const override { return Vec3d(0, 0, 0); }
  bool is_normal_double() const override { return true; }
  Vec3uc color(VertexHandle) const override { return Vec3uc(0, 0, 0); }
  Vec4uc colorA(VertexHandle) const override { return Vec4uc(0, 0, 0, 0); }
  Vec3ui colori(VertexHandle) const override { return Vec3ui(0, 0, 0); }
  Vec4ui colorAi(VertexHandle) const override { return Vec4ui(0, 0, 0, 0); }
  Vec3f colorf(VertexHandle) const override { return Vec3f(0, 0, 0); }
  Vec4f colorAf(VertexHandle) const override { return Vec4f(0, 0, 0, 0); }
  Vec2f texcoord(VertexHandle) const override { return Vec2f(0, 0); }
  Vec2f texcoord(HalfedgeHandle) const override { return Vec2f(0, 0); }
  StatusInfo status(VertexHandle) const override { return {}; }
  HalfedgeHandle getHeh(FaceHandle, VertexHandle) const override { return HalfedgeHandle(); }
  unsigned int get_face_texcoords(std::vector<Vec2f>&) const override { return 0; }
  Vec3uc color(FaceHandle) const override { return Vec3uc(0, 0, 0); }
  Vec4uc colorA(FaceHandle) const override { return Vec4uc(0, 0, 0, 0); }
  Vec3ui colori(FaceHandle) const override { return Vec3ui(0, 0, 0); }
  Vec4ui colorAi(FaceHandle) const override { return Vec4ui(0, 0, 0, 0); }
  Vec3f colorf(FaceHandle) const override { return Vec3f(0, 0, 0); }
  Vec4f colorAf(FaceHandle) const override { return Vec4f(0, 0, 0, 0); }
  StatusInfo status(FaceHandle) const override { return {}; }
  Vec3uc color(EdgeHandle) const override { return Vec3uc(0, 0, 0); }
  Vec4uc colorA(EdgeHandle) const override { return Vec4uc(0, 0, 0, 0); }
  Vec3ui colori(EdgeHandle) const override { return Vec3ui(0, 0, 0); }
  Vec4ui colorAi(EdgeHandle) const override { return Vec4ui(0, 0, 0, 0); }
  Vec3f colorf(EdgeHandle) const override { return Vec3f(0, 0, 0); }
  Vec4f colorAf(EdgeHandle) const override { return Vec4f(0, 0, 0, 0); }
  StatusInfo status(EdgeHandle) const override { return {}; }
  int get_halfedge_id(VertexHandle) override { return -1; }
  int get_halfedge_id(FaceHandle) override { return -1; }
  int get_next_halfedge_id(HalfedgeHandle) override { return -1; }
  int get_to_vertex_id(HalfedgeHandle) override { return -1; }
  int get_face_id(HalfedgeHandle) override { return -1; }
  StatusInfo status(HalfedgeHandle) const override { return {}; }
  // The PLY writer lists custom properties through a kernel; an empty one has none.
  const OpenMesh::BaseKernel* kernel() override { return &no_properties_; }

 private:
  const Mesh& mesh_;
  OpenMesh::BaseKernel no_properties_;
  std::vector<Vec3d> face_normals_;
};

}  // namespace rilievo
