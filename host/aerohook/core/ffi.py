"""Access to the compiled C core and small numpy <-> C helpers shared by the wrappers."""
from __future__ import annotations

import numpy as np

try:
    from ._core import ffi, lib  # type: ignore[import-not-found]
except ImportError as exc:  # pragma: no cover - only when the package was not built
    raise ImportError(
        f"aerohook.core._core (the compiled shared_c core) cannot be loaded ({exc}): install the package with "
        "`pip install .` (or `make setup` / `make ext` in a checkout), which builds it through cffi"
    ) from exc

__all__ = ["ffi", "lib", "f64", "dptr", "check"]


class CoreError(RuntimeError):
    """A shared_c function returned a negative ah_status_t."""


_STATUS = {
    lib.AH_ERR_ARG: "bad argument",
    lib.AH_ERR_NOT_PD: "matrix not positive definite",
    lib.AH_ERR_SINGULAR: "singular or degenerate input",
    lib.AH_ERR_NONFINITE: "NaN or Inf in the input",
    lib.AH_ERR_RANGE: "value out of range",
}


def f64(x, shape: tuple[int, ...] | None = None, name: str = "array") -> np.ndarray:
    """A C-contiguous float64 copy of ``x``, checked against ``shape`` when given."""
    a = np.array(x, dtype=np.float64, order="C", copy=True)
    if shape is not None and a.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {a.shape}")
    return a


def dptr(a: np.ndarray):
    """``double *`` into a C-contiguous float64 array (no copy; keep ``a`` alive)."""
    if a.dtype != np.float64 or not a.flags["C_CONTIGUOUS"]:
        raise TypeError("dptr needs a C-contiguous float64 array")
    return ffi.cast("double *", ffi.from_buffer(a))


def check(status: int, what: str) -> int:
    """Raise CoreError for a negative status; return it otherwise."""
    if status < 0:
        raise CoreError(f"{what}: {_STATUS.get(status, 'error')} (status {status})")
    return status
