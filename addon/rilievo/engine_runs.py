"""What every operator's run shares: the request it hands the engine (read from Blender on the
main thread), the settings it reads them from (the scene's, with the operator's own on top), and
the operator's life around the engine — modal with a worker thread in the UI, direct under
--background — which changes the scene only once the engine has succeeded."""
import time
import uuid

import bpy
import numpy as np
from bpy.props import BoolProperty, FloatProperty
from mathutils import Vector

from . import bridge, core, jobs, live, props
from .engine import ENGINE_ERROR, engine  # None when missing: every operator reports it

# What a run can end with, each reported in the engine's own words: bad input (ValueError), a
# stage that failed (RuntimeError), memory that ran out (MemoryError), a cancel.
ENGINE_ERRORS = (ValueError, RuntimeError, MemoryError) + ((engine.Cancelled,) if engine else ())

# The settings an operator can be given for one call (a script's keywords): the view's, and every
# parameter the panel offers, of the relief's scope or also the print's.
VIEW_SETTINGS = ("view_source", "axis")
RELIEF_SETTINGS = VIEW_SETTINGS + tuple(p["property"] for p in props.TABLE if p["for_artists"] and p["scope"] == "relief")
PRINT_SETTINGS = tuple(p["property"] for p in props.TABLE if p["for_artists"] and p["scope"] == "print") + (
    "export_path", "height_map_path")


class Request:
    """What an operator hands the worker and gets back. It names the objects it came from rather
    than holding them: the worker's run may outlive them (deleted, or undone)."""

    def __init__(self, sources, vertices, triangles, params, counts=None):
        self.source_names = [source.name for source in sources]
        self.source_name = self.source_names[0]  # what the messages name
        self.vertices = vertices
        self.triangles = triangles
        self.params = params
        self.counts = counts if counts is not None else [len(vertices)]  # each source's vertices, in turn
        self.handles = None
        self.corners = None  # per source, its topology as read (bridge.evaluated_triangles)
        self.live = False
        self.solver = None
        self.relief_names = []  # a re-solve's reliefs, one per source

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

    def stages(self):
        """The stages this run will report, for its progress."""
        return core.expected_stages(first_run=self.solver is None, handles_given=self.handles is not None,
                                    method=self.params.get("method", "paper"),
                                    fits_depth=self.params.get("alpha_sets_depth", True))

    def estimate(self):
        """The engine's estimate of this run (its dry run's "estimate")."""
        return engine.estimate(self.vertices, self.triangles, inspect=False, **self.params)["estimate"]

    def progress(self):
        """How its share done is told: the stages to come, the engine's estimate of the run's time."""
        estimate = self.estimate()
        return core.StageProgress(self.stages(), estimate["seconds"], core.stage_weights(estimate))

    def gone(self):
        """Why the scene can no longer take this request's result: an object it came from was
        deleted. None while they are all there."""
        for names, role in ((self.source_names, "source"), (self.relief_names, "relief")):
            for name in names:
                if name not in bpy.data.objects:
                    return f"the {role} '{name}' was deleted while Rilievo worked: nothing was added"
        return None


class PrintRequest(Request):
    """Make Printable's work: the relief at its depth and size, the plate solid, the height map.
    The engine works in millimetres: the model goes in scaled from scene units to millimetres
    (`mm_per_unit`), so that without a size the solid keeps the model's size in the scene, and its
    lengths in input units with it; the solid comes back in scene units."""

    def __init__(self, sources, vertices, triangles, params, print_params, mm_per_unit, export_path, height_map_path):
        scaled = {name: value * mm_per_unit if value is not None and name in LENGTHS_IN_INPUT_UNITS else value
                  for name, value in params.items()}
        if params.get("eye") is not None:  # a position: in millimetres with the model
            scaled["eye"] = tuple(mm_per_unit * np.asarray(params["eye"], dtype=float))
        super().__init__(sources, vertices * mm_per_unit, triangles, scaled)
        self.print_params = print_params
        self.mm_per_unit = mm_per_unit
        self.export_path = export_path
        self.height_map_path = height_map_path

    def run(self, progress=None, cancel=None):
        made = engine.make_printable(self.vertices, self.triangles, frame="relief", **self.params, **self.print_params,
                                     progress=progress, cancel=cancel)
        # Before anything enters the scene: a failed export changes nothing.
        if self.export_path:
            engine.write_solid(self.export_path, made["solid_vertices"], made["solid_faces"])
        if self.height_map_path:
            engine.write_height_map(self.height_map_path, made["height_map"])
        return made

    def estimate(self):
        """With the solid's memory and time in it."""
        return engine.estimate(self.vertices, self.triangles, inspect=False, **self.params,
                               **self.print_params)["estimate"]

    def stages(self):
        return core.expected_stages(method=self.params.get("method", "paper"), printing=True,
                                    fits_depth=self.params.get("alpha_sets_depth", True))


LENGTHS_IN_INPUT_UNITS = {p["name"] for p in props.TABLE if p["unit"] == "input units"}


class SettingsView:
    """The scene settings, with the operator's explicitly set properties on top. An operator has one
    property for a parameter and, for one with an Auto switch, the switch too; a script may leave the
    switch out and give a negative value for auto."""

    def __init__(self, settings, operator):
        self._settings = settings
        self._operator = operator
        own = operator.properties.bl_rna.properties.keys()
        self._own = [name for name in own if name != "rna_type"]
        self._set = {name for name in self._own if operator.properties.is_property_set(name)}

    def __getattr__(self, name):
        if name in self._set:
            return getattr(self._operator, name)
        switched = name[: -len("_auto")] if name.endswith("_auto") else None
        if switched in self._set:
            return getattr(self._operator, switched) < 0.0
        return getattr(self._settings, name)

    def record(self):
        """Writes the values this run uses into the operator's properties, so the redo panel shows
        them (and a redo starts from them). A value that was auto keeps the scene's number beside
        its switch, for when the switch is turned off there."""
        used = {name: getattr(self, name) for name in self._own}  # all read before any is written
        for name, value in used.items():
            if f"{name}_auto" in used and value < 0.0:
                value = getattr(self._settings, name)
            setattr(self._operator, name, value)


def operator_settings(names):
    """A class decorator: the settings `names` as operator properties, for scripts to set and for
    the redo panel. They carry no update callback (only the scene's settings are Live) and are not
    remembered from one call to the next (SKIP_SAVE): a click takes the panel's settings."""

    def decorate(cls):
        annotations = dict(cls.__dict__.get("__annotations__", {}))
        by_property = {p["property"]: p for p in props.TABLE}
        view = props.settings_annotations()
        for name in names:
            parameter = by_property.get(name)
            if parameter is None:
                annotations[name] = skip_save(view[name])
            elif core.auto_switch(parameter):
                label = parameter["label"] + (f" ({parameter['symbol']})" if parameter["symbol"] else "")
                length = {"unit": "LENGTH"} if core.is_length(parameter) else {}  # as the panel shows it
                annotations[name] = FloatProperty(name=label, description=props.describe(parameter) + "; negative: auto",
                                                  default=-1.0, min=-1.0, max=parameter["maximum"],
                                                  options={"SKIP_SAVE"}, **length)
                annotations[core.auto_switch(parameter)] = BoolProperty(
                    name="Auto", description=f"Leave it to the engine: {parameter['unset']}", default=True,
                    options={"SKIP_SAVE"})
            else:
                annotations[name] = skip_save(props.parameter_property(parameter))
        cls.__annotations__ = annotations
        cls.setting_names = tuple(names)
        return cls

    return decorate


def skip_save(prop):
    """The same property, not remembered between calls."""
    function, keywords = prop.function, dict(prop.keywords)
    keywords["options"] = set(keywords.get("options", set())) | {"SKIP_SAVE"}
    return function(**keywords)


def view_up_and_eye(context, settings, objects):
    """The view, the up vector and, seen in perspective, the eye (None: orthographic). A
    perspective camera's rays all start at its location, whatever its sensor fit, lens shift or
    focal length, which only say where on its image a ray lands: the relief takes the location and
    the axis. Its clip range must hold every object whole, or the render would cut what the
    relief keeps."""
    if settings.view_source == "CAMERA":
        camera = context.scene.camera
        if camera is None:
            raise ValueError("the scene has no camera: add one, or take the view from the viewport or an axis")
        view, up = core.view_from_rotation(np.array(camera.matrix_world.to_3x3()))
        eye = np.array(camera.matrix_world.translation, dtype=float)
        boxes = {obj.name: np.array([obj.matrix_world @ Vector(corner) for corner in obj.bound_box]) for obj in objects}
        for name, corners in boxes.items():
            if core.looks_away(eye, view, corners):
                raise ValueError(f"the camera '{camera.name}' looks away from '{name}'")
        if camera.type != "CAMERA" or camera.data.type == "ORTHO":
            return view, up, None
        if camera.data.type != "PERSP":
            raise ValueError(f"the camera '{camera.name}' is panoramic: Rilievo takes perspective and orthographic "
                             f"cameras")
        for name, corners in boxes.items():
            clipped = core.outside_clip(eye, view, corners, camera.data.clip_start, camera.data.clip_end)
            if clipped:
                raise ValueError(f"'{name}' {clipped} of '{camera.name}'")
        return view, up, tuple(float(c) for c in eye)
    if settings.view_source == "VIEWPORT":
        region = getattr(context, "region_data", None) or viewport_region(context)
        if region is None:
            raise ValueError("no 3D viewport to take the view from")
        view, up = core.view_from_rotation(np.array(region.view_rotation.to_matrix()))
        eye = tuple(float(c) for c in region.view_matrix.inverted().translation) if region.is_perspective else None
        return view, up, eye
    return (*core.view_from_axis(settings.axis), None)


def viewport_region(context):
    screen = getattr(context, "screen", None)
    for area in (screen.areas if screen else []):
        if area.type == "VIEW_3D":
            return area.spaces.active.region_3d
    return None


def redraw_panels(context):
    """Asks every 3D viewport's sidebar to draw again: the panel shows a run's progress."""
    window_manager = getattr(context, "window_manager", None)
    for window in (window_manager.windows if window_manager else []):
        for area in window.screen.areas:
            if area.type == "VIEW_3D":
                for region in area.regions:
                    if region.type == "UI":
                        region.tag_redraw()


def scene_sources(context):
    """The objects a relief is made of: the active mesh, then the other selected meshes by name.
    A scene's cameras and lights may be selected with them, and the reliefs Rilievo made (selected
    as it leaves them): they are left out."""
    active = context.active_object
    others = sorted((obj for obj in context.selected_objects
                     if obj is not active and obj.type == "MESH" and "rilievo_stage" not in obj),
                    key=lambda obj: obj.name)
    return [active] + others


def source_request(context, objects, settings):
    """The request for one relief of `objects`: their evaluated meshes in world space, joined."""
    parts, corners = [], []
    for obj in objects:
        reason = mesh_refusal(obj)  # poll's, for a caller that skipped it
        if reason:
            raise ValueError(reason)
        vertices, triangles, obj_corners = bridge.evaluated_triangles(context, obj)
        if len(triangles) == 0:
            raise ValueError(f"'{obj.name}' has no faces")
        parts.append((vertices, triangles))
        corners.append(obj_corners)
    view, up, eye = view_up_and_eye(context, settings, objects)
    params = core.engine_params(settings, props.TABLE)
    params.update(view=view, up=up, eye=eye)
    vertices, triangles, counts = core.join_meshes(parts)
    request = Request(objects, vertices, triangles, params, counts)
    request.corners = corners
    request.live = settings.live
    return request


def draw_settings(layout, operator, names):
    """The redo panel: an operator's settings under the panel's sub-panel titles."""
    layout.use_property_decorate = False
    if "view_source" in names:
        column = layout.column()
        column.prop(operator, "view_source", text="")
        if operator.view_source == "AXIS":
            column.prop(operator, "axis", text="")
    for panel in props.PANEL_GROUPS + ("advanced",):
        paths = [name for name in ("export_path", "height_map_path") if name in names] if panel == "make" else []
        if not props.panel_parameters(panel, names) and not paths:
            continue
        layout.label(text=props.GROUP_TITLES[panel])
        column = layout.column()
        props.draw_parameters(column, operator, panel, names)
        for name in paths:
            column.prop(operator, name)


def mesh_refusal(obj):
    """Why an operator cannot start on `obj` as its model, or None: what poll() tells Blender
    (and a script, in the error it raises). Faces made by modifiers alone are checked by the run."""
    if engine is None:
        return ENGINE_ERROR
    if obj is None:
        return "no active object: select the model to turn into a relief"
    if obj.type != "MESH":
        return f"'{obj.name}' is a {obj.type.lower()}, not a mesh"
    if not obj.data.polygons and not obj.modifiers:
        return f"'{obj.name}' has no faces"
    return None


def refuse_in_poll(cls, reason):
    """poll()'s answer: False with the reason shown in Blender's tooltip (3.0+), or True."""
    if reason is None:
        return True
    if hasattr(cls, "poll_message_set"):
        cls.poll_message_set(reason[:1].upper() + reason[1:])
    return False


class EngineOperator:
    """The shared life of the operators: prepare, run (modal or not), apply."""

    _job = None
    _timer = None
    _request = None
    setting_names = ()

    @classmethod
    def poll(cls, context):
        return refuse_in_poll(cls, mesh_refusal(context.active_object))

    def prepare(self, context):
        raise NotImplementedError

    def apply(self, context, request, result):
        raise NotImplementedError

    def draw(self, context):
        """The redo panel: the values the run used, by the panel's groups."""
        draw_settings(self.layout, self, self.setting_names)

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
            progress = self._request.progress()
        except ENGINE_ERRORS as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        self._job = jobs.EngineJob(self._request.run)
        self._job.progress = progress
        window_manager = context.window_manager
        self._timer = window_manager.event_timer_add(0.1, window=context.window)
        window_manager.progress_begin(0, 100)
        window_manager.modal_handler_add(self)
        self._show_progress(context)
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
        self._show_progress(context)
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

    def _show_progress(self, context):
        """The stage running and the share done, from the engine's stage events: in the status bar,
        Blender's progress indicator and the panel (which reads the job's progress)."""
        job = self._job
        job.hear()
        text = job.progress.text(time.monotonic())
        context.window_manager.progress_update(int(100 * job.progress.share(time.monotonic())))
        if context.workspace is not None:
            context.workspace.status_text_set(f"Rilievo: {text}  (Esc to stop)")
        redraw_panels(context)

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
        self._job.handled = True
        window_manager = context.window_manager
        window_manager.progress_end()
        if self._timer is not None:
            window_manager.event_timer_remove(self._timer)
            self._timer = None
        workspace = getattr(context, "workspace", None)
        if workspace is not None:
            workspace.status_text_set(None)
        redraw_panels(context)

    def remember(self, context, reliefs, request, result):
        """The run on its reliefs (one per source, in turn): the kept solver under Live, the sources,
        the parameters, the report. Reliefs made together share a set token and their sources'
        names, which is how a re-solve finds them all."""
        token = uuid.uuid4().hex
        if request.solver is not None:
            live.LIVE_SOLVERS[token] = live.KeptSolver(request.solver, request.params)
        for obj, source_name in zip(reliefs, request.source_names):
            if request.solver is not None:
                obj["rilievo_solver"] = token
            elif "rilievo_solver" in obj:
                del obj["rilievo_solver"]
            obj["rilievo_set"] = token
            obj["rilievo_source"] = source_name
            obj["rilievo_sources"] = core.stored(request.source_names)
            obj["rilievo_params"] = core.stored(request.params)
            figures = live.store_report(context, obj, result["report"])
        pieces = f" of {len(reliefs)} objects" if len(reliefs) > 1 else ""
        self.report({"INFO"}, f"Rilievo: relief{pieces}: {figures['attaching']} attaching, {figures['back']} back, "
                              f"{figures['connection']} connection handles; mNA {core.figure(figures['mna'], '°')}, "
                              f"{figures['seconds']:.2f} s")
