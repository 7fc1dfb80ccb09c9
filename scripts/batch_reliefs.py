"""Batch: every mesh file of a folder to a relief, each saved as a .blend, through the add-on.

blender -b --factory-startup --python scripts/batch_reliefs.py -- --zip build/rilievo_addon.zip IN_DIR OUT_DIR
        [--axis POS_Y] [--alpha 0.4] [--t 0.7]

Works in Blender 3.4 and 4.x (whose importers have other names). A file that fails is reported
and skipped; the exit code is the number of failures.
"""
import argparse
import os
import sys

import bpy

IMPORTERS_4 = {".obj": "wm.obj_import", ".ply": "wm.ply_import", ".stl": "wm.stl_import"}
IMPORTERS_3 = {".obj": "import_scene.obj", ".ply": "import_mesh.ply", ".stl": "import_mesh.stl"}


def importer(extension):
    table = IMPORTERS_4 if bpy.app.version >= (4, 0, 0) else IMPORTERS_3
    group, name = table[extension].split(".")
    return getattr(getattr(bpy.ops, group), name)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--zip", required=True)
    parser.add_argument("input")
    parser.add_argument("output")
    parser.add_argument("--axis", default="POS_Y", help="the world axis the viewer looks along (after import)")
    parser.add_argument("--alpha", type=float, default=0.4)
    parser.add_argument("--t", type=float, default=0.7)
    args = parser.parse_args(sys.argv[sys.argv.index("--") + 1:])
    bpy.ops.preferences.addon_install(filepath=os.path.abspath(args.zip), overwrite=True)
    bpy.ops.preferences.addon_enable(module="rilievo")
    os.makedirs(args.output, exist_ok=True)

    failures = 0
    for name in sorted(os.listdir(args.input)):
        stem, extension = os.path.splitext(name)
        if extension.lower() not in IMPORTERS_3:
            continue
        bpy.ops.wm.read_factory_settings(use_empty=True)
        bpy.ops.preferences.addon_enable(module="rilievo")
        try:
            importer(extension.lower())(filepath=os.path.join(args.input, name))
            imported = [obj for obj in bpy.context.scene.objects if obj.type == "MESH"]
            if not imported:
                raise RuntimeError("no mesh in the file")
            bpy.context.view_layer.objects.active = imported[0]
            bpy.ops.rilievo.make_relief(view_source="AXIS", axis=args.axis, alpha=args.alpha, t=args.t)
            target = os.path.abspath(os.path.join(args.output, f"{stem}_relief.blend"))
            bpy.ops.wm.save_as_mainfile(filepath=target, compress=True)
            print(f"batch: {name} -> {target}")
        except (RuntimeError, ValueError) as error:
            failures += 1
            print(f"batch: {name} failed: {error}")
    return failures


sys.exit(main())
