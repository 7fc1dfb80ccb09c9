"""The sidebar panel: View3D > Sidebar > Rilievo."""
import json

import bpy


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

        column = layout.column(heading="Depth")
        column.prop(settings, "alpha")
        row = column.row(heading="Detail")
        row.prop(settings, "beta_auto", text="Auto")
        sub = row.row()
        sub.active = not settings.beta_auto
        sub.prop(settings, "beta", text="")

        column = layout.column(heading="Handles")
        column.prop(settings, "t")
        column.prop(settings, "theta")
        column.prop(settings, "vd")
        column.prop(settings, "grid")
        column.prop(settings, "groups")

        column = layout.column(heading="Parts")
        column.prop(settings, "connect")
        row = column.row(heading="ε")
        row.active = settings.connect
        row.prop(settings, "epsilon_auto", text="Auto")
        sub = row.row()
        sub.active = settings.connect and not settings.epsilon_auto
        sub.prop(settings, "epsilon", text="")

        column = layout.column(align=True)
        column.operator("rilievo.find_handles", icon="VERTEXSEL")
        column.operator("rilievo.make_relief", icon="MOD_DISPLACE")
        column.operator("rilievo.resolve", icon="FILE_REFRESH")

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
                ("mNA", f"{figures['mna']:.1f}°"),
                ("PSNR", f"{figures['psnr']:.1f} dB"),
                ("Time", f"{figures['seconds']:.2f} s"),
            ):
                grid.label(text=label)
                grid.label(text=value)


CLASSES = (VIEW3D_PT_rilievo,)
