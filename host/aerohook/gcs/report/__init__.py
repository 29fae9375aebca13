"""The flight report: one self-contained HTML page from a .tlog (``aerohook report``)."""
from __future__ import annotations

from .extract import extract
from .page import render

__all__ = ["extract", "render"]
