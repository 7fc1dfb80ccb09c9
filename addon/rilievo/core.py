"""What the add-on computes without Blender: parameters, view vectors, handle sets, summaries.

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


def engine_params(settings):
    """Keyword parameters for _rilievo from the scene settings (any object with the fields)."""
    params = {
        "alpha": settings.alpha,
        "beta": None if settings.beta_auto else settings.beta,
        "t": settings.t,
        "theta": settings.theta,
        "vd": settings.vd,
        "grid": settings.grid,
        "groups": settings.groups,
        "epsilon": None if settings.epsilon_auto else settings.epsilon,
        "connect": settings.connect,
    }
    return params


def print_params(settings):
    """make_printable's own keyword parameters from the settings: 0 leaves a size or depth unset."""
    params = {
        "base_mm": settings.base_mm,
        "margin_mm": settings.margin_mm,
        "outline": settings.outline.lower(),
        "dpi": settings.dpi,
    }
    for name, key in (("depth_mm", "depth"), ("width_mm", "width_mm"), ("height_mm", "height_mm")):
        if getattr(settings, name) > 0.0:
            params[key] = getattr(settings, name)
    return params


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


def handle_sets(memberships):
    """{'back': indices, ...} from {'back': boolean array, ...} (vertices in each group)."""
    return {name: np.flatnonzero(members).astype(np.int64).tolist() for name, members in memberships.items()}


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
