"""Every parameter of the engine as scene properties, with the paper's defaults and meaning."""
import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty, StringProperty


def depth_changed(settings, context):
    """With Live on, a change of α or β re-solves the active relief on its kept factorization."""
    # Operators copy these properties, callback included: only the scene's settings are Live.
    if isinstance(settings, RilievoSettings) and settings.live:
        from . import operators  # imported here: operators imports this module
        operators.live_resolve(context)


def live_changed(settings, context):
    """Turning Live off lets the kept solvers (and their factorizations' memory) go."""
    if not settings.live:
        from . import operators
        operators.LIVE_SOLVERS.clear()


class RilievoSettings(bpy.types.PropertyGroup):
    live: BoolProperty(
        name="Live", description="Re-solve the active relief as α or β change, and from edited handles, on "
        "kept factorizations (keeps the relief's solver in memory)", default=False, update=live_changed)
    view_source: EnumProperty(
        name="View",
        description="Where the view direction comes from",
        items=(
            ("CAMERA", "Scene Camera", "Look along the scene camera, its up vector fixing the roll"),
            ("VIEWPORT", "Viewport", "Look along the current 3D viewport"),
            ("AXIS", "Axis", "Look along a chosen world axis"),
        ),
        default="CAMERA",
    )
    axis: EnumProperty(
        name="Axis",
        description="The world axis the viewer looks along",
        items=(
            ("POS_Y", "Along +Y (front view)", "Look along +Y, as the Front view does"),
            ("NEG_Y", "Along −Y (back view)", "Look along −Y, as the Back view does"),
            ("NEG_Z", "Along −Z (top view)", "Look down along −Z, as the Top view does"),
            ("POS_Z", "Along +Z (bottom view)", "Look up along +Z, as the Bottom view does"),
            ("NEG_X", "Along −X (right view)", "Look along −X, as the Right view does"),
            ("POS_X", "Along +X (left view)", "Look along +X, as the Left view does"),
        ),
        default="POS_Y",
    )
    alpha: FloatProperty(
        name="Compression α", description="Depth compression ratio d = α·d̄: smaller is flatter",
        default=0.4, min=0.01, max=1.0, soft_min=0.05, update=depth_changed)
    beta_auto: BoolProperty(
        name="Auto β", description="β = 1 when α > 0.6, else 2 (the paper's choice)", default=True,
        update=depth_changed)
    beta: FloatProperty(
        name="Detail β", description="Scales the angle between smoothed and original normals: "
        "larger brings back more surface detail", default=2.0, min=0.0, max=10.0, update=depth_changed)
    t: FloatProperty(
        name="Attach t", description="Back handles whose normalized depth is at most t become attaching "
        "points on the background: larger attaches more", default=0.7, min=0.0, max=1.0)
    theta: FloatProperty(
        name="Normal θ", description="Largest angle (degrees) between a back handle's normal and the "
        "view, seen from behind", default=10.0, min=0.0, max=90.0)
    vd: FloatProperty(
        name="Distance v_d", description="Smallest distance (model normalized to size 1) from a back "
        "handle to anything already behind the background", default=0.1, min=0.0, max=1.0)
    grid: IntProperty(
        name="Grid N", description="Voxels per side of the grid that keeps one back handle per voxel",
        default=20, min=1, max=1000)
    groups: IntProperty(
        name="Groups m", description="Groups along x: the highest and lowest attaching point of each "
        "are kept", default=10, min=1, max=10000)
    epsilon_auto: BoolProperty(
        name="Auto ε", description="ε = the mean edge length", default=True)
    epsilon: FloatProperty(
        name="Connect ε", description="Vertices of separate parts closer than this are joined",
        default=0.01, min=0.0, unit="LENGTH")
    connect: BoolProperty(
        name="Connect parts", description="Join topologically separate parts with connection handles",
        default=True)
    depth_mm: FloatProperty(
        name="Depth", description="The relief's exact height above the background, in mm (0: as α gives it)",
        default=0.0, min=0.0)
    width_mm: FloatProperty(
        name="Width", description="Scale so the relief is this wide, in mm (0: one Blender unit is one mm)",
        default=0.0, min=0.0)
    height_mm: FloatProperty(
        name="Height", description="Scale so the relief is this tall, in mm; with a width too, it fits inside both "
        "(0: not set)", default=0.0, min=0.0)
    base_mm: FloatProperty(
        name="Base", description="Thickness of the base plate behind the background, in mm", default=3.0, min=0.0)
    margin_mm: FloatProperty(
        name="Margin", description="Plate beyond the relief's outline, in mm", default=5.0, min=0.0)
    outline: EnumProperty(
        name="Outline", description="The shape of the base plate",
        items=(
            ("RECTANGLE", "Rectangle", "The relief's bounding rectangle grown by the margin"),
            ("SILHOUETTE", "Silhouette", "The relief's silhouette offset by the margin"),
        ),
        default="RECTANGLE",
    )
    dpi: FloatProperty(
        name="Resolution", description="Samples per inch of the solid's front surface and of the height map",
        default=100.0, min=1.0, max=10000.0)
    export_path: StringProperty(
        name="Export STL", description="Make Printable also writes the solid here as binary STL (empty: do not export)",
        default="", subtype="FILE_PATH")
    last_summary: StringProperty(name="Last run", description="Figures of the last relief (JSON)", default="")


CLASSES = (RilievoSettings,)
