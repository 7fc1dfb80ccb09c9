"""The report's mNA and front_visible_kept against an independent measure in Blender.

Runs the rilievo CLI on generated meshes (and on ../shared/meshes when it is there), reads the
input file and the relief it wrote, and measures both again with Blender's own tools: vertex
normals as Blender computes them (Mesh.vertex_normals, weighted by corner angle) and visibility
by ray casting (mathutils.bvhtree.BVHTree) from each vertex towards the viewer. The report must
agree within 0.5 degrees of mNA and 0.005 of front_visible_kept. With --eye-distance K each mesh
is seen in perspective, from an eye K bounding-box diagonals from its centre along its view (a
tenth of a diagonal aside), and the rays are cast from each vertex towards that eye.

    python tests/blender/independent_measures.py --cli build/rilievo --shapes build/rilievo_shapes \
        [--meshes ../shared/meshes --views tests/data/shared_views.json] [--only NAME ...] [--eye-distance K]

Prints one line per mesh and closes with 'N passed, M failed'; exits non-zero on a failure.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile


import bpy  # noqa: E402  (the bpy module, or Blender itself)
import numpy as np
from mathutils import Vector
from mathutils.bvhtree import BVHTree

MNA_TOLERANCE_DEG = 0.5
KEPT_TOLERANCE = 0.005
# The ray starts this far (times the bounding box's longest side) towards the viewer from the
# vertex, so the vertex's own faces, which meet the ray at the vertex, are not hits.
RAY_OFFSET = 1e-5


# --- Mesh files: just enough of OBJ, OFF and PLY (ASCII and binary) to read vertices and faces.

def read_obj(path):
    vertices, faces = [], []
    with open(path, errors="replace") as file:
        for line in file:
            parts = line.split()
            if not parts:
                continue
            if parts[0] == "v":
                vertices.append([float(c) for c in parts[1:4]])
            elif parts[0] == "f":
                corners = [int(p.split("/")[0]) for p in parts[1:]]
                faces.append([c - 1 if c > 0 else len(vertices) + c for c in corners])
    return np.array(vertices, dtype=np.float64), faces


def read_off(path):
    with open(path) as file:
        tokens = [line.split("#")[0].split() for line in file]
    tokens = [t for t in tokens if t]
    first = tokens[0]
    counts = first[1:] if len(first) > 1 else tokens[1]
    start = 1 if len(first) > 1 else 2
    nv, nf = int(counts[0]), int(counts[1])
    vertices = np.array([[float(c) for c in t[:3]] for t in tokens[start:start + nv]])
    faces = [[int(c) for c in t[1:1 + int(t[0])]] for t in tokens[start + nv:start + nv + nf]]
    return vertices, faces


PLY_TYPES = {"char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2", "int16": "i2",
             "ushort": "u2", "uint16": "u2", "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
             "float": "f4", "float32": "f4", "double": "f8", "float64": "f8"}


def read_ply(path):
    with open(path, "rb") as file:
        data = file.read()
    end = data.index(b"end_header") + len(b"end_header")
    end = data.index(b"\n", end) + 1
    header = data[:end].decode("ascii", "replace").splitlines()
    fmt, elements = None, []
    for line in header:
        parts = line.split()
        if not parts:
            continue
        if parts[0] == "format":
            fmt = parts[1]
        elif parts[0] == "element":
            elements.append((parts[1], int(parts[2]), []))
        elif parts[0] == "property":
            elements[-1][2].append(parts[1:])
    body = data[end:]
    vertices, faces = None, []
    if fmt == "ascii":
        tokens = body.split()
        at = 0
        for name, count, props in elements:
            rows = []
            for _ in range(count):
                row = []
                for prop in props:
                    if prop[0] == "list":
                        n = int(tokens[at]); at += 1
                        row.append([int(t) for t in tokens[at:at + n]]); at += n
                    else:
                        row.append(float(tokens[at])); at += 1
                rows.append(row)
            if name == "vertex":
                names = [p[-1] for p in props]
                vertices = np.array([[r[names.index(c)] for c in "xyz"] for r in rows])
            elif name == "face":
                faces = [r[0] for r in rows]
        return vertices, faces
    order = "<" if fmt == "binary_little_endian" else ">"
    at = 0
    for name, count, props in elements:
        if all(p[0] != "list" for p in props):
            dtype = np.dtype([(p[1], order + PLY_TYPES[p[0]]) for p in props])
            table = np.frombuffer(body, dtype=dtype, count=count, offset=at)
            at += dtype.itemsize * count
            if name == "vertex":
                vertices = np.column_stack([table[c].astype(np.float64) for c in "xyz"])
            continue
        assert len(props) == 1, "a face element with a list and other properties"
        count_type, index_type = order + PLY_TYPES[props[0][1]], order + PLY_TYPES[props[0][2]]
        first = int(np.frombuffer(body, dtype=count_type, count=1, offset=at)[0])
        dtype = np.dtype([("n", count_type), ("i", index_type, (first,))])
        table = np.frombuffer(body, dtype=dtype, count=count, offset=at) if len(body) - at >= dtype.itemsize * count else None
        if table is not None and np.all(table["n"] == first):
            at += dtype.itemsize * count
            if name == "face":
                faces = table["i"].astype(np.int64).tolist()
            continue
        rows, size_count, size_index = [], np.dtype(count_type).itemsize, np.dtype(index_type).itemsize
        for _ in range(count):
            n = int(np.frombuffer(body, dtype=count_type, count=1, offset=at)[0]); at += size_count
            rows.append(np.frombuffer(body, dtype=index_type, count=n, offset=at).tolist()); at += n * size_index
        if name == "face":
            faces = rows
    return vertices, faces


def read_mesh(path):
    ext = os.path.splitext(path)[1].lower()
    return {".obj": read_obj, ".off": read_off, ".ply": read_ply}[ext](path)


# --- Blender's measures.

def blender_mesh(name, vertices, faces):
    """A Blender mesh as the file has it, degenerate faces included (Blender keeps what from_pydata gets)."""
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(vertices.tolist(), [], [list(f) for f in faces])
    return mesh


def vertex_normals(mesh):
    normals = np.empty(len(mesh.vertices) * 3)
    mesh.vertex_normals.foreach_get("vector", normals)
    return normals.reshape(-1, 3)


def ray_cast_visible(vertices, faces, toward_viewer, eye=None):
    """Per vertex on a face: nothing is hit by a ray from it towards the viewer (or, given an eye,
    by the segment from it to the eye)."""
    tree = BVHTree.FromPolygons(vertices.tolist(), [list(f) for f in faces], epsilon=0.0)
    offset = RAY_OFFSET * float(np.max(vertices.max(axis=0) - vertices.min(axis=0)))
    on_face = np.zeros(len(vertices), dtype=bool)
    on_face[[v for f in faces for v in f]] = True
    visible = np.zeros(len(vertices), dtype=bool)
    for v in np.flatnonzero(on_face):
        if eye is None:
            direction, reach = Vector(toward_viewer), None
        else:
            to_eye = eye - vertices[v]
            direction, reach = Vector(to_eye / np.linalg.norm(to_eye)), float(np.linalg.norm(to_eye))
        origin = Vector(vertices[v]) + offset * direction
        hit = tree.ray_cast(origin, direction) if reach is None else tree.ray_cast(origin, direction, reach)
        visible[v] = hit[0] is None
    return visible, on_face


def with_area(vertices, faces):
    """The faces whose corners do not lie on a line (to 1e-10 of the longest edge, squared)."""
    corners = np.asarray([list(f)[:3] for f in faces], dtype=np.int64).reshape(-1, 3)
    a, b, c = (vertices[corners[:, k]] for k in range(3))
    cross = np.linalg.norm(np.cross(b - a, c - a), axis=1)
    longest = np.max([np.sum((b - a) ** 2, axis=1), np.sum((c - b) ** 2, axis=1), np.sum((a - c) ** 2, axis=1)], axis=0)
    return [faces[k] for k in np.flatnonzero(cross > 1e-10 * longest)]


def independent(input_path, relief_path, view, eye=None):
    vertices, faces = read_mesh(input_path)
    relief_vertices, relief_faces = read_mesh(relief_path)
    assert relief_vertices.shape == vertices.shape, "the relief has other vertices than its input"
    toward_viewer = -np.asarray(view, dtype=np.float64) / np.linalg.norm(view)
    # Both are measured on the relief's triangles (the file's polygons fanned from their first
    # corner, as rilievo reads and writes them): Blender's normal of a quad that is not flat is not
    # its two triangles' (3.4 degrees apart on average over Suzanne's), and a ray through it hits
    # or misses depending on the diagonal.
    visible, on_face = ray_cast_visible(vertices, relief_faces, toward_viewer, eye)
    relief_visible, _ = ray_cast_visible(relief_vertices, relief_faces, toward_viewer, eye)
    # A face whose corners lie on a line gets the normal +z of the file's axes in Blender, whatever
    # the geometry; the report's definition lets it add nothing, so it is left out here too.
    source_faces, shown_faces = with_area(vertices, relief_faces), with_area(relief_vertices, relief_faces)
    dropped = (len(relief_faces) - len(source_faces), len(relief_faces) - len(shown_faces))
    if dropped != (0, 0):
        print(f"      {os.path.basename(input_path)}: {dropped[0]} faces of the input and {dropped[1]} of the relief "
              "have no area and are left out of the normals")
    source = blender_mesh("input", vertices, source_faces)
    relief = blender_mesh("relief", relief_vertices, shown_faces)
    n_in, n_out = vertex_normals(source), vertex_normals(relief)
    bpy.data.meshes.remove(source)
    bpy.data.meshes.remove(relief)
    counted = visible & on_face
    # As in the report, a vertex with no face of any area has no normal and no angle.
    angled = counted.copy()
    for kept in (source_faces, shown_faces):
        has = np.zeros(len(vertices), dtype=bool)
        has[[v for f in kept for v in f]] = True
        angled &= has
    cosine = np.clip(np.einsum("ij,ij->i", n_in[angled], n_out[angled]), -1.0, 1.0)
    return {"mna_deg": float(np.degrees(np.arccos(cosine)).mean()),
            "front_visible_kept": float(np.mean(relief_visible[counted])),
            "front_visible": int(counted.sum())}


def run_cli(cli, mesh, view, workdir, extra):
    tag = os.path.splitext(os.path.basename(mesh))[0]
    relief, report = os.path.join(workdir, tag + "_relief.obj"), os.path.join(workdir, tag + ".json")
    command = [cli, mesh, relief, "--quiet", "--frame", "input", "--report", report,
               "--view", *map(str, view), *extra]
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(command)} failed: {done.stderr.strip()}")
    with open(report) as file:
        return relief, json.load(file)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cli", required=True)
    parser.add_argument("--shapes", required=True)
    parser.add_argument("--meshes", help="../shared/meshes: its meshes too, when the folder exists")
    parser.add_argument("--views", help="tests/data/shared_views.json")
    parser.add_argument("--only", nargs="*", help="mesh names to keep")
    parser.add_argument("--alpha", type=float, nargs="*", default=[0.35])
    parser.add_argument("--eye-distance", type=float, help="seen from an eye this many diagonals away on the view")
    parser.add_argument("--extra", nargs=argparse.REMAINDER, default=[], help="more CLI options")
    args = parser.parse_args()

    passed = failed = 0
    with tempfile.TemporaryDirectory() as workdir:
        cases = []
        for shape in ("blob", "figure", "skeleton"):
            path = os.path.join(workdir, shape + ".obj")
            subprocess.run([args.shapes, shape, path, "--subdivisions", "3"], check=True, capture_output=True)
            cases.append((shape + " (generated)", path, [0, 0, -1]))
        if args.meshes and os.path.isdir(args.meshes):
            with open(args.views) as file:
                views = json.load(file)
            for kind in ("single_part", "multi_part", "hard_surface"):
                for name, view in views[kind].items():
                    path = os.path.join(args.meshes, name)
                    if os.path.exists(path):
                        cases.append((name, path, view))
                    else:
                        print(f"skip  {name}: {path} not found")
        else:
            print(f"skip  the shared meshes: {args.meshes or 'no folder given'} absent, only generated meshes measured")
        for name, path, view in cases:
            if args.only and not any(o in name for o in args.only):
                continue
            eye, seen_from = None, []
            if args.eye_distance:
                vertices = read_mesh(path)[0]
                centre, diagonal = 0.5 * (vertices.min(0) + vertices.max(0)), np.linalg.norm(np.ptp(vertices, axis=0))
                # A little off the view through the centre: an eye in a model's plane of symmetry
                # sees the edges on that plane edge-on, where either answer of a ray cast is right.
                direction = np.asarray(view, dtype=float) / np.linalg.norm(view)
                aside = np.cross(direction, (0.31, 0.87, 0.38))
                eye = centre - args.eye_distance * diagonal * direction + 0.1 * diagonal * aside / np.linalg.norm(aside)
                seen_from = ["--eye", *map(repr, eye.tolist())]
            for alpha in args.alpha:
                relief, report = run_cli(args.cli, path, view, workdir, ["--alpha", str(alpha), *seen_from, *args.extra])
                assert (report["frame"]["projection"] == "perspective") == (eye is not None)
                ours = independent(path, relief, view, eye)
                q = report["quality"]
                mna_gap = q["mna_deg"] - ours["mna_deg"]
                kept_gap = q["front_visible_kept"] - ours["front_visible_kept"]
                ok = abs(mna_gap) <= MNA_TOLERANCE_DEG and abs(kept_gap) <= KEPT_TOLERANCE
                passed, failed = passed + ok, failed + (not ok)
                print(f"{'ok   ' if ok else 'FAIL '} {name} α={alpha}: mNA report {q['mna_deg']:.2f}° Blender "
                      f"{ours['mna_deg']:.2f}° ({mna_gap:+.2f}); front_visible_kept report "
                      f"{q['front_visible_kept']:.4f} ray casts {ours['front_visible_kept']:.4f} ({kept_gap:+.4f}); "
                      f"{ours['front_visible']} front-visible vertices", flush=True)
    print(f"{passed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
