"""Time steppers and the integration driver (stepper.h)."""
from __future__ import annotations

import ctypes
import enum
import os
from typing import Any, Callable, Dict, NamedTuple, Optional

from . import _lib
from ._arrays import as_count, as_real
from ._handle import Handle
from .errors import make_error
from .mobility import Mobility
from .system import Pending, System, callback_result, guarded

__all__ = ["Stepper", "StopReason", "Integration", "ObserverFn", "STEPPERS"]

#: Stepper names accepted by :class:`Stepper`.
STEPPERS = ("euler", "rk4", "dopri5", "ros34pw2")

#: An observer: ``fn(system, t, k)`` called at the output times t = k dt_out
#: (and at the stop). ``system`` is the integrated :class:`System`, its
#: positions at time t. Return None/0 to go on, > 0 to stop the run cleanly
#: (stop reason OBSERVER), < 0 to stop it with UserStopError.
ObserverFn = Callable[[System, float, int], Optional[int]]


class StopReason(enum.IntEnum):
    """Why :meth:`Stepper.integrate` returned (``hf_stop_reason``)."""
    NONE = 0       #: not stopped yet / failure
    T_END = 1      #: reached t_end
    EVENT = 2      #: the closest end-bead distance reached the stop distance
    OBSERVER = 3   #: the observer returned > 0
    GAP_FLOOR = 4  #: a surface gap between non-bonded beads fell below the gap floor


class Integration(NamedTuple):
    """Result of :meth:`Stepper.integrate`: the time reached and why it stopped."""
    t: float
    stop_reason: StopReason


class Stepper(Handle):
    """A time stepper (``hf_stepper``) moving ``system``'s beads with the
    velocities ``mobility`` gives for the system's forces.

    Args:
        name: "euler", "rk4" (fixed step), "dopri5" or "ros34pw2" (adaptive).
        system, mobility: the objects it moves and uses; the stepper keeps
            references to both, and closing the system closes the stepper first.
        dt: fixed step, or first trial step of adaptive steppers (0 = automatic).
        rtol, atol: tolerances of adaptive steppers (both or neither).
        dt_min, dt_max: step limits (dt_max 0 = none; both or neither).
        max_steps: trial steps allowed for one accepted step (0 = unlimited).
        stop_end_distance: stop when two fibers' end beads come this close (0 = off).
        dense_output: interpolate output times (adaptive steppers; default on).
        gap_floor: stop when a surface gap between non-bonded beads falls below it.
        mobility_reuse: reuse the mobility matrix between steps (ros34pw2; default on).
    None leaves the library's default.
    """

    _kind = "stepper"

    def __init__(self, name: str, system: System, mobility: Mobility, *,
                 dt: Optional[float] = None, rtol: Optional[float] = None,
                 atol: Optional[float] = None, dt_min: Optional[float] = None,
                 dt_max: Optional[float] = None, max_steps: Optional[int] = None,
                 stop_end_distance: Optional[float] = None, dense_output: Optional[bool] = None,
                 gap_floor: Optional[float] = None, mobility_reuse: Optional[bool] = None) -> None:
        self._ptr = None
        if not isinstance(system, System) or not isinstance(mobility, Mobility):
            raise ValueError("Stepper(name, system, mobility): system must be a hydrofiber.System "
                             "and mobility a hydrofiber.Mobility")
        if not isinstance(name, str):
            raise ValueError(f"name must be a string, one of {STEPPERS}, got {name!r}")
        rc, ptr, msg = _lib.create(_lib.lib.hf_stepper_create_ex, name.encode(), system._h, mobility._h)
        if rc != 0:
            raise make_error(rc, msg or f"cannot create stepper {name!r}")
        self._attach(ptr, system, mobility)
        try:
            if dt is not None:
                self.set_dt(dt)
            if (rtol is None) != (atol is None):
                raise ValueError("give rtol and atol together")
            if rtol is not None:
                self.set_tolerances(rtol, atol)
            if (dt_min is None) != (dt_max is None):
                raise ValueError("give dt_min and dt_max together")
            if dt_min is not None:
                self.set_dt_limits(dt_min, dt_max)
            if max_steps is not None:
                self.set_max_steps(max_steps)
            if stop_end_distance is not None:
                self.stop_end_distance = stop_end_distance
            if dense_output is not None:
                self.dense_output = dense_output
            if gap_floor is not None:
                self.gap_floor = gap_floor
            if mobility_reuse is not None:
                self.mobility_reuse = mobility_reuse
        except BaseException:
            self.close()
            raise

    def _attach(self, ptr: int, system: System, mobility: Mobility) -> None:
        self.system, self.mobility = system, mobility
        self._pending = Pending()
        self._own(ptr)
        system._users.add(self)

    def close(self) -> None:
        """Destroy the C stepper now (before its system and mobility; idempotent)."""
        system = getattr(self, "system", None)
        if system is not None:
            system._users.discard(self)
        super().close()

    @classmethod
    def _wrap(cls, ptr: int, system: System, mobility: Mobility) -> "Stepper":
        """An owning wrapper of a handle made by another C function (scene.py)."""
        st = cls.__new__(cls)
        st._attach(ptr, system, mobility)
        return st

    def __repr__(self) -> str:
        if self.closed:
            return "<hydrofiber.Stepper closed>"
        return f"<hydrofiber.Stepper {self.name!r} order {self.order}>"

    # ---- description and settings ----
    @property
    def name(self) -> str:
        """Stepper name."""
        return _lib.lib.hf_stepper_name(self._h).decode()

    @property
    def order(self) -> int:
        """Order of accuracy of the propagated solution."""
        return int(_lib.lib.hf_stepper_order(self._h))

    @property
    def is_adaptive(self) -> bool:
        """True when the stepper controls its step size."""
        return bool(_lib.lib.hf_stepper_is_adaptive(self._h))

    def set_dt(self, dt: float) -> None:
        """Fixed step (fixed-step steppers) or first trial step (adaptive; 0 = automatic)."""
        self._check(_lib.lib.hf_stepper_set_dt(self._h, as_real(dt, "dt")), "dt")

    def set_tolerances(self, rtol: float, atol: float) -> None:
        """Relative and absolute tolerances of adaptive steppers (>= 0, not both 0)."""
        self._check(_lib.lib.hf_stepper_set_tolerances(self._h, as_real(rtol, "rtol"),
                                                       as_real(atol, "atol")), "tolerances")

    def set_dt_limits(self, dt_min: float, dt_max: float) -> None:
        """Smallest allowed step (below it: StepError) and largest (0 = none)."""
        self._check(_lib.lib.hf_stepper_set_dt_limits(self._h, as_real(dt_min, "dt_min"),
                                                      as_real(dt_max, "dt_max")), "dt limits")

    def set_max_steps(self, max_steps: int) -> None:
        """Trial steps allowed for one accepted step (0 = unlimited)."""
        self._check(_lib.lib.hf_stepper_set_max_steps(self._h, as_count(max_steps, "max_steps")))

    @property
    def stop_end_distance(self) -> float:
        """Write-only in the C API: the value last set from Python (0 = off)."""
        return getattr(self, "_stop_dend", 0.0)

    @stop_end_distance.setter
    def stop_end_distance(self, dend: float) -> None:
        d = as_real(dend, "stop_end_distance")
        self._check(_lib.lib.hf_stepper_set_stop_end_distance(self._h, d), "stop_end_distance")
        self._stop_dend = d

    @property
    def dense_output(self) -> bool:
        """Dense output of integrate() (adaptive steppers)."""
        return bool(_lib.lib.hf_stepper_dense_output(self._h))

    @dense_output.setter
    def dense_output(self, on: bool) -> None:
        self._check(_lib.lib.hf_stepper_set_dense_output(self._h, 1 if on else 0), "dense_output")

    @property
    def gap_floor(self) -> float:
        """The gap floor (length; 0 = off)."""
        return float(_lib.lib.hf_stepper_gap_floor(self._h))

    @gap_floor.setter
    def gap_floor(self, value: float) -> None:
        self._check(_lib.lib.hf_stepper_set_gap_floor(self._h, as_real(value, "gap_floor")), "gap_floor")

    @property
    def mobility_reuse(self) -> bool:
        """Mobility reuse policy of implicit steppers (ros34pw2)."""
        return bool(_lib.lib.hf_stepper_mobility_reuse(self._h))

    @mobility_reuse.setter
    def mobility_reuse(self, on: bool) -> None:
        self._check(_lib.lib.hf_stepper_set_mobility_reuse(self._h, 1 if on else 0), "mobility_reuse")

    # ---- running ----
    def _after_call(self, status: int, context: str) -> None:
        err = self._fail(status, context) if status else None
        for pending in (self._pending, self.system._pending):
            if pending.exc is not None:
                pending.raise_if_any(status, err)
        if err is not None:
            raise err

    def reset(self) -> None:
        """Forget the step-size history and cached stages (after outside changes)."""
        self._check(_lib.lib.hf_stepper_reset(self._h))

    def step(self, t: float, t_max: float) -> float:
        """Take one accepted step from t, not beyond t_max; returns the new time.
        On failure the system and the time are unchanged."""
        tt = ctypes.c_double(as_real(t, "t"))
        rc = _lib.lib.hf_stepper_step(self._h, ctypes.byref(tt), as_real(t_max, "t_max"))
        self._after_call(rc, "step")
        return tt.value

    def integrate(self, t: float, t_end: float, dt_out: float = 0.0,
                  observer: Optional[ObserverFn] = None) -> Integration:
        """Integrate from t to t_end, calling ``observer(system, t, k)`` at the
        output times k dt_out (dt_out <= 0: only the start and the stop).

        Returns an :class:`Integration` (time reached, stop reason). On failure
        the exception (a hydrofiber.Error, or the exception a callback raised)
        has the attribute ``t``: the time of the last accepted state, which the
        system holds.
        """
        tt = ctypes.c_double(as_real(t, "t"))
        t_end, dt_out = as_real(t_end, "t_end"), as_real(dt_out, "dt_out")
        obs_c = _lib.OBSERVER_FN()
        if observer is not None:
            if not callable(observer):
                raise ValueError(f"observer must be callable or None, got {observer!r}")
            obs_c = _lib.OBSERVER_FN(self._observer_trampoline(observer))
        rc = _lib.lib.hf_stepper_integrate(self._h, ctypes.byref(tt), t_end, dt_out, obs_c, None)
        try:
            self._after_call(rc, "integrate")
        except BaseException as e:
            try:
                e.t = tt.value
            except (AttributeError, TypeError):
                pass
            raise
        return Integration(tt.value, self.stop_reason)

    def _observer_trampoline(self, observer: ObserverFn) -> Callable[..., int]:
        system = self.system
        return guarded(self._pending, -1,
                       lambda _sys, t, k, _ud: callback_result(observer(system, t, k), "observer"))

    @property
    def stop_reason(self) -> StopReason:
        """Why the last integrate() returned."""
        return StopReason(_lib.lib.hf_stepper_stop_reason(self._h))

    def gap_stop(self) -> Optional[Dict[str, Any]]:
        """The bead pair that stopped the last integrate() at the gap floor
        (keys bead_i, bead_j from 0, gap, t, message), or None."""
        i, j = ctypes.c_size_t(), ctypes.c_size_t()
        gap, ts, msg = ctypes.c_double(), ctypes.c_double(), ctypes.c_char_p()
        rc = _lib.lib.hf_stepper_gap_stop(self._h, ctypes.byref(i), ctypes.byref(j), ctypes.byref(gap),
                                          ctypes.byref(ts), ctypes.byref(msg))
        if rc != 0:
            return None
        return {"bead_i": i.value, "bead_j": j.value, "gap": gap.value, "t": ts.value,
                "message": (msg.value or b"").decode()}

    # ---- statistics ----
    def stats(self) -> Dict[str, Any]:
        """Counters since creation or reset, named as in run.txt: steps,
        rejected, force_evals, mobility_evals, mobility_matrices,
        mobility_reuses, jacobian_evals, linear_solves, and last_dt."""
        L, h = _lib.lib, self._h
        return {
            "steps": int(L.hf_stepper_num_steps(h)), "rejected": int(L.hf_stepper_num_rejected(h)),
            "force_evals": int(L.hf_stepper_num_force_evals(h)),
            "mobility_evals": int(L.hf_stepper_num_mobility_evals(h)),
            "mobility_matrices": int(L.hf_stepper_num_mobility_matrices(h)),
            "mobility_reuses": int(L.hf_stepper_num_mobility_reuses(h)),
            "jacobian_evals": int(L.hf_stepper_num_jacobian_evals(h)),
            "linear_solves": int(L.hf_stepper_num_linear_solves(h)),
            "last_dt": float(L.hf_stepper_last_dt(h)),
        }

    @property
    def num_steps(self) -> int:
        """Accepted steps since creation or reset."""
        return int(_lib.lib.hf_stepper_num_steps(self._h))

    # ---- checkpoints ----
    def save_checkpoint(self, t: float, path: "os.PathLike[str] | str") -> None:
        """Save the whole state at time t to ``path`` (atomically)."""
        self._check(_lib.lib.hf_stepper_save_checkpoint(self._h, as_real(t, "t"), os.fsencode(path)),
                    "save_checkpoint")

    def load_checkpoint(self, path: "os.PathLike[str] | str") -> float:
        """Load a checkpoint into this stepper and its system; returns its time."""
        tt = ctypes.c_double()
        self._check(_lib.lib.hf_stepper_load_checkpoint(self._h, ctypes.byref(tt), os.fsencode(path)),
                    "load_checkpoint")
        return tt.value
