"""Make relief, Find handles, Re-solve from edited handles.

Each reads what it needs from Blender on the main thread, runs the engine (in a worker thread
with a modal timer in the UI, directly under --background), and only then changes the scene:
a failure or a cancel leaves the scene as it was.
"""
import json
import time
import uuid

import bpy
import numpy as np
from bpy.props import FloatProperty
from mathutils import Vector

from . import bridge, core, jobs
from .props import RilievoSettings

from .engine import ENGINE_ERROR, engine  # None when missing: every operator reports it

# What a run can end with, each reported in the engine's own words: bad input (ValueError), a
# stage that failed (RuntimeError), memory that ran out (MemoryError), a cancel.
ENGINE_ERRORS = (ValueError, RuntimeError, MemoryError) + ((engine.Cancelled,) if engine else ())


class KeptSolver:
    """A relief's ReliefSolver and the engine parameters it stands at."""

    def __init__(self, solver, params):
        self.solver = solver
        self.params = dict(params)


# A relief's "rilievo_solver" key (a token written on the object) -> its KeptSolver, kept while Live is on so sliders and Re-solve
# from edited handles work on kept factorizations. A job takes its solver out while it works on it
# (a solver is not for two threads at once) and puts it back when it succeeds. Emptied when Live
# is turned off, before a file loads and on unregister.
LIVE_SOLVERS = {}


@bpy.app.handlers.persistent
def forget_solvers(*_):
    LIVE_SOLVERS.clear()
    PENDING_QUALITY.clear()


# Live re-solves leave the quality figures out (they take as long as the re-solve): they are
# measured once the sliders have rested this long. The token of the relief waiting for them, and
# when Live last re-solved it.
QUALITY_DELAY = 0.4
PENDING_QUALITY = {}


def live_resolve(context):
    relief = context.active_object
    kept = LIVE_SOLVERS.get(relief.get("rilievo_solver")) if relief is not None else None
    if kept is None:
        return
    settings = context.scene.rilievo
    beta = None if settings.beta_auto else settings.beta
    result = kept.solver.resolve_alpha(settings.alpha, beta, measure=False)
    kept.params.update(alpha=settings.alpha, beta=beta)
    bridge.set_positions(relief, result["vertices"])
    store_report(context, relief, result["report"])
    PENDING_QUALITY.update(token=relief["rilievo_solver"], changed=time.monotonic())
    if not bpy.app.timers.is_registered(measure_live_quality):
        bpy.app.timers.register(measure_live_quality, first_interval=QUALITY_DELAY)


def measure_live_quality():
    """Timer: the quality figures of the relief Live re-solved last, once its sliders rest."""
    if not PENDING_QUALITY:
        return None
    waited = time.monotonic() - PENDING_QUALITY["changed"]
    if waited < QUALITY_DELAY:
        return QUALITY_DELAY - waited
    token = PENDING_QUALITY.pop("token")
    PENDING_QUALITY.clear()
    kept = LIVE_SOLVERS.get(token)  # absent while a job works on it: that job measures anyway
    relief = next((obj for obj in bpy.data.objects if obj.get("rilievo_solver") == token), None)
    if kept is None or relief is None:
        return None
    store_report(bpy.context, relief, kept.solver.measure_quality()["report"])
    for window in bpy.context.window_manager.windows:
        for area in window.screen.areas:
            if area.type == "VIEW_3D":
                area.tag_redraw()
    return None


def store_report(context, obj, report):
    """The run's figures on the relief object and in the panel; returns the panel's summary."""
    obj["rilievo_report"] = core.stored({key: report[key] for key in ("input", "parts", "quality", "seconds")})
    figures = core.summary(report)
    context.scene.rilievo.last_summary = core.stored(figures)
    return figures


class Request:
    """What an operator hands the worker and gets back. It names the objects it came from rather
    than holding them: the worker's run may outlive them (deleted, or undone)."""

    def __init__(self, source, vertices, triangles, params):
        self.source_name = source.name
        self.vertices = vertices
        self.triangles = triangles
        self.params = params
        self.handles = None
        self.live = False
        self.solver = None
        self.relief_name = None

    def run(self, progress=None, cancel=None):
        listening = {"progress": progress, "cancel": cancel}
        if self.solver is not None:  # a kept solver: only the handles changed
            return self.solver.resolve_handles(self.handles, **listening)
        if not self.live:
            return engine.make_relief(self.vertices, self.triangles, self.handles, frame="input", **self.params,
                                      **listening)
        self.solver = engine.ReliefSolver(self.vertices, self.triangles, self.handles, frame="input", **self.params,
                                          **listening)
        return self.solver.relief()

    def gone(self):
        """Why the scene can no longer take this request's result: an object it came from was
        deleted. None while they are all there."""
        for name, role in ((self.source_name, "source"), (self.relief_name, "relief")):
            if name is not None and name not in bpy.data.objects:
                return f"the {role} '{name}' was deleted while Rilievo worked: nothing was added"
        return None


def _overrides(operator):
    """Operator properties set by the caller win over the scene's settings."""
    own = operator.properties.bl_rna.properties.keys()
    return {name for name in OVERRIDABLE + PRINT_SETTINGS if name in own and operator.properties.is_property_set(name)}


OVERRIDABLE = ("view_source", "axis", "alpha", "beta", "t", "theta", "vd", "grid", "groups", "connect")
PRINT_SETTINGS = ("depth_mm", "width_mm", "height_mm", "base_mm", "margin_mm", "outline", "dpi", "export_path")


class SettingsView:
    """The scene settings, with the operator's explicitly set properties on top."""

    def __init__(self, settings, operator):
        self._settings = settings
        self._operator = operator
        self._set = _overrides(operator)

    def __getattr__(self, name):
        if name in self._set:
            return getattr(self._operator, name)
        if name == "beta_auto" and "beta" in self._set:
            return self._operator.beta < 0.0
        return getattr(self._settings, name)


def view_and_up(context, settings, obj):
    if settings.view_source == "CAMERA":
        camera = context.scene.camera
        if camera is None:
            raise ValueError("the scene has no camera: add one, or take the view from the viewport or an axis")
        view, up = core.view_from_rotation(np.array(camera.matrix_world.to_3x3()))
        corners = [obj.matrix_world @ Vector(corner) for corner in obj.bound_box]
        if core.looks_away(np.array(camera.matrix_world.translation), view, np.array(corners)):
            raise ValueError(f"the camera '{camera.name}' looks away from '{obj.name}'")
        return view, up
    if settings.view_source == "VIEWPORT":
        region = getattr(context, "region_data", None) or viewport_region(context)
        if region is None:
            raise ValueError("no 3D viewport to take the view from")
        return core.view_from_rotation(np.array(region.view_rotation.to_matrix()))
    return core.view_from_axis(settings.axis)


def viewport_region(context):
    screen = getattr(context, "screen", None)
    for area in (screen.areas if screen else []):
        if area.type == "VIEW_3D":
            return area.spaces.active.region_3d
    return None


def source_request(context, obj, settings):
    if obj is None:
        raise ValueError("no active object: select the model to turn into a relief")
    if obj.type != "MESH":
        raise ValueError(f"'{obj.name}' is a {obj.type.lower()}, not a mesh")
    vertices, triangles = bridge.evaluated_triangles(context, obj)
    if len(triangles) == 0:
        raise ValueError(f"'{obj.name}' has no faces")
    view, up = view_and_up(context, settings, obj)
    params = core.engine_params(settings)
    params.update(view=view, up=up)
    request = Request(obj, vertices, triangles, params)
    request.live = settings.live
    return request


class EngineOperator:
    """The shared life of the three operators: prepare, run (modal or not), apply."""

    _job = None
    _timer = None
    _request = None

    def prepare(self, context):
        raise NotImplementedError

    def apply(self, context, request, result):
        raise NotImplementedError

    def execute(self, context):
        if engine is None:
            self.report({"ERROR"}, ENGINE_ERROR)
            return {"CANCELLED"}
        try:
            request = self.prepare(context)
            self.apply(context, request, request.run())
        except ENGINE_ERRORS as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        return {"FINISHED"}

    def invoke(self, context, event):
        if bpy.app.background or engine is None:
            return self.execute(context)
        try:
            self._request = self.prepare(context)
        except ENGINE_ERRORS as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        self._job = jobs.EngineJob(self._request.run)
        window_manager = context.window_manager
        self._timer = window_manager.event_timer_add(0.1, window=context.window)
        window_manager.progress_begin(0, 100)
        window_manager.modal_handler_add(self)
        return {"RUNNING_MODAL"}

    def modal(self, context, event):
        job = self._job
        if event.type == "ESC":
            return self._stop(context, "Rilievo: cancelled, nothing changed")
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        if job.scene_changed:
            return self._stop(context, "Rilievo: the scene was undone or reloaded while Rilievo worked: nothing was "
                                       "added (run it again)")
        gone = self._request.gone()
        if gone:
            return self._stop(context, f"Rilievo: {gone}")
        # The engine reports no fraction: the bar creeps towards the end while it works.
        context.window_manager.progress_update(int(100 * (1.0 - 1.0 / (1.0 + job.elapsed()))))
        if not job.done:
            return {"RUNNING_MODAL"}
        self._finish(context)
        if job.error is not None:
            self.report({"ERROR"}, str(job.error))
            return {"CANCELLED"}
        try:
            self.apply(context, self._request, job.result)
        except ENGINE_ERRORS as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        return {"FINISHED"}

    def cancel(self, context):
        """Blender ends the modal run itself (an undo, a file load, a closed window): stop the worker."""
        self._job.stop()
        self._finish(context)

    def _stop(self, context, message):
        """Ends the run early: the worker stops at the engine's next stage boundary, nothing is applied."""
        self._job.stop()
        self._finish(context)
        self.report({"WARNING"}, message)
        return {"CANCELLED"}

    def _finish(self, context):
        window_manager = context.window_manager
        window_manager.progress_end()
        if self._timer is not None:
            window_manager.event_timer_remove(self._timer)
            self._timer = None

    def remember(self, context, obj, request, result):
        if request.solver is not None:
            obj["rilievo_solver"] = uuid.uuid4().hex
            LIVE_SOLVERS[obj["rilievo_solver"]] = KeptSolver(request.solver, request.params)
        obj["rilievo_source"] = request.source_name
        obj["rilievo_params"] = core.stored(request.params)
        figures = store_report(context, obj, result["report"])
        self.report({"INFO"}, f"Rilievo: {figures['attaching']} attaching, {figures['back']} back, "
                              f"{figures['connection']} connection handles; mNA {core.figure(figures['mna'], '°')}, "
                              f"{figures['seconds']:.2f} s")


def parameter_properties(cls):
    """The scene settings' parameters as operator properties, for scripts to set."""
    annotations = dict(cls.__dict__.get("__annotations__", {}))
    for name in OVERRIDABLE:
        annotations[name] = RilievoSettings.__annotations__[name]
    # One property stands for the settings' β and its auto switch: negative means auto.
    annotations["beta"] = FloatProperty(name="Detail β", description="Negative: auto", default=-1.0, max=10.0)
    cls.__annotations__ = annotations
    return cls


def printable_properties(cls):
    """The print settings as operator properties too, for scripts to set."""
    annotations = dict(cls.__dict__.get("__annotations__", {}))
    for name in PRINT_SETTINGS:
        annotations[name] = RilievoSettings.__annotations__[name]
    cls.__annotations__ = annotations
    return cls


def relief_object(context, request, positions, result, stage):
    name = f"{request.source_name}_relief"
    mesh = bridge.new_mesh(name, positions, request.triangles)
    obj = bpy.data.objects.new(name, mesh)
    bridge.relief_collection(context.scene).objects.link(obj)
    bridge.write_groups(obj, result["handles"])
    obj["rilievo_stage"] = stage
    for selected in context.selected_objects:
        selected.select_set(False)
    obj.select_set(True)
    context.view_layer.objects.active = obj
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


@parameter_properties
class RILIEVO_OT_make_relief(NewReliefOperator, bpy.types.Operator):
    """Turn the active mesh into a high relief seen from the chosen view, as a new object"""

    bl_idname = "rilievo.make_relief"
    bl_label = "Make Relief"
    bl_options = {"REGISTER", "UNDO"}


@parameter_properties
class RILIEVO_OT_find_handles(NewReliefOperator, bpy.types.Operator):
    """Find the handles and show them as vertex groups on the model at its initial location, before any deformation, for editing"""

    bl_idname = "rilievo.find_handles"
    bl_label = "Find Handles"
    bl_options = {"REGISTER", "UNDO"}
    positions = "located"
    stage = "handles"


@parameter_properties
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
        params = core.engine_params(SettingsView(context.scene.rilievo, self))
        params.update(view=stored["view"], up=stored["up"])
        request = Request(source, vertices, triangles, params)
        request.handles = bridge.read_groups(relief)
        request.relief_name = relief.name
        kept = LIVE_SOLVERS.pop(relief.get("rilievo_solver"), None)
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


class PrintRequest(Request):
    """Make Printable's work: the relief at its depth and size, the plate solid, the height map."""

    def __init__(self, source, vertices, triangles, params, print_params, export_path):
        super().__init__(source, vertices, triangles, params)
        self.print_params = print_params
        self.export_path = export_path

    def run(self, progress=None, cancel=None):
        made = engine.make_printable(self.vertices, self.triangles, frame="relief", **self.params, **self.print_params,
                                     progress=progress, cancel=cancel)
        if self.export_path:  # before anything enters the scene: a failed export changes nothing
            engine.write_mesh(self.export_path, made["solid_vertices"], made["solid_faces"])
        return made


@printable_properties
@parameter_properties
class RILIEVO_OT_make_printable(EngineOperator, bpy.types.Operator):
    """Make the active mesh's relief ready to print or mill: exact depth and size in mm, fused with a base plate into one closed solid, as a new object (and an STL when a path is set)"""

    bl_idname = "rilievo.make_printable"
    bl_label = "Make Printable"
    bl_options = {"REGISTER", "UNDO"}

    def prepare(self, context):
        settings = SettingsView(context.scene.rilievo, self)
        request = source_request(context, context.active_object, settings)
        print_params = core.print_params(settings)
        if not print_params["base_mm"] > 0.0:
            raise ValueError("a printable solid needs a base plate: set Base above 0 mm")
        export_path = bpy.path.abspath(settings.export_path) if settings.export_path else ""
        return PrintRequest(context.active_object, request.vertices, request.triangles, request.params, print_params,
                            export_path)

    def apply(self, context, request, result):
        name = f"{request.source_name}_printable"
        obj = bpy.data.objects.new(name, bridge.new_mesh(name, result["solid_vertices"], result["solid_faces"]))
        obj.location = context.scene.cursor.location
        bridge.relief_collection(context.scene).objects.link(obj)
        for selected in context.selected_objects:
            selected.select_set(False)
        obj.select_set(True)
        context.view_layer.objects.active = obj
        printed = result["report"]["print"]
        obj["rilievo_source"] = request.source_name
        obj["rilievo_stage"] = "printable"
        obj["rilievo_print"] = core.stored(printed)
        store_report(context, obj, result["report"])
        exported = f", written to {request.export_path}" if request.export_path else ""
        self.report({"INFO"}, f"Rilievo: solid {printed['width_mm']:.1f} × {printed['height_mm']:.1f} × "
                              f"{printed['depth_mm']:.2f} mm on a {printed['base_mm']:.1f} mm plate{exported}")


CLASSES = (RILIEVO_OT_make_relief, RILIEVO_OT_find_handles, RILIEVO_OT_resolve, RILIEVO_OT_make_printable)
