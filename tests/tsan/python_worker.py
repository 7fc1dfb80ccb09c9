"""A relief solved from a Python worker thread with the GIL released, the way the Blender add-on
runs it, while the main thread keeps running Python: scripts/tsan.sh runs this with the module
built under ThreadSanitizer (and its runtime preloaded into Python). Exits non-zero on a wrong
result; ThreadSanitizer's own reports fail the script that runs it.

RILIEVO_MODULE_DIR=build/tsan/addon/rilievo python3 tests/tsan/python_worker.py
"""
import os
import sys
import threading

import numpy as np

sys.path.insert(0, os.environ["RILIEVO_MODULE_DIR"])
import _rilievo  # noqa: E402


def sphere(rings=200, segments=300):
    """A bumpy UV sphere: enough vertices for every parallel loop of the engine."""
    theta, phi = np.meshgrid(np.linspace(0.05, np.pi - 0.05, rings), np.linspace(0, 2 * np.pi, segments, endpoint=False))
    radius = 1.0 + 0.05 * np.sin(7 * theta) * np.cos(5 * phi)
    points = np.column_stack([(radius * np.sin(theta) * np.cos(phi)).ravel(),
                              (radius * np.sin(theta) * np.sin(phi)).ravel(),
                              (radius * np.cos(theta)).ravel()])
    index = np.arange(rings * segments).reshape(segments, rings)
    a, b = index[:, :-1], index[:, 1:]
    c, d = np.roll(a, -1, axis=0), np.roll(b, -1, axis=0)
    faces = np.concatenate([np.stack([a, c, b], -1).reshape(-1, 3), np.stack([b, c, d], -1).reshape(-1, 3)])
    return points, faces.astype(np.int64)


def main():
    vertices, faces = sphere()
    heard, results = [], {}
    cancel = threading.Event()

    def work():
        results["relief"] = _rilievo.make_relief(vertices, faces, progress=lambda stage, seconds: heard.append(stage),
                                                 cancel=cancel)
        solver = _rilievo.ReliefSolver(vertices, faces, progress=lambda stage, seconds: heard.append(stage))
        results["resolved"] = solver.resolve_alpha(0.3, progress=lambda stage, seconds: heard.append(stage))

    worker = threading.Thread(target=work)
    worker.start()
    spins = 0
    while worker.is_alive():  # the main thread runs Python all along, as Blender's UI does
        spins += sum(range(100))
        worker.join(0.001)
    relief = results["relief"]
    assert np.isfinite(relief["vertices"]).all() and relief["report"]["quality"]["front_cut"] == 0.0
    assert np.isfinite(results["resolved"]["vertices"]).all()
    assert heard.count("solve") >= 4, heard
    assert spins > 0
    print(f"python_worker: {len(vertices)} vertices solved on a worker thread, {len(heard)} stage events heard")


main()
