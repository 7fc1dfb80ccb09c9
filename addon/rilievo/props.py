"""The scene's Rilievo settings: every parameter the engine's table offers artists
(engine.parameters()) as a property, beside the add-on's own (where the view comes from, Live,
the export paths, the last run's figures). The table's lengths (its millimetres and input units)
are lengths in the scene's unit system, as Blender holds them: in scene units, one being
unit_settings.scale_length metres; the operators convert them to the engine's millimetres."""
import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty, StringProperty

from . import core, live
from .engine import engine

# The engine's parameter table; empty when the engine is missing, and then the panel says why.
TABLE = engine.parameters() if engine else []


def describe(parameter):
    """The tooltip: the help, the paper's symbol and the unit."""
    text = parameter["help"][:1].upper() + parameter["help"][1:]
    details = [f"paper: {parameter['symbol']}"] if parameter["symbol"] else []
    if core.is_length(parameter):
        details.append("a length in the scene's units")
    elif parameter["unit"]:
        details.append(parameter["unit"])
    if core.zero_means_unset(parameter):
        details.append(f"0: {parameter['unset']}")
    return text + (f" ({', '.join(details)})" if details else "")


def parameter_property(parameter, update=None, default=None):
    """The Blender property for one parameter of the table, starting from the artist's default (or
    `default`)."""
    start = parameter["artist_default"] if default is None else default
    label = parameter["label"] + (f" ({parameter['symbol']})" if parameter["symbol"] else "")
    common = {"name": label, "description": describe(parameter)}
    if update is not None:
        common["update"] = update
    kind = parameter["kind"]
    if kind == "switch":
        return BoolProperty(default=bool(start), **common)
    if kind == "choice":
        items = tuple((core.enum_identifier(choice), choice.replace("-", " ").capitalize(), describe(parameter))
                      for choice in parameter["choices"])
        return EnumProperty(items=items, default=core.enum_identifier(start), **common)
    bounds = {}
    lowest, highest = parameter["minimum"], parameter["maximum"]
    if lowest != float("-inf"):
        # An open end the slider cannot reach: a hundredth of the range inside it, or 0 where 0 means unset.
        inside = 0.0 if core.zero_means_unset(parameter) or highest == float("inf") else 0.01 * (highest - lowest)
        bounds["min"] = lowest + inside if parameter["minimum_open"] else lowest
    if highest != float("inf"):
        bounds["max"] = highest
    if kind == "integer":
        return IntProperty(default=int(start or 0), **{key: int(value) for key, value in bounds.items()}, **common)
    start = float(start or 0.0)
    if core.is_length(parameter):
        common["unit"] = "LENGTH"
        common["precision"] = 4
    if parameter["unit"] == "mm":  # held in scene units: the table's millimetres are metres / 1000 at scale 1
        start /= 1000.0
        # Soft limits only: a scene whose unit is a millimetre would clamp a resolution of 0.1 mm
        # to the 0.01 that 10 mm is at scale 1. The engine refuses what is out of range, in mm.
        bounds = {f"soft_{key}": value / 1000.0 for key, value in bounds.items()}
        bounds["min"] = 0.0
    return FloatProperty(default=start, **bounds, **common)


def auto_property(parameter, update=None):
    """The switch that leaves a parameter to the engine ("Auto β")."""
    keywords = {"name": f"Auto {parameter['symbol'] or parameter['label']}",
                "description": f"Leave it to the engine: {parameter['unset']}", "default": True}
    if update is not None:
        keywords["update"] = update
    return BoolProperty(**keywords)


def settings_annotations():
    annotations = {
        "live": BoolProperty(
            name="Live", description="Re-solve the active relief as α or β change, and from edited handles, on kept "
            "factorizations (keeps the relief's solver in memory)", default=False, update=live.live_changed),
        "view_source": EnumProperty(
            name="View", description="Where the view direction comes from",
            items=(("CAMERA", "Scene Camera", "Look along the scene camera, its up vector fixing the roll"),
                   ("VIEWPORT", "Viewport", "Look along the current 3D viewport"),
                   ("AXIS", "Axis", "Look along a chosen world axis")),
            default="CAMERA"),
        "axis": EnumProperty(
            name="Axis", description="The world axis the viewer looks along",
            items=(("POS_Y", "Along +Y (front view)", "Look along +Y, as the Front view does"),
                   ("NEG_Y", "Along −Y (back view)", "Look along −Y, as the Back view does"),
                   ("NEG_Z", "Along −Z (top view)", "Look down along −Z, as the Top view does"),
                   ("POS_Z", "Along +Z (bottom view)", "Look up along +Z, as the Bottom view does"),
                   ("NEG_X", "Along −X (right view)", "Look along −X, as the Right view does"),
                   ("POS_X", "Along +X (left view)", "Look along +X, as the Left view does")),
            default="POS_Y"),
        "export_path": StringProperty(
            name="Export solid", description="Make Printable also writes the solid here: 3MF (.3mf) or binary STL "
            "(.stl), by the extension (empty: do not export)", default="", subtype="FILE_PATH"),
        "height_map_path": StringProperty(
            name="Export height map", description="Make Printable also writes the height map here as a 16-bit "
            "grayscale PNG, for CNC software (empty: the image datablock only)", default="", subtype="FILE_PATH"),
        "last_summary": StringProperty(name="Last run", description="Figures of the last relief (JSON)", default=""),
        "last_estimate": StringProperty(name="Estimate", description="The dry run of the active mesh (JSON), made "
                                        "by Estimate", default=""),
    }
    for parameter in TABLE:
        if not parameter["for_artists"]:
            continue
        update = live.parameter_changed if parameter["name"] in live.LIVE_PARAMETERS else None
        annotations[parameter["property"]] = parameter_property(parameter, update)
        switch = core.auto_switch(parameter)
        if switch:
            annotations[switch] = auto_property(parameter, update)
    return annotations


class RilievoSettings(bpy.types.PropertyGroup):
    __annotations__ = settings_annotations()


CLASSES = (RilievoSettings,)


# How the panel and the redo panel draw the table: each group has a sub-panel (the parameters
# marked advanced, and any group without one, go to Advanced), and a parameter listed here is
# greyed out while the switch it depends on is off.
GROUP_TITLES = {"view": "View", "shape": "Shape", "handles": "Handles", "parts": "Parts", "make": "Make",
                "advanced": "Advanced"}
PANEL_GROUPS = ("view", "shape", "handles", "parts", "make")
ENABLED_BY = {"epsilon": "connect"}


def drawn_in(parameter):
    """The group whose sub-panel draws a parameter, or "advanced"."""
    if parameter["advanced"] or parameter["group"] not in PANEL_GROUPS:
        return "advanced"
    return parameter["group"]


def panel_parameters(panel, names=None):
    """The parameters the artist sees in `panel` (a group of PANEL_GROUPS, or "advanced"), in the
    table's order; only those among `names` (property names) when given."""
    return [parameter for parameter in TABLE
            if parameter["for_artists"] and drawn_in(parameter) == panel
            and (names is None or parameter["property"] in names)]


def draw_parameter(layout, data, parameter):
    """One parameter as the artist sets it, fit for a narrow sidebar: a number with its name inside
    the field and, where it has one, its Auto switch beside it (the number greyed out while that, or
    the switch it depends on, leaves it unused); a choice after its name."""
    row = layout.row(align=True)
    enabler = ENABLED_BY.get(parameter["name"])
    if enabler and hasattr(data, enabler):
        row.active = bool(getattr(data, enabler))
    if parameter["kind"] == "choice":
        split = row.split(factor=0.4)
        split.label(text=parameter["label"])
        split.prop(data, parameter["property"], text="")
        return
    switch = core.auto_switch(parameter)
    if not (switch and hasattr(data, switch)):
        row.prop(data, parameter["property"])
        return
    split = row.split(factor=0.72, align=True)
    value = split.row(align=True)
    value.active = row.active and not getattr(data, switch)
    value.prop(data, parameter["property"])
    split.prop(data, switch, text="Auto", toggle=True)


def draw_parameters(layout, data, panel, names=None):
    for parameter in panel_parameters(panel, names):
        draw_parameter(layout, data, parameter)
