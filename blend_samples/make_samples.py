"""Writes the sample scenes: blender -b --factory-startup --python blend_samples/make_samples.py

suzanne.blend  Blender's Suzanne (her eyes are separate parts), a camera in front of her.
figure.blend   A figure of separate primitives that touch (body, head, arms reaching forward and out,
               hands, legs), and a camera: its hands stand off the body, so it has handles to attach.
scene.blend    A shot: four objects at depths from 5 to 14 m (a sphere, Suzanne, a torus, a cone), each
               with its own material and UV map, seen by a perspective camera with its lens shifted.
Both render with Cycles on the CPU without denoising (Debian's Blender has no OpenImageDenoise).
"""
import math
import os

import bpy

HERE = os.path.dirname(os.path.abspath(__file__))


def empty_scene():
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = 32
    scene.cycles.use_denoising = False
    scene.render.resolution_x = 960
    scene.render.resolution_y = 540
    world = bpy.data.worlds.new("World")
    world.color = (0.6, 0.6, 0.65)
    scene.world = world
    return scene


def camera_and_light(scene, location, rotation_deg, light_location):
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    camera.location = location
    camera.rotation_euler = [math.radians(a) for a in rotation_deg]
    scene.collection.objects.link(camera)
    scene.camera = camera
    light = bpy.data.objects.new("Light", bpy.data.lights.new("Light", type="SUN"))
    light.location = light_location
    light.rotation_euler = (math.radians(50), math.radians(10), math.radians(-30))
    light.data.energy = 3.0
    scene.collection.objects.link(light)


def save(name):
    path = os.path.join(HERE, name)
    bpy.ops.wm.save_as_mainfile(filepath=path, compress=True)
    print(f"make_samples: wrote {path}")


def suzanne():
    scene = empty_scene()
    bpy.ops.mesh.primitive_monkey_add(size=2.0)
    head = bpy.context.active_object
    head.name = "Suzanne"
    bpy.ops.object.shade_smooth()
    camera_and_light(scene, (0.0, -7.0, 0.3), (88.0, 0.0, 0.0), (3.0, -4.0, 5.0))
    save("suzanne.blend")


def figure():
    scene = empty_scene()
    # (name, kind, location, scale, rotation in degrees); the camera looks along +y.
    parts = (
        ("Body", "sphere", (0.0, 0.0, 1.4), (0.45, 0.3, 0.7), (0, 0, 0)),
        ("Head", "sphere", (0.0, 0.0, 2.38), (0.3, 0.28, 0.32), (0, 0, 0)),
        ("ArmLeft", "cylinder", (-0.75, -0.35, 1.75), (0.11, 0.11, 0.5), (60, 0, -50)),
        ("ArmRight", "cylinder", (0.75, -0.35, 1.75), (0.11, 0.11, 0.5), (60, 0, 50)),
        ("HandLeft", "sphere", (-1.12, -0.68, 2.05), (0.16, 0.16, 0.16), (0, 0, 0)),
        ("HandRight", "sphere", (1.12, -0.68, 2.05), (0.16, 0.16, 0.16), (0, 0, 0)),
        ("LegLeft", "cylinder", (-0.3, -0.1, 0.3), (0.15, 0.15, 0.6), (10, -12, 0)),
        ("LegRight", "cylinder", (0.3, -0.1, 0.3), (0.15, 0.15, 0.6), (10, 12, 0)),
    )
    pieces = []
    for name, kind, location, scale, rotation in parts:
        if kind == "sphere":
            bpy.ops.mesh.primitive_uv_sphere_add(segments=48, ring_count=24, location=location)
        else:
            bpy.ops.mesh.primitive_cylinder_add(vertices=32, location=location)
        piece = bpy.context.active_object
        piece.name = name
        piece.scale = scale
        piece.rotation_euler = [math.radians(a) for a in rotation]
        pieces.append(piece)
    bpy.ops.object.select_all(action="DESELECT")
    for piece in pieces:
        piece.select_set(True)
    bpy.context.view_layer.objects.active = pieces[0]
    bpy.ops.object.transform_apply(location=False, rotation=True, scale=True)
    bpy.ops.object.join()  # one object of separate parts, as sculptors' files often are
    figure_object = bpy.context.active_object
    figure_object.name = "Figure"
    bpy.ops.object.shade_smooth()
    camera_and_light(scene, (0.0, -9.0, 1.4), (90.0, 0.0, 0.0), (3.0, -4.0, 6.0))
    save("figure.blend")


def shot():
    scene = empty_scene()
    # (name, operator, location, rotation in degrees, colour); the camera looks along +y from y = −8.
    objects = (
        ("Sphere", bpy.ops.mesh.primitive_uv_sphere_add, (-2.0, -2.0, 1.0), (0, 0, 0), (0.8, 0.25, 0.2)),
        ("Suzanne", bpy.ops.mesh.primitive_monkey_add, (0.3, 0.5, 1.7), (0, 0, 15), (0.85, 0.7, 0.4)),
        ("Torus", bpy.ops.mesh.primitive_torus_add, (2.7, 3.0, 2.3), (70, 0, 20), (0.25, 0.5, 0.8)),
        ("Cone", bpy.ops.mesh.primitive_cone_add, (-0.2, 5.0, 0.4), (0, 0, 0), (0.3, 0.7, 0.35)),
    )
    for name, add, location, rotation, colour in objects:
        add(location=location, rotation=[math.radians(a) for a in rotation])
        obj = bpy.context.active_object
        obj.name = name
        material = bpy.data.materials.new(name)
        material.use_nodes = True
        material.node_tree.nodes["Principled BSDF"].inputs["Base Color"].default_value = (*colour, 1.0)
        obj.data.materials.append(material)
        if name != "Cone":  # its flat base stays flat
            bpy.ops.object.shade_smooth()
    camera_and_light(scene, (0.0, -8.0, 1.8), (88.0, 0.0, 0.0), (3.0, -4.0, 8.0))
    camera = scene.camera.data
    camera.lens = 35.0
    camera.sensor_fit = "HORIZONTAL"
    camera.shift_x = 0.06
    camera.clip_end = 40.0
    save("scene.blend")


suzanne()
figure()
shot()
