"""The operators, one class per action: Make Relief, Find Handles, Re-solve from Edited Handles,
Make Printable. Each reads what it needs from Blender, runs the engine (engine_runs.py) and only
then changes the scene: a failure or a cancel leaves the scene as it was.
"""
import json

import bpy

from . import bridge, core, live, props
from .engine_runs import (PRINT_SETTINGS, RELIEF_SETTINGS, EngineOperator, PrintRequest, Request, SettingsView,
                          operator_settings, source_request)


def add_to_scene(context, obj):
    """A new object into the Rilievo collection, selected and active alone."""
    bridge.relief_collection(context.scene).objects.link(obj)
    for selected in context.selected_objects:
        selected.select_set(False)
    obj.select_set(True)
    context.view_layer.objects.active = obj


def relief_object(context, request, positions, result, stage):
    name = f"{request.source_name}_relief"
    obj = bpy.data.objects.new(name, bridge.new_mesh(name, positions, request.triangles))
    add_to_scene(context, obj)
    bridge.write_groups(obj, result["handles"])
    obj["rilievo_stage"] = stage
    return obj


class NewReliefOperator(EngineOperator):
    """Runs the engine on the active mesh and writes a new object from one of its results."""

    positions = "vertices"  # which result becomes the new object's vertices
    stage = "relief"

    def prepare(self, context):
        return source_request(context, context.active_object, SettingsView(context.scene.rilievo, self))

    def apply(self, context, request, result):
        obj = relief_object(context, request, result[self.positions], result, self.stage)
        self.remember(context, obj, request, result)


@operator_settings(RELIEF_SETTINGS)
class RILIEVO_OT_make_relief(NewReliefOperator, bpy.types.Operator):
    """Turn the active mesh into a high relief seen from the chosen view, as a new object"""

    bl_idname = "rilievo.make_relief"
    bl_label = "Make Relief"
    bl_options = {"REGISTER", "UNDO"}


@operator_settings(RELIEF_SETTINGS)
class RILIEVO_OT_find_handles(NewReliefOperator, bpy.types.Operator):
    """Find the handles and show them as vertex groups on the model at its initial location, before any deformation, for editing"""

    bl_idname = "rilievo.find_handles"
    bl_label = "Find Handles"
    bl_options = {"REGISTER", "UNDO"}
    positions = "located"
    stage = "handles"


@operator_settings(RELIEF_SETTINGS)
class RILIEVO_OT_resolve(EngineOperator, bpy.types.Operator):
    """Solve the relief again from its source with the vertex groups exactly as they are now"""

    bl_idname = "rilievo.resolve"
    bl_label = "Re-solve from Edited Handles"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        obj = context.active_object
        return obj is not None and "rilievo_source" in obj

    def prepare(self, context):
        relief = context.active_object
        if relief is None or "rilievo_source" not in relief:
            raise ValueError("the active object is not a relief made by Rilievo")
        if relief.mode == "EDIT":
            relief.update_from_editmode()
        source = bpy.data.objects.get(relief["rilievo_source"])
        if source is None:
            raise ValueError(f"the relief's source object '{relief['rilievo_source']}' is gone")
        vertices, triangles = bridge.evaluated_triangles(context, source)
        if len(vertices) != len(relief.data.vertices):
            raise ValueError(f"'{source.name}' now has {len(vertices)} vertices and the relief "
                             f"{len(relief.data.vertices)}: make the relief again")
        stored = json.loads(relief["rilievo_params"])
        params = core.engine_params(SettingsView(context.scene.rilievo, self), props.TABLE)
        params.update(view=stored["view"], up=stored["up"])
        request = Request(source, vertices, triangles, params)
        request.handles = bridge.read_groups(relief)
        request.relief_name = relief.name
        kept = live.LIVE_SOLVERS.pop(relief.get("rilievo_solver"), None)
        if kept is not None and core.stored(kept.params) == core.stored(params):
            request.solver = kept.solver
        else:
            request.live = context.scene.rilievo.live
        return request

    def apply(self, context, request, result):
        relief = bpy.data.objects[request.relief_name]
        editing = relief.mode == "EDIT"
        if editing:
            bpy.ops.object.mode_set(mode="OBJECT")
        bridge.set_positions(relief, result["vertices"])
        bridge.write_groups(relief, result["handles"])
        relief["rilievo_stage"] = "relief"
        self.remember(context, relief, request, result)
        if editing:
            bpy.ops.object.mode_set(mode="EDIT")


@operator_settings(RELIEF_SETTINGS + PRINT_SETTINGS)
class RILIEVO_OT_make_printable(EngineOperator, bpy.types.Operator):
    """Make the active mesh's relief ready to print or mill: exact depth and size in mm, fused with a base plate into one closed solid, as a new object (and an STL when a path is set)"""

    bl_idname = "rilievo.make_printable"
    bl_label = "Make Printable"
    bl_options = {"REGISTER", "UNDO"}

    def prepare(self, context):
        settings = SettingsView(context.scene.rilievo, self)
        request = source_request(context, context.active_object, settings)
        print_params = core.engine_params(settings, props.TABLE, scope="print")
        if not print_params["base_mm"] > 0.0:
            raise ValueError("a printable solid needs a base plate: set Base above 0 mm")
        export_path = bpy.path.abspath(settings.export_path) if settings.export_path else ""
        return PrintRequest(context.active_object, request.vertices, request.triangles, request.params, print_params,
                            export_path)

    def apply(self, context, request, result):
        name = f"{request.source_name}_printable"
        obj = bpy.data.objects.new(name, bridge.new_mesh(name, result["solid_vertices"], result["solid_faces"]))
        obj.location = context.scene.cursor.location
        add_to_scene(context, obj)
        printed = result["report"]["print"]
        obj["rilievo_source"] = request.source_name
        obj["rilievo_stage"] = "printable"
        obj["rilievo_print"] = core.stored(printed)
        live.store_report(context, obj, result["report"])
        exported = f", written to {request.export_path}" if request.export_path else ""
        self.report({"INFO"}, f"Rilievo: solid {printed['width_mm']:.1f} × {printed['height_mm']:.1f} × "
                              f"{printed['depth_mm']:.2f} mm on a {printed['base_mm']:.1f} mm plate{exported}")


CLASSES = (RILIEVO_OT_make_relief, RILIEVO_OT_find_handles, RILIEVO_OT_resolve, RILIEVO_OT_make_printable)
