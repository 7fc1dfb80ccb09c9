"""The _rilievo module's contract: NumPy in and out, the CLI's errors as ValueError, the kept
factorization, and the GIL released while the engine works.

RILIEVO_MODULE_DIR=build/addon/rilievo python -m pytest tests/python
"""
import os
import sys
import threading

import numpy as np
import pytest

sys.path.insert(0, os.environ["RILIEVO_MODULE_DIR"])
import _rilievo  # noqa: E402


def bumps(cells=40):
    """A closed-ish test shape: a bumpy height field over a flat back, as one triangle mesh."""
    x, y = np.meshgrid(np.linspace(-1, 1, cells + 1), np.linspace(-1, 1, cells + 1))
    z = 0.3 * np.exp(-4 * (x ** 2 + y ** 2)) + 0.05 * np.sin(6 * x) * np.cos(5 * y)
    top = np.column_stack([x.ravel(), y.ravel(), z.ravel()])
    bottom = top * [1, 1, 0] - [0, 0, 0.2]
    vertices = np.vstack([top, bottom])
    n = top.shape[0]
    faces = []
    for j in range(cells):
        for i in range(cells):
            a = j * (cells + 1) + i
            b, c, d = a + 1, a + cells + 1, a + cells + 2
            faces += [(a, b, d), (a, d, c), (n + a, n + d, n + b), (n + a, n + c, n + d)]
    return vertices, np.array(faces, dtype=np.int64)


def test_relief_arrays_and_report():
    vertices, faces = bumps()
    relief = _rilievo.make_relief(vertices, faces, alpha=0.5)
    assert relief["vertices"].shape == vertices.shape and relief["vertices"].dtype == np.float64
    assert relief["located"].shape == vertices.shape
    assert relief["depth"].shape == (len(vertices),)
    assert np.allclose(relief["vertices"][:, 2], relief["depth"])
    for name in ("back", "attaching", "connection"):
        assert relief["handles"][name].dtype == np.int32
    report = relief["report"]
    assert report["input"]["vertices"] == len(vertices)
    assert report["params"]["alpha"] == 0.5
    assert report["quality"]["front_cut"] == 0.0


def test_faces_as_int32_and_handles_given():
    vertices, faces = bumps(20)
    first = _rilievo.make_relief(vertices, faces.astype(np.int32))
    attaching = first["handles"]["attaching"].tolist()[:1] + [0]
    second = _rilievo.make_relief(vertices, faces, {"attaching": attaching})
    assert sorted(second["handles"]["attaching"].tolist()) == sorted(attaching)
    assert np.allclose(second["vertices"][attaching, 2], 0.0, atol=1e-9)


@pytest.mark.parametrize("change, message", [
    ({"alpha": 2.0}, "alpha must be in (0, 1]"),
    ({"t": -1.0}, "t must be in [0, 1]"),
    ({"grid": 0}, "grid N must be in [1, 1000]"),
    ({"view": (0, 0, 0)}, "view vector must be finite and non-zero"),
    ({"method": "magic"}, "unknown method 'magic'"),
    ({"colour": 1}, "unknown parameter 'colour'"),
])
def test_bad_parameters_raise_value_error_with_the_cli_message(change, message):
    vertices, faces = bumps(10)
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)").replace("[", r"\[").replace("]", r"\]")):
        _rilievo.make_relief(vertices, faces, **change)


def test_bad_meshes_raise_value_error():
    vertices, faces = bumps(10)
    broken = vertices.copy()
    broken[3, 1] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        _rilievo.make_relief(broken, faces)
    with pytest.raises(ValueError, match="shape"):
        _rilievo.make_relief(vertices[:, :2], faces)
    with pytest.raises(ValueError, match="does not exist"):
        _rilievo.make_relief(vertices, faces + len(vertices))
    with pytest.raises(ValueError, match="no faces"):
        _rilievo.make_relief(vertices, np.zeros((0, 3), dtype=np.int64))
    with pytest.raises(ValueError, match="does not exist"):
        _rilievo.make_relief(vertices, faces, {"attaching": [len(vertices)]})


def test_solver_resolves_beta_like_a_fresh_run():
    vertices, faces = bumps(30)
    solver = _rilievo.ReliefSolver(vertices, faces)
    factored = solver.factorizations
    again = solver.resolve_beta(3.0)
    fresh = _rilievo.make_relief(vertices, faces, beta=3.0)
    assert np.allclose(again["depth"], fresh["depth"], atol=1e-9)
    assert solver.factorizations <= factored + again["report"]["solve"]["guard_rounds"]


def test_solver_resolves_alpha_with_the_same_handles():
    vertices, faces = bumps(30)
    solver = _rilievo.ReliefSolver(vertices, faces)
    handles = {name: ids.tolist() for name, ids in solver.relief()["handles"].items()}
    flatter = solver.resolve_alpha(0.25)
    fresh = _rilievo.make_relief(vertices, faces, handles, alpha=0.25)
    assert np.allclose(flatter["depth"], fresh["depth"], atol=1e-9)
    with pytest.raises(ValueError, match="alpha"):
        solver.resolve_alpha(1.5)


def test_the_gil_is_released_while_the_engine_works():
    vertices, faces = bumps(120)
    ticks = 0
    done = threading.Event()

    def count():
        nonlocal ticks
        while not done.is_set():
            ticks += 1

    counter = threading.Thread(target=count)
    counter.start()
    before = ticks
    _rilievo.make_relief(vertices, faces)
    during = ticks - before
    done.set()
    counter.join()
    assert during > 1000, "the other thread could not run while the engine worked"
