"""Blender with a window (under Xvfb): the Rilievo tab open, a relief made from the panel's
operator the way a click runs it (invoked, modal, in a worker thread), and a screenshot.

xvfb-run -a -s "-screen 0 1600x1000x24" blender --factory-startup --enable-event-simulate SAMPLE --python gui_test.py -- --zip ZIP --screenshot PNG
"""
import argparse
import os
import sys
import time
import traceback

import bpy

args = argparse.ArgumentParser()
args.add_argument("--zip", required=True)
args.add_argument("--screenshot", required=True)
args = args.parse_args(sys.argv[sys.argv.index("--") + 1:])
state = {"started": None, "failures": [], "passes": 0}


def fail(message):
    state["failures"].append(message)
    print(f"FAIL {message}")


def view3d():
    window = bpy.context.window_manager.windows[0]
    for area in window.screen.areas:
        if area.type == "VIEW_3D":
            region = next(r for r in area.regions if r.type == "WINDOW")
            return window, area, region
    raise RuntimeError("no 3D viewport in the window")


def passed(message):
    state["passes"] += 1
    print(f"PASS {message}")


def finish():
    print(f"{state['passes']} passed, {len(state['failures'])} failed")
    sys.stdout.flush()
    os._exit(1 if state["failures"] else 0)


def start():
    try:
        bpy.ops.preferences.addon_install(filepath=os.path.abspath(args.zip), overwrite=True)
        bpy.ops.preferences.addon_enable(module="rilievo")
        window, area, region = view3d()
        area.spaces.active.show_region_ui = True
        sidebar = next(r for r in area.regions if r.type == "UI")
        if hasattr(sidebar, "active_panel_category"):  # 4.x
            sidebar.active_panel_category = "Rilievo"
        else:  # 3.4 has no API for it: click down the tab column until the Rilievo panel draws
            state["tab_x"] = sidebar.x + sidebar.width - 10
            state["tab_y"] = sidebar.y + sidebar.height - 8
            state["tab_bottom"] = sidebar.y
        panel = bpy.types.VIEW3D_PT_rilievo
        original_draw = panel.draw

        def draw(self, context):
            state["panel_drawn"] = True
            original_draw(self, context)

        panel.draw = draw
        source = bpy.data.objects["Suzanne"]
        bpy.context.view_layer.objects.active = source
        source.select_set(True)
        with bpy.context.temp_override(window=window, area=area, region=region):
            result = bpy.ops.rilievo.make_relief("INVOKE_DEFAULT")
        if result != {"RUNNING_MODAL"}:
            fail(f"the panel's Make Relief should run modal in the UI, it returned {result}")
            finish()
        state["started"] = time.monotonic()
        bpy.app.timers.register(open_tab, first_interval=0.3)
    except Exception:
        traceback.print_exc()
        fail("setting up the window")
        finish()


def open_tab():
    if "tab_x" in state and not state.get("panel_drawn"):
        if state["tab_y"] < state["tab_bottom"]:
            fail("the Rilievo tab was not found in the sidebar")
            finish()
        window = bpy.context.window_manager.windows[0]
        for value in ("PRESS", "RELEASE"):
            window.event_simulate(type="LEFTMOUSE", value=value, x=state["tab_x"], y=state["tab_y"])
        state["tab_y"] -= 12
        return 0.25
    if not state.get("panel_drawn"):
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
    # Let the panel draw its results before the picture is taken.
    bpy.app.timers.register(screenshot, first_interval=1.0)
    return None


def screenshot():
    try:
        window, area, region = view3d()
        with bpy.context.temp_override(window=window, area=area, region=region):
            bpy.ops.screen.screenshot(filepath=os.path.abspath(args.screenshot))
        if not os.path.exists(args.screenshot) or os.path.getsize(args.screenshot) < 10000:
            fail("no screenshot written")
        else:
            passed(f"screenshot {args.screenshot}")
        # One undo step removes the relief and nothing else.
        with bpy.context.temp_override(window=window, area=area, region=region):
            bpy.ops.ed.undo()
        if "Suzanne_relief" in bpy.data.objects or "Suzanne" not in bpy.data.objects:
            fail("undo did not remove exactly the relief")
        else:
            passed("undo removes the relief")
        undo_each_operator(window, area, region)
        move_live_slider(window, area, region)
    except Exception:
        traceback.print_exc()
        fail("taking the screenshot")
        finish()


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
    from rilievo import operators
    figures = json.loads(bpy.context.scene.rilievo.last_summary)
    waited = time.monotonic() - state["live_moved"]
    if figures["mna"] is None:
        if waited > 10.0:
            fail("the quality figures of the Live relief were never measured")
            finish()
        return 0.2
    if waited < operators.QUALITY_DELAY:
        fail(f"the quality figures came {waited:.2f} s after the slider moved, before it rested")
    else:
        passed(f"Live: the relief at once, its quality figures {waited:.1f} s later (mNA {figures['mna']:.1f}°)")
    bpy.context.scene.rilievo.live = False
    finish()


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
                                        (bpy.ops.rilievo.make_printable, "Suzanne_printable", {"dpi": 20.0})):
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
