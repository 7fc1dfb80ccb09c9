"""The intrinsic Delaunay Laplacian (_rilievo.intrinsic_laplacian) against the robust-laplacian
package (Sharp & Crane's own implementation of the tufted cover, on geometry-central) as the
oracle, on the meshes it is for: needles, fans, non-manifold edges and fins, seams split, random
soups, and the hard-surface meshes of ../shared/meshes when they are there.

Where four vertices lie on one circle the Delaunay triangulation is not unique: both diagonals
give the same cotangent weights but not the same lumped areas. The stiffness is compared
everywhere; the mass is compared vertex by vertex on meshes without such quads, and by its total
(the surface's area, which no flip changes) on all.
"""
import os
import sys

import numpy as np
import pytest
import robust_laplacian
import scipy.sparse

if os.environ.get("RILIEVO_MODULE_DIR"):
    sys.path.insert(0, os.environ["RILIEVO_MODULE_DIR"])
    import _rilievo  # noqa: E402
else:
    from rilievo import _rilievo  # noqa: E402

from shapes import bumps  # noqa: E402

SHARED = os.path.join(os.path.dirname(__file__), "..", "..", "..", "shared", "meshes")


def ours(vertices, faces):
    result = _rilievo.intrinsic_laplacian(vertices, faces)
    data, rows, starts = result["stiffness"]
    n = len(vertices)
    return scipy.sparse.csc_matrix((data, rows, starts), shape=(n, n)), result["mass"], result


def compare(vertices, faces, mass_by_vertex=True):
    stiffness, mass, result = ours(vertices, faces)
    oracle_stiffness, oracle_mass = robust_laplacian.mesh_laplacian(vertices, faces)
    oracle_mass = oracle_mass.diagonal()
    scale = abs(oracle_stiffness).max()
    assert abs(stiffness - oracle_stiffness).max() <= 1e-7 * scale
    assert mass.sum() == pytest.approx(oracle_mass.sum(), rel=1e-10)
    if mass_by_vertex:
        np.testing.assert_allclose(mass, oracle_mass, rtol=1e-9, atol=1e-12 * oracle_mass.max())
    return stiffness, mass, result


def compact(vertices, faces):
    """The vertices the faces use, in their order (the oracle gives the others a row of its own)."""
    used = np.unique(faces)
    renumbered = -np.ones(len(vertices), dtype=np.int64)
    renumbered[used] = np.arange(len(used))
    return vertices[used], renumbered[faces]


def random_soup(seed, vertex_count=40, face_count=120):
    """Triangles on random vertices: edges of three and more faces, fins, inconsistent orientation."""
    random = np.random.default_rng(seed)
    vertices = random.normal(size=(vertex_count, 3))
    faces = np.array([random.choice(vertex_count, 3, replace=False) for _ in range(face_count)])
    return compact(vertices, faces)


def fanned_cylinder(sides=24, rings=3):
    """A CAD export's cylinder: long side strips and each cap one vertex fanning to its rim (needles)."""
    angle = np.linspace(0, 2 * np.pi, sides, endpoint=False)
    rim = np.column_stack([np.cos(angle), np.sin(angle)])
    vertices = [np.column_stack([rim, np.full(sides, z)]) for z in np.linspace(0, 4, rings + 1)]
    vertices = np.vstack(vertices)
    faces = []
    for r in range(rings):
        for i in range(sides):
            a, b = r * sides + i, r * sides + (i + 1) % sides
            faces += [(a, b, b + sides), (a, b + sides, a + sides)]
    top = (rings) * sides
    for i in range(1, sides - 1):  # the caps as fans from their first vertex
        faces += [(0, i + 1, i), (top, top + i, top + i + 1)]
    return vertices, np.array(faces)


def split_at_seam(cells=12):
    """A wavy sheet cut along a UV seam: the vertices down its middle twice, one copy per side."""
    x, y = np.meshgrid(np.linspace(0, 1, cells + 1), np.linspace(0, 1, cells + 1))
    vertices = np.column_stack([x.ravel(), y.ravel(), 0.1 * np.sin(5 * x.ravel()) * np.cos(3 * y.ravel())])
    seam = cells // 2
    copies = {}
    faces = []
    for j in range(cells):
        for i in range(cells):
            a = j * (cells + 1) + i
            quad = [a, a + 1, a + cells + 2, a + cells + 1]
            if i >= seam:  # right of the seam: its column of vertices as copies
                quad = [copies.setdefault(v, len(vertices) + len(copies)) if v % (cells + 1) == seam else v for v in quad]
            faces += [(quad[0], quad[1], quad[2]), (quad[0], quad[2], quad[3])]
    extra = np.array([vertices[v] for v, _ in sorted(copies.items(), key=lambda item: item[1])])
    return np.vstack([vertices, extra]), np.array(faces)


def test_one_right_triangle_is_its_cotangent_laplacian():
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=float)
    stiffness, mass, result = compare(vertices, np.array([[0, 1, 2]]))
    np.testing.assert_allclose(stiffness.toarray(), [[1, -0.5, -0.5], [-0.5, 0.5, 0], [-0.5, 0, 0.5]], atol=1e-12)
    assert result["flips"] == 0


def test_a_needle_pair_is_flipped_and_its_weights_are_non_negative():
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0.5, 1e-7, 0], [0.5, -1, 0]], dtype=float)
    stiffness, _, result = compare(vertices, np.array([[0, 1, 2], [0, 3, 1]]))
    assert result["flips"] >= 1 and result["mollified"] > 0
    off = stiffness - scipy.sparse.diags(stiffness.diagonal())
    assert off.max() <= 1e-6


def test_a_fin_of_three_faces_on_one_edge():
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0.5, 1, 0], [0.5, -0.5, 0.8], [0.5, -0.5, -0.8]], dtype=float)
    compare(vertices, np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4]]))


@pytest.mark.parametrize("seed", range(6))
def test_random_non_manifold_soups(seed):
    vertices, faces = random_soup(seed)
    stiffness, _, _ = compare(vertices, faces)
    np.testing.assert_allclose(np.asarray(stiffness.sum(axis=1)).ravel(), 0, atol=1e-9 * abs(stiffness).max())


def test_a_fanned_cylinder_and_a_seam_split_sheet():
    compare(*fanned_cylinder(), mass_by_vertex=False)  # its rim's quads are cocircular
    compare(*split_at_seam(), mass_by_vertex=False)  # so are the sheet's squares


def test_orientation_and_face_order_do_not_change_it():
    vertices, faces = bumps(12)
    random = np.random.default_rng(3)
    jittered = vertices + random.normal(scale=0.01, size=vertices.shape)
    stiffness, mass, _ = compare(jittered, faces)
    flipped = faces.copy()
    flipped[::3] = flipped[::3, ::-1]
    shuffled = flipped[random.permutation(len(flipped))]
    other_stiffness, other_mass, _ = ours(jittered, shuffled)
    assert abs(stiffness - other_stiffness).max() <= 1e-9 * abs(stiffness).max()
    np.testing.assert_allclose(other_mass, mass, rtol=1e-9)


def test_bad_input_is_refused():
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=float)
    with pytest.raises(ValueError):
        _rilievo.intrinsic_laplacian(vertices, np.array([[0, 1, 3]]))
    with pytest.raises(ValueError):
        _rilievo.intrinsic_laplacian(vertices, np.array([[0, 1, 2]]), mollify_factor=0.0)
    with pytest.raises(ValueError):
        _rilievo.intrinsic_laplacian(np.array([[0, 0, 0], [np.nan, 0, 0], [0, 1, 0]]), np.array([[0, 1, 2]]))


@pytest.mark.parametrize("name", ["BoomBox.obj", "Lantern.obj", "ToyCar.obj", "suzanne.obj"])
def test_shared_hard_surface_meshes(name):
    path = os.path.join(SHARED, name)
    if not os.path.exists(path):
        pytest.skip(f"{path} is not here (../shared/meshes is not part of a clone)")
    vertices, faces = compact(*_rilievo.read_mesh(path))
    compare(vertices, faces, mass_by_vertex=False)
