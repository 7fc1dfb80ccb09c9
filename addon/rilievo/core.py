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


def engine_value(parameter, settings):
    """A parameter's value for the engine from the settings (any object with the properties);
    None leaves it unset."""
    switch = auto_switch(parameter)
    if switch and getattr(settings, switch):
        return None
    value = getattr(settings, parameter["property"])
    if zero_means_unset(parameter) and value == 0.0:
        return None
    if parameter["kind"] == "choice":
        return next(choice for choice in parameter["choices"] if enum_identifier(choice) == value)
    return value


def engine_params(settings, table, scope="relief"):
    """Keyword parameters for the engine from the scene settings: every parameter of `scope` in the
    engine's table (engine.parameters()) that the panel offers."""
    return {parameter["name"]: engine_value(parameter, settings)
            for parameter in table if parameter["scope"] == scope and parameter["for_artists"]}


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
