"""Test meshes made with NumPy alone, for the module's tests and the installed wheel's."""
import numpy as np


def bumps(cells=40, shift=0.0):
    """A bumpy height field over a flat back, as one triangle mesh: 2 (cells + 1)² vertices."""
    x, y = np.meshgrid(np.linspace(-1, 1, cells + 1), np.linspace(-1, 1, cells + 1))
    z = 0.3 * np.exp(-4 * (x ** 2 + y ** 2)) + 0.05 * np.sin(6 * x + shift) * np.cos(5 * y)
    top = np.column_stack([x.ravel(), y.ravel(), z.ravel()])
    vertices = np.vstack([top, top * [1, 1, 0] - [0, 0, 0.2]])
    n = top.shape[0]
    faces = []
    for j in range(cells):
        for i in range(cells):
            a = j * (cells + 1) + i
            b, c, d = a + 1, a + cells + 1, a + cells + 2
            faces += [(a, b, d), (a, d, c), (n + a, n + d, n + b), (n + a, n + c, n + d)]
    return vertices, np.array(faces, dtype=np.int64)


def two_parts(cells):
    """Two bump fields side by side: a model of two parts."""
    vertices, faces = bumps(cells)
    return np.vstack([vertices - [1.2, 0, 0], vertices + [1.2, 0, 0]]), np.vstack([faces, faces + len(vertices)])
