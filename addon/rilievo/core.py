"""What the add-on computes without Blender: parameters and their units, view vectors, handle sets,
a run's progress from its stages, summaries.

Kept free of bpy so it can be read and tested on its own; the operators hand it plain values
and NumPy arrays.
"""
import json

import numpy as np

GROUPS = {"back": "rilievo_back", "attaching": "rilievo_attach", "connection": "rilievo_connect"}
AXES = {
    "NEG_Z": (0.0, 0.0, -1.0), "POS_Z": (0.0, 0.0, 1.0),
    "NEG_Y": (0.0, -1.0, 0.0), "POS_Y": (0.0, 1.0, 0.0),
    "NEG_X": (-1.0, 0.0, 0.0), "POS_X": (1.0, 0.0, 0.0),
}


def zero_means_unset(parameter):
    """A value that must be positive leaves 0 free to mean "not set" in a property."""
    return bool(parameter["unset"]) and parameter["minimum_open"] and parameter["minimum"] == 0.0


def auto_switch(parameter):
    """The name of the switch that leaves a parameter unset ("Auto β"), or None where 0 does it or
    the parameter must always have a value."""
    if not parameter["unset"] or zero_means_unset(parameter):
        return None
    return f"{parameter['property']}_auto"


def enum_identifier(choice):
    """A choice as a Blender enum item: "attach-only" -> "ATTACH_ONLY"."""
    return choice.upper().replace("-", "_")


def is_length(parameter):
    """A length in the scene's units in Blender: the table's millimetres and input units."""
    return parameter["unit"] in ("mm", "input units")


def engine_value(parameter, settings, mm_per_unit=1.0):
    """A parameter's value for the engine from the settings (any object with the properties);
    None leaves it unset. A length in mm is held in scene units: `mm_per_unit` converts it."""
    switch = auto_switch(parameter)
    if switch and getattr(settings, switch):
        return None
    value = getattr(settings, parameter["property"])
    if zero_means_unset(parameter) and value == 0.0:
        return None
    if parameter["kind"] == "choice":
        return next(choice for choice in parameter["choices"] if enum_identifier(choice) == value)
    if parameter["unit"] == "mm":
        return value * mm_per_unit
    return value


def engine_params(settings, table, scope="relief", mm_per_unit=1.0):
    """Keyword parameters for the engine from the scene settings: every parameter of `scope` in the
    engine's table (engine.parameters()) that the panel offers."""
    return {parameter["name"]: engine_value(parameter, settings, mm_per_unit)
            for parameter in table if parameter["scope"] == scope and parameter["for_artists"]}


def mm_per_unit(scale_length):
    """Millimetres in one Blender unit: a scene unit is `scale_length` metres."""
    return 1000.0 * scale_length


def view_from_rotation(rotation):
    """A camera or viewport looks along its local −Z with +Y up: (view, up) in world space."""
    rotation = np.asarray(rotation, dtype=float).reshape(3, 3)
    return tuple(rotation @ (0.0, 0.0, -1.0)), tuple(rotation @ (0.0, 1.0, 0.0))


def view_from_axis(axis):
    """A chosen axis: the viewer looks along it; up is +Z, or +Y when looking along Z."""
    view = AXES[axis]
    up = (0.0, 1.0, 0.0) if abs(view[2]) > 0.5 else (0.0, 0.0, 1.0)
    return view, up


def looks_away(eye, view, corners):
    """True when every corner of the object's bounding box lies behind a camera at `eye`."""
    offsets = np.asarray(corners, dtype=float) - np.asarray(eye, dtype=float)
    return bool(np.all(offsets @ np.asarray(view, dtype=float) <= 0.0))


def world_positions(local, matrix_world):
    """(n, 3) local coordinates through a 4×4 matrix."""
    matrix = np.asarray(matrix_world, dtype=float).reshape(4, 4)
    return local @ matrix[:3, :3].T + matrix[:3, 3]


def outside_clip(eye, view, corners, clip_start, clip_end):
    """Why a camera at `eye` looking along `view` would not render the box of `corners` whole
    (nearer than its clip start, or beyond its clip end), or None."""
    axis = np.asarray(view, dtype=float) / np.linalg.norm(view)
    depths = (np.asarray(corners, dtype=float) - np.asarray(eye, dtype=float)) @ axis
    if depths.min() < clip_start:
        return f"reaches nearer to the camera than its clip start ({clip_start:g})"
    if depths.max() > clip_end:
        return f"reaches beyond the camera's clip end ({clip_end:g})"
    return None


def join_meshes(parts):
    """Several (vertices, triangles) as one: the vertices in turn, each one's triangles renumbered
    to its own. Returns the joined vertices, triangles and each part's vertex count."""
    counts = [len(vertices) for vertices, _ in parts]
    offsets = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)
    vertices = np.concatenate([np.asarray(v, dtype=np.float64) for v, _ in parts])
    triangles = np.concatenate([np.asarray(t, dtype=np.int64) + offset for (_, t), offset in zip(parts, offsets)])
    return vertices, triangles, counts


def split_rows(rows, counts):
    """The joined rows back in turn, one array per part."""
    return np.split(np.asarray(rows), np.cumsum(counts)[:-1])


def split_handles(handles, counts):
    """Handle sets of the joined vertices as one handle dict per part, in each part's own indices."""
    bounds = np.concatenate([[0], np.cumsum(counts)])
    parts = []
    for first, end in zip(bounds[:-1], bounds[1:]):
        parts.append({name: [int(i) - int(first) for i in handles[name] if first <= int(i) < end] for name in GROUPS})
    return parts


def join_handles(parts, counts):
    """Each part's handle sets (its own indices) as those of the joined vertices."""
    offsets = np.concatenate([[0], np.cumsum(counts)[:-1]])
    return {name: [int(i) + int(offset) for part, offset in zip(parts, offsets) for i in part[name]] for name in GROUPS}


def handle_sets(memberships):
    """{'back': indices, ...} from {'back': boolean array, ...} (vertices in each group)."""
    return {name: np.flatnonzero(members).astype(np.int64).tolist() for name, members in memberships.items()}


# The engine's stages as an artist reads them, and each one's typical share of a first run in
# percent: the benchmark's (docs/speed.md) on the blobs of 100k and 1M vertices and the 327k
# figure, where the solve takes four fifths and preparing the surface a tenth. "plate" is Make
# Printable's solid and height map (measured on Suzanne at 100 dpi: see the commit).
STAGES = {
    "frame": ("Preparing the surface", 9.0),
    "locate": ("Placing the model", 3.0),
    "handles": ("Taking your handles", 1.0),
    "back_handles": ("Finding back handles", 2.0),
    "attach": ("Choosing attaching points", 0.5),
    "connect": ("Connecting parts", 1.0),
    "targets": ("Moving the handles", 0.5),
    "enhance": ("Enhancing detail", 2.0),
    "solve": ("Solving", 72.0),
    "depth_fit": ("Fitting the depth", 8.0),
    "ams": ("Fitting the normals", 80.0),
    "quality": ("Measuring quality", 2.0),
    "plate": ("Building the solid", 5.0),
}
SELECTING = ("back_handles", "attach", "connect")
SOLVING = ("targets", "enhance", "solve")


def expected_stages(first_run=True, handles_given=False, method="paper", printing=False, fits_depth=True):
    """The stages a run will report, in order: a first run prepares the surface; handles are
    selected unless given; the compress baseline solves nothing and the ams one fits the normals
    in one stage; a solve fits the depth to α unless α only compresses (alpha_sets_depth off)."""
    stages = ["frame", "locate"] if first_run else []
    if method == "ams":
        stages.append("ams")
    elif method != "compress":
        stages += ["handles"] if handles_given else list(SELECTING)
        stages += list(SOLVING)
        if fits_depth:
            stages.append("depth_fit")
    stages.append("quality")
    if printing:
        stages.append("plate")
    return stages


def stage_label(stage):
    return STAGES.get(stage, (stage.replace("_", " ").capitalize(), 1.0))[0]


class StageProgress:
    """A run's share done from the engine's stage events: the typical shares (STAGES, or `weights`
    where given) of the stages ended, out of those the run will report, and a part of the running
    stage's: the fraction it says it is through (a long stage on its way), or else a part that
    grows with the time it has run against its typical time (its share of the engine's estimate of
    the whole run): two thirds once that time has passed, nearer all of it the longer it runs (a
    loaded machine runs slower than the estimate's), never all of it. Stages the run repeats (Make
    Printable's depth fit re-solves) count once; the share only grows and stays below 1 until the
    run is done."""

    def __init__(self, stages, expected_seconds, weights=None):
        self.stages = list(stages)
        self.expected_seconds = max(float(expected_seconds), 1e-3)
        self.weights = dict(weights or {})
        self.ended = set()
        self.stage = None
        self.stage_started = None
        self.step = None  # what the running stage says it is doing, and how far through it is
        self.fraction = None
        self._share = 0.0

    def _weight(self, stage):
        return self.weights.get(stage, STAGES.get(stage, ("", 1.0))[1])

    def heard(self, stage, seconds, when, step=None, fraction=None):
        """One event: `stage` starts (seconds None), is on its way (`step`, `fraction`) or ends, at
        monotonic time `when`."""
        if stage not in self.stages:
            self.stages.append(stage)
        if fraction is not None:
            if self.stage == stage:
                self.step, self.fraction = step, float(fraction)
        elif seconds is None:
            self.stage, self.stage_started = stage, when
            self.step = self.fraction = None
        else:
            self.ended.add(stage)
            if self.stage == stage:
                self.stage = None
                self.step = self.fraction = None

    def share(self, now):
        total = sum(self._weight(stage) for stage in self.stages)
        done = sum(self._weight(stage) for stage in self.ended)
        if self.stage is not None and self.stage not in self.ended:
            weight = self._weight(self.stage)
            if self.fraction is not None:
                done += weight * self.fraction
            else:
                typical = self.expected_seconds * weight / total
                running = now - self.stage_started
                done += weight * running / (running + typical / 2.0)
        self._share = max(self._share, min(done / total, 0.99))
        return self._share

    def text(self, now):
        """"Solving — 42 %", or the running stage's step where it tells one ("Simplifying the seams
        — 61 %", short enough for the sidebar): what the status bar and the panel show."""
        if self.step:
            label = self.step[:1].upper() + self.step[1:]
        else:
            label = stage_label(self.stage) if self.stage else "Starting"
        return f"{label} — {100.0 * self.share(now):.0f} %"


def stage_weights(estimate):
    """The shares a run's stages take when it makes a solid: the solid's its estimated time against
    the relief's (STAGES' percents are a first run's), whose share grows with the resolution."""
    solid = estimate.get("solid")
    if not solid:
        return {}
    relief_seconds = max(estimate["seconds"] - solid["seconds"], 1e-3)
    return {"plate": 100.0 * solid["seconds"] / relief_seconds}


def megabytes(bytes_):
    return f"{bytes_ / 1e9:.2f} GB" if bytes_ >= 1e9 else f"{bytes_ / 1e6:.0f} MB"


def estimate_lines(dry_run):
    """The dry run's figures for the panel: (label, value) pairs; with "printable" (Make
    Printable's estimate at its settings), its solid's too, and where it does not fit, the finest
    resolution that does (in millimetres)."""
    estimate = dry_run["estimate"]
    lines = []
    if "input" in dry_run:
        source = dry_run["input"]
        lines += [("Vertices", f"{source['vertices']:,}"), ("Faces", f"{source['faces']:,}"),
                  ("Parts", f"{source['parts']}")]
        if source.get("welded_vertices"):
            lines.append(("Welded", f"{source['welded_vertices']:,}"))
    lines += [("Memory", f"{megabytes(estimate['peak_bytes'])} of {megabytes(estimate['memory_limit_bytes'])}"),
              ("Time", f"about {estimate['seconds']:.1f} s")]
    printable = dry_run.get("printable")  # Make Printable's, at its settings
    if printable and printable.get("solid"):
        solid = printable["solid"]
        lines += [("Solid memory", megabytes(solid["peak_bytes"])), ("Solid time", f"about {solid['seconds']:.1f} s")]
        if not printable["fits"] and solid.get("finest_resolution_mm") is not None:
            finest = solid["finest_resolution_mm"]
            lines.append(("Fits at", f"{finest:g} mm" if finest > 0 else "no resolution"))
    return lines


def summary(report):
    """The figures the panel shows after a run."""
    handles = report["handles"]
    quality = report["quality"]
    parts = report["parts"]
    return {
        "back": len(handles["back"]),
        "attaching": len(handles["attaching"]),
        "connection": len(handles["connection"]),
        "parts": parts["total"],
        "mna": quality["mna_deg"] if quality["measured"] else None,
        "psnr": quality["normal_psnr_db"] if quality["measured"] else None,
        "seconds": report["seconds"]["total"],
    }


def figure(value, unit):
    """A quality figure for the panel: one decimal, or an ellipsis while it waits to be measured."""
    return "…" if value is None else f"{value:.1f}{unit}"


def stored(value):
    """A JSON string for a custom property (Blender's ID properties hold no nested lists well)."""
    return json.dumps(value, sort_keys=True)
