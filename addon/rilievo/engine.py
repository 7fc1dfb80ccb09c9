"""Finds the engine module: the one bundled beside the add-on (the legacy zip, for Blender 3.4–4.1),
or the `rilievo` wheel Blender installed with the extension (4.2+, the manifest's `wheels`).

`engine` is the module, or None with `ENGINE_ERROR` saying why; every operator reports that
instead of the add-on failing to register.
"""
engine = None
ENGINE_ERROR = ""

try:
    from . import _rilievo as engine  # the legacy zip carries the module in the package
except ImportError as bundled_error:
    try:
        from rilievo import _rilievo as engine  # the extension: Blender's site-packages for its wheels
    except ImportError as wheel_error:
        ENGINE_ERROR = (f"Rilievo's engine module could not be loaded: {wheel_error} "
                        f"(bundled with the add-on: {bundled_error})")
