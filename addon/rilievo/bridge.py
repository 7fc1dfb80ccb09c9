"""Blender mesh data to and from NumPy, in bulk (foreach_get / foreach_set), and vertex groups."""
import bpy
import numpy as np

from . import core


def evaluated_triangles(context, obj):
    """World-space vertices (n, 3) and triangles (m, 3) of `obj` with its modifiers applied."""
    depsgraph = context.evaluated_depsgraph_get()
    evaluated = obj.evaluated_get(depsgraph)
    mesh = evaluated.to_mesh()
    try:
        mesh.calc_loop_triangles()
        local = np.empty(len(mesh.vertices) * 3, dtype=np.float64)
        mesh.vertices.foreach_get("co", local)
        triangles = np.empty(len(mesh.loop_triangles) * 3, dtype=np.int32)
        mesh.loop_triangles.foreach_get("vertices", triangles)
        matrix = np.array(evaluated.matrix_world, dtype=np.float64)
        return core.world_positions(local.reshape(-1, 3), matrix), triangles.reshape(-1, 3)
    finally:
        evaluated.to_mesh_clear()


def new_mesh(name, vertices, triangles):
    """A mesh datablock of triangles, built in bulk."""
    mesh = bpy.data.meshes.new(name)
    mesh.vertices.add(len(vertices))
    mesh.vertices.foreach_set("co", np.ascontiguousarray(vertices, dtype=np.float32).ravel())
    corners = np.ascontiguousarray(triangles, dtype=np.int32).ravel()
    mesh.loops.add(len(corners))
    mesh.loops.foreach_set("vertex_index", corners)
    mesh.polygons.add(len(triangles))
    mesh.polygons.foreach_set("loop_start", np.arange(0, len(corners), 3, dtype=np.int32))
    if bpy.app.version < (4, 0, 0):  # read-only, and derived from loop_start, since 4.0
        mesh.polygons.foreach_set("loop_total", np.full(len(triangles), 3, dtype=np.int32))
    mesh.update(calc_edges=True)
    return mesh


def set_positions(obj, vertices):
    obj.data.vertices.foreach_set("co", np.ascontiguousarray(vertices, dtype=np.float32).ravel())
    obj.data.update()


def relief_collection(scene):
    collection = bpy.data.collections.get("Rilievo")
    if collection is None:
        collection = bpy.data.collections.new("Rilievo")
    if collection.name not in scene.collection.children:
        scene.collection.children.link(collection)
    return collection


def write_groups(obj, handles):
    """One vertex group per handle set, replacing what was there."""
    for name, group_name in core.GROUPS.items():
        group = obj.vertex_groups.get(group_name)
        if group is not None:
            obj.vertex_groups.remove(group)
        group = obj.vertex_groups.new(name=group_name)
        indices = [int(i) for i in handles[name]]
        if indices:
            group.add(indices, 1.0, "REPLACE")


def read_groups(obj):
    """{'back': [...], 'attaching': [...], 'connection': [...]} from the object's vertex groups.

    Blender has no bulk accessor for group membership, so this walks the vertices once.
    """
    index_of = {}
    for name, group_name in core.GROUPS.items():
        group = obj.vertex_groups.get(group_name)
        if group is not None:
            index_of[group.index] = name
    members = {name: np.zeros(len(obj.data.vertices), dtype=bool) for name in core.GROUPS}
    for vertex in obj.data.vertices:
        for element in vertex.groups:
            name = index_of.get(element.group)
            if name is not None and element.weight > 0.0:
                members[name][vertex.index] = True
    return core.handle_sets(members)
