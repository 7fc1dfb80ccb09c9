"""Blender mesh data to and from NumPy, in bulk (foreach_get / foreach_set), and vertex groups."""
import json

import bpy
import numpy as np

from . import core


def _evaluated(context, obj):
    depsgraph = context.evaluated_depsgraph_get()
    return obj.evaluated_get(depsgraph), depsgraph


def _mesh_arrays(mesh):
    """Local vertices (n, 3), the loop triangles (m, 3) and the corners (the polygons' vertex
    indices, loop by loop, and each polygon's corner count) of a mesh. The corners say what its
    topology is: the triangles do not, as two copies of a mesh may split a quad along either
    diagonal."""
    mesh.calc_loop_triangles()
    local = np.empty(len(mesh.vertices) * 3, dtype=np.float64)
    mesh.vertices.foreach_get("co", local)
    triangles = np.empty(len(mesh.loop_triangles) * 3, dtype=np.int32)
    mesh.loop_triangles.foreach_get("vertices", triangles)
    return local.reshape(-1, 3), triangles.reshape(-1, 3), _corners(mesh)


def _corners(mesh):
    """The polygons' vertex indices, loop by loop, then each polygon's corner count."""
    loops = np.empty(len(mesh.loops), dtype=np.int32)
    mesh.loops.foreach_get("vertex_index", loops)
    sizes = np.empty(len(mesh.polygons), dtype=np.int32)
    mesh.polygons.foreach_get("loop_total", sizes)
    return np.concatenate([loops, sizes])


def evaluated_triangles(context, obj):
    """World-space vertices (n, 3), triangles (m, 3) and corners (see _mesh_arrays) of `obj` with
    its modifiers applied: its evaluated mesh, as evaluated_copy() copies it (the same vertices in
    the same order)."""
    evaluated, depsgraph = _evaluated(context, obj)
    mesh = evaluated.to_mesh(preserve_all_data_layers=True, depsgraph=depsgraph)
    try:
        local, triangles, corners = _mesh_arrays(mesh)
        return core.world_positions(local, np.array(evaluated.matrix_world, dtype=np.float64)), triangles, corners
    finally:
        evaluated.to_mesh_clear()


def evaluated_copy(context, obj, name, corners):
    """A new mesh datablock that is `obj`'s evaluated mesh (modifiers applied) with every layer it
    has: its polygons as they are (quads and n-gons), smooth flags and sharp edges, UV maps, color
    attributes, materials and their indices, vertex groups, and the source mesh's custom
    properties. `corners` are those of the mesh the engine was given: a source whose topology
    changed since is refused."""
    evaluated, depsgraph = _evaluated(context, obj)
    mesh = bpy.data.meshes.new_from_object(evaluated, preserve_all_data_layers=True, depsgraph=depsgraph)
    if not np.array_equal(_corners(mesh), corners):
        bpy.data.meshes.remove(mesh)
        raise ValueError(f"'{obj.name}' changed its faces while Rilievo worked: nothing was added (run it again)")
    mesh.name = name
    for key in obj.data.keys():
        mesh[key] = obj.data[key]
    return mesh


def new_mesh(name, vertices, triangles):
    """A mesh datablock of triangles, built in bulk: the printable solid, which is the engine's own."""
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


def set_relief_positions(mesh, vertices):
    """The engine's positions into a copy of the source's mesh. Custom split normals, made for the
    source's shape, would shade the relief as the model: they go back to the relief's own."""
    mesh.vertices.foreach_set("co", np.ascontiguousarray(vertices, dtype=np.float32).ravel())
    if mesh.has_custom_normals:
        mesh.normals_split_custom_set(np.zeros((len(mesh.loops), 3)).tolist())
    mesh.update()


def keep_object_look(source, obj):
    """What the relief takes of its source object beyond the mesh: materials linked to the object
    rather than its mesh, and the object's own custom properties (not Rilievo's)."""
    for index, slot in enumerate(source.material_slots):
        if slot.link == "OBJECT" and index < len(obj.material_slots):
            obj.material_slots[index].link = "OBJECT"
            obj.material_slots[index].material = slot.material
    for key in source.keys():
        if not key.startswith("rilievo_"):
            obj[key] = source[key]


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


def relief_set(relief):
    """The reliefs made together with `relief` (itself among them), in the order of their sources:
    the objects that carry its set token. A relief whose set has lost a member is refused by the
    caller, which compares the count with its sources'."""
    token = relief.get("rilievo_set")
    if token is None:
        return [relief]
    members = {obj.get("rilievo_source"): obj for obj in bpy.data.objects
               if obj.get("rilievo_set") == token and obj.users_collection}
    order = json.loads(relief["rilievo_sources"]) if "rilievo_sources" in relief else [relief.get("rilievo_source")]
    return [members[name] for name in order if name in members]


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
