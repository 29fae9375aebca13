"""aerohook — flight stack of an unmanned aerial manipulator.

The numerical core is the portable C99 library in shared_c/, compiled into
``aerohook.core._core`` by cffi at install time; the modules here wrap it with numpy.
Importing the package loads nothing heavy: sub-modules (``aerohook.params``,
``aerohook.rotation``, ...) are imported on first use.
"""
from __future__ import annotations

import importlib

__version__ = "0.1.0"

__all__ = ["params", "rotation", "__version__"]


def __getattr__(name: str) -> object:  # PEP 562: ``aerohook.params`` without importing numpy up front
    if name in ("params", "rotation"):
        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module 'aerohook' has no attribute {name!r}")
