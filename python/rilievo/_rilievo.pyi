"""Type stubs of the compiled engine module (native/python/*.cpp): keep them in step with it."""
from typing import Any, Callable, Literal, Mapping, Optional, Protocol, Sequence, Tuple, TypedDict, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

Vector3 = Tuple[float, float, float] | Sequence[float]
# The sets by name ('back', 'attaching', 'connection'), and optionally 'depth_fit_start': a float.
HandleInput = Mapping[str, Sequence[int] | NDArray[np.integer[Any]] | float]


class CancelFlag(Protocol):
    """What `cancel` takes: a threading.Event, or anything with is_set()."""

    def is_set(self) -> bool: ...


# progress(stage, seconds): each stage as it starts (seconds None) and ends (its wall time); a
# callable that also takes step= and fraction= hears a long stage's steps on the way
# (progress(stage, None, step="meshing", fraction=0.3)).
Progress = Callable[..., Any]


class Cancelled(Exception):
    """The run stopped at a stage boundary or a step because `cancel` was set (or `progress` raised)."""


class Handles(TypedDict):
    back: NDArray[np.int32]
    attaching: NDArray[np.int32]
    connection: NDArray[np.int32]


class Relief(TypedDict):
    vertices: NDArray[np.float64]   # (n, 3)
    located: NDArray[np.float64]    # (n, 3): the initial location, before deformation
    depth: NDArray[np.float64]      # (n,): height above the plane
    handles: Handles
    report: dict[str, Any]          # the CLI's JSON report


class Printable(Relief):
    relief: NDArray[np.float64]          # (n, 3) millimetres, relief frame, exact depth
    solid_vertices: NDArray[np.float64]  # (k, 3)
    solid_faces: NDArray[np.int32]       # (l, 3)
    height_map: NDArray[np.uint16]       # rows from the top


@overload
def make_relief(
    vertices: ArrayLike,
    faces: ArrayLike,
    handles: Optional[HandleInput] = None,
    *,
    view: Vector3 = ...,
    up: Optional[Vector3] = ...,
    eye: Optional[Vector3] = ...,
    alpha: float = ...,
    alpha_sets_depth: bool = ...,
    beta: Optional[float] = ...,
    t: Optional[float] = ...,
    theta: float = ...,
    vd: float = ...,
    grid: int = ...,
    groups: int = ...,
    min_attaching: int = ...,
    epsilon: Optional[float] = ...,
    connect: bool = ...,
    link_stiffness: float = ...,
    method: str = ...,
    frame: Literal["relief", "input"] = ...,
    detail_limit: float = ...,
    hidden_depth: Optional[float] = ...,
    gradient_weight: float = ...,
    hidden_weight: float = ...,
    keep_depth_order: bool = ...,
    smoothing: int = ...,
    solver: Literal["fast", "reference"] = ...,
    laplacian: Literal["cotangent", "intrinsic"] = ...,
    memory_limit_gb: float = ...,
    threads: int = ...,
    progress: Optional[Progress] = ...,
    cancel: Optional[CancelFlag] = ...,
) -> Relief:
    """Make a relief of a triangle mesh: vertices float64 (n, 3), faces int (m, 3).

    Raises ValueError for bad input, MemoryError naming the stage when memory runs out,
    RuntimeError naming the stage that failed, Cancelled when `cancel` was set.
    """


class SceneRelief(Relief):
    meshes: list[NDArray[np.float64]]  # each mesh's relief vertices, in turn


@overload
def make_relief(
    meshes: Sequence[Tuple[ArrayLike, ArrayLike]],
    handles: Optional[HandleInput] = None,
    **parameters: Any,  # the keywords of the overload above
) -> SceneRelief:
    """One relief of several meshes (a scene's objects), as of the meshes joined in turn."""


def make_printable(
    vertices: ArrayLike,
    faces: ArrayLike,
    handles: Optional[HandleInput] = None,
    *,
    depth: Optional[float] = ...,
    width_mm: Optional[float] = ...,
    height_mm: Optional[float] = ...,
    base_mm: Optional[float] = ...,
    margin_mm: Optional[float] = ...,
    outline: Literal["rectangle", "silhouette"] = ...,
    dpi: Optional[float] = ...,
    samples: Optional[int] = ...,
    undercuts: Literal["keep", "fill"] = ...,
    resolution_mm: float = ...,
    progress: Optional[Progress] = ...,
    cancel: Optional[CancelFlag] = ...,
    **relief_parameters: Any,
) -> Printable:
    """Make a relief ready to print or mill: exact depth, size in mm, a plate, a height map."""


class ReliefSolver:
    """A relief that keeps its factorization: a change of beta re-solves without refactoring."""

    def __init__(self, vertices: ArrayLike, faces: ArrayLike, handles: Optional[HandleInput] = None,
                 **parameters: Any) -> None: ...
    def relief(self) -> Relief: ...
    def resolve_beta(self, beta: Optional[float] = None, measure: bool = True, *,
                     progress: Optional[Progress] = None, cancel: Optional[CancelFlag] = None) -> Relief: ...
    def resolve_alpha(self, alpha: float, beta: Optional[float] = None, measure: bool = True, *,
                      progress: Optional[Progress] = None, cancel: Optional[CancelFlag] = None) -> Relief: ...
    def resolve_handles(self, handles: HandleInput, measure: bool = True, *,
                        progress: Optional[Progress] = None, cancel: Optional[CancelFlag] = None) -> Relief: ...
    def measure_quality(self) -> Relief: ...
    @property
    def factorizations(self) -> int: ...
    @property
    def memory_bytes(self) -> float:
        """What it keeps in memory: factorizations and analysis (CHOLMOD's sizes), system, arrays."""


class InputSummary(TypedDict):
    vertices: int
    faces: int
    parts: int
    welded_vertices: int
    depth_extent: float
    hygiene: dict[str, int]


class SolidEstimate(TypedDict, total=False):
    undercuts: Literal["keep", "fill"]
    peak_bytes: float
    seconds: float
    resolution_mm: float          # keep
    area_mm2: float               # keep: the relief's surface above the plane
    faces_voxelized: float        # keep
    finest_resolution_mm: float   # keep: the finest that fits beside the relief; 0: none
    samples: float                # fill


class RunEstimate(TypedDict, total=False):
    vertices: int
    peak_bytes: float  # the whole run's, a solid's included
    seconds: float
    memory_limit_bytes: float
    fits: bool
    solid: SolidEstimate  # with base_mm
    refusal: str          # when it does not fit: what the run would raise


class DryRun(TypedDict, total=False):
    input: InputSummary  # left out with inspect=False
    estimate: RunEstimate


def estimate(vertices: ArrayLike, faces: ArrayLike, *, inspect: bool = True, **parameters: Any) -> DryRun:
    """What make_relief, or with make_printable's keywords make_printable, would start from and need,
    without running it (the CLI's --dry-run); inspect=False skips reading the mesh and gives the
    estimate alone."""


class Parameter(TypedDict):
    name: str
    kind: Literal["number", "integer", "switch", "choice", "direction"]
    scope: Literal["relief", "print"]
    label: str
    symbol: str
    group: str
    unit: str
    help: str
    minimum: float
    maximum: float
    minimum_open: bool
    choices: list[str]
    unset: str
    property: str
    for_artists: bool
    advanced: bool
    cli: str
    default: Any
    artist_default: Any


def parameters() -> list[Parameter]:
    """The parameter table the CLI, these keywords and the Blender panel are made from."""


def read_mesh(path: str) -> Tuple[NDArray[np.float64], NDArray[np.int32]]:
    """Read a triangle mesh (.obj, .ply, .off, .stl): (vertices (n, 3), faces (m, 3))."""


def intrinsic_laplacian(vertices: ArrayLike, faces: ArrayLike, mollify_factor: float = 1e-5) -> dict[str, Any]:
    """The intrinsic Delaunay Laplacian on the tufted cover: 'stiffness' (data, indices, indptr),
    'mass' (n,), 'flips', 'mollified'."""


def write_mesh(path: str, vertices: ArrayLike, faces: ArrayLike) -> None:
    """Write a triangle mesh (.stl binary, .obj, .ply, .off) atomically."""


def write_solid(path: str, vertices: ArrayLike, faces: ArrayLike) -> None:
    """Write a solid (.3mf in millimetres, one object; .stl, .obj, .ply, .off) atomically."""


def read_height_map(path: str) -> NDArray[np.uint16]:
    """Read a grayscale PNG height map: uint16 (rows, columns), rows from the top."""


def write_height_map(path: str, pixels: ArrayLike) -> None:
    """Write a 16-bit grayscale PNG atomically."""
