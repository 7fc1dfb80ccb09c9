"""The sidebar panel: View3D > Sidebar > Rilievo."""
import json

import bpy

from . import core


class VIEW3D_PT_rilievo(bpy.types.Panel):
    """Turn the active model into a high relief"""

    bl_label = "Rilievo"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Rilievo"

    def draw(self, context):
        layout = self.layout
        settings = context.scene.rilievo
        obj = context.active_object
        layout.use_property_split = True
        layout.use_property_decorate = False

        box = layout.box()
        if obj is None:
            box.label(text="No active object", icon="ERROR")
        else:
            box.label(text=obj.name, icon="OUTLINER_OB_MESH" if obj.type == "MESH" else "ERROR")
            if "rilievo_source" in obj:
                box.label(text=f"Relief of {obj['rilievo_source']}", icon="MOD_DISPLACE")

        column = layout.column()
        column.prop(settings, "view_source")
        if settings.view_source == "AXIS":
            column.prop(settings, "axis")

        column = layout.column()
        column.prop(settings, "alpha", text="Depth α")
        column.prop(settings, "beta_auto", text="Auto β")
        sub = column.column()
        sub.active = not settings.beta_auto
        sub.prop(settings, "beta", text="Detail β")

        column = layout.column()
        column.prop(settings, "t", text="Attach t")
        column.prop(settings, "theta", text="Normal θ")
        column.prop(settings, "vd", text="Clear v_d")
        column.prop(settings, "grid", text="Grid N")
        column.prop(settings, "groups", text="Groups m")

        column = layout.column()
        column.prop(settings, "connect", text="Connect parts")
        sub = column.column()
        sub.active = settings.connect
        sub.prop(settings, "epsilon_auto", text="Auto ε")
        sub = sub.column()
        sub.active = settings.connect and not settings.epsilon_auto
        sub.prop(settings, "epsilon", text="Connect ε")

        column = layout.column(align=True)
        column.operator("rilievo.find_handles", icon="VERTEXSEL")
        column.operator("rilievo.make_relief", icon="MOD_DISPLACE")
        column.operator("rilievo.resolve", icon="FILE_REFRESH")
        layout.prop(settings, "live", text="Live")

        box = layout.box()
        box.label(text="Ready to make (mm, 0 = free)", icon="MOD_SOLIDIFY")
        column = box.column()
        column.prop(settings, "depth_mm", text="Depth")
        column.prop(settings, "width_mm", text="Width")
        column.prop(settings, "height_mm", text="Height")
        column.prop(settings, "base_mm", text="Base")
        column.prop(settings, "margin_mm", text="Margin")
        column.prop(settings, "outline")
        column.prop(settings, "dpi", text="DPI")
        column.prop(settings, "export_path", text="STL")
        box.operator("rilievo.make_printable", icon="EXPORT")

        if settings.last_summary:
            figures = json.loads(settings.last_summary)
            box = layout.box()
            box.label(text="Last relief", icon="INFO")
            grid = box.grid_flow(row_major=True, columns=2, align=True)
            for label, value in (
                ("Attaching", f"{figures['attaching']}"),
                ("Back handles", f"{figures['back']}"),
                ("Connection", f"{figures['connection']}"),
                ("Parts", f"{figures['parts']}"),
                ("mNA", core.figure(figures["mna"], "°")),
                ("PSNR", core.figure(figures["psnr"], " dB")),
                ("Time", f"{figures['seconds']:.2f} s"),
            ):
                grid.label(text=label)
                grid.label(text=value)


CLASSES = (VIEW3D_PT_rilievo,)
