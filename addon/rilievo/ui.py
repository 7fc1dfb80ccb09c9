"""The sidebar panel (View3D > Sidebar > Rilievo) with its sub-panels, and the Object menu's
Rilievo submenu (which F3 search reads). The sub-panels draw the engine's parameter table by its
groups (props.draw_parameters): a parameter added to the table appears without a change here."""
import json
import time

import bpy

from . import core, jobs, live, props
from .engine import ENGINE_ERROR


class RilievoPanel:
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Rilievo"

    def settings_layout(self, context):
        layout = self.layout
        layout.use_property_decorate = False
        return layout, context.scene.rilievo


def draw_progress(layout, job):
    """The running job's stage and share: a bar where Blender has one (4.0+), else a label. The
    events the worker told since the modal operator's last tick are heard first: a redraw between
    two ticks shows the stage running, not the one before it."""
    job.hear()
    now = time.monotonic()
    text = "Stopping at the next stage…" if job.stopped_at else job.progress.text(now)
    if hasattr(layout, "progress"):
        layout.progress(factor=job.progress.share(now), type="BAR", text=text)
    else:
        layout.label(text=text, icon="SORTTIME")
    layout.label(text="Esc stops it", icon="CANCEL")


class VIEW3D_PT_rilievo(RilievoPanel, bpy.types.Panel):
    """Turn the active model into a high relief"""

    bl_label = "Rilievo"

    def draw(self, context):
        layout, settings = self.settings_layout(context)
        if not props.TABLE:
            layout.label(text="The engine did not load", icon="ERROR")
            layout.label(text=ENGINE_ERROR[:80])
            return
        obj = context.active_object
        box = layout.box()
        if obj is None:
            box.label(text="No active object", icon="ERROR")
        else:
            box.label(text=obj.name, icon="OUTLINER_OB_MESH" if obj.type == "MESH" else "ERROR")
            if "rilievo_params" in obj:
                box.label(text=f"Relief of {obj['rilievo_source']}", icon="MOD_DISPLACE")
                together = len(json.loads(obj["rilievo_sources"])) if "rilievo_sources" in obj else 1
                if together > 1:
                    box.label(text=f"1 of {together} made together", icon="LINKED")
        job = jobs.running()
        if job is not None:
            draw_progress(layout.box(), job)
        column = layout.column(align=True)
        column.scale_y = 1.2
        column.operator("rilievo.make_relief", icon="MOD_DISPLACE")
        column.operator("rilievo.find_handles", icon="VERTEXSEL")
        column.operator("rilievo.resolve", text="Re-solve", icon="FILE_REFRESH")
        layout.prop(settings, "live")


class VIEW3D_PT_rilievo_view(RilievoPanel, bpy.types.Panel):
    bl_label = "View"
    bl_parent_id = "VIEW3D_PT_rilievo"

    def draw(self, context):
        layout, settings = self.settings_layout(context)
        layout.prop(settings, "view_source", text="")
        if settings.view_source == "AXIS":
            layout.prop(settings, "axis", text="")
        props.draw_parameters(layout, settings, "view")


def group_panel(group, title):
    """The sub-panel of one of the table's groups."""

    def draw(self, context):
        layout, settings = self.settings_layout(context)
        props.draw_parameters(layout, settings, group)

    return type(f"VIEW3D_PT_rilievo_{group}", (RilievoPanel, bpy.types.Panel),
                {"bl_label": title, "bl_parent_id": "VIEW3D_PT_rilievo", "draw": draw})


class VIEW3D_PT_rilievo_make(RilievoPanel, bpy.types.Panel):
    """Ready to print or mill"""

    bl_label = "Make"
    bl_parent_id = "VIEW3D_PT_rilievo"

    def draw(self, context):
        layout, settings = self.settings_layout(context)
        column = layout.column()
        props.draw_parameters(column, settings, "make")
        column.separator()
        column.label(text="Also write (optional)")
        column.prop(settings, "export_path", text="Solid")
        column.prop(settings, "height_map_path", text="PNG")
        layout.operator("rilievo.make_printable", icon="EXPORT")


class VIEW3D_PT_rilievo_last(RilievoPanel, bpy.types.Panel):
    bl_label = "Last Relief"
    bl_parent_id = "VIEW3D_PT_rilievo"

    @classmethod
    def poll(cls, context):
        return bool(context.scene.rilievo.last_summary)

    def draw(self, context):
        layout, settings = self.settings_layout(context)
        figures = json.loads(settings.last_summary)
        grid = layout.grid_flow(row_major=True, columns=2, align=True)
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
        draw_kept_solvers(layout, context)


def draw_kept_solvers(layout, context):
    """What Live keeps in memory: the active relief's solver, and all of them."""
    if not live.LIVE_SOLVERS and not context.scene.rilievo.live:
        return
    box = layout.box()
    obj = context.active_object
    kept = live.LIVE_SOLVERS.get(obj.get("rilievo_solver")) if obj is not None else None
    if kept is not None:
        box.label(text=f"Live solver kept: {core.megabytes(kept.memory_bytes)}", icon="MEMORY")
    elif obj is not None and "rilievo_params" in obj and context.scene.rilievo.live:
        box.label(text="No solver kept: Re-solve keeps one", icon="INFO")
    total = sum(solver.memory_bytes for solver in live.LIVE_SOLVERS.values())
    count = len(live.LIVE_SOLVERS)
    box.label(text=f"{count} solver{'s' if count != 1 else ''} kept: {core.megabytes(total)}")


class VIEW3D_PT_rilievo_advanced(RilievoPanel, bpy.types.Panel):
    bl_label = "Advanced"
    bl_parent_id = "VIEW3D_PT_rilievo"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        layout, settings = self.settings_layout(context)
        props.draw_parameters(layout.column(), settings, "advanced")
        box = layout.box()
        row = box.row()
        row.label(text="Before a big run", icon="MEMORY")
        row.operator("rilievo.estimate", text="Estimate")
        obj = context.active_object
        dry_run = json.loads(settings.last_estimate) if settings.last_estimate else None
        if dry_run is None or obj is None or dry_run.get("object") != obj.name:
            return
        grid = box.grid_flow(row_major=True, columns=2, align=True)
        for label, value in core.estimate_lines(dry_run):
            grid.label(text=label)
            grid.label(text=value)
        if not dry_run["estimate"]["fits"]:
            box.label(text="More than this machine has free", icon="ERROR")


class VIEW3D_MT_rilievo(bpy.types.Menu):
    """Rilievo's operators in the Object menu: F3 search finds them there"""

    bl_label = "Rilievo"

    def draw(self, context):
        layout = self.layout
        layout.operator("rilievo.make_relief", icon="MOD_DISPLACE")
        layout.operator("rilievo.find_handles", icon="VERTEXSEL")
        layout.operator("rilievo.resolve", icon="FILE_REFRESH")
        layout.separator()
        layout.operator("rilievo.make_printable", icon="EXPORT")
        layout.operator("rilievo.estimate", icon="MEMORY")


def object_menu_entry(self, _context):
    self.layout.separator()
    self.layout.menu("VIEW3D_MT_rilievo")


CLASSES = (VIEW3D_PT_rilievo, VIEW3D_PT_rilievo_view,
           *(group_panel(group, props.GROUP_TITLES[group]) for group in ("shape", "handles", "parts")),
           VIEW3D_PT_rilievo_make, VIEW3D_PT_rilievo_last, VIEW3D_PT_rilievo_advanced, VIEW3D_MT_rilievo)
