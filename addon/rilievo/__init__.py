"""Rilievo: turn a 3D model into a high relief attached to a background plane."""

bl_info = {
    "name": "Rilievo",
    "author": "Rilievo engineers",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "View3D > Sidebar > Rilievo",
    "description": "High relief from a 3D model by Laplacian-based deformation",
    "category": "Mesh",
}

import bpy

from . import operators, props, ui

CLASSES = props.CLASSES + operators.CLASSES + ui.CLASSES


def register():
    for cls in CLASSES:
        bpy.utils.register_class(cls)
    bpy.types.Scene.rilievo = bpy.props.PointerProperty(type=props.RilievoSettings)
    bpy.app.handlers.load_pre.append(operators.forget_solvers)


def unregister():
    if operators.forget_solvers in bpy.app.handlers.load_pre:
        bpy.app.handlers.load_pre.remove(operators.forget_solvers)
    if bpy.app.timers.is_registered(operators.measure_live_quality):
        bpy.app.timers.unregister(operators.measure_live_quality)
    operators.forget_solvers()
    del bpy.types.Scene.rilievo
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)
