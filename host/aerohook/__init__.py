"""aerohook — flight stack of an unmanned aerial manipulator.

The numerical core is the portable C99 library in shared_c/, compiled into
``aerohook._core`` by cffi at install time; the modules here wrap it with numpy.
"""
from __future__ import annotations

__version__ = "0.1.0"

from . import params, rotation  # noqa: E402,F401  (public sub-modules)

__all__ = ["params", "rotation", "__version__"]
