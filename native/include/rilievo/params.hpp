#pragma once
// One parameter struct per pipeline stage, with the paper's defaults.
#include <Eigen/Core>

#include <optional>
#include <string>

namespace rilievo {

// Stage 1a: the relief frame. The viewer looks along `view`; `up` fixes the roll.
struct FrameParams {
  Eigen::Vector3d view{0.0, 0.0, -1.0};
  std::optional<Eigen::Vector3d> up;  // default: +y, or +z when `view` is parallel to y
  // A perspective view: the eye stands here and looks along `view` (the camera's axis). Every
  // vertex then moves along its ray from the eye. None: orthographic, the viewer at infinity.
  std::optional<Eigen::Vector3d> eye;
};

// Stage 1b: initial location [paper 3.1].
struct LocateParams {
  double alpha = 0.4;       // linear depth compression, d = α·d̄, in (0, 1]
  // α sets the relief's depth: α × the model's depth in front of the plane, what `compress`
  // gives, whatever the attachment does (the solve is repeated at another compression until it
  // rises that high). false: α only compresses (eq. 3.1) and the attachment may leave the relief
  // shallower, as in the paper.
  bool alpha_sets_depth = true;
  int raster_resolution = 0;  // depth-sampling pixels on the longest side; 0 = chosen from the mesh
};

// The largest compression the depth fit tries (beyond 1 the model is deepened before attaching).
inline constexpr double max_depth_fit_compression = 4.0;

// Stage 2: back-handle candidates and voxel clustering [3.2].
struct BackHandleParams {
  double theta_deg = 10.0;  // max angle between a candidate's normal and −z
  double vd = 0.1;          // min distance (normalized units) to any vertex behind the plane
  int grid = 20;            // N of the N×N×N clustering grid in the unit cube
};

// Stage 3: attaching points [3.2]. The paper's threshold t, and the stricter one a model of several
// parts also tries when t is left to the run (pipeline.cpp).
inline constexpr double paper_attach_threshold = 0.7;
// The automatic hidden depth of a model of one part (EnhanceParams::hidden_depth); a model of
// several keeps the paper's 1: there the same flattening cost the truck what the viewer saw.
inline constexpr double one_part_hidden_depth = 0.2;
inline constexpr double strict_attach_threshold = 0.3;
struct AttachParams {
  // Normalized-depth threshold in [0, 1]. Unset: the paper's for a model of one part; for several,
  // whichever of the two above gives the relief nearer the model.
  std::optional<double> t;
  int groups = 10;  // m uniform groups along x; the top and bottom of each are kept
  // Every piece seen from the back gets at least this many attaching points: where the paper's
  // criteria find fewer, its back vertices nearest the plane (attach.hpp). 0 = the paper's alone.
  int minimum_per_part = 4;
};

// Stage 5: connection handles between topologically separate parts [3.3].
struct ConnectParams {
  bool enabled = true;
  std::optional<double> epsilon;  // pairing distance in input units; default: mean edge length
  int grid = 20;                  // N of the voxel grid used to find close pairs
  // Each pair of connection handles is linked, μ·(d_v − d_w − c)² in the solve's energy with μ
  // this many times the mean of the two vertices' diagonal entries, so touching parts move
  // together; only parts joined to no handle at all keep the paper's fixed targets.
  double link_stiffness = 10.0;
};

// Stage 6: detail enhancement [3.4].
struct EnhanceParams {
  std::optional<double> beta;    // angle scale; empty = auto (1.0 when α > 0.6, else 2.0)
  int smoothing_iterations = 10;  // Laplacian filtering passes that give the smoothed normals n°
  // The enhanced detail angle never exceeds this many times the model's own detail angle
  // (its normal against its smoothed normal, before compression): β recovers what compression
  // flattened without inventing more. 0 lifts the limit (the paper's formula as written).
  double detail_limit = 1.0;
  // Below 1, what no viewer sees is compressed this many times as much as what is seen (never
  // less than the compression beyond 1): its faces' target gradients, and on a model of one part
  // its handles' depths (on one of several they hold parts on each other and stay put). A
  // seen face's target is never steeper than the model's. What is hidden gives its depth to what
  // is seen. 1 is the paper's, every face at the same compression; empty = auto (resolved_hidden_depth).
  std::optional<double> hidden_depth;
};

// The paper's method, or a baseline to measure it against (the `method` parameter's choices).
enum class Method { Paper, Compress, Laplacian, AttachOnly, Ams };

// How the constrained solves are done: on kept factorizations with Schur updates and sparse
// forward solves (fast), or each factored afresh by Eigen's CHOLMOD wrapper (reference: the plain
// path the fast one is tested against, and a way to switch it off).
enum class SolveBackend { Fast, Reference };

// The Laplacian the bi-Laplacian is made of: the cotangent one on the mesh's own triangles, or the
// intrinsic Delaunay one on the same vertices (laplacian.hpp), whose weights needles and fans
// cannot turn negative. The first-order term stays on the mesh's own faces either way.
enum class LaplacianKind { Cotangent, Intrinsic };

// Stage 7: attachment solve [3.4].
struct SolveParams {
  int max_guard_rounds = 8;  // active-set rounds that pin front-visible vertices cut by the plane (or hidden)
  // Rounds also pin what keeps the model's depth order where the relief hid a front-visible
  // vertex: the covering face lowered where no one sees it, or the vertex raised above it.
  bool keep_depth_order = true;
  // λ of ‖L·d − M⁻¹·div g‖²_M + λ·Σ_f w_f·‖∇d − g‖²_f: a first-order term that holds the target
  // gradients (the normals) above about 2π/√(λ·w_f) normalized units, where the bi-Laplacian
  // alone lets them drift; below that scale the bi-Laplacian rules and handles stay cusp-free.
  // w_f is 1 on faces with a corner seen from the front and hidden_weight on the others, so the
  // deformation the attachment needs goes where no one sees it. 0 is the paper's pure
  // bi-Laplacian. Not used by the `laplacian` baseline.
  double gradient_weight = 1e4;
  double hidden_weight = 0.01;
  // A mesh whose estimated peak memory (resources.hpp) exceeds this is refused before any work;
  // 0 is the memory available when the run starts.
  double memory_limit_bytes = 0.0;
  // The threads of the run's parallel loops and of its factorizations' BLAS; 0 is the cores free
  // when the run (or a re-solve) starts: those it may use, less the tasks other processes run.
  int threads = 0;
  SolveBackend backend = SolveBackend::Fast;
  LaplacianKind laplacian = LaplacianKind::Cotangent;
};

enum class OutputFrame { Relief, Input };

struct ReliefParams {
  FrameParams frame;
  LocateParams locate;
  BackHandleParams back_handles;
  AttachParams attach;
  ConnectParams connect;
  EnhanceParams enhance;
  SolveParams solve;
  Method method = Method::Paper;
  OutputFrame output_frame = OutputFrame::Relief;
};

// Throws InputError naming the first parameter out of range.
void validate_params(const ReliefParams& params);

double resolved_beta(const EnhanceParams& enhance, double alpha);
// The hidden depth a run uses: as given, or one_part_hidden_depth for a model of one part and 1
// (the paper's) for one of several.
double resolved_hidden_depth(const EnhanceParams& enhance, int parts);

std::string method_name(Method method);

}  // namespace rilievo
