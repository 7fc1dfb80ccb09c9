"""Live: the solvers kept for the reliefs made with Live on, the re-solve a slider's move makes on
them, and the quality figures measured once the slider rests. The settings' update callbacks and
the operators both use this module; it uses neither."""
import time

import bpy

from . import bridge, core


class KeptSolver:
    """A relief's ReliefSolver, the engine parameters it stands at and the memory it holds (the
    engine's count, taken when it is kept and after each Live re-solve: the panel shows it)."""

    def __init__(self, solver, params):
        self.solver = solver
        self.params = dict(params)
        self.memory_bytes = solver.memory_bytes


# A relief's "rilievo_solver" key (a token written on the object) -> its KeptSolver, kept while
# Live is on so sliders and Re-solve from edited handles work on kept factorizations. A job takes
# its solver out while it works on it (a solver is not for two threads at once) and puts it back
# when it succeeds. A solver whose relief is gone (deleted, undone) is let go at the next depsgraph
# update or undo step; all are when Live is turned off, before a file loads and on unregister.
LIVE_SOLVERS = {}

# The parameters a kept solver re-solves for without selecting handles again.
LIVE_PARAMETERS = ("alpha", "beta")

# Live re-solves leave the quality figures out (they take as long as the re-solve): they are
# measured once the sliders have rested this long. The token of the relief waiting for them, and
# when Live last re-solved it.
QUALITY_DELAY = 0.4
PENDING_QUALITY = {}


@bpy.app.handlers.persistent
def forget_solvers(*_):
    LIVE_SOLVERS.clear()
    PENDING_QUALITY.clear()


@bpy.app.handlers.persistent
def drop_gone_solvers(*_):
    """Handler (depsgraph updates, undo, redo): lets go the solvers whose relief object is no longer
    in the file's scenes (deleted, or undone), and the memory they hold."""
    if not LIVE_SOLVERS:
        return
    held = {obj.get("rilievo_solver") for obj in bpy.data.objects if "rilievo_solver" in obj and obj.users_collection}
    for token in [token for token in LIVE_SOLVERS if token not in held]:
        del LIVE_SOLVERS[token]
        if PENDING_QUALITY.get("token") == token:
            PENDING_QUALITY.clear()


def parameter_changed(settings, context):
    """With Live on, a change of α or β re-solves the active relief on its kept factorization."""
    # Operators have properties of their own, without this callback: only the scene's settings are Live.
    if settings.live:
        live_resolve(context)


def live_changed(settings, _context):
    """Turning Live off lets the kept solvers (and their factorizations' memory) go."""
    if not settings.live:
        LIVE_SOLVERS.clear()


def live_resolve(context):
    relief = context.active_object
    kept = LIVE_SOLVERS.get(relief.get("rilievo_solver")) if relief is not None else None
    if kept is None:
        return
    reliefs = bridge.relief_set(relief)
    counts = [len(obj.data.vertices) for obj in reliefs]
    settings = context.scene.rilievo
    beta = None if settings.beta_auto else settings.beta
    result = kept.solver.resolve_alpha(settings.alpha, beta, measure=False)
    kept.params.update(alpha=settings.alpha, beta=beta)
    kept.memory_bytes = kept.solver.memory_bytes
    if sum(counts) != len(result["vertices"]):
        return  # a relief of the set was deleted: Re-solve says so
    for obj, rows in zip(reliefs, core.split_rows(result["vertices"], counts)):
        bridge.set_positions(obj, rows)
        store_report(context, obj, result["report"])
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
    report = kept.solver.measure_quality()["report"]
    for obj in bridge.relief_set(relief):
        store_report(bpy.context, obj, report)
    for window in bpy.context.window_manager.windows:
        for area in window.screen.areas:
            if area.type == "VIEW_3D":
                area.tag_redraw()
    return None


def store_report(context, obj, report):
    """The run's figures on the relief object and in the panel; returns the panel's summary. With
    them, the compression the relief was made at, where Re-solve starts its depth fit."""
    kept = {key: report[key] for key in ("input", "parts", "quality", "seconds")}
    kept["solve"] = {key: report["solve"][key] for key in ("compression", "depth_fit_start")}
    obj["rilievo_report"] = core.stored(kept)
    figures = core.summary(report)
    context.scene.rilievo.last_summary = core.stored(figures)
    return figures
