"""Checks of the arrays handed to C: refused with ValueError before any C call."""
from __future__ import annotations

from typing import Any, Optional

import numpy as np


def as_input(a: Any, name: str, rows: Optional[int] = None, cols: int = 3) -> np.ndarray:
    """Validate an (rows, cols) float64 array for C.

    numpy arrays must already be float64 and C-contiguous (no silent copy or
    conversion); nested Python sequences of numbers are converted. Every entry
    must be finite. ``rows=None`` accepts any number of rows >= 1.
    """
    if isinstance(a, np.ndarray):
        if a.dtype != np.float64:
            raise ValueError(f"{name} must have dtype float64, got {a.dtype}")
        if not a.flags.c_contiguous:
            raise ValueError(f"{name} must be C-contiguous (use numpy.ascontiguousarray)")
        arr = a
    else:
        try:
            arr = np.array(a, dtype=np.float64)
        except (TypeError, ValueError) as e:
            raise ValueError(f"{name} must be an array of real numbers: {e}") from None
    want = f"({'M' if rows is None else rows}, {cols})" if cols else f"({rows},)"
    if cols:
        if arr.ndim != 2 or arr.shape[1] != cols or (rows is not None and arr.shape[0] != rows):
            raise ValueError(f"{name} must have shape {want}, got {arr.shape}")
        if arr.shape[0] < 1:
            raise ValueError(f"{name} must have at least one row")
    elif arr.shape != (rows,):
        raise ValueError(f"{name} must have shape {want}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))[0]
        raise ValueError(f"{name} has a non-finite entry at index {tuple(int(i) for i in bad)}")
    return arr


def as_real(v: Any, name: str) -> float:
    """A finite real number (bool refused)."""
    if isinstance(v, (bool, np.bool_)):
        raise ValueError(f"{name} must be a real number, got {v!r}")
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real number, got {v!r}") from None
    if not np.isfinite(f):
        raise ValueError(f"{name} must be finite, got {f}")
    return f


def as_count(v: Any, name: str, minimum: int = 0) -> int:
    """A non-negative integer (no float, no bool)."""
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, np.integer)):
        raise ValueError(f"{name} must be an integer, got {v!r}")
    if v < minimum:
        raise ValueError(f"{name} must be >= {minimum}, got {v}")
    return int(v)
