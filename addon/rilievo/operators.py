"""The operators, one class per action: Make Relief, Find Handles, Re-solve from Edited Handles,
Make Printable, and Estimate. Each reads what it needs from Blender, runs the engine
(engine_runs.py) and only then changes the scene: a failure or a cancel leaves the scene as it was.
"""
import json
import os
import tempfile

import bpy

from . import bridge, core, live, props
from .engine import engine
from .engine_runs import (ENGINE_ERRORS, PRINT_SETTINGS, RELIEF_SETTINGS, EngineOperator, PrintRequest, Request,
                          SettingsView, mesh_refusal, operator_settings, refuse_in_poll, source_request)


def add_to_scene(context, obj):
    """A new object into the Rilievo collection, selected and active alone."""
    bridge.relief_collection(context.scene).objects.link(obj)
    for selected in context.selected_objects:
        selected.select_set(False)
    obj.select_set(True)
    context.view_layer.objects.active = obj


def relief_object(context, request, positions, result, stage):
    """The relief: a copy of the source's evaluated mesh, its polygons, shading, UV maps,
    attributes and materials as they are, with the engine's positions for its vertices."""
    source = bpy.data.objects[request.source_name]
    name = f"{request.source_name}_relief"
    mesh = bridge.evaluated_copy(context, source, name, request.corners)
    bridge.set_relief_positions(mesh, positions)
    obj = bpy.data.objects.new(name, mesh)
    bridge.keep_object_look(source, obj)
    add_to_scene(context, obj)
    bridge.write_groups(obj, result["handles"])
    obj["rilievo_stage"] = stage
    return obj


class NewReliefOperator(EngineOperator):
    """Runs the engine on the active mesh and writes a new object from one of its results."""

    positions = "vertices"  # which result becomes the new object's vertices
    stage = "relief"

    def prepare(self, context):
        settings = SettingsView(context.scene.rilievo, self)
        request = source_request(context, context.active_object, settings)
        settings.record()
        return request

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


def relief_refusal(obj):
    """Why Re-solve cannot start on `obj`, or None."""
    if engine is None or obj is None:
        return mesh_refusal(obj)
    if "rilievo_params" not in obj or obj.type != "MESH":
        return f"'{obj.name}' is not a relief made by Rilievo: make one, or select one"
    if obj.get("rilievo_source") not in bpy.data.objects:
        return f"the relief's source object '{obj.get('rilievo_source')}' is gone"
    return None


@operator_settings(RELIEF_SETTINGS)
class RILIEVO_OT_resolve(EngineOperator, bpy.types.Operator):
    """Solve the relief again from its source with the vertex groups exactly as they are now"""

    bl_idname = "rilievo.resolve"
    bl_label = "Re-solve from Edited Handles"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return refuse_in_poll(cls, relief_refusal(context.active_object))

    def prepare(self, context):
        relief = context.active_object
        reason = relief_refusal(relief)  # poll's, for a caller that skipped it
        if reason:
            raise ValueError(reason)
        if relief.mode == "EDIT":
            relief.update_from_editmode()
        source = bpy.data.objects[relief["rilievo_source"]]
        vertices, triangles, _ = bridge.evaluated_triangles(context, source)
        if len(vertices) != len(relief.data.vertices):
            raise ValueError(f"'{source.name}' now has {len(vertices)} vertices and the relief "
                             f"{len(relief.data.vertices)}: make the relief again")
        stored = json.loads(relief["rilievo_params"])
        settings = SettingsView(context.scene.rilievo, self)
        params = core.engine_params(settings, props.TABLE)
        params.update(view=stored["view"], up=stored["up"])
        settings.record()
        request = Request(source, vertices, triangles, params)
        request.handles = bridge.read_groups(relief)
        made = json.loads(relief["rilievo_report"]).get("solve") if "rilievo_report" in relief else None
        if made is not None and stored.get("alpha") == params.get("alpha"):
            # Where the relief was made, as its kept solver would start: an edit moves the height
            # little, and the search has nothing or a step to do.
            request.handles["depth_fit_start"] = made["compression"]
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


def height_map_image(name, pixels):
    """The height map as an image datablock: the engine's own 16-bit PNG, read back and packed into
    the .blend, so Blender keeps its 16 bits (a 16-bit PNG loads as float pixels, value / 65535) and
    the Image Editor saves it as it is. Non-color data: the heights are not shaded."""
    with tempfile.TemporaryDirectory() as folder:
        path = os.path.join(folder, f"{bpy.path.clean_name(name)}.png")
        engine.write_height_map(path, pixels)
        image = bpy.data.images.load(path)
        image.pack()
    image.name = name
    image.colorspace_settings.name = "Non-Color"
    image.filepath_raw = f"//{os.path.basename(path)}"  # where Save writes it: beside the .blend
    return image


def export_path(settings, name, extensions):
    """A path setting made absolute; refused when it does not end in one of `extensions`."""
    path = getattr(settings, name)
    if not path:
        return ""
    path = bpy.path.abspath(path)
    if os.path.splitext(path)[1].lower() not in extensions:
        raise ValueError(f"'{path}' does not end in {' or '.join(extensions)}")
    return path


def print_request(context, settings):
    """Make Printable's request from `settings`: the relief's, the print's in millimetres, the paths."""
    request = source_request(context, context.active_object, settings)
    scale = core.mm_per_unit(context.scene.unit_settings.scale_length)
    print_params = core.engine_params(settings, props.TABLE, scope="print", mm_per_unit=scale)
    if not print_params["base_mm"] > 0.0:
        raise ValueError("a printable solid needs a base plate: set Base above 0")
    export = export_path(settings, "export_path", (".3mf", ".stl"))
    height_map = export_path(settings, "height_map_path", (".png",))
    return PrintRequest(context.active_object, request.vertices, request.triangles, request.params, print_params,
                        scale, export, height_map)


@operator_settings(RELIEF_SETTINGS + PRINT_SETTINGS)
class RILIEVO_OT_make_printable(EngineOperator, bpy.types.Operator):
    """Make the active mesh's relief ready to print or mill: exact depth and size, fused with a base plate into one closed solid, as a new object, and its 16-bit height map as an image (and a 3MF or STL, and a PNG, where a path is set)"""

    bl_idname = "rilievo.make_printable"
    bl_label = "Make Printable"
    bl_options = {"REGISTER", "UNDO"}

    def prepare(self, context):
        settings = SettingsView(context.scene.rilievo, self)
        request = print_request(context, settings)
        # Refused before it starts when it would need more memory than the machine has free, with
        # the resolution that would do.
        refusal = request.estimate().get("refusal")
        if refusal:
            raise ValueError(refusal)
        settings.record()
        return request

    def apply(self, context, request, result):
        # The image first: writing it is what can still fail, before the scene holds anything.
        image = height_map_image(f"{request.source_name}_height_map", result["height_map"])
        name = f"{request.source_name}_printable"
        solid = result["solid_vertices"] / request.mm_per_unit  # millimetres to scene units
        obj = bpy.data.objects.new(name, bridge.new_mesh(name, solid, result["solid_faces"]))
        obj.location = context.scene.cursor.location
        add_to_scene(context, obj)
        obj["rilievo_height_map"] = image  # the image's user: it lives as long as the solid
        printed = result["report"]["print"]
        obj["rilievo_source"] = request.source_name
        obj["rilievo_stage"] = "printable"
        obj["rilievo_print"] = core.stored(printed)
        live.store_report(context, obj, result["report"])
        written = [path for path in (request.export_path, request.height_map_path) if path]
        exported = f", written to {' and '.join(written)}" if written else ""
        self.report({"INFO"}, f"Rilievo: solid {printed['width_mm']:.1f} × {printed['height_mm']:.1f} × "
                              f"{printed['depth_mm']:.2f} mm on a {printed['base_mm']:.1f} mm plate, height map "
                              f"'{image.name}'{exported}")


class RILIEVO_OT_estimate(bpy.types.Operator):
    """What a relief of the active mesh would need before it is made: its vertices, faces and parts, the memory and the time, and those of its printable solid at the Make settings (the command line's --dry-run)"""

    bl_idname = "rilievo.estimate"
    bl_label = "Estimate"
    bl_options = {"REGISTER"}

    @classmethod
    def poll(cls, context):
        return refuse_in_poll(cls, mesh_refusal(context.active_object))

    def execute(self, context):
        settings = context.scene.rilievo
        try:
            request = source_request(context, context.active_object, settings)
            dry_run = engine.estimate(request.vertices, request.triangles, **request.params)
            if settings.base_mm > 0.0:
                dry_run["printable"] = print_request(context, settings).estimate()
        except ENGINE_ERRORS as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        dry_run["object"] = request.source_name
        settings.last_estimate = core.stored(dry_run)
        figures = dict(core.estimate_lines(dry_run))
        fits = "" if dry_run["estimate"]["fits"] else ": more than this machine has free"
        solid = f"; solid {figures['Solid memory']}, {figures['Solid time']}" if "Solid memory" in figures else ""
        refusal = dry_run.get("printable", {}).get("refusal")
        self.report({"WARNING" if refusal else "INFO"},
                    f"Rilievo: {figures['Vertices']} vertices, {figures['Memory']}, {figures['Time']}{fits}{solid}"
                    + (f" — Make Printable would refuse: {refusal}" if refusal else ""))
        return {"FINISHED"}


CLASSES = (RILIEVO_OT_make_relief, RILIEVO_OT_find_handles, RILIEVO_OT_resolve, RILIEVO_OT_make_printable,
           RILIEVO_OT_estimate)
