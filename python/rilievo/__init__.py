"""Rilievo: turn a 3D model into a high relief attached to a background plane.

A relief of a triangle mesh, from NumPy arrays::

    import rilievo
    vertices, faces = rilievo.read_mesh("model.obj")
    relief = rilievo.make_relief(vertices, faces, alpha=0.4, view=(0, 0, -1))
    rilievo.write_mesh("relief.obj", relief["vertices"], faces)

``ReliefSolver`` keeps the factorizations for new α, β or edited handles without factoring
again (``memory_bytes`` says what it holds); ``estimate`` says what a run would need before it
starts; ``make_printable`` gives the relief at an exact depth and size in millimetres, fused with
a base plate into one closed solid, and a 16-bit height map. Bad input raises ValueError (with
the message the ``rilievo`` command prints), memory that runs out MemoryError and a failed stage
RuntimeError, each naming the stage; ``progress=`` hears each stage (and, taking ``step=`` and
``fraction=``, a long stage's steps) and ``cancel=`` (a threading.Event) stops a run at the next of
those, raising ``Cancelled``. The ``rilievo`` command,
installed with this package, is the same engine on files.
"""
from importlib import metadata as _metadata

from ._rilievo import (
    Cancelled,
    ReliefSolver,
    estimate,
    make_printable,
    make_relief,
    parameters,
    read_height_map,
    read_mesh,
    write_height_map,
    write_mesh,
    write_solid,
)
from ._cli import cli_path

try:
    __version__ = _metadata.version("rilievo")
except _metadata.PackageNotFoundError:  # the package's folder put on sys.path by hand
    __version__ = "unknown"

__all__ = [
    "Cancelled",
    "ReliefSolver",
    "cli_path",
    "estimate",
    "make_printable",
    "make_relief",
    "parameters",
    "read_height_map",
    "read_mesh",
    "write_height_map",
    "write_mesh",
    "write_solid",
]
