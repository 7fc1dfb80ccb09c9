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
                          SettingsView, mesh_refusal, operator_settings, refuse_in_poll, scene_sources,
                          source_request)


def add_to_scene(context, objects):
    """New objects into the Rilievo collection, selected alone, the first one active."""
    collection = bridge.relief_collection(context.scene)
    for obj in objects:
        collection.objects.link(obj)
    for selected in context.selected_objects:
        selected.select_set(False)
    for obj in objects:
        obj.select_set(True)
    context.view_layer.objects.active = objects[0]


def relief_objects(context, request, positions, result, stage):
    """The reliefs, one per source: each a copy of its source's evaluated mesh, its polygons,
    shading, UV maps, attributes and materials as they are, with the engine's positions for its
    vertices and its own share of the handles. Every mesh is copied (and checked against what the
    engine was given) before any object enters the scene."""
    meshes = []
    try:
        for name, corners in zip(request.source_names, request.corners):
            meshes.append(bridge.evaluated_copy(context, bpy.data.objects[name], f"{name}_relief", corners))
    except ValueError:
        for mesh in meshes:
            bpy.data.meshes.remove(mesh)
        raise
    reliefs = []
    for name, mesh, rows, handles in zip(request.source_names, meshes, core.split_rows(positions, request.counts),
                                         core.split_handles(result["handles"], request.counts)):
        bridge.set_relief_positions(mesh, rows)
        obj = bpy.data.objects.new(mesh.name, mesh)
        bridge.keep_object_look(bpy.data.objects[name], obj)
        bridge.write_groups(obj, handles)
        obj["rilievo_stage"] = stage
        reliefs.append(obj)
    add_to_scene(context, reliefs)
    return reliefs


class NewReliefOperator(EngineOperator):
    """Runs the engine on the active mesh and writes a new object from one of its results."""

    positions = "vertices"  # which result becomes the new object's vertices
    stage = "relief"

    def prepare(self, context):
        settings = SettingsView(context.scene.rilievo, self)
        request = source_request(context, scene_sources(context), settings)
        settings.record()
        return request

    def apply(self, context, request, result):
        reliefs = relief_objects(context, request, result[self.positions], result, self.stage)
        self.remember(context, reliefs, request, result)


@operator_settings(RELIEF_SETTINGS)
class RILIEVO_OT_make_relief(NewReliefOperator, bpy.types.Operator):
    """Turn the active mesh, and the other meshes selected with it, into one high relief seen from the chosen view (in perspective from a perspective camera), as a new object per mesh"""

    bl_idname = "rilievo.make_relief"
    bl_label = "Make Relief"
    bl_options = {"REGISTER", "UNDO"}


@operator_settings(RELIEF_SETTINGS)
class RILIEVO_OT_find_handles(NewReliefOperator, bpy.types.Operator):
    """Find the handles and show them as vertex groups on the model (the selected meshes) at its initial location, before any deformation, for editing"""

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
    sources = json.loads(obj["rilievo_sources"]) if "rilievo_sources" in obj else [obj.get("rilievo_source")]
    for name in sources:
        if name not in bpy.data.objects:
            return f"the relief's source object '{name}' is gone"
    if len(bridge.relief_set(obj)) != len(sources):
        return f"a relief made with '{obj.name}' is gone: make the relief again"
    return None


@operator_settings(RELIEF_SETTINGS)
class RILIEVO_OT_resolve(EngineOperator, bpy.types.Operator):
    """Solve the relief again from its sources with the vertex groups exactly as they are now, with every relief made together with it"""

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
        reliefs = bridge.relief_set(relief)
        for obj in reliefs:  # several may be in Edit Mode together
            if obj.mode == "EDIT":
                obj.update_from_editmode()
        sources = [bpy.data.objects[obj["rilievo_source"]] for obj in reliefs]
        parts = []
        for source, obj in zip(sources, reliefs):
            vertices, triangles, _ = bridge.evaluated_triangles(context, source)
            if len(vertices) != len(obj.data.vertices):
                raise ValueError(f"'{source.name}' now has {len(vertices)} vertices and the relief "
                                 f"{len(obj.data.vertices)}: make the relief again")
            parts.append((vertices, triangles))
        vertices, triangles, counts = core.join_meshes(parts)
        stored = json.loads(relief["rilievo_params"])
        settings = SettingsView(context.scene.rilievo, self)
        params = core.engine_params(settings, props.TABLE)
        params.update(view=stored["view"], up=stored["up"], eye=stored.get("eye"))
        settings.record()
        request = Request(sources, vertices, triangles, params, counts)
        request.handles = core.join_handles([bridge.read_groups(obj) for obj in reliefs], counts)
        made = json.loads(relief["rilievo_report"]).get("solve") if "rilievo_report" in relief else None
        if made is not None and stored.get("alpha") == params.get("alpha"):
            # Where the relief was made, as its kept solver would start: an edit moves the height
            # little, and the search has nothing or a step to do.
            request.handles["depth_fit_start"] = made["compression"]
        request.relief_names = [obj.name for obj in reliefs]
        kept = live.LIVE_SOLVERS.pop(relief.get("rilievo_solver"), None)
        if kept is not None and core.stored(kept.params) == core.stored(params):
            request.solver = kept.solver
        else:
            request.live = context.scene.rilievo.live
        return request

    def apply(self, context, request, result):
        reliefs = [bpy.data.objects[name] for name in request.relief_names]
        editing = context.active_object is not None and context.active_object.mode == "EDIT"
        if editing:
            bpy.ops.object.mode_set(mode="OBJECT")
        for relief, rows, handles in zip(reliefs, core.split_rows(result["vertices"], request.counts),
                                         core.split_handles(result["handles"], request.counts)):
            bridge.set_positions(relief, rows)
            bridge.write_groups(relief, handles)
            relief["rilievo_stage"] = "relief"
        self.remember(context, reliefs, request, result)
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
    request = source_request(context, scene_sources(context), settings)
    scale = core.mm_per_unit(context.scene.unit_settings.scale_length)
    print_params = core.engine_params(settings, props.TABLE, scope="print", mm_per_unit=scale)
    if not print_params["base_mm"] > 0.0:
        raise ValueError("a printable solid needs a base plate: set Base above 0")
    export = export_path(settings, "export_path", (".3mf", ".stl"))
    height_map = export_path(settings, "height_map_path", (".png",))
    sources = [bpy.data.objects[name] for name in request.source_names]
    return PrintRequest(sources, request.vertices, request.triangles, request.params, print_params, scale, export,
                        height_map)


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
        add_to_scene(context, [obj])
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
            request = source_request(context, scene_sources(context), settings)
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
