"""What the window tests (gui_test.py, gui_scene.py) share: their tally of checks, the 3D viewport
of the window, and the guard that ends a test whose timer step raised. A window test runs as
Blender timers, one step registering the next, so an exception must end it rather than leave the
window waiting with nothing left to run."""
import argparse
import functools
import os
import sys
import time
import traceback

import bpy

state = {"started": None, "failures": [], "passes": 0}


def window_test_arguments():
    """What follows Blender's "--": the add-on zip to install and where the screenshot goes."""
    parser = argparse.ArgumentParser()
    parser.add_argument("--zip", required=True)
    parser.add_argument("--screenshot", required=True)
    return parser.parse_args(sys.argv[sys.argv.index("--") + 1:])


def fail(message):
    state["failures"].append(message)
    print(f"FAIL {message}")


def passed(message):
    state["passes"] += 1
    print(f"PASS {message}")


def finish():
    print(f"{state['passes']} passed, {len(state['failures'])} failed")
    sys.stdout.flush()
    os._exit(1 if state["failures"] else 0)


def view3d():
    window = bpy.context.window_manager.windows[0]
    for area in window.screen.areas:
        if area.type == "VIEW_3D":
            region = next(r for r in area.regions if r.type == "WINDOW")
            return window, area, region
    raise RuntimeError("no 3D viewport in the window")


def ends_the_test_on_error(doing):
    """For a timer step: an exception fails the test as `doing` and ends it. Blender only prints
    what escapes a timer."""
    def guard(step):
        @functools.wraps(step)
        def guarded(*arguments):
            try:
                return step(*arguments)
            except Exception:
                traceback.print_exc()
                fail(doing)
                finish()
        return guarded
    return guard


def install_and_show_panel(zip_path):
    """Installs and enables the add-on from `zip_path` and opens the sidebar on the Rilievo tab: 4.x
    names the tab; 3.4 has no API for it, so panel_shown() clicks down the tab column until the
    panel draws (a hook on its draw says when)."""
    bpy.ops.preferences.addon_install(filepath=os.path.abspath(zip_path), overwrite=True)
    bpy.ops.preferences.addon_enable(module="rilievo")
    _, area, _ = view3d()
    area.spaces.active.show_region_ui = True
    sidebar = next(r for r in area.regions if r.type == "UI")
    if hasattr(sidebar, "active_panel_category"):
        sidebar.active_panel_category = "Rilievo"
    else:
        state["tab"] = [sidebar.x + sidebar.width - 10, sidebar.y + sidebar.height - 8, sidebar.y]
    panel = bpy.types.VIEW3D_PT_rilievo
    original_draw = panel.draw

    def draw(self, context):
        state["panel_drawn"] = True
        original_draw(self, context)

    panel.draw = draw


def panel_shown():
    """Whether the Rilievo panel has drawn; if not, on 3.4, one more click down the tab column (a
    failure that ends the test once the column is passed)."""
    if state.get("panel_drawn"):
        return True
    if "tab" in state:
        x, y, bottom = state["tab"]
        if y < bottom:
            fail("the Rilievo tab was not found in the sidebar")
            finish()
        window = bpy.context.window_manager.windows[0]
        for value in ("PRESS", "RELEASE"):
            window.event_simulate(type="LEFTMOUSE", value=value, x=x, y=y)
        state["tab"][1] -= 12
    return False


def invoke_make_relief():
    """Make Relief on the selection as a click runs it, in the viewport: it must go modal (a failure
    that ends the test otherwise). The run's start time goes into state["started"]."""
    window, area, region = view3d()
    with bpy.context.temp_override(window=window, area=area, region=region):
        result = bpy.ops.rilievo.make_relief("INVOKE_DEFAULT")
    if result != {"RUNNING_MODAL"}:
        fail(f"the panel's Make Relief should run modal in the UI, it returned {result}")
        finish()
    state["started"] = time.monotonic()
