"""The add-on in a real Blender, headless: install, enable, make reliefs, edit handles, bad cases.

Blender 3.4:  blender -b --factory-startup --python-exit-code 1 --python tests/blender/addon_tests.py -- --zip ZIP --samples DIR
bpy module:   python tests/blender/addon_tests.py --extension rilievo-VERSION-linux_x64.zip --samples DIR
              (or --package BUILD/addon: the build tree's package, registered directly)

Prints one line per check and closes with 'N passed, M failed'; exits non-zero on a failure.
"""
import argparse
import importlib
import json
import os
import sys
import tempfile
import time
import traceback

import bpy
import numpy as np
from mathutils import Vector

RESULTS = []
ADDON = "rilievo"  # the add-on's module: an extension's is bl_ext.<repository>.rilievo


def check(name):
    def wrap(test):
        RESULTS.append((name, test))
        return test
    return wrap


def arguments():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]
    parser = argparse.ArgumentParser()
    parser.add_argument("--zip", help="install this add-on zip into a clean user folder")
    parser.add_argument("--package", help="register the package found in this folder (bpy module)")
    parser.add_argument("--extension", help="install this extension zip from disk into the clean user folder (4.2+)")
    parser.add_argument("--self-contained", action="store_true",
                        help="check that the installed engine loads nothing from outside the user folder")
    parser.add_argument("--samples", required=True)
    return parser.parse_args(argv)


def addon(submodule=""):
    return importlib.import_module(ADDON + (f".{submodule}" if submodule else ""))


def install(args):
    global ADDON
    if args.extension:
        # As Install from Disk… does it, into the user repository of the clean user folder
        # (the test runner points BLENDER_USER_EXTENSIONS at a fresh directory).
        assert bpy.ops.extensions.package_install_files(
            filepath=os.path.abspath(args.extension), repo="user_default", enable_on_install=True) == {"FINISHED"}
        ADDON = "bl_ext.user_default.rilievo"
        assert ADDON in bpy.context.preferences.addons, "the extension is installed but not enabled"
    elif args.zip:
        # A clean user folder: the test runner points BLENDER_USER_SCRIPTS at a fresh directory.
        bpy.ops.preferences.addon_install(filepath=os.path.abspath(args.zip), overwrite=True)
        bpy.ops.preferences.addon_enable(module="rilievo")
    else:
        sys.path.insert(0, os.path.abspath(args.package))
        import rilievo
        rilievo.register()
    assert hasattr(bpy.types.Scene, "rilievo"), "the add-on did not register its settings"
    assert hasattr(bpy.ops.rilievo, "make_relief")


def open_sample(args, name, active):
    bpy.ops.wm.open_mainfile(filepath=os.path.join(args.samples, name))
    obj = bpy.data.objects[active]
    bpy.context.view_layer.objects.active = obj
    return obj


def world_vertices(obj):
    co = np.empty(len(obj.data.vertices) * 3)
    obj.data.vertices.foreach_get("co", co)
    matrix = np.array(obj.matrix_world)
    return co.reshape(-1, 3) @ matrix[:3, :3].T + matrix[:3, 3]


def group_members(obj, name):
    group = obj.vertex_groups[name]
    return sorted(v.index for v in obj.data.vertices if any(g.group == group.index for g in v.groups))


def view_of(relief):
    return np.array(json.loads(relief["rilievo_params"])["view"], dtype=float)


def plane_deviation(relief, indices):
    """How far the given vertices are from one plane perpendicular to the view, relative to size."""
    points = world_vertices(relief)
    depth = points[indices] @ (view_of(relief) / np.linalg.norm(view_of(relief)))
    size = np.linalg.norm(points.max(0) - points.min(0))
    return (depth.max() - depth.min()) / size


def expect_refused(operator, message_part, **kwargs):
    before = set(bpy.data.objects.keys())
    try:
        result = operator(**kwargs)
    except RuntimeError as error:  # an operator that reports an error, or whose poll refuses, raises in scripts
        assert message_part.lower() in str(error).lower(), f"unexpected message: {error}"
    else:
        raise AssertionError(f"expected a refusal, got {result}")
    assert set(bpy.data.objects.keys()) == before, "a refused operator changed the scene"


def make_relief_of(args, sample, name):
    source = open_sample(args, sample, name)
    before = world_vertices(source)
    assert bpy.ops.rilievo.make_relief() == {"FINISHED"}
    relief = bpy.data.objects[f"{name}_relief"]
    assert relief.name in bpy.data.collections["Rilievo"].objects
    evaluated = source.evaluated_get(bpy.context.evaluated_depsgraph_get())
    assert len(relief.data.vertices) == len(evaluated.data.vertices)
    assert {g.name for g in relief.vertex_groups} == {"rilievo_back", "rilievo_attach", "rilievo_connect"}
    assert relief["rilievo_source"] == name
    assert np.array_equal(world_vertices(source), before), "the original was changed"
    attaching = group_members(relief, "rilievo_attach")
    assert len(attaching) >= 2, f"only {len(attaching)} attaching points"
    assert plane_deviation(relief, attaching) < 1e-5, "attaching points are off the background plane"
    return source, relief


for sample, name in (("suzanne.blend", "Suzanne"), ("figure.blend", "Figure")):
    @check(f"make relief of {sample}: vertex count, groups, attaching on the plane, original untouched")
    def _(args, sample=sample, name=name):
        make_relief_of(args, sample, name)

    @check(f"edit the groups of {sample}'s relief and re-solve: the edit is honoured exactly")
    def _(args, sample=sample, name=name):
        source, relief = make_relief_of(args, sample, name)
        attaching = group_members(relief, "rilievo_attach")
        removed = attaching[: len(attaching) // 2]
        group = relief.vertex_groups["rilievo_attach"]
        group.remove(removed)
        taken = set(attaching) | set(group_members(relief, "rilievo_back")) | set(group_members(relief, "rilievo_connect"))
        added = next(v for v in range(len(relief.data.vertices)) if v not in taken)
        group.add([added], 1.0, "REPLACE")
        expected = sorted(set(attaching) - set(removed) | {added})
        bpy.context.view_layer.objects.active = relief
        assert bpy.ops.rilievo.resolve() == {"FINISHED"}
        assert group_members(relief, "rilievo_attach") == expected
        assert plane_deviation(relief, expected) < 1e-5, "an edited attaching point is off the plane"
        report = json.loads(relief["rilievo_report"])
        assert report["input"]["vertices"] == len(relief.data.vertices)


def dressed_suzanne(args):
    """Suzanne as an artist hands her over: Subdivision and Edge Split modifiers, UV maps, a color
    attribute, two materials on alternate faces, flat and smooth faces, sharp edges, custom
    properties."""
    source = open_sample(args, "suzanne.blend", "Suzanne")
    mesh = source.data
    if not mesh.uv_layers:
        mesh.uv_layers.new(name="UVMap")
    mesh.uv_layers.new(name="Decals")
    colors = mesh.color_attributes.new(name="Paint", type="FLOAT_COLOR", domain="POINT")
    colors.data.foreach_set("color", np.random.default_rng(1).random(len(mesh.vertices) * 4).astype(np.float32))
    for name in ("Skin", "Eyes"):
        mesh.materials.append(bpy.data.materials.new(name))
    mesh.polygons.foreach_set("material_index", (np.arange(len(mesh.polygons)) % 2).astype(np.int32))
    mesh.polygons.foreach_set("use_smooth", np.arange(len(mesh.polygons)) % 3 != 0)
    mesh.edges.foreach_set("use_edge_sharp", np.arange(len(mesh.edges)) % 7 == 0)
    mesh["artist_note"] = "keep me"
    source["turntable"] = 3
    source.modifiers.new("Subdivision", "SUBSURF").levels = 1
    # Split at its sharp edges: coincident vertices, which the engine welds for its solve.
    split = source.modifiers.new("EdgeSplit", "EDGE_SPLIT")
    split.use_edge_angle = False
    mesh.update()
    bpy.context.view_layer.update()
    return source


def polygon_data(mesh):
    """What an artist set on the faces: corner vertices, corner counts, smooth flags, materials."""
    def read(collection, name, count, dtype):
        values = np.empty(count, dtype=dtype)
        collection.foreach_get(name, values)
        return values
    return {"corners": read(mesh.loops, "vertex_index", len(mesh.loops), np.int32),
            "sizes": read(mesh.polygons, "loop_total", len(mesh.polygons), np.int32),
            "smooth": read(mesh.polygons, "use_smooth", len(mesh.polygons), bool),
            "materials": read(mesh.polygons, "material_index", len(mesh.polygons), np.int32),
            "sharp": read(mesh.edges, "use_edge_sharp", len(mesh.edges), bool)}


@check("the relief is the source's evaluated mesh: its quads, smooth flags, sharp edges, UVs, colors, materials, properties")
def _(args):
    source = dressed_suzanne(args)
    assert bpy.ops.rilievo.make_relief() == {"FINISHED"}
    relief = bpy.data.objects["Suzanne_relief"]
    evaluated = source.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    expected, got = polygon_data(evaluated), polygon_data(relief.data)
    assert len(relief.data.polygons) == len(evaluated.polygons) > len(source.data.polygons), "not the evaluated mesh"
    assert np.all(got["sizes"] == 4), "the subdivided Suzanne is all quads: the relief must be too"
    for name in expected:
        assert np.array_equal(expected[name], got[name]), f"{name} differ from the evaluated source's"
    assert got["smooth"].any() and not got["smooth"].all() and got["sharp"].any()
    assert [uv.name for uv in relief.data.uv_layers] == [uv.name for uv in evaluated.uv_layers] == ["UVMap", "Decals"]
    for layer in evaluated.uv_layers:
        uv, want = np.empty(len(relief.data.loops) * 2), np.empty(len(evaluated.loops) * 2)
        relief.data.uv_layers[layer.name].data.foreach_get("uv", uv)
        layer.data.foreach_get("uv", want)
        assert np.allclose(uv, want), f"the UV map {layer.name} differs"
    assert "Paint" in relief.data.color_attributes
    assert [m.name for m in relief.data.materials] == ["Skin", "Eyes"]
    assert relief.data["artist_note"] == "keep me" and relief["turntable"] == 3
    assert {g.name for g in relief.vertex_groups} >= {"rilievo_back", "rilievo_attach", "rilievo_connect"}
    assert not relief.modifiers, "the modifiers are applied in the relief, not carried again"
    # The positions are the engine's: the same vertices the engine was given, moved.
    report = json.loads(relief["rilievo_report"])
    assert report["input"]["vertices"] == len(relief.data.vertices) == len(evaluated.vertices)
    assert report["input"]["welded_vertices"] > 0, "the edge split made no coincident vertices to weld"
    assert not np.allclose(world_vertices(relief), world_vertices(source.evaluated_get(bpy.context.evaluated_depsgraph_get())))


@check("every operator's poll refuses without a mesh, and says why")
def _(args):
    open_sample(args, "suzanne.blend", "Suzanne")
    operators = (bpy.ops.rilievo.make_relief, bpy.ops.rilievo.find_handles, bpy.ops.rilievo.resolve,
                 bpy.ops.rilievo.make_printable, bpy.ops.rilievo.estimate)
    for active, reason in ((None, "no active object"), (bpy.data.objects["Camera"], "not a mesh")):
        bpy.context.view_layer.objects.active = active
        for operator in operators:
            assert not operator.poll(), f"{operator.idname()} can start on {active}"
            relief_only = operator.idname() == "RILIEVO_OT_resolve" and active is not None
            expect_refused(operator, "is not a relief made by Rilievo" if relief_only else reason)
    bpy.context.view_layer.objects.active = bpy.data.objects["Suzanne"]
    assert all(operator.poll() for operator in operators if operator.idname() != "RILIEVO_OT_resolve")
    expect_refused(bpy.ops.rilievo.resolve, "not a relief made by Rilievo")
    # In the Object menu, where F3 search finds them.
    ui = addon("ui")
    assert ui.object_menu_entry in bpy.types.VIEW3D_MT_object._dyn_ui_initialize()
    for operator in operators:
        assert bpy.types.Operator.bl_rna_get_subclass_py(f"RILIEVO_OT_{operator.idname().split('_OT_')[1]}").__doc__


@check("the redo panel shows the values a run used: the scene's, with what was passed on top")
def _(args):
    open_sample(args, "suzanne.blend", "Suzanne")
    settings = bpy.context.scene.rilievo
    settings.alpha, settings.t_auto, settings.t, settings.beta_auto, settings.beta = 0.3, False, 0.6, False, 2.5
    # As a click runs it (undo on): Blender keeps the operator for its redo panel.
    assert bpy.ops.rilievo.make_relief("EXEC_DEFAULT", True, theta=20.0) == {"FINISHED"}
    used = bpy.context.window_manager.operators[-1]
    assert used.bl_idname == "RILIEVO_OT_make_relief"
    assert abs(used.properties.alpha - 0.3) < 1e-6 and abs(used.properties.t - 0.6) < 1e-6
    assert abs(used.properties.theta - 20.0) < 1e-6 and not used.properties.beta_auto
    assert abs(used.properties.beta - 2.5) < 1e-6
    params = json.loads(bpy.data.objects["Suzanne_relief"]["rilievo_params"])
    assert abs(params["beta"] - 2.5) < 1e-6 and abs(params["theta"] - 20.0) < 1e-6 and abs(params["t"] - 0.6) < 1e-6
    # A script's negative β means auto: the redo panel shows the switch on, the run leaves β to the engine.
    bpy.context.view_layer.objects.active = bpy.data.objects["Suzanne"]
    assert bpy.ops.rilievo.make_relief("EXEC_DEFAULT", True, beta=-1.0) == {"FINISHED"}
    used = bpy.context.window_manager.operators[-1]
    assert used.properties.beta_auto and used.properties.beta > 0.0
    assert json.loads(bpy.data.objects["Suzanne_relief.001"]["rilievo_params"])["beta"] is None


@check("the panel's progress bar is this Blender's layout.progress (4.0+), else a label")
def _(args):
    functions = bpy.types.UILayout.bl_rna.functions
    if bpy.app.version < (4, 0, 0):
        assert "progress" not in functions, "this Blender has layout.progress: the panel should use it"
        return
    parameters = functions["progress"].parameters
    assert {"factor", "type", "text"} <= set(parameters.keys())
    assert "BAR" in {item.identifier for item in parameters["type"].enum_items}


SCENE_OBJECTS = ("Sphere", "Suzanne", "Torus", "Cone")


def scene_relief(args, camera_type="PERSP"):
    """scene.blend's four objects selected (the Sphere active) and made into one relief."""
    open_sample(args, "scene.blend", "Sphere")
    bpy.data.objects["Camera"].data.type = camera_type
    if camera_type == "ORTHO":
        bpy.data.objects["Camera"].data.ortho_scale = 12.0
    for name in SCENE_OBJECTS:
        bpy.data.objects[name].select_set(True)
    bpy.data.objects["Camera"].select_set(True)  # left out: not a mesh
    assert bpy.ops.rilievo.make_relief() == {"FINISHED"}
    return [bpy.data.objects[f"{name}_relief"] for name in SCENE_OBJECTS]


def seen_from(eye, objects, hide=()):
    """Per object, which of its vertices a ray from `eye` reaches first (Blender's scene.ray_cast
    on the evaluated scene, the `hide` objects out of it)."""
    for obj in hide:
        obj.hide_viewport = True
    try:
        depsgraph = bpy.context.evaluated_depsgraph_get()
        seen = []
        for obj in objects:
            points = evaluated_world(obj)
            flags = np.zeros(len(points), dtype=bool)
            for v, point in enumerate(points):
                offset = point - eye
                distance = np.linalg.norm(offset)
                hit, location, _, _, hit_object, _ = bpy.context.scene.ray_cast(
                    depsgraph, Vector(eye), Vector(offset / distance), distance=distance * 1.001)
                flags[v] = hit and hit_object.name == obj.name and np.linalg.norm(np.array(location) - point) < 1e-4 * distance
            seen.append(flags)
        return seen
    finally:
        for obj in hide:
            obj.hide_viewport = False


def evaluated_world(obj):
    return world_vertices(obj.evaluated_get(bpy.context.evaluated_depsgraph_get()))


def camera_axis():
    camera = bpy.data.objects["Camera"]
    return np.array(camera.matrix_world.translation), np.array(camera.matrix_world.to_3x3()) @ (0.0, 0.0, -1.0)


@check("a scene of four objects seen by a perspective camera: one relief, an object per source, each vertex on its ray from the eye")
def _(args):
    reliefs = scene_relief(args)
    eye, axis = camera_axis()
    collection = bpy.data.collections["Rilievo"]
    tokens = {relief["rilievo_set"] for relief in reliefs}
    assert len(tokens) == 1 and all(relief.name in collection.objects for relief in reliefs)
    assert "Camera_relief" not in bpy.data.objects
    report = json.loads(reliefs[0]["rilievo_report"])
    assert report["input"]["vertices"] == sum(len(r.data.vertices) for r in reliefs)
    assert json.loads(reliefs[0]["rilievo_params"])["eye"] is not None
    heights, sizes = [], []
    for name, relief in zip(SCENE_OBJECTS, reliefs):
        source = bpy.data.objects[name]
        assert relief["rilievo_source"] == name
        evaluated = source.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
        assert len(relief.data.polygons) == len(evaluated.polygons), f"{name}: the polygons differ"
        assert [uv.name for uv in relief.data.uv_layers] == [uv.name for uv in evaluated.uv_layers] != []
        assert [m.name for m in relief.data.materials] == [name]
        model, made = evaluated_world(source) - eye, world_vertices(relief) - eye
        unit = lambda rows: rows / np.linalg.norm(rows, axis=1)[:, None]
        off_ray = np.linalg.norm(np.cross(unit(model), unit(made)), axis=1).max()
        assert off_ray < 1e-5, f"{name}: a vertex is {off_ray:.2e} (sine) off its ray from the eye"
        heights.append(made @ axis)
        sizes.append(model @ axis)
    depth_of_model = np.concatenate(sizes).max() - np.concatenate(sizes).min()
    for relief in reliefs:
        attaching = group_members(relief, "rilievo_attach")
        assert len(attaching) >= 4, f"{relief.name}: {len(attaching)} attaching points"
    # The plane: one depth along the axis for every attaching point of every object.
    plane = np.concatenate([(world_vertices(r)[group_members(r, "rilievo_attach")] - eye) @ axis for r in reliefs])
    assert plane.max() - plane.min() < 1e-5 * depth_of_model, "the attaching points are not on one plane"
    # What the eye sees of the scene (Blender's ray casts, the reliefs hidden) stays in front of the plane.
    seen = seen_from(eye, [bpy.data.objects[name] for name in SCENE_OBJECTS], hide=reliefs)
    behind = max((heights[k][seen[k]] - plane.mean()).max() for k in range(len(reliefs)))
    # Within a ten-thousandth of the depth (the solve's guards hold seen vertices at the plane, not past it).
    assert behind <= 1e-4 * depth_of_model, f"a vertex the eye sees lies {behind:.2e} behind the plane"
    assert report["quality"]["front_cut"] == 0.0
    assert sum(int(s.sum()) for s in seen) > 500, "the ray casts saw almost nothing"
    # α sets the depth: α times the model's depth in front of the plane (which stays where the
    # model's reference point was: the relief rises from there toward the eye).
    in_front = plane.mean() - np.concatenate(sizes).min()
    asked = json.loads(reliefs[0]["rilievo_params"])["alpha"] * in_front
    made_depth = plane.mean() - np.concatenate(heights).min()
    print(f"scene: the relief is {made_depth:.5f} deep, {asked:.5f} asked (compression {report['solve']['compression']:.3f}); "
          f"{behind:.2e} the most a seen vertex lies behind the plane")
    assert abs(made_depth / asked - 1.0) < 1e-3, f"the relief is {made_depth:.5f} deep, {asked:.5f} was asked"


@check("the same scene seen by an orthographic camera: every vertex moves along the view, as before")
def _(args):
    reliefs = scene_relief(args, camera_type="ORTHO")
    _, axis = camera_axis()
    assert json.loads(reliefs[0]["rilievo_params"])["eye"] is None
    for name, relief in zip(SCENE_OBJECTS, reliefs):
        moved = world_vertices(relief) - evaluated_world(bpy.data.objects[name])
        across = moved - np.outer(moved @ axis, axis)
        assert np.abs(across).max() < 1e-4, f"{name}: a vertex moved {np.abs(across).max():.2e} across the view"


@check("a handle edited on one relief of a scene, and Re-solve: that one's neighbourhood moves, the others stay attached")
def _(args):
    reliefs = scene_relief(args)
    before = [world_vertices(r) for r in reliefs]
    suzanne = reliefs[1]
    attaching = group_members(suzanne, "rilievo_attach")
    taken = set(attaching) | set(group_members(suzanne, "rilievo_back")) | set(group_members(suzanne, "rilievo_connect"))
    eye, axis = camera_axis()
    # The vertex facing away from the eye that stands highest above the plane and is no handle yet:
    # made an attaching point, it goes to the plane and pulls its neighbourhood with it.
    normals = np.empty(len(suzanne.data.vertices) * 3)
    suzanne.data.vertices.foreach_get("normal", normals)
    facing_away = (normals.reshape(-1, 3) * (before[1] - eye)).sum(axis=1) > 0.0
    depths = (before[1] - eye) @ axis
    added = min((v for v in range(len(depths)) if v not in taken and facing_away[v]), key=lambda v: depths[v])
    suzanne.vertex_groups["rilievo_attach"].add([added], 1.0, "REPLACE")
    bpy.context.view_layer.objects.active = suzanne
    assert bpy.ops.rilievo.resolve() == {"FINISHED"}
    after = [world_vertices(r) for r in reliefs]
    assert added in group_members(suzanne, "rilievo_attach")
    size = np.ptp(np.concatenate(before) @ axis)
    moved = np.linalg.norm(after[1] - before[1], axis=1)
    assert moved[added] > 1e-3 * size, f"the edited vertex moved {moved[added]:.2e}"
    plane = np.concatenate([(after[k][group_members(r, "rilievo_attach")] - eye) @ axis for k, r in enumerate(reliefs)])
    assert np.ptp(plane) < 1e-5 * size, "after the re-solve the attaching points are off the plane"
    for k in (0, 2, 3):
        assert len(group_members(reliefs[k], "rilievo_attach")) >= 4
    assert len({r["rilievo_set"] for r in reliefs}) == 1


@check("one undo takes back a scene's whole relief: every relief object and the Rilievo collection's links")
def _(args):
    open_sample(args, "scene.blend", "Sphere")
    bpy.ops.ed.undo_push(message="before the relief")
    for name in SCENE_OBJECTS:
        bpy.data.objects[name].select_set(True)
    assert bpy.ops.rilievo.make_relief("EXEC_DEFAULT", True) == {"FINISHED"}
    assert all(f"{name}_relief" in bpy.data.objects for name in SCENE_OBJECTS)
    bpy.ops.ed.undo()
    left = [name for name in SCENE_OBJECTS if f"{name}_relief" in bpy.context.scene.objects]
    assert not left, f"after one undo these reliefs are still in the scene: {left}"
    assert all(name in bpy.context.scene.objects for name in SCENE_OBJECTS)


def solid_size_mm(obj):
    """The solid's width, height and depth in millimetres, in Blender's own measure (its world
    dimensions at the scene's unit scale)."""
    scale = bpy.context.scene.unit_settings.scale_length
    return np.array(obj.dimensions) * scale * 1000.0


def png_bit_depth(path):
    with open(path, "rb") as png:
        header = png.read(26)
    assert header[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG"
    return header[24]


for scale in (1.0, 0.001):
    @check(f"a 120 mm plate measures 120 mm at scale_length {scale}, and its height map is an image: white peak, black plane")
    def _(args, scale=scale):
        open_sample(args, "suzanne.blend", "Suzanne")
        bpy.context.scene.unit_settings.scale_length = scale
        mm = 0.001 / scale  # scene units in a millimetre
        png = os.path.join(tempfile.mkdtemp(), "suzanne.png")
        assert bpy.ops.rilievo.make_printable(width_mm=110.0 * mm, margin_mm=5.0 * mm, depth_mm=8.0 * mm,
                                              base_mm=2.0 * mm, dpi=50.0, undercuts="FILL", resolution_mm=0.1 * mm,
                                              height_map_path=png) == {"FINISHED"}
        solid = bpy.data.objects["Suzanne_printable"]
        width, _, depth = solid_size_mm(solid)
        assert abs(width - 120.0) < 0.12, f"the plate measures {width:.3f} mm"
        assert abs(depth - 10.0) < 0.01, f"relief and base measure {depth:.3f} mm"
        image = bpy.data.images["Suzanne_height_map"]
        assert solid["rilievo_height_map"] == image and image.packed_file is not None
        printed = json.loads(solid["rilievo_print"])  # what the engine was given, in mm, unclamped
        assert abs(printed["resolution_mm"] - 0.1) < 1e-6 and abs(printed["base_mm"] - 2.0) < 1e-6, printed  # float32
        columns, rows = image.size
        assert abs(columns - 120.0 / 25.4 * 50.0) <= 2, f"{columns} columns for 120 mm at 50 dpi"
        pixels = np.empty(columns * rows * 4, dtype=np.float32)
        image.pixels.foreach_get(pixels)
        gray = pixels.reshape(rows, columns, 4)[..., 0]
        assert gray.max() == 1.0, f"the peak is {gray.max()}, not full white"
        assert np.all(gray[:, :3] == 0.0) and np.all(gray[:3, :] == 0.0), "the margin, on the plane, is not black"
        assert png_bit_depth(png) == 16, "the PNG beside it is not 16-bit"


@check("Live: a kept solver says what it holds, and goes when its relief is deleted or a file loads")
def _(args):
    open_sample(args, "suzanne.blend", "Suzanne")
    live = addon("live")
    bpy.context.scene.rilievo.live = True
    for _ in range(2):
        bpy.context.view_layer.objects.active = bpy.data.objects["Suzanne"]
        assert bpy.ops.rilievo.make_relief() == {"FINISHED"}
    first, second = bpy.data.objects["Suzanne_relief"], bpy.data.objects["Suzanne_relief.001"]
    assert set(live.LIVE_SOLVERS) == {first["rilievo_solver"], second["rilievo_solver"]}
    held = live.LIVE_SOLVERS[first["rilievo_solver"]].memory_bytes
    assert 20 * 3 * 8 * len(first.data.vertices) < held < 1e9, f"a kept solver holds {held} bytes"
    token = second["rilievo_solver"]
    bpy.data.objects.remove(second)
    bpy.context.view_layer.update()  # the depsgraph update that follows a deletion
    assert set(live.LIVE_SOLVERS) == {first["rilievo_solver"]}, f"the deleted relief's solver {token} stayed"
    bpy.ops.wm.open_mainfile(filepath=os.path.join(args.samples, "suzanne.blend"))
    assert not live.LIVE_SOLVERS, "a loaded file kept the solvers"


@check("estimate: the dry run of the active mesh, for the panel")
def _(args):
    source = dressed_suzanne(args)
    assert bpy.ops.rilievo.estimate() == {"FINISHED"}
    dry_run = json.loads(bpy.context.scene.rilievo.last_estimate)
    evaluated = source.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    assert dry_run["object"] == "Suzanne" and dry_run["input"]["vertices"] == len(evaluated.vertices)
    assert dry_run["estimate"]["peak_bytes"] > 0 and dry_run["estimate"]["seconds"] > 0 and dry_run["estimate"]["fits"]
    assert not bpy.data.objects.get("Suzanne_relief"), "an estimate adds nothing"


@check("a kept solid over the memory limit: the estimate says it, Make Printable refuses it before it starts with "
       "the resolution that fits, nothing made")
def _(args):
    open_sample(args, "suzanne.blend", "Suzanne")
    settings = bpy.context.scene.rilievo
    mm = 0.001
    settings.width_mm, settings.depth_mm, settings.base_mm, settings.resolution_mm = 60.0 * mm, 6.0 * mm, 2.0 * mm, 0.02 * mm
    settings.undercuts = "KEEP"
    settings.memory_limit_gb = 0.3
    assert bpy.ops.rilievo.estimate() == {"FINISHED"}
    dry_run = json.loads(settings.last_estimate)
    printable = dry_run["printable"]
    assert not printable["fits"] and printable["solid"]["undercuts"] == "keep", printable
    finest = printable["solid"]["finest_resolution_mm"]
    assert finest > 0.02 and f"at least {finest:g} mm" in printable["refusal"], printable
    assert dict(addon("core").estimate_lines(dry_run))["Fits at"] == f"{finest:g} mm"
    images = set(bpy.data.images.keys())
    expect_refused(bpy.ops.rilievo.make_printable, f"choose a resolution of at least {finest:g} mm")
    assert set(bpy.data.images.keys()) == images, "a refused Make Printable left an image behind"
    settings.resolution_mm = finest * mm
    settings.margin_mm = 2.0 * mm
    assert json.loads(settings.last_estimate)  # what the panel shows stays until the next estimate
    assert bpy.ops.rilievo.make_printable() == {"FINISHED"}, "the resolution the refusal named does not fit"
    printed = json.loads(bpy.data.objects["Suzanne_printable"]["rilievo_print"])
    assert abs(printed["resolution_mm"] - finest) < 1e-6 and printed["solid"]["step_seconds"]["simplifying"] > 0


@check("find handles writes the groups on the model at its initial location")
def _(args):
    open_sample(args, "suzanne.blend", "Suzanne")
    assert bpy.ops.rilievo.find_handles() == {"FINISHED"}
    handles = bpy.data.objects["Suzanne_relief"]
    assert handles["rilievo_stage"] == "handles"
    assert group_members(handles, "rilievo_attach")


@check("parameters passed to the operator win over the scene's settings")
def _(args):
    open_sample(args, "figure.blend", "Figure")
    assert bpy.ops.rilievo.make_relief(alpha=0.6, view_source="AXIS", axis="NEG_Y", t=0.5) == {"FINISHED"}
    params = json.loads(bpy.data.objects["Figure_relief"]["rilievo_params"])
    assert abs(params["alpha"] - 0.6) < 1e-6 and abs(params["t"] - 0.5) < 1e-6
    assert np.allclose(params["view"], (0.0, -1.0, 0.0))
    assert abs(bpy.context.scene.rilievo.alpha - 0.4) < 1e-6, "the scene setting must stay as it was"


@check("Live: moving the α slider re-solves the active relief as a fresh run with its handles would")
def _(args):
    open_sample(args, "suzanne.blend", "Suzanne")
    settings = bpy.context.scene.rilievo
    settings.live = True
    assert bpy.ops.rilievo.make_relief() == {"FINISHED"}
    relief = bpy.data.objects["Suzanne_relief"]
    before = world_vertices(relief)
    settings.alpha = 0.25  # the slider: its update re-solves in place
    after = world_vertices(relief)
    assert not np.allclose(before, after), "Live did not re-solve"
    # The quality figures wait for the slider to rest: a timer measures them (timers do not run
    # in the background, so the test calls it once the delay has passed).
    assert not json.loads(relief["rilievo_report"])["quality"]["measured"]
    assert json.loads(bpy.context.scene.rilievo.last_summary)["mna"] is None
    live = addon("live")
    assert bpy.app.timers.is_registered(live.measure_live_quality)
    assert live.measure_live_quality() > 0.0, "measured before the slider rested"
    time.sleep(live.QUALITY_DELAY)
    assert live.measure_live_quality() is None
    quality = json.loads(relief["rilievo_report"])["quality"]
    assert quality["measured"] and quality["depth_ratio"] > 0 and quality["mna_deg"] > 0
    assert json.loads(bpy.context.scene.rilievo.last_summary)["mna"] == quality["mna_deg"]
    bpy.app.timers.unregister(live.measure_live_quality)
    bpy.context.view_layer.objects.active = relief
    kept = live.LIVE_SOLVERS[relief["rilievo_solver"]].solver
    # An artist's edit of the groups: Re-solve updates the kept solver instead of starting again.
    taken = set().union(*(group_members(relief, g) for g in ("rilievo_back", "rilievo_attach", "rilievo_connect")))
    relief.vertex_groups["rilievo_back"].add([next(v for v in range(len(relief.data.vertices)) if v not in taken)],
                                            1.0, "REPLACE")
    made_at = json.loads(relief["rilievo_report"])["solve"]["compression"]
    assert bpy.ops.rilievo.resolve() == {"FINISHED"}
    assert live.LIVE_SOLVERS[relief["rilievo_solver"]].solver is kept, "Re-solve did not use the kept solver"
    updated = world_vertices(relief)
    assert not np.allclose(updated, after), "the edited handle changed nothing"
    # The edit's depth fit started where the relief it edits was made, not at α.
    edited_at = json.loads(relief["rilievo_report"])["solve"]
    assert edited_at["depth_fit_start"] == made_at != 0.25, edited_at
    settings.live = False  # lets the kept solvers go: the next Re-solve starts afresh
    assert not live.LIVE_SOLVERS
    assert bpy.ops.rilievo.resolve() == {"FINISHED"}  # the same handles and α 0.25, solved afresh
    assert json.loads(relief["rilievo_report"])["solve"]["depth_fit_start"] == edited_at["compression"]
    assert np.allclose(world_vertices(relief), updated, atol=1e-5), "the kept solver and a fresh solve disagree"


def print3d_toolbox_counts(obj):
    """The 3D-Print Toolbox's non-manifold and intersection counts, when Blender bundles it (3.4 does;
    in 4.2+ it is an extension, not in the bpy module)."""
    import addon_utils
    if not any(module.__name__ == "object_print3d_utils" for module in addon_utils.modules()):
        return None
    addon_utils.enable("object_print3d_utils", default_set=True)
    from object_print3d_utils import report
    bpy.context.view_layer.objects.active = obj
    counts = {}
    for check_operator in (bpy.ops.mesh.print3d_check_solid, bpy.ops.mesh.print3d_check_intersect):
        assert check_operator() == {"FINISHED"}
        for text, (_kind, elements) in report.info():
            counts[text.split(":")[0]] = len(elements)
    return counts


@check("make printable, undercuts kept (3MF) and filled (STL): one closed solid at the asked size and depth, "
       "flat back, the 3D-Print Toolbox passes")
def _(args):
    mm = 0.001  # the lengths are in scene units: a metre each at the default scale
    for undercuts, extension in (("keep", ".3mf"), ("fill", ".stl")):
        open_sample(args, "suzanne.blend", "Suzanne")
        stl = os.path.join(tempfile.mkdtemp(), "suzanne" + extension)
        assert bpy.ops.rilievo.make_printable(width_mm=80.0 * mm, depth_mm=10.0 * mm, base_mm=3.0 * mm,
                                              margin_mm=4.0 * mm, dpi=40.0, undercuts=undercuts.upper(),
                                              resolution_mm=0.5 * mm, export_path=stl) == {"FINISHED"}
        solid = bpy.data.objects["Suzanne_printable"]
        co = np.empty(len(solid.data.vertices) * 3)
        solid.data.vertices.foreach_get("co", co)
        co = co.reshape(-1, 3) / mm
        assert abs(co[:, 2].min() + 3.0) < 1e-3 and np.all((co[:, 2] > -1e-3) | (np.abs(co[:, 2] + 3.0) < 1e-3)), "back not flat"
        assert abs(co[:, 2].max() - 10.0) < 0.01, f"depth {co[:, 2].max()}"
        assert abs(np.ptp(co[:, 0]) - 88.0) < 0.088, f"width {np.ptp(co[:, 0])}"
        import bmesh
        mesh = bmesh.new()
        mesh.from_mesh(solid.data)
        assert all(edge.is_manifold for edge in mesh.edges) and all(v.is_manifold for v in mesh.verts), "not manifold"
        mesh.free()
        counts = print3d_toolbox_counts(solid)
        print("3D-Print Toolbox:", "not bundled with this Blender" if counts is None else counts)
        if counts is not None:
            # The kept solid in a scene in metres: the toolbox's intersection test, within its fixed
            # tolerance in scene units, still finds two faces where the solid was lifted off the plate
            # (the native tests find none with CGAL): asserted for the filled solid, shown for the kept.
            assert counts and counts["Non Manifold Edges"] == 0 and counts["Bad Contiguous Edges"] == 0, counts
            assert undercuts == "keep" or all(count == 0 for count in counts.values()), f"3D-Print Toolbox: {counts}"
        if extension == ".stl":
            assert os.path.getsize(stl) == 84 + 50 * len(solid.data.polygons), "the STL is not the solid"
        else:
            with open(stl, "rb") as written:
                assert written.read(2) == b"PK", "the 3MF is not a zip package"
        printed = json.loads(solid["rilievo_print"])
        assert abs(printed["width_mm"] - 80.0) < 0.08 and printed["undercuts"] == undercuts


@check("make printable without a base, or exporting where it cannot write: refused, nothing made")
def _(args):
    open_sample(args, "suzanne.blend", "Suzanne")
    images = set(bpy.data.images.keys())
    expect_refused(bpy.ops.rilievo.make_printable, "base plate", base_mm=0.0)
    expect_refused(bpy.ops.rilievo.make_printable, "cannot", base_mm=0.002, dpi=20.0, undercuts="FILL",
                   export_path="/nonexistent-folder/suzanne.stl")
    expect_refused(bpy.ops.rilievo.make_printable, "cannot", base_mm=0.002, dpi=20.0, undercuts="FILL",
                   height_map_path="/nonexistent-folder/suzanne.png")
    expect_refused(bpy.ops.rilievo.make_printable, "does not end in .png", height_map_path="/tmp/suzanne.stl")
    expect_refused(bpy.ops.rilievo.make_printable, "more than the model's own depth", depth_mm=1e3, dpi=20.0)
    assert set(bpy.data.images.keys()) == images, "a refused Make Printable left an image behind"


@check("no active object: a clear report and no new object")
def _(args):
    open_sample(args, "suzanne.blend", "Suzanne")
    bpy.context.view_layer.objects.active = None
    expect_refused(bpy.ops.rilievo.make_relief, "no active object")


@check("a camera instead of a mesh: refused")
def _(args):
    open_sample(args, "suzanne.blend", "Suzanne")
    bpy.context.view_layer.objects.active = bpy.data.objects["Camera"]
    expect_refused(bpy.ops.rilievo.make_relief, "not a mesh")


@check("an empty mesh: refused")
def _(args):
    open_sample(args, "suzanne.blend", "Suzanne")
    empty = bpy.data.objects.new("Empty mesh", bpy.data.meshes.new("Empty mesh"))
    bpy.context.scene.collection.objects.link(empty)
    bpy.context.view_layer.objects.active = empty
    expect_refused(bpy.ops.rilievo.make_relief, "has no faces")


@check("a camera looking away: refused")
def _(args):
    open_sample(args, "suzanne.blend", "Suzanne")
    bpy.data.objects["Camera"].rotation_euler[2] += np.pi
    expect_refused(bpy.ops.rilievo.make_relief, "looks away")


@check("a bad parameter from a script: refused with the engine's reason")
def _(args):
    open_sample(args, "suzanne.blend", "Suzanne")
    bpy.context.scene.rilievo.grid = 1
    bpy.context.scene.rilievo.theta = 0.0
    assert bpy.ops.rilievo.make_relief() == {"FINISHED"}  # legal, if few handles
    bpy.context.scene.camera = None
    expect_refused(bpy.ops.rilievo.make_relief, "no camera")


def out_of_memory_check_runs_here():
    """The check needs allocations that can be made to fail: the ctest entry preloads a library
    for that into the bpy module's Python, but Debian's Blender 3.4 allocates with jemalloc."""
    if "large_allocations_fail" in os.environ.get("LD_PRELOAD", ""):
        return True
    print("NOTE memory that runs out: checked in the bpy module's run, not in this Blender (its jemalloc "
          "cannot start under the preloaded allocator)")
    return False


@check("memory that runs out: the engine's words in the report, the scene as it was")
def _(args):
    if not out_of_memory_check_runs_here():
        return
    open_sample(args, "suzanne.blend", "Suzanne")
    bpy.ops.mesh.primitive_uv_sphere_add(segments=256, ring_count=160)
    bpy.context.view_layer.update()
    os.environ["RILIEVO_FAIL_ALLOCATIONS_ABOVE_MB"] = "8"  # as on a machine without the memory
    try:
        expect_refused(bpy.ops.rilievo.make_relief, "out of memory while")
    finally:
        del os.environ["RILIEVO_FAIL_ALLOCATIONS_ABOVE_MB"]


@check("unregister leaves nothing behind")
def _(args):
    rilievo = addon()
    live = addon("live")
    live.LIVE_SOLVERS["left over"] = None
    rilievo.unregister()
    assert not hasattr(bpy.types.Scene, "rilievo")
    assert not hasattr(bpy.types, "VIEW3D_PT_rilievo")
    assert not any(hasattr(bpy.types, name) for name in ("RILIEVO_OT_make_relief", "RILIEVO_OT_make_printable"))
    for kind in ("load_pre", "undo_post", "redo_post"):
        assert all("rilievo" not in getattr(handler, "__module__", "") for handler in getattr(bpy.app.handlers, kind))
    assert not live.LIVE_SOLVERS, "kept solvers outlived the add-on"
    rilievo.register()
    assert live.forget_solvers in bpy.app.handlers.load_pre


def self_contained_checks(args):
    """With --self-contained: where the engine was installed, and what it loads (all inside the user folder)."""
    if not args.self_contained:
        return

    @check("the installed engine (the extension's wheel, or the legacy zip's module) loads nothing from outside it")
    def _(args):
        engine = addon("engine")
        assert engine.engine is not None, engine.ENGINE_ERROR
        module = os.path.realpath(engine.engine.__file__)
        if args.extension:  # the wheel, in Blender's site-packages for extensions
            root = os.path.realpath(bpy.utils.user_resource("EXTENSIONS"))
            site = os.path.dirname(os.path.dirname(module))
            folders = [os.path.join(root, "user_default", "rilievo"), os.path.dirname(module)]
            folders += [os.path.join(site, name) for name in os.listdir(site) if name.startswith("rilievo.libs")]
        else:  # inside the add-on's folder
            root = os.path.realpath(bpy.utils.user_resource("SCRIPTS"))
            folders = [os.path.dirname(module)]
        assert module.startswith(root + os.sep), f"the engine {module} is not inside {root}"
        sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "package"))
        import elf_deps
        files, problems, text = elf_deps.describe(folders)
        print(f"the engine: {module}\n{text}")
        assert len(files) >= 2 and not problems, text


def main():
    args = arguments()
    install(args)
    self_contained_checks(args)
    passed = failed = 0
    for name, test in RESULTS:
        try:
            test(args)
            passed += 1
            print(f"PASS {name}")
        except Exception:
            failed += 1
            print(f"FAIL {name}")
            traceback.print_exc()
    print(f"{passed} passed, {failed} failed")
    sys.stdout.flush()
    return 1 if failed else 0


code = main()
if bpy.app.binary_path:
    sys.exit(code)
# The bpy module can hang in its own teardown at interpreter exit; the results are printed.
sys.stderr.flush()
os._exit(code)
