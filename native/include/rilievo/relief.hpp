#pragma once
// The pipeline's entry points: a one-off make_relief() and a ReliefSolver that keeps its
// factorization for re-solves.
#include <rilievo/handles.hpp>
#include <rilievo/mesh.hpp>
#include <rilievo/params.hpp>

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace rilievo {

// Measured in the relief frame against the rotated input, over its front-visible vertices.
struct Quality {
  bool measured = true;             // false when a re-solve left the figures out (all 0 then)
  double mna_deg = 0.0;             // mean angle between input and relief vertex normals
  double normal_psnr_db = 0.0;      // PSNR of the front-view normal maps (512 px)
  double front_visible_kept = 0.0;  // share of front-visible vertices still front-visible
  double front_cut = 0.0;           // share of front-visible vertices behind the plane
  double depth_ratio = 0.0;         // relief depth / input depth extent
  double cusp_share = 0.0;          // share of the Laplacian residual sitting on handles
  double connection_stretch = 0.0;  // farthest apart a pair of touching parts ends, in ε
  int spikes = 0;                   // vertices farther from their neighbours' plane than 5 of their input edges
};

// What the input's mesh is like, and what was done about it (see hygiene.cpp).
struct MeshHygiene {
  int unreferenced_vertices = 0;  // on no face: ignored, keep their index and located depth
  int degenerate_faces = 0;       // naming one position twice (repeated or coincident corners): dropped
  int zero_area_faces = 0;        // area 0 to rounding
  int slivers_left_out = 0;       // an angle under 1e-5 rad (zero-area ones too): left out of the solve
  int needle_faces = 0;           // smallest angle under 1°, above that: kept
  int non_manifold_edges = 0;     // shared by more than two faces: tolerated
  int non_manifold_vertices = 0;  // whose faces form more than one fan: tolerated
  int inconsistent_edges = 0;     // whose two faces run it the same way: tolerated (normals per part)
  int boundary_edges = 0;
  int holes = 0;                  // boundary loops: tolerated
};

struct InputSummary {
  int vertices = 0;
  int faces = 0;
  int parts = 0;
  int welded_vertices = 0;    // vertices at the position of an earlier one, joined for the solve
  double depth_extent = 0.0;  // along the view, input units
  MeshHygiene hygiene;
};

struct PartSummary {
  int total = 0;
  int attached = 0;   // has a back handle or attaching point of its own
  int connected = 0;  // reached only through connection handles
  int fallback = 0;   // neither: moved by the interpolated movement, shape still solved
  // Pieces: parts with those they touch (when parts are joined). Seen from the back: with a
  // vertex a viewer behind sees. Short: of those, with fewer attaching points than the minimum.
  int pieces = 0, pieces_seen_from_back = 0, pieces_short = 0;
};

struct StageTime {
  std::string stage;
  double seconds = 0.0;
  double resident_bytes = 0.0;  // the process's resident memory when the stage (last) ended
  double kept_bytes = 0.0;      // what the stage left resident (−: gave back), over all its runs
};

struct Relief {
  Vertices vertices;      // input's vertex order; relief frame (z = 0 plane) or input frame
  Eigen::VectorXd depth;  // height above the plane, input units
  // The input in the relief frame before compression, input units. Seen from an eye, the eye's
  // projective frame: x, y where each ray meets the image plane, z the depth along the axis.
  Vertices reference;
  Vertices located;       // the initial location (paper 3.1), before any deformation, same frame as `vertices`
  // A perspective relief: the eye in the frame of `vertices`. Each vertex lies on the ray from it
  // through the input's vertex.
  std::optional<Eigen::Vector3d> eye;
  HandleSets handles;
  std::vector<int> guards;   // front-visible vertices the active set pinned onto the plane
  std::vector<int> raised;   // front-visible vertices the relief hid, pinned where they are seen again
  std::vector<int> anchors;  // per part without handles, the vertex that fixes its depth
  int guard_rounds = 0;
  double residual = 0.0;  // of the last solve's free rows, relative: checked below 1e-8
  double compression = 0.0;       // the compression the relief was solved at: α, or what gives α's depth
  double depth_fit_start = 0.0;   // the compression the depth fit's guarded solves started from: as given, where earlier fits put its height (an α or β re-solve), or as predicted from α
  int depth_solves = 0;           // re-solves that search took
  int depth_predictions = 0;      // back-substitutions that predicted its start (a fit with none given)
  double depth_correction = 1.0;  // the last < 1 % of the depth, closed by scaling
  double beta = 0.0;     // as resolved
  double hidden_depth = 1.0;  // as resolved
  double t = 0.0;        // the attaching threshold the handles were chosen with (as given, or chosen)
  double epsilon = 0.0;  // as resolved, input units
  ReliefParams params;
  InputSummary input;
  PartSummary parts;
  Quality quality;
  std::vector<StageTime> seconds;
  double total_seconds = 0.0;
  int threads = 1;  // the threads its last run or re-solve took (SolveParams::threads)
  // Why each factorization of its last run or re-solve was made rather than an update of a kept
  // one (a line each): their count is how many it made.
  std::vector<std::string> factored_because;
};

// What a run would start from, without running it (--dry-run): counts, parts, depth extent and
// hygiene. Throws InputError for what a run would refuse.
InputSummary inspect_input(const Mesh& mesh, const ReliefParams& params);

// A stage of a run as it starts, as it ends, and on the way through its steps when it is long.
struct StageEvent {
  std::string stage;               // "frame", "locate", ..., "solve", "quality": the report's "seconds" keys
  std::optional<double> seconds;   // its wall time once it has ended; empty before
  std::optional<double> fraction;  // on the way: how far through the stage, 0 to 1; empty at its start and end
  std::string step;                // on the way: what it is doing ("meshing"); empty at its start and end
};

// Hears each stage start and end, and a long stage's steps at most ten times a second. Returning
// false stops the run there: it throws Cancelled (errors.hpp).
using ProgressFn = std::function<bool(const StageEvent&)>;

// Runs the whole pipeline once. `handles`, when given, replaces handle selection (an artist's
// edited sets come back this way). Throws InputError for bad input, OutOfMemoryError or StageError
// (errors.hpp) naming the stage that failed (the solve among them), Cancelled when `progress`
// stops it.
Relief make_relief(const Mesh& mesh, const ReliefParams& params,
                   const std::optional<HandleSets>& handles = std::nullopt,
                   const ProgressFn& progress = {});

// Whether a re-solve measures the quality figures too, or leaves them for measure_quality():
// they take as long as the re-solve itself, and a slider moved live needs the relief first.
enum class Measure { Quality, ReliefOnly };

// Keeps everything that depends only on the mesh and the view — operators, the system's analysis
// and its factorizations — so a change of α or β re-solves with a new right-hand side, and a
// change of a few handles with a small update of a kept factorization.
class ReliefSolver {
 public:
  ReliefSolver(const Mesh& mesh, const ReliefParams& params,
               const std::optional<HandleSets>& handles = std::nullopt,
               const ProgressFn& progress = {});
  ~ReliefSolver();
  ReliefSolver(ReliefSolver&&) noexcept;
  ReliefSolver& operator=(ReliefSolver&&) noexcept;

  const Relief& relief() const;
  // Re-solves for another β (empty = auto) without factoring the system again, unless the
  // new depths cut a front-visible vertex and the active set must grow.
  const Relief& resolve_beta(std::optional<double> beta, Measure measure = Measure::Quality);
  // Re-solves for another α (and β) with the same handles: α moves the initial depths and the
  // targets, not the matrix, so the kept factorization serves. The result equals a fresh run
  // given these handles.
  const Relief& resolve_alpha(double alpha, std::optional<double> beta, Measure measure = Measure::Quality);
  // Re-solves with other handle sets (the input's vertex indices, as an artist edited them),
  // keeping α and β: the operators, the analysis and the factorizations serve, and a few handles
  // added or removed cost a few columns of a block solve on a kept factorization instead of a
  // factorization. The result equals a fresh run given these handles.
  const Relief& resolve_handles(const HandleSets& handles, Measure measure = Measure::Quality);
  // The quality figures of the current relief, when its re-solve left them out.
  const Relief& measure_quality();
  int factorizations() const;  // numeric factorizations of the system so far
  // What it keeps in memory, in bytes: its factorizations and analysis (CHOLMOD's own sizes),
  // the system and every mesh-sized array kept for re-solves.
  double memory_bytes() const;
  void set_progress(ProgressFn progress);  // what hears the re-solves' stages from now on

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace rilievo
