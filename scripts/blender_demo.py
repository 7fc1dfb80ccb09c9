"""The demo's Blender half: the add-on makes a relief of a sample scene, puts it beside its
source, and renders both with Cycles on the CPU (denoising off: Debian's Blender has none).

blender -b blend_samples/suzanne.blend --python scripts/blender_demo.py -- --zip build/rilievo_addon.zip --out out/demo
"""
import argparse
import os
import sys

import bpy
import numpy as np

args = argparse.ArgumentParser()
args.add_argument("--zip", required=True)
args.add_argument("--out", required=True)
args.add_argument("--object", default="Suzanne")
args = args.parse_args(sys.argv[sys.argv.index("--") + 1:])
os.makedirs(args.out, exist_ok=True)

bpy.ops.preferences.addon_install(filepath=os.path.abspath(args.zip), overwrite=True)
bpy.ops.preferences.addon_enable(module="rilievo")

scene = bpy.context.scene
source = bpy.data.objects[args.object]
bpy.context.view_layer.objects.active = source
if bpy.ops.rilievo.make_relief() != {"FINISHED"}:
    sys.exit("demo: the relief failed")
relief = bpy.data.objects[f"{args.object}_relief"]

# Beside its source, seen by the same camera: shift it along the camera's right by the
# source's width, and widen the view to hold both.
camera = scene.camera
right = np.array(camera.matrix_world.to_3x3().col[0])
corners = np.array([source.matrix_world @ __import__("mathutils").Vector(c) for c in source.bound_box])
width = float((corners @ right).max() - (corners @ right).min())
relief.location = tuple(1.25 * width * right)
camera.location = tuple(np.array(camera.location) + 0.625 * width * right)
camera.data.lens *= 0.6

scene.render.engine = "CYCLES"
scene.cycles.device = "CPU"
scene.cycles.use_denoising = False
scene.cycles.samples = 24
scene.render.resolution_x, scene.render.resolution_y = 960, 540
scene.render.filepath = os.path.abspath(os.path.join(args.out, f"{args.object.lower()}_relief.png"))
bpy.ops.render.render(write_still=True)
blend = os.path.abspath(os.path.join(args.out, f"{args.object.lower()}_relief.blend"))
bpy.ops.wm.save_as_mainfile(filepath=blend, compress=True)
print(f"demo: render  {scene.render.filepath}")
print(f"demo: scene   {blend}")
