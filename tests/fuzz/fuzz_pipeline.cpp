// libFuzzer: small random meshes and parameters through the whole pipeline. It may refuse
// (InputError) or report a failed solve (std::runtime_error) but must not crash, and a relief it
// returns must be finite, keep the vertex count and hold its attaching points on the plane.
#include <rilievo/relief.hpp>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <stdexcept>

namespace {

struct Bytes {
  const std::uint8_t* data;
  std::size_t size, at = 0;
  std::uint8_t next() { return at < size ? data[at++] : 0; }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Bytes in{data, size};
  rilievo::Mesh mesh;
  const int vertices = 3 + in.next() % 40, faces = 1 + in.next() % 80;
  mesh.vertices.resize(vertices, 3);
  for (int v = 0; v < vertices; ++v)
    for (int k = 0; k < 3; ++k) {
      const std::uint8_t b = in.next();
      // Mostly a small lattice, now and then a special value: coincident, huge, tiny, NaN.
      mesh.vertices(v, k) = b == 255 ? std::nan("") : b == 254 ? 1e120 : b == 253 ? 1e-200 : (b % 16) * 0.25;
    }
  mesh.faces.resize(faces, 3);
  for (int f = 0; f < faces; ++f)
    for (int k = 0; k < 3; ++k) mesh.faces(f, k) = in.next() % (vertices + 1) - (in.next() == 7 ? vertices + 1 : 0);
  rilievo::ReliefParams params;
  const double views[][3] = {{0, 0, -1}, {1, 0, 0}, {0, -1, 0}, {0.3, 0.4, -0.5}, {0, 0, 0}};
  const auto& view = views[in.next() % 5];
  params.frame.view = {view[0], view[1], view[2]};
  params.locate.alpha = (in.next() % 12) / 10.0;  // 0 and 1.1 are out of range on purpose
  if (in.next() % 2) params.enhance.beta = (in.next() % 30) * 0.5 - 2.0;
  if (in.next() % 3 == 0) params.enhance.hidden_depth = (in.next() % 13) / 10.0 - 0.1;  // −0.1 and 1.1 out of range
  // 1.1 is out of range; 12 leaves t unset: the default, which makes a model of several parts twice
  if (const int t = in.next() % 13; t < 12) params.attach.t = t / 10.0;
  params.back_handles.grid = in.next() % 30;
  params.connect.enabled = in.next() % 2;
  params.method = static_cast<rilievo::Method>(in.next() % 5);  // the paper and its four baselines
  params.solve.threads = in.next() % 5 - 1;  // −1 is out of range; 0 the cores free
  try {
    const rilievo::Relief relief = rilievo::make_relief(mesh, params);
    if (relief.vertices.rows() != vertices || !relief.vertices.allFinite()) std::abort();
    if (params.solve.threads > 0 ? relief.threads != params.solve.threads : relief.threads < 1) std::abort();
    for (const int v : relief.handles.attaching)
      if (std::abs(relief.vertices(v, 2)) > 1e-6 * (1.0 + relief.vertices.cwiseAbs().maxCoeff())) std::abort();
  } catch (const rilievo::InputError&) {
  } catch (const std::runtime_error&) {
  }
  return 0;
}
