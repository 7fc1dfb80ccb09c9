"""Blender's front end on rilievo-batch: a folder of meshes, or the selected objects, to reliefs,
as meshes or .blend files. The reliefs are made by the `rilievo-batch` command (the wheel with its
batch extra, in a venv of its own: Blender's Python needs neither Dask nor the engine).

blender -b --factory-startup --python scripts/batch_reliefs.py -- IN_DIR OUT_DIR [--blend] [OPTIONS]
blender -b scene.blend --python scripts/batch_reliefs.py -- --selected OUT_DIR [--axis POS_Y] [--blend] [OPTIONS]

OPTIONS are rilievo-batch's (--alpha 0.3, --workers 2, --scheduler ADDRESS, --preview, …), passed on
as they are; --command names the program (default: rilievo-batch on the PATH). A folder's meshes
keep their own coordinates; --blend saves each made relief beside its source, imported by
Blender's importers without an axis change, as OUT/…/NAME.blend. The selected objects are
written, as the scene shows them, into OUT/sources/ (so a rerun finds them unchanged and skips
them), seen along the world --axis, and their reliefs, in the objects' place (--frame input), come
back as NAME_relief in the collection Rilievo; --blend saves the file as OUT/FILE_reliefs.blend.
Works in Blender 3.4 and 4.x; the exit code is rilievo-batch's (0 all made or up to date, 1 some
failed, 2 bad arguments).
"""
import argparse
import json
import os
import subprocess
import sys

import bpy
import numpy as np

AXES = {"POS_X": (1, 0, 0), "NEG_X": (-1, 0, 0), "POS_Y": (0, 1, 0), "NEG_Y": (0, -1, 0),
        "POS_Z": (0, 0, 1), "NEG_Z": (0, 0, -1)}


def import_mesh(path):
    """The objects Blender's importer makes of a mesh file, in the file's own coordinates."""
    extension = os.path.splitext(path)[1].lower()
    before = set(bpy.data.objects)
    if bpy.app.version >= (4, 0, 0):
        importer = {".obj": bpy.ops.wm.obj_import, ".ply": bpy.ops.wm.ply_import, ".stl": bpy.ops.wm.stl_import}
        importer[extension](filepath=path, forward_axis="Y", up_axis="Z")
    elif extension == ".ply":
        bpy.ops.import_mesh.ply(filepath=path)
    else:
        importer = {".obj": bpy.ops.import_scene.obj, ".stl": bpy.ops.import_mesh.stl}
        importer[extension](filepath=path, axis_forward="Y", axis_up="Z")
    return [obj for obj in bpy.data.objects if obj not in before]


def save_blends(out):
    """Each made relief of summary.json with its source, in a .blend beside the relief."""
    with open(os.path.join(out, "summary.json")) as stream:
        totals = json.load(stream)
    source = totals["source"]
    for line in totals["models"]:
        if line["status"] == "failed":
            continue
        stem, extension = os.path.splitext(line["model"])
        if extension.lower() == ".off":
            print(f"batch: {line['model']}: no .blend (Blender reads no .off files)")
            continue
        bpy.ops.wm.read_factory_settings(use_empty=True)
        for obj in import_mesh(os.path.join(source, line["model"])):
            obj.name = os.path.basename(stem)
        for obj in import_mesh(os.path.join(out, line["model"])):
            obj.name = os.path.basename(stem) + "_relief"
        target = os.path.join(out, stem + ".blend")
        bpy.ops.wm.save_as_mainfile(filepath=target, compress=True)
        print(f"batch: {line['model']} -> {target}")


def world_triangles(obj):
    """An object's mesh as the scene shows it (modifiers applied, in world space): vertices, triangles."""
    evaluated = obj.evaluated_get(bpy.context.evaluated_depsgraph_get())
    mesh = evaluated.to_mesh()
    try:
        mesh.calc_loop_triangles()
        vertices = np.empty(len(mesh.vertices) * 3)
        mesh.vertices.foreach_get("co", vertices)
        vertices = vertices.reshape(-1, 3) @ np.array(obj.matrix_world)[:3, :3].T + np.array(obj.matrix_world)[:3, 3]
        triangles = np.empty(len(mesh.loop_triangles) * 3, dtype=np.int32)
        mesh.loop_triangles.foreach_get("vertices", triangles)
        return vertices, triangles.reshape(-1, 3)
    finally:
        evaluated.to_mesh_clear()


def write_obj(path, vertices, triangles):
    with open(path, "w") as stream:
        stream.writelines(f"v {x!r} {y!r} {z!r}\n" for x, y, z in vertices)
        stream.writelines(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in triangles)


def read_obj_vertices(path):
    with open(path) as stream:
        return np.array([[float(w) for w in line.split()[1:4]] for line in stream if line.startswith("v ")])


def export_selected(folder):
    """The selected mesh objects as OBJ files in `folder`: {file name: (object, triangles)}."""
    os.makedirs(folder, exist_ok=True)
    exported = {}
    for obj in bpy.context.selected_objects:
        if obj.type != "MESH":
            continue
        vertices, triangles = world_triangles(obj)
        name = bpy.path.clean_name(obj.name) + ".obj"
        write_obj(os.path.join(folder, name), vertices, triangles)
        exported[name] = (obj, triangles)
    return exported


def add_reliefs(out, exported):
    """Each made relief as NAME_relief in the collection Rilievo, its source's triangles."""
    collection = bpy.data.collections.get("Rilievo") or bpy.data.collections.new("Rilievo")
    if collection.name not in bpy.context.scene.collection.children:
        bpy.context.scene.collection.children.link(collection)
    with open(os.path.join(out, "summary.json")) as stream:
        rows = {line["model"]: line for line in json.load(stream)["models"]}
    for name, (obj, triangles) in exported.items():
        if rows[name]["status"] == "failed":
            continue
        mesh = bpy.data.meshes.new(obj.name + "_relief")
        mesh.from_pydata(read_obj_vertices(os.path.join(out, name)).tolist(), [], triangles.tolist())
        relief = bpy.data.objects.new(obj.name + "_relief", mesh)
        collection.objects.link(relief)
        print(f"batch: {obj.name} -> {relief.name}")


def main():
    parser = argparse.ArgumentParser(prog="batch_reliefs.py")
    parser.add_argument("input", nargs="?", help="a folder of meshes (or --selected)")
    parser.add_argument("output")
    parser.add_argument("--selected", action="store_true", help="the selected objects of the open file")
    parser.add_argument("--axis", choices=sorted(AXES), default="POS_Y",
                        help="with --selected: the world axis the viewer looks along")
    parser.add_argument("--blend", action="store_true", help="save .blend files too")
    parser.add_argument("--command", default="rilievo-batch", help="the rilievo-batch program")
    args, options = parser.parse_known_args(sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else [])
    if args.selected == (args.input is not None):
        parser.error("give a folder IN_DIR or --selected, not both")
    out = os.path.abspath(args.output)
    exported = None
    if args.selected:
        source = os.path.join(out, "sources")
        exported = export_selected(source)
        if not exported:
            parser.error("no mesh object is selected")
        options = ["--view", *map(str, AXES[args.axis]), "--frame", "input", *options]
    else:
        source = os.path.abspath(args.input)
    summary = os.path.join(out, "summary.json")
    before = os.stat(summary).st_mtime_ns if os.path.exists(summary) else None
    try:
        code = subprocess.run([args.command, source, out, *options]).returncode
    except OSError as error:
        parser.error(f"cannot run {args.command}: {error.strerror} (pip install 'rilievo[batch]' in a venv, "
                     "and give its rilievo-batch as --command)")
    if code == 2 or not os.path.exists(summary) or os.stat(summary).st_mtime_ns == before:
        return code  # no summary of this run: an earlier run's would pair these exports with its reliefs
    if exported is not None:
        add_reliefs(out, exported)
        if args.blend:
            name = os.path.splitext(os.path.basename(bpy.data.filepath) or "untitled")[0]
            bpy.ops.wm.save_as_mainfile(filepath=os.path.join(out, name + "_reliefs.blend"), compress=True)
    elif args.blend:
        save_blends(out)
    return code


sys.exit(main())
