"""scene.blend and its perspective relief rendered with Cycles from the scene's camera, and their
silhouettes compared pixel by pixel.

blender -b --factory-startup --python-exit-code 1 --python tests/blender/scene_render.py -- \
    --zip ZIP --samples DIR --out DIR

Renders at 1920×1080 the scene's four objects alone and their reliefs alone (transparent film, one
sample a pixel: only the coverage counts), and asserts that the relief's silhouette covers the
scene's with an intersection over union of 0.99 or more. Then writes, for a person to look at,
OUT/scene_and_relief.png: the scene and the relief in colour (same camera, same light), and a side
view of the relief from the camera's right, orthographic, showing its depth and its plane.
Prints one line per check and closes with 'N passed, M failed'.
"""
import argparse
import math
import os
import sys
import traceback

import bpy
import numpy as np
from mathutils import Vector

OBJECTS = ("Sphere", "Suzanne", "Torus", "Cone")


def arguments():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]
    parser = argparse.ArgumentParser()
    parser.add_argument("--zip", required=True, help="the legacy add-on zip to install")
    parser.add_argument("--samples", required=True)
    parser.add_argument("--out", required=True)
    return parser.parse_args(argv)


def render(path, resolution, samples, shown):
    """Renders the scene's camera with only `shown` among the meshes; returns (h, w, 4) floats."""
    scene = bpy.context.scene
    for obj in scene.objects:
        if obj.type == "MESH":
            obj.hide_render = obj.name not in shown
    scene.render.resolution_x, scene.render.resolution_y = resolution
    scene.render.resolution_percentage = 100
    scene.cycles.samples = samples
    scene.render.filepath = path
    scene.render.image_settings.file_format = "PNG"
    scene.render.image_settings.color_mode = "RGBA"
    bpy.ops.render.render(write_still=True)
    image = bpy.data.images.load(path)
    pixels = np.empty(len(image.pixels), dtype=np.float32)
    image.pixels.foreach_get(pixels)
    width, height = image.size
    bpy.data.images.remove(image)
    return pixels.reshape(height, width, 4)[::-1]  # rows from the top


def save(path, rgba):
    height, width = rgba.shape[:2]
    image = bpy.data.images.new("picture", width, height, alpha=True)
    image.pixels.foreach_set(np.ascontiguousarray(rgba[::-1], dtype=np.float32).ravel())
    image.filepath_raw = path
    image.file_format = "PNG"
    image.save()
    bpy.data.images.remove(image)


def on_white(rgba):
    rgb, alpha = rgba[..., :3], rgba[..., 3:4]
    return np.concatenate([rgb * alpha + (1.0 - alpha), np.ones_like(alpha)], axis=-1)


def main():
    args = arguments()
    bpy.ops.preferences.addon_install(filepath=os.path.abspath(args.zip), overwrite=True)
    bpy.ops.preferences.addon_enable(module="rilievo")
    os.makedirs(args.out, exist_ok=True)
    bpy.ops.wm.open_mainfile(filepath=os.path.join(args.samples, "scene.blend"))
    scene = bpy.context.scene
    scene.render.film_transparent = True
    scene.cycles.use_denoising = False
    for name in OBJECTS:
        bpy.data.objects[name].select_set(True)
    bpy.context.view_layer.objects.active = bpy.data.objects["Sphere"]
    assert bpy.ops.rilievo.make_relief() == {"FINISHED"}
    reliefs = [f"{name}_relief" for name in OBJECTS]
    camera = scene.camera.data
    print(f"camera: {camera.type}, lens {camera.lens} mm, sensor fit {camera.sensor_fit}, shift x {camera.shift_x}")

    results = []

    def check(name, test):
        try:
            test()
            results.append(True)
            print(f"PASS {name}")
        except Exception:
            results.append(False)
            print(f"FAIL {name}")
            traceback.print_exc()

    def silhouettes():
        model = render(os.path.join(args.out, "scene_mask.png"), (1920, 1080), 1, OBJECTS)[..., 3] > 0.5
        relief = render(os.path.join(args.out, "relief_mask.png"), (1920, 1080), 1, reliefs)[..., 3] > 0.5
        union = np.logical_or(model, relief).sum()
        iou = np.logical_and(model, relief).sum() / union
        print(f"silhouettes at 1920x1080: model {model.sum()} px, relief {relief.sum()} px, "
              f"differing {np.logical_xor(model, relief).sum()} px, IoU {iou:.5f}")
        assert model.sum() > 0.05 * model.size, "the scene covers almost nothing of the picture"
        assert iou >= 0.99, f"IoU {iou:.5f}"

    def pictures():
        model = on_white(render(os.path.join(args.out, "scene.png"), (960, 540), 16, OBJECTS))
        relief = on_white(render(os.path.join(args.out, "relief.png"), (960, 540), 16, reliefs))
        # The side view: an orthographic camera on the right of the shot, looking across it.
        eye = np.array(scene.camera.matrix_world.translation)
        axis = np.array(scene.camera.matrix_world.to_3x3()) @ (0.0, 0.0, -1.0)
        points = np.concatenate([np.array([bpy.data.objects[r].matrix_world @ v.co for v in bpy.data.objects[r].data.vertices])
                                 for r in reliefs])
        centre = 0.5 * (points.min(0) + points.max(0))
        side = bpy.data.objects.new("Side", bpy.data.cameras.new("Side"))
        scene.collection.objects.link(side)
        side.data.type = "ORTHO"
        side.data.ortho_scale = 1.2 * max(np.ptp(points @ axis), np.ptp(points[:, 2]) * 16.0 / 9.0)
        side.location = Vector(centre + 30.0 * np.cross(axis, (0.0, 0.0, 1.0)))
        side.rotation_euler = (math.radians(90.0), 0.0, math.radians(90.0))
        side.data.clip_end = 100.0
        scene.camera = side
        side_view = on_white(render(os.path.join(args.out, "side.png"), (960, 540), 16, reliefs))
        top = np.concatenate([model, relief], axis=1)
        bottom = np.concatenate([side_view, np.ones_like(side_view)], axis=1)
        save(os.path.join(args.out, "scene_and_relief.png"), np.concatenate([top, bottom], axis=0))
        print(f"pictures: {os.path.join(args.out, 'scene_and_relief.png')} (eye {eye.round(2).tolist()})")

    check("the relief's silhouette from the camera is the scene's (Cycles, 1920x1080, IoU >= 0.99)", silhouettes)
    check("the scene beside its relief, and a side view, rendered for a person to look at", pictures)
    print(f"{sum(results)} passed, {len(results) - sum(results)} failed")
    return 0 if all(results) else 1


sys.exit(main())
