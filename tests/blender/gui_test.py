"""Blender with a window (under Xvfb): the Rilievo tab open, a relief made from the panel's
operator the way a click runs it (invoked, modal, in a worker thread), and screenshots: the panel
with its sub-panels after the run (SCREENSHOT), a run in progress showing its stage (SCREENSHOT
with _progress before .png), and Make Printable's solid on its way, its bar moving with the
stage's steps (_plate before .png), until Esc ends it.

xvfb-run -a -s "-screen 0 1600x1000x24" blender --factory-startup --enable-event-simulate SAMPLE --python gui_test.py -- --zip ZIP --screenshot PNG
"""
import os
import sys
import time

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from gui_steps import (ends_the_test_on_error, fail, finish, install_and_show_panel,  # noqa: E402
                       invoke_make_relief, panel_shown, passed, state, view3d, window_test_arguments)

args = window_test_arguments()
PROGRESS_SCREENSHOT = os.path.splitext(os.path.abspath(args.screenshot))[0] + "_progress.png"
PLATE_SCREENSHOT = os.path.splitext(os.path.abspath(args.screenshot))[0] + "_plate.png"


@ends_the_test_on_error("setting up the window")
def start():
    install_and_show_panel(args.zip)
    ui = sys.modules["rilievo.ui"]
    original_progress = ui.draw_progress

    def draw_progress(layout, job):
        original_progress(layout, job)
        state.setdefault("progress_drawn", []).append(
            (time.monotonic(), "stopping" if job.stopped_at else job.progress.text(time.monotonic())))

    ui.draw_progress = draw_progress
    source = bpy.data.objects["Suzanne"]
    bpy.context.view_layer.objects.active = source
    source.select_set(True)
    invoke_make_relief()
    bpy.app.timers.register(open_tab, first_interval=0.3)


def open_tab():
    if not panel_shown():
        return 0.25
    bpy.app.timers.register(wait_for_relief, first_interval=0.2)
    return None


def wait_for_relief():
    relief = bpy.data.objects.get("Suzanne_relief")
    if relief is None:
        if time.monotonic() - state["started"] > 60:
            fail("no relief after 60 s")
            finish()
        return 0.2
    if len(relief.vertex_groups) != 3:
        fail("the relief lacks its vertex groups")
    if not bpy.context.scene.rilievo.last_summary:
        fail("the panel has no figures to show")
    else:
        passed("the relief made from the panel, modal, with its groups and figures")
    # The redo panel of the run, opened as a click on its header opens it.
    operator = bpy.types.RILIEVO_OT_make_relief
    original_draw = operator.draw

    def draw(self, context):
        state["redo_values"] = (self.alpha, self.t, self.beta_auto)
        original_draw(self, context)

    operator.draw = draw
    window, area, _ = view3d()
    hud = next((r for r in area.regions if r.type == "HUD"), None)
    if hud is None or hud.height < 10:
        fail("no redo panel after the run")
    else:
        x, y = hud.x + 40, hud.y + hud.height - 12
        window.event_simulate(type="MOUSEMOVE", value="NOTHING", x=x, y=y)
        for value in ("PRESS", "RELEASE"):
            window.event_simulate(type="LEFTMOUSE", value=value, x=x, y=y)
    # Let the panels draw before the pictures are taken.
    bpy.app.timers.register(redo_panel_drawn, first_interval=1.0)
    return None


def redo_panel_drawn():
    settings = bpy.context.scene.rilievo
    used = state.get("redo_values")
    if used is None:
        fail("the redo panel was not drawn")
    elif abs(used[0] - settings.alpha) > 1e-6 or abs(used[1] - settings.t) > 1e-6 or used[2] != settings.beta_auto:
        fail(f"the redo panel shows {used}, not the scene's values the run used")
    else:
        redo = os.path.splitext(os.path.abspath(args.screenshot))[0] + "_redo.png"
        screenshot_checked(redo, f"the redo panel shows the values the run used: {redo}", "no screenshot of the redo panel")
    bpy.app.timers.register(screenshot, first_interval=0.2)
    return None


def screenshot_checked(path, passed_as, failed_as):
    """A screenshot of the window to `path`: a pass when a real picture was written, else a failure."""
    window, area, region = view3d()
    with bpy.context.temp_override(window=window, area=area, region=region):
        bpy.ops.screen.screenshot(filepath=path)
    if os.path.exists(path) and os.path.getsize(path) > 10000:
        passed(passed_as)
    else:
        fail(failed_as)


def toggle_full_area():
    """The viewport full-screen (Ctrl+Space), or back."""
    window, area, region = view3d()
    with bpy.context.temp_override(window=window, area=area, region=region):
        bpy.ops.screen.screen_full_area()


def scroll_sidebar(wheel):
    """The sidebar scrolled as a mouse wheel (WHEELDOWNMOUSE or WHEELUPMOUSE) over it scrolls it,
    as far as it goes."""
    window, area, _ = view3d()
    sidebar = next(r for r in area.regions if r.type == "UI")
    x, y = sidebar.x + sidebar.width // 2, sidebar.y + sidebar.height // 2
    window.event_simulate(type="MOUSEMOVE", value="NOTHING", x=x, y=y)
    for _ in range(25):
        window.event_simulate(type=wheel, value="PRESS", x=x, y=y)


@ends_the_test_on_error("making the viewport full-screen")
def screenshot():
    """The viewport made full-screen (Ctrl+Space), so the sidebar has the window's height for the
    panel and its sub-panels, then back."""
    toggle_full_area()
    bpy.app.timers.register(screenshot_full_area, first_interval=1.0)


@ends_the_test_on_error("taking the screenshot")
def screenshot_full_area():
    screenshot_checked(os.path.abspath(args.screenshot), f"screenshot {args.screenshot}", "no screenshot written")
    scroll_sidebar("WHEELDOWNMOUSE")  # to the lower sub-panels (Last Relief, Advanced)
    bpy.app.timers.register(screenshot_scrolled, first_interval=1.0)


@ends_the_test_on_error("taking the screenshot")
def screenshot_scrolled():
    lower = os.path.splitext(os.path.abspath(args.screenshot))[0] + "_lower.png"
    screenshot_checked(lower, f"screenshot of the lower sub-panels {lower}", "no screenshot of the lower sub-panels")
    scroll_sidebar("WHEELUPMOUSE")  # back to the top, where a run shows its progress
    bpy.app.timers.register(leave_full_area, first_interval=0.5)  # once the wheel has scrolled


@ends_the_test_on_error("taking the screenshot")
def leave_full_area():
    toggle_full_area()
    bpy.app.timers.register(after_screenshot, first_interval=0.5)


@ends_the_test_on_error("undoing the first relief")
def after_screenshot():
    window, area, region = view3d()
    # One undo step removes the relief and nothing else.
    with bpy.context.temp_override(window=window, area=area, region=region):
        bpy.ops.ed.undo()
    if "Suzanne_relief" in bpy.data.objects or "Suzanne" not in bpy.data.objects:
        fail("undo did not remove exactly the relief")
    else:
        passed("undo removes the relief")
    undo_each_operator(window, area, region)
    move_live_slider(window, area, region)


def move_live_slider(window, area, region):
    """With Live on, α moves the relief at once; its quality figures follow when the slider rests."""
    import json
    settings = bpy.context.scene.rilievo
    settings.live = True
    with bpy.context.temp_override(window=window, area=area, region=region):
        bpy.context.view_layer.objects.active = bpy.data.objects["Suzanne"]
        bpy.ops.rilievo.make_relief("EXEC_DEFAULT", True)
    relief = next(obj for obj in bpy.data.objects if "rilievo_solver" in obj)  # the one Live keeps
    bpy.context.view_layer.objects.active = relief
    before = positions(relief.name)
    settings.alpha = 0.3
    import numpy as np
    if np.allclose(positions(relief.name), before):
        fail("moving α with Live on did not re-solve the relief")
    if json.loads(settings.last_summary)["mna"] is not None:
        fail("the quality figures were measured while the slider moved")
    state["live_moved"] = time.monotonic()
    bpy.app.timers.register(live_quality_measured, first_interval=0.2)


def live_quality_measured():
    import json
    from rilievo import live
    figures = json.loads(bpy.context.scene.rilievo.last_summary)
    waited = time.monotonic() - state["live_moved"]
    if figures["mna"] is None:
        if waited > 10.0:
            fail("the quality figures of the Live relief were never measured")
            finish()
        return 0.2
    if waited < live.QUALITY_DELAY:
        fail(f"the quality figures came {waited:.2f} s after the slider moved, before it rested")
    else:
        passed(f"Live: the relief at once, its quality figures {waited:.1f} s later (mNA {figures['mna']:.1f}°)")
    # Undoing the relief lets its solver go.
    if not live.LIVE_SOLVERS:
        fail("Live kept no solver for its relief")
    window, area, region = view3d()
    with bpy.context.temp_override(window=window, area=area, region=region):
        bpy.ops.ed.undo()
    if any("rilievo_solver" in obj for obj in bpy.data.objects):
        fail("undo did not take back the Live relief")
    elif live.LIVE_SOLVERS:
        fail(f"the undone relief's solver stayed in memory: {list(live.LIVE_SOLVERS)}")
    else:
        passed("undo takes back the Live relief and lets its solver go")
    bpy.context.scene.rilievo.live = False
    bpy.app.timers.register(run_ended_early("escape"), first_interval=0.1, persistent=True)  # one reloads the file
    return None


# A running solve can end early: Esc, its source deleted, or the file replaced by another (a
# file load frees the modal operator). Each stops the worker at its next stage boundary, leaves
# nothing behind, says so, and prints no traceback (the ctest entry fails on one). Blender refuses
# an undo while the run is modal (ed.undo's poll fails): Ctrl+Z then changes nothing, and the run
# ends as it would have.
EARLY_ENDS = ("escape", "plate", "delete", "reload", "undo")  # the panel shows until a file is loaded
EXPECTED_REPORT = {"escape": "cancelled, nothing changed", "delete": "was deleted while Rilievo worked",
                   "reload": None, "undo": "attaching", "plate": "cancelled, nothing changed"}


def run_ended_early(how):
    """A timer chain: start a long modal run, end it early by `how`, check what is left."""
    from rilievo import jobs
    window, area, region = view3d()
    step = {"name": "start"}

    @ends_the_test_on_error(f"ending a run early by {how}")
    def tick():
        nonlocal window, area, region  # a reloaded file brings its own
        if step["name"] == "start" and how == "plate":
            # Make Printable of Suzanne at 120 mm, its undercuts kept at 0.08 mm: a solid of
            # millions of voxel faces, long enough to watch its steps go by.
            step["objects"] = sorted(bpy.data.objects.keys())
            bpy.context.view_layer.objects.active = bpy.data.objects["Suzanne"]
            settings = bpy.context.scene.rilievo
            settings.width_mm, settings.depth_mm, settings.base_mm = 0.12, 0.01, 0.003
            settings.undercuts, settings.resolution_mm = "KEEP", 0.00008
            with bpy.context.temp_override(window=window, area=area, region=region):
                result = bpy.ops.rilievo.make_printable("INVOKE_DEFAULT")
            if result != {"RUNNING_MODAL"}:
                fail(f"plate: Make Printable did not start modal ({result})")
                return next_test()
            step.update(name="running", started=time.monotonic())
            return 0.05
        if step["name"] == "start":
            step["objects"] = sorted(bpy.data.objects.keys())
            with bpy.context.temp_override(window=window, area=area, region=region):
                bpy.ops.mesh.primitive_uv_sphere_add(segments=512, ring_count=256, location=(4, 0, 0))
                step["big"] = bpy.context.active_object.name
                if how in ("escape", "undo"):
                    step["objects"].append(step["big"])
                if how == "undo":
                    step["objects"].append(step["big"] + "_relief")
                result = bpy.ops.rilievo.make_relief("INVOKE_DEFAULT")
            if result != {"RUNNING_MODAL"}:
                fail(f"{how}: the run did not start modal ({result})")
                return next_test()
            step.update(name="running", started=time.monotonic())
            return 0.05
        if step["name"] == "running":
            job = step.setdefault("seen", None) or next(iter(jobs.RUNNING), None)  # kept once it is seen
            step["seen"] = job
            if job is None or job.stage is None:
                if time.monotonic() - step["started"] > 30:
                    fail(f"{how}: the engine never started a stage")
                    return next_test()
                return 0.05
            if how == "escape" and not step.get("progress_checked"):
                # The panel and the status bar show the stage running and its share: once the
                # panel has drawn during the solve (the window redraws when the main thread gets
                # to it), a picture of it.
                now = time.monotonic()
                if job.stage != "solve" and now - step["started"] < 30:
                    return 0.05
                step.setdefault("solving_since", now)
                shown = [text for when, text in state.get("progress_drawn", []) if when > step["solving_since"]]
                if not shown and now - step["solving_since"] < 10 and not job.done:
                    return 0.05
                step["progress_checked"] = True
                label = ui_stage_label("solve")
                if not shown or not shown[-1].startswith(label) or not 0 < int(shown[-1].split()[-2]) < 100:
                    fail(f"during the solve the panel showed {shown}, not {label!r} and its share")
                else:
                    screenshot_checked(PROGRESS_SCREENSHOT, f"the panel shows the run's stage ({shown[-1]!r}): "
                                       f"{PROGRESS_SCREENSHOT}", "no screenshot of the run in progress")
                if job.done:
                    fail("escape: the run ended before Esc could be pressed")
                    return next_test()
            if how == "plate" and not step.get("progress_checked"):
                # Through the plate stage the bar moves with its steps: shares drawn while it ran
                # that grow, a step named; a picture of it; then Esc.
                now = time.monotonic()
                if job.stage != "plate" and now - step["started"] < 60 and not job.done:
                    return 0.05
                step.setdefault("plate_since", now)
                steps = ("Volume", "Thin parts", "Meshing", "Opening the plane", "Simplifying")
                shown = [text for when, text in state.get("progress_drawn", []) if when > step["plate_since"]
                         and text.startswith(steps)]
                shares = sorted({int(text.split()[-2]) for text in shown})
                if (len(shares) < 3 or not any(text.startswith("Simplifying") for text in shown)) and not job.done \
                        and now - step["plate_since"] < 60:
                    return 0.1
                step["progress_checked"] = True
                if len(shares) < 3:
                    drawn = [text for when, text in state.get("progress_drawn", []) if when > step["started"]]
                    fail(f"during the plate stage the panel showed {shown}: its share did not move (drawn since the "
                         f"start: {drawn[-8:]}; the job's error {job.error!r}, its last events {job.events[-5:]})")
                else:
                    screenshot_checked(PLATE_SCREENSHOT, f"the plate stage's bar moves with its steps ({shares[0]} % to "
                                       f"{shares[-1]} %, {shown[-1]!r}): {PLATE_SCREENSHOT}",
                                       "no screenshot of the plate stage")
                if job.done:
                    fail("plate: the solid was made before Esc could be pressed")
                    return next_test()
                for value in ("PRESS", "RELEASE"):
                    window.event_simulate(type="ESC", value=value)
                step.update(job=job, ended_at=time.monotonic(), name="ending")
                return 0.02
            step["job"] = job  # Esc at once, while the solve still runs
            step["ended_at"] = time.monotonic()
            if how == "escape":
                for value in ("PRESS", "RELEASE"):
                    window.event_simulate(type="ESC", value=value)
            elif how == "delete":
                bpy.data.objects.remove(bpy.data.objects[step["big"]])
            elif how == "reload":
                bpy.ops.wm.open_mainfile(filepath=bpy.data.filepath)
                window, area, region = view3d()
                step["objects"] = sorted(bpy.data.objects.keys())
            else:  # Ctrl+Z over the viewport would take back the sphere's creation
                x, y = region.x + region.width // 2, region.y + region.height // 2
                window.event_simulate(type="MOUSEMOVE", value="NOTHING", x=x, y=y)
                window.event_simulate(type="LEFT_CTRL", value="PRESS", x=x, y=y)
                window.event_simulate(type="Z", value="PRESS", x=x, y=y, ctrl=True)
                window.event_simulate(type="Z", value="RELEASE", x=x, y=y, ctrl=True)
                window.event_simulate(type="LEFT_CTRL", value="RELEASE", x=x, y=y)
            step["name"] = "ending"
            return 0.1
        job = step["job"]
        # Done is the worker's end; the modal operator applies its result on its next timer tick.
        if not (job.done and job.handled):
            if time.monotonic() - step["ended_at"] > 60:
                fail(f"{how}: the worker was still running a minute later")
                return next_test()
            return 0.1
        check_early_end(how, job, step)
        return next_test()

    def next_test():
        index = EARLY_ENDS.index(how) + 1
        if index < len(EARLY_ENDS):
            bpy.app.timers.register(run_ended_early(EARLY_ENDS[index]), first_interval=0.5, persistent=True)
        else:
            finish()
        return None

    return tick


def check_early_end(how, job, step):
    from rilievo.engine import engine
    problems = []
    if how == "undo":
        if job.stopped_at is not None or job.error is not None:
            problems.append(f"Ctrl+Z stopped the run ({job.error!r})")
    elif job.stopped_at is None:
        problems.append("the worker was not told to stop")
    else:
        after = [(stage, seconds) for stage, seconds, when, _, fraction in job.events
                 if when > job.stopped_at and fraction is None]
        # The stage running when it was told finishes; the next one is refused as it starts.
        if sum(seconds is None for _, seconds in after) > 1 or sum(seconds is not None for _, seconds in after) > 1:
            problems.append(f"the worker went on after it was told to stop: {after}")
        # A worker that had ended when it was told (Esc between its end and the operator's next tick)
        # cannot be stopped: its result must be dropped, which the scene and the report show below.
        ended_first = job.error is None and job.ended is not None and job.ended <= job.stopped_at
        if not isinstance(job.error, engine.Cancelled) and not ended_first:
            problems.append(f"the worker ended with {job.error!r}, not cancelled")
    objects = sorted(bpy.data.objects.keys())
    if objects != sorted(step["objects"]):
        problems.append(f"the scene holds {objects}, not {step['objects']}")
    report = last_report() if EXPECTED_REPORT[how] else "(a new file: no report)"
    if EXPECTED_REPORT[how] and EXPECTED_REPORT[how] not in report:
        problems.append(f"the last report is {report!r}")
    if problems:
        fail(f"a run ended early by {how}: " + "; ".join(problems))
    else:
        stages = [stage for stage, seconds, *_ in job.events if seconds is not None]
        outcome = "ran to its end, its relief added" if how == "undo" else "nothing added"
        stopped = f", stopped {job.ended - job.stopped_at:.2f} s after it was told" if job.stopped_at and job.ended else ""
        passed(f"a run ended early by {how}: {len(stages)} stages, {outcome}, reported {report!r}{stopped}")


def ui_stage_label(stage):
    from rilievo import core
    return core.stage_label(stage)


def last_report():
    """The newest report in Blender's Info log, as the user reads it there: the timeline's area
    shows the Info log for a moment, its reports are copied, and it goes back."""
    window, area, _ = view3d()
    info = next(a for a in window.screen.areas if a.type in ("DOPESHEET_EDITOR", "TIMELINE", "INFO") and a != area)
    kept = info.type, getattr(info, "ui_type", None)
    info.type = "INFO"
    try:
        region = next(r for r in info.regions if r.type == "WINDOW")
        with bpy.context.temp_override(window=window, area=info, region=region):
            bpy.ops.info.select_all(action="SELECT")
            bpy.ops.info.report_copy()
        lines = bpy.context.window_manager.clipboard.strip().splitlines()
        return lines[-1] if lines else ""
    finally:
        info.type = kept[0]
        if kept[1]:
            info.ui_type = kept[1]


def positions(name):
    import numpy as np
    obj = bpy.data.objects[name]
    co = np.empty(len(obj.data.vertices) * 3)
    obj.data.vertices.foreach_get("co", co)
    return co


def undo_each_operator(window, area, region):
    """Each mutating operator is one undo step, and undoing it restores the scene."""
    import numpy as np
    with bpy.context.temp_override(window=window, area=area, region=region):
        for operator, made, options in ((bpy.ops.rilievo.find_handles, "Suzanne_relief", {}),
                                        (bpy.ops.rilievo.make_printable, "Suzanne_printable", {"dpi": 20.0, "undercuts": "FILL"})):
            bpy.context.view_layer.objects.active = bpy.data.objects["Suzanne"]
            before = sorted(bpy.data.objects.keys())
            if operator("EXEC_DEFAULT", True, **options) != {"FINISHED"} or made not in bpy.data.objects:
                fail(f"{operator.idname()} made no {made}")
                continue
            bpy.ops.ed.undo()
            after = sorted(bpy.data.objects.keys())
            if after != before:
                fail(f"undo after {operator.idname()} left {after}, not {before}")
            else:
                passed(f"undo after {operator.idname()} restores the scene")
        # Re-solve changes a relief in place: undo brings its vertices back.
        bpy.context.view_layer.objects.active = bpy.data.objects["Suzanne"]
        bpy.ops.rilievo.make_relief("EXEC_DEFAULT", True)
        bpy.context.view_layer.objects.active = bpy.data.objects["Suzanne_relief"]
        before = positions("Suzanne_relief")
        bpy.ops.rilievo.resolve("EXEC_DEFAULT", True, alpha=0.8)
        changed = positions("Suzanne_relief")
        bpy.ops.ed.undo()
        restored = positions("Suzanne_relief")
        if np.allclose(changed, before) or not np.array_equal(restored, before):
            fail("undo after Re-solve did not bring the relief's vertices back")
        else:
            passed("undo after rilievo.resolve restores the relief")


bpy.app.timers.register(start, first_interval=1.0)
