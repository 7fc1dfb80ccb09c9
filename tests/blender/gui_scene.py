"""Blender with a window (under Xvfb) on scene.blend: its four objects selected and made into one
perspective relief by the panel's Make Relief as a click runs it (invoked, modal), then the
viewport put in the camera's view with the sources hidden, and a screenshot (SCREENSHOT) of the
reliefs overlaying the shot with the Rilievo panel open beside them.

xvfb-run -a -s "-screen 0 1600x1000x24" blender --factory-startup --enable-event-simulate scene.blend --python gui_scene.py -- --zip ZIP --screenshot PNG
"""
import os
import sys
import time

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from gui_steps import (ends_the_test_on_error, fail, finish, install_and_show_panel,  # noqa: E402
                       invoke_make_relief, panel_shown, passed, state, view3d, window_test_arguments)

args = window_test_arguments()
SOURCES = ("Sphere", "Suzanne", "Torus", "Cone")


@ends_the_test_on_error("setting up the window and starting the run")
def start():
    install_and_show_panel(args.zip)
    for name in SOURCES:
        bpy.data.objects[name].select_set(True)
    bpy.context.view_layer.objects.active = bpy.data.objects["Sphere"]
    invoke_make_relief()
    bpy.app.timers.register(wait_for_reliefs, first_interval=0.3)


@ends_the_test_on_error("waiting for the reliefs")
def wait_for_reliefs():
    if not panel_shown():
        return 0.25
    reliefs = [bpy.data.objects.get(f"{name}_relief") for name in SOURCES]
    if not all(reliefs):
        if time.monotonic() - state["started"] > 60:
            fail("no reliefs after 60 s")
            finish()
        return 0.2
    collection = bpy.data.collections["Rilievo"]
    if all(r.name in collection.objects for r in reliefs) and len({r["rilievo_set"] for r in reliefs}) == 1:
        passed("one relief of the four objects, modal from the panel: four relief objects of one set in Rilievo")
    else:
        fail("the reliefs are not one set in the Rilievo collection")
    for name in SOURCES:
        bpy.data.objects[name].hide_set(True)
    window, area, _ = view3d()
    space = area.spaces.active
    space.region_3d.view_perspective = "CAMERA"
    space.shading.type = "SOLID"
    space.shading.color_type = "MATERIAL"
    bpy.context.view_layer.objects.active = reliefs[1]
    bpy.app.timers.register(screenshot, first_interval=1.0)
    return None


@ends_the_test_on_error("taking the screenshot")
def screenshot():
    path = os.path.abspath(args.screenshot)
    window, area, region = view3d()
    with bpy.context.temp_override(window=window, area=area, region=region):
        bpy.ops.screen.screenshot(filepath=path)
    if os.path.exists(path) and os.path.getsize(path) > 20000:
        passed(f"the reliefs from the camera, with the panel: {path}")
    else:
        fail("no screenshot written")
    finish()


bpy.app.timers.register(start, first_interval=0.5)
