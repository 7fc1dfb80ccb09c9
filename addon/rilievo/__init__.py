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

from . import jobs, live, operators, props, ui

CLASSES = props.CLASSES + operators.CLASSES + ui.CLASSES
# What each handler list calls: a loaded file lets the kept solvers go, a relief deleted or undone
# its own, and an undo, redo or load makes what running jobs read from the scene stale.
HANDLERS = (("load_pre", live.forget_solvers), ("load_pre", jobs.scene_changed),
            ("undo_post", jobs.scene_changed), ("redo_post", jobs.scene_changed),
            ("depsgraph_update_post", live.drop_gone_solvers), ("undo_post", live.drop_gone_solvers),
            ("redo_post", live.drop_gone_solvers))


def register():
    for cls in CLASSES:
        bpy.utils.register_class(cls)
    bpy.types.Scene.rilievo = bpy.props.PointerProperty(type=props.RilievoSettings)
    for kind, handler in HANDLERS:
        getattr(bpy.app.handlers, kind).append(handler)
    bpy.types.VIEW3D_MT_object.append(ui.object_menu_entry)


def unregister():
    jobs.stop_all()
    bpy.types.VIEW3D_MT_object.remove(ui.object_menu_entry)
    for kind, handler in HANDLERS:
        if handler in getattr(bpy.app.handlers, kind):
            getattr(bpy.app.handlers, kind).remove(handler)
    if bpy.app.timers.is_registered(live.measure_live_quality):
        bpy.app.timers.unregister(live.measure_live_quality)
    live.forget_solvers()
    del bpy.types.Scene.rilievo
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)
