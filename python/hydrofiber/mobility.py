"""Mobility evaluators: bead velocities from bead forces (mobility.h)."""
from __future__ import annotations

import ctypes
import math
from typing import Any, Optional

import numpy as np

from . import _lib
from ._arrays import as_input, as_real
from ._handle import Handle
from .errors import make_error

__all__ = ["Mobility", "MODELS"]

#: Model names accepted by :class:`Mobility` (``"rpy"`` is an alias of ``"rp"``).
MODELS = ("rp", "rpy", "free", "multipole")


class Mobility(Handle):
    """A mobility evaluator (``hf_mobility``): U = M(x) F for torque-free spheres.

    Args:
        model: ``"rp"`` (Rotne–Prager–Yamakawa with its overlap form),
            ``"free"`` (free draining, M = I/(6 pi eta a)) or ``"multipole"``
            (multipole expansion of order ``order`` with the two-body
            lubrication correction).
        radius: bead radius a > 0 (default 0.5, the paper's d = 1).
        viscosity: fluid viscosity eta > 0 (default 1/pi, the paper's units).
        order: multipole order L, 1..16 (``"multipole"`` only; ignored otherwise).
        lubrication: the lubrication correction on or off (``"multipole"`` only).
        lubrication_tolerance: tolerance of the lubrication cut-off, 0 < tol < 1
            (``"multipole"`` only; None keeps the library's default 1e-6).

    Raises:
        hydrofiber.InvalidArgumentError: unknown model, bad radius, viscosity or order.

    Positions ``x`` are (M, 3) float64 arrays of bead centres; results are new
    arrays (never views of C memory). Each evaluator owns work buffers: use one
    per thread (calls release the GIL, so separate evaluators run in parallel).
    """

    _kind = "mobility"

    def __init__(self, model: str, radius: float = 0.5, viscosity: float = 1.0 / math.pi,
                 order: int = 3, lubrication: bool = True,
                 lubrication_tolerance: Optional[float] = None) -> None:
        self._ptr = None
        if not isinstance(model, str):
            raise ValueError(f"model must be a string, one of {MODELS}, got {model!r}")
        radius = as_real(radius, "radius")
        viscosity = as_real(viscosity, "viscosity")
        rc, ptr, msg = _lib.create(_lib.lib.hf_mobility_create_ex, model.encode(), radius, viscosity)
        if rc != 0:
            raise make_error(rc, msg or f"cannot create mobility {model!r}")
        self._own(ptr)
        if self.name == "multipole":
            if isinstance(order, bool) or not isinstance(order, (int, np.integer)):
                self.close()
                raise ValueError(f"order must be an integer, got {order!r}")
            try:
                self._check(_lib.lib.hf_mobility_set_order(self._h, int(order)), "order")
                self._check(_lib.lib.hf_mobility_set_lubrication(self._h, 1 if lubrication else 0))
                if lubrication_tolerance is not None:
                    self.set_lubrication_tolerance(lubrication_tolerance)
            except BaseException:
                self.close()
                raise

    @classmethod
    def _wrap(cls, ptr: int) -> "Mobility":
        """An owning wrapper of a handle made by another C function (scene.py)."""
        m = cls.__new__(cls)
        m._own(ptr)
        return m

    def __repr__(self) -> str:
        if self.closed:
            return "<hydrofiber.Mobility closed>"
        extra = f", order={self.order}, lubrication={self.lubrication}" if self.order else ""
        return f"<hydrofiber.Mobility {self.name!r}{extra}>"

    @property
    def name(self) -> str:
        """Canonical model name ("rp", "free", "multipole")."""
        return _lib.lib.hf_mobility_name(self._h).decode()

    @property
    def order(self) -> int:
        """Multipole order L; 0 for models without one."""
        return int(_lib.lib.hf_mobility_order(self._h))

    @property
    def lubrication(self) -> bool:
        """True when the lubrication correction is on (multipole only)."""
        return bool(_lib.lib.hf_mobility_lubrication(self._h))

    @property
    def lubrication_cutoff(self) -> float:
        """Centre distance, in radii, beyond which no lubrication correction is applied (0 if off)."""
        return float(_lib.lib.hf_mobility_lubrication_cutoff(self._h))

    @property
    def lubrication_achieved_tolerance(self) -> float:
        """The tolerance the lubrication correction achieves (never above the
        set one); 0 when it is off or the model is not "multipole"."""
        return float(_lib.lib.hf_mobility_lubrication_achieved_tolerance(self._h))

    @property
    def num_evaluations(self) -> int:
        """Number of evaluations (apply or matrix) since creation."""
        return int(_lib.lib.hf_mobility_num_evaluations(self._h))

    def set_order(self, order: int) -> None:
        """Set the multipole order L (1..16); raises NotSupportedError for other models."""
        if isinstance(order, bool) or not isinstance(order, (int, np.integer)):
            raise ValueError(f"order must be an integer, got {order!r}")
        self._check(_lib.lib.hf_mobility_set_order(self._h, int(order)), "order")

    def set_lubrication(self, on: bool) -> None:
        """Switch the lubrication correction on or off (multipole only)."""
        self._check(_lib.lib.hf_mobility_set_lubrication(self._h, 1 if on else 0))

    def set_lubrication_tolerance(self, tol: float) -> None:
        """Tolerance of the lubrication cut-off, 0 < tol < 1 (multipole only)."""
        self._check(_lib.lib.hf_mobility_set_lubrication_tolerance(self._h, as_real(tol, "tol")))

    def set_solver(self, solver: str) -> None:
        """How a "multipole" evaluator solves its system: "dense", "iterative"
        (matrix-free, for clouds; docs/matrix-free.md) or "auto" (the default:
        dense up to 256 beads). Accepted and ignored by the other models."""
        if not isinstance(solver, str):
            raise ValueError(f"solver must be a string, one of auto, dense, iterative, got {solver!r}")
        self._check(_lib.lib.hf_mobility_set_solver(self._h, solver.encode()), "solver")

    def solver(self, n: int) -> str:
        """The path ("dense" or "iterative") an apply of n beads takes; "" for other models."""
        return _lib.lib.hf_mobility_solver(self._h, int(n)).decode()

    @property
    def solver_iterations(self) -> int:
        """Krylov iterations of the last iterative solve (0 if none)."""
        return int(_lib.lib.hf_mobility_solver_iterations(self._h))

    @property
    def solver_tolerance(self) -> float:
        """The iterative path's accuracy against the dense one (relative); 0 for other models."""
        return float(_lib.lib.hf_mobility_solver_tolerance(self._h))

    def set_solver_tolerance(self, tol: float) -> None:
        """Set that accuracy, 1e-14 <= tol <= 1e-2 (default 1e-6): the Krylov
        residual and the fast multipole far field follow it."""
        self._check(_lib.lib.hf_mobility_set_solver_tolerance(self._h, as_real(tol, "tol")), "solver tolerance")

    @property
    def far_field_order(self) -> int:
        """Expansion order of the fast multipole far field of the last iterative
        apply (0: every pair exactly, or no iterative apply yet)."""
        return int(_lib.lib.hf_mobility_far_field_order(self._h))

    @property
    def threads(self) -> int:
        """Threads of the matrix-free pair loops (1 by default)."""
        return int(_lib.lib.hf_mobility_threads(self._h))

    def set_threads(self, threads: int) -> None:
        """Threads of the matrix-free pair loops, 1..256; the results are the
        same bits for any count."""
        if isinstance(threads, bool) or not isinstance(threads, (int, np.integer)):
            raise ValueError(f"threads must be an integer, got {threads!r}")
        self._check(_lib.lib.hf_mobility_set_threads(self._h, int(threads)), "threads")

    def apply(self, x: Any, f: Any) -> np.ndarray:
        """Velocities of torque-free beads, u = M(x) f.

        Args:
            x: (M, 3) float64 bead centres.
            f: (M, 3) float64 forces on the beads.
        Returns:
            (M, 3) float64 velocities (a new array).
        Raises:
            ValueError: wrong shape, dtype, layout or non-finite values.
            hydrofiber.DomainError: a configuration the model excludes
                (e.g. overlapping spheres under "multipole").
        """
        x = as_input(x, "x")
        f = as_input(f, "f", rows=x.shape[0])
        u = np.empty_like(x)
        self._check(_lib.lib.hf_mobility_apply(self._h, x.shape[0], _lib.dptr(x), _lib.dptr(f),
                                               _lib.dptr(u)))
        return u

    def matrix(self, x: Any) -> np.ndarray:
        """Dense (3M, 3M) translational mobility of torque-free beads.

        Entry (3i+a, 3j+b) is velocity component a of bead i per unit force
        component b on bead j (rows and columns bead by bead, x, y, z), exactly
        as ``hf_mobility_matrix`` and ``hydrofiber mobility`` give it.
        """
        x = as_input(x, "x")
        n = x.shape[0]
        mat = np.empty((3 * n, 3 * n))
        self._check(_lib.lib.hf_mobility_matrix(self._h, n, _lib.dptr(x), _lib.dptr(mat)))
        return mat

    def grand_matrix(self, x: Any) -> np.ndarray:
        """Dense (6M, 6M) grand mobility, bead by bead: rows (U_i, Omega_i)
        against columns (F_i, T_i). Raises NotSupportedError for "rp"."""
        x = as_input(x, "x")
        n = x.shape[0]
        mat = np.empty((6 * n, 6 * n))
        self._check(_lib.lib.hf_mobility_grand_matrix(self._h, n, _lib.dptr(x), _lib.dptr(mat)))
        return mat
