"""Fiber systems, their potentials, forces and observables (system.h, potential.h, observables.h)."""
from __future__ import annotations

import ctypes
import math
from dataclasses import dataclass
from typing import Any, Callable, Optional, Sequence, Tuple

import numpy as np

from . import _lib
from ._arrays import as_input, as_real
from ._handle import Handle
from .errors import Error, make_error

__all__ = ["System", "ForceFn", "Potential", "Fene", "Harmonic", "Bending", "ConstantForce",
           "ContactRepulsion"]

#: A Python force callback: ``fn(t, x, f)`` with x the (M, 3) bead centres
#: (read-only) and f the (M, 3) forces to ADD to (writable; valid during the
#: call only). Return None or 0 to go on, > 0 to ask for a smaller step, < 0 to stop.
ForceFn = Callable[[float, np.ndarray, np.ndarray], Optional[int]]


class Pending:
    """The first exception raised by a Python callback during one C call."""

    __slots__ = ("exc",)

    def __init__(self) -> None:
        self.exc: Optional[BaseException] = None

    def raise_if_any(self, status: int = 0, cause: Optional[Error] = None) -> None:
        exc, self.exc = self.exc, None
        if exc is not None:
            raise exc.with_traceback(exc.__traceback__) from cause


def guarded(pending: Pending, fail: int, body: Callable[..., int]) -> Callable[..., int]:
    """A ctypes trampoline around ``body``: ctypes holds the GIL while it runs.
    The first exception is kept in ``pending`` (re-raised by the Python call
    that led here) and makes the C side stop with ``fail``; no later callback runs."""
    def trampoline(*args: Any) -> int:
        if pending.exc is not None:
            return fail
        try:
            return body(*args)
        except BaseException as e:  # KeyboardInterrupt too: nothing may escape into C
            pending.exc = e
            return fail
    return trampoline


def callback_result(value: Any, what: str) -> int:
    """A callback's return value as the C int (None -> 0)."""
    if value is None:
        return 0
    if isinstance(value, (bool, np.bool_)):
        return int(value)
    if isinstance(value, (int, np.integer)):
        return max(-1, min(1, int(value)))  # the sign is what the C API reads
    raise TypeError(f"{what} must return None or an int, got {value!r}")


@dataclass(frozen=True)
class Potential:
    """Base of the potential descriptions that :meth:`System.add` puts in a system."""

    def _add(self, system: "System") -> int:  # pragma: no cover - abstract
        raise NotImplementedError


@dataclass(frozen=True)
class Fene(Potential):
    """Finite-extensible stretching of every bond, U = -(1/2) k delta^2 sum ln[1 - ((l-l0)/delta)^2].

    Attributes: k (force/length, >= 0), l0 (rest length > 0), delta (window half-width, 0 < delta <= l0).
    """
    k: float
    l0: float
    delta: float

    def _add(self, system: "System") -> int:
        return _lib.lib.hf_system_add_fene(system._h, as_real(self.k, "k"), as_real(self.l0, "l0"),
                                           as_real(self.delta, "delta"))


@dataclass(frozen=True)
class Harmonic(Potential):
    """Harmonic stretching of every bond, U = (k/2) sum (l - l0)^2 (k >= 0, l0 > 0)."""
    k: float
    l0: float

    def _add(self, system: "System") -> int:
        return _lib.lib.hf_system_add_harmonic(system._h, as_real(self.k, "k"), as_real(self.l0, "l0"))


@dataclass(frozen=True)
class Bending(Potential):
    """Bending of every interior bead, U = (A/(2 l0)) sum beta_n^2 (A >= 0 energy·length, l0 > 0)."""
    A: float
    l0: float

    def _add(self, system: "System") -> int:
        return _lib.lib.hf_system_add_bending(system._h, as_real(self.A, "A"), as_real(self.l0, "l0"))


@dataclass(frozen=True)
class ConstantForce(Potential):
    """A constant force on every bead, e.g. gravity (0, 0, -m g)."""
    force: Tuple[float, float, float]

    def _add(self, system: "System") -> int:
        f = as_input(self.force, "force", rows=3, cols=0)
        return _lib.lib.hf_system_add_constant_force(system._h, _lib.dptr(f))


@dataclass(frozen=True)
class ContactRepulsion(Potential):
    """Repulsion between beads of different fibers, U = F0 lambda sum exp(-(r - 2a)/lambda).

    Attributes: force F0 >= 0 (force at contact), range lambda > 0 (length).
    """
    force: float
    range: float

    def _add(self, system: "System") -> int:
        return _lib.lib.hf_system_add_contact_repulsion(system._h, as_real(self.force, "force"),
                                                        as_real(self.range, "range"))


class System(Handle):
    """A fiber system (``hf_system``): beads grouped into fibers, bead radius,
    viscosity, potentials and an optional Python force callback.

    Args:
        radius: bead radius a > 0 (default 0.5: the paper's d = 2a = 1).
        viscosity: fluid viscosity eta > 0 (default 1/pi: the paper's pi eta = 1).

    Arrays returned (positions, forces, observables) are copies: they stay
    valid whatever happens to the system afterwards. Fibers and beads are
    numbered from 0, as in the C API. A system must not be used by two threads
    at once; separate systems are independent.
    """

    _kind = "system"

    def __init__(self, radius: float = 0.5, viscosity: float = 1.0 / math.pi) -> None:
        self._ptr = None
        self._init_common()
        rc, ptr, msg = _lib.create(_lib.lib.hf_system_create_ex)
        if rc != 0:
            raise make_error(rc, msg or "cannot create a system")
        self._own(ptr)
        try:
            self.radius = radius
            self.viscosity = viscosity
        except BaseException:
            self.close()
            raise

    def _init_common(self) -> None:
        self._pending = Pending()
        self._force_fn: Optional[ForceFn] = None
        self._force_c = None  # keeps the ctypes trampoline alive while C holds it
        import weakref
        self._users: "weakref.WeakSet[Any]" = weakref.WeakSet()  # steppers using this system

    @classmethod
    def _wrap(cls, ptr: int) -> "System":
        """An owning wrapper of a handle made by another C function (scene.py)."""
        s = cls.__new__(cls)
        s._init_common()
        s._own(ptr)
        return s

    def close(self) -> None:
        """Destroy the system, after the steppers that use it (they are closed first)."""
        for st in list(getattr(self, "_users", ())):
            st.close()
        super().close()

    def __repr__(self) -> str:
        if self.closed:
            return "<hydrofiber.System closed>"
        return f"<hydrofiber.System {self.num_fibers} fibers, {self.num_beads} beads>"

    # ---- parameters ----
    @property
    def radius(self) -> float:
        """Bead radius a (length)."""
        return float(_lib.lib.hf_system_radius(self._h))

    @radius.setter
    def radius(self, value: float) -> None:
        self._check(_lib.lib.hf_system_set_radius(self._h, as_real(value, "radius")), "radius")

    @property
    def viscosity(self) -> float:
        """Fluid viscosity eta."""
        return float(_lib.lib.hf_system_viscosity(self._h))

    @viscosity.setter
    def viscosity(self, value: float) -> None:
        self._check(_lib.lib.hf_system_set_viscosity(self._h, as_real(value, "viscosity")), "viscosity")

    # ---- beads and fibers ----
    @property
    def num_beads(self) -> int:
        """Number of beads M."""
        return int(_lib.lib.hf_system_num_beads(self._h))

    @property
    def num_fibers(self) -> int:
        """Number of fibers."""
        return int(_lib.lib.hf_system_num_fibers(self._h))

    def add_fiber(self, x: Any) -> int:
        """Append a fiber with the given (N, 3) bead centres; returns its index."""
        x = as_input(x, "x")
        self._check(_lib.lib.hf_system_add_fiber(self._h, x.shape[0], _lib.dptr(x)))
        return self.num_fibers - 1

    def add_straight_fiber(self, centre: Sequence[float], theta: float, phi: float, nbeads: int,
                           bond_length: float) -> int:
        """Append a straight fiber of ``nbeads`` beads ``bond_length`` apart,
        centred at ``centre``, its end-to-end vector at polar angle ``theta``
        from +z and azimuth ``phi`` from +x (radians); returns its index."""
        c = as_input(centre, "centre", rows=3, cols=0)
        if isinstance(nbeads, bool) or not isinstance(nbeads, (int, np.integer)) or nbeads < 1:
            raise ValueError(f"nbeads must be an integer >= 1, got {nbeads!r}")
        self._check(_lib.lib.hf_system_add_straight_fiber(
            self._h, _lib.dptr(c), as_real(theta, "theta"), as_real(phi, "phi"), int(nbeads),
            as_real(bond_length, "bond_length")))
        return self.num_fibers - 1

    def fiber_range(self, k: int) -> Tuple[int, int]:
        """(first bead, bead count) of fiber k."""
        first, count = ctypes.c_size_t(), ctypes.c_size_t()
        self._check(_lib.lib.hf_system_fiber_range(self._h, _index(k, "k"), ctypes.byref(first),
                                                   ctypes.byref(count)))
        return first.value, count.value

    @property
    def positions(self) -> np.ndarray:
        """Bead centres, a new (M, 3) float64 array (a copy: it does not follow
        later changes of the system). Assign an (M, 3) array to move the beads
        (the system's steppers are reset, as after any change of its potentials
        or force callback)."""
        n = self.num_beads
        p = _lib.lib.hf_system_positions(self._h)
        if n == 0 or not p:
            return np.empty((0, 3))
        return np.ctypeslib.as_array(p, shape=(n, 3)).copy()

    @positions.setter
    def positions(self, x: Any) -> None:
        x = as_input(x, "positions", rows=self.num_beads)
        self._check(_lib.lib.hf_system_set_positions(self._h, _lib.dptr(x)))
        self._changed()

    def _changed(self) -> None:
        """Reset the steppers of this system: they cache stages of the old
        positions and forces (stepper.h asks for hf_stepper_reset)."""
        for st in list(self._users):
            if not st.closed:
                st.reset()

    # ---- potentials ----
    def add(self, potential: Potential) -> "System":
        """Append a potential (Fene, Harmonic, Bending, ConstantForce,
        ContactRepulsion) to the system's list; returns the system."""
        if not isinstance(potential, Potential):
            raise ValueError(f"not a hydrofiber potential: {potential!r}")
        self._check(potential._add(self), type(potential).__name__)
        self._changed()
        return self

    def add_fene(self, k: float, l0: float, delta: float) -> None:
        """Append finite-extensible stretching (see :class:`Fene`)."""
        self.add(Fene(k, l0, delta))

    def add_harmonic(self, k: float, l0: float) -> None:
        """Append harmonic stretching (see :class:`Harmonic`)."""
        self.add(Harmonic(k, l0))

    def add_bending(self, A: float, l0: float) -> None:
        """Append bending (see :class:`Bending`)."""
        self.add(Bending(A, l0))

    def add_constant_force(self, force: Sequence[float]) -> None:
        """Append a constant force on every bead (see :class:`ConstantForce`)."""
        self.add(ConstantForce(tuple(force)))

    def add_contact_repulsion(self, force: float, range: float) -> None:
        """Append the short-range repulsion between fibers (see :class:`ContactRepulsion`)."""
        self.add(ContactRepulsion(force, range))

    @property
    def num_potentials(self) -> int:
        """Number of potentials in the system's list."""
        return int(_lib.lib.hf_system_num_potentials(self._h))

    def clear_potentials(self) -> None:
        """Remove all potentials."""
        self._check(_lib.lib.hf_system_clear_potentials(self._h))
        self._changed()

    # ---- the force callback ----
    @property
    def force_fn(self) -> Optional[ForceFn]:
        """The Python force callback, or None. See :data:`ForceFn`.

        Set it to a callable ``fn(t, x, f)`` (x read-only, add into f), or to
        None to remove it. An exception raised inside it stops the C call that
        evaluated the forces and is re-raised from that call (``forces()``,
        ``Stepper.step()``, ``Stepper.integrate()``) with its own type.
        """
        return self._force_fn

    @force_fn.setter
    def force_fn(self, fn: Optional[ForceFn]) -> None:
        if fn is None:
            self._check(_lib.lib.hf_system_set_force_fn(self._h, _lib.FORCE_FN(), None))
            self._force_fn = self._force_c = None
            self._changed()
            return
        if not callable(fn):
            raise ValueError(f"force_fn must be callable or None, got {fn!r}")
        def body(t: float, n: int, xp: Any, fp: Any, _ud: Any) -> int:
            x = np.ctypeslib.as_array(xp, shape=(n, 3))
            x.flags.writeable = False
            f = np.ctypeslib.as_array(fp, shape=(n, 3))
            return callback_result(fn(t, x, f), "force_fn")

        trampoline = guarded(self._pending, -1, body)
        c = _lib.FORCE_FN(trampoline)
        self._check(_lib.lib.hf_system_set_force_fn(self._h, c, None))
        self._force_fn, self._force_c = fn, c
        self._changed()

    def _after_call(self, status: int, context: str = "") -> None:
        """Raise a callback's exception, else the C failure, after a C call."""
        if self._pending.exc is not None:
            self._pending.raise_if_any(status, self._fail(status, context) if status else None)
        self._check(status, context)

    # ---- forces, energy, Jacobian ----
    def _x_or_own(self, x: Any) -> Tuple[Any, Optional[np.ndarray]]:
        if x is None:
            return None, None
        arr = as_input(x, "x", rows=self.num_beads)
        return _lib.dptr(arr), arr

    def forces(self, t: float = 0.0, x: Any = None) -> np.ndarray:
        """Total forces, (M, 3), of all potentials and the callback at time t
        and positions x (None: the system's own)."""
        xp, _keep = self._x_or_own(x)
        f = np.empty((self.num_beads, 3))
        self._after_call(_lib.lib.hf_system_forces(self._h, as_real(t, "t"), xp, _lib.dptr(f)))
        return f

    def energy(self, x: Any = None) -> float:
        """Elastic and external potential energy at x (None: own positions); the callback adds none."""
        xp, _keep = self._x_or_own(x)
        e = ctypes.c_double()
        self._check(_lib.lib.hf_system_energy(self._h, xp, ctypes.byref(e)))
        return e.value

    def force_jacobian(self, x: Any = None) -> np.ndarray:
        """Analytic Jacobian dF/dx of the potentials' forces, (3M, 3M) (the callback is not included)."""
        xp, _keep = self._x_or_own(x)
        n = self.num_beads
        J = np.empty((3 * n, 3 * n))
        self._check(_lib.lib.hf_system_force_jacobian(self._h, xp, _lib.dptr(J)))
        return J

    def force_jvp(self, v: Any, x: Any = None) -> np.ndarray:
        """Jacobian-vector product (dF/dx) v for an (M, 3) direction v, without forming J."""
        xp, _keep = self._x_or_own(x)
        v = as_input(v, "v", rows=self.num_beads)
        out = np.empty_like(v)
        self._check(_lib.lib.hf_system_force_jvp(self._h, xp, _lib.dptr(v), _lib.dptr(out)))
        return out

    # ---- observables (docs/model.md §6): angles in radians ----
    def _vec3(self, fn: Any, k: int) -> np.ndarray:
        out = np.empty(3)
        self._check_plain(fn(self._h, _index(k, "k"), _lib.dptr(out)))
        return out

    def _check_plain(self, status: int) -> None:
        # observables record no message on the system: describe the code
        if status != 0:
            raise make_error(status, _lib.strerror(status))

    def fiber_centre(self, k: int) -> np.ndarray:
        """Centre (mean of the bead centres) of fiber k, shape (3,)."""
        return self._vec3(_lib.lib.hf_fiber_centre, k)

    def fiber_end_to_end(self, k: int) -> np.ndarray:
        """End-to-end vector r_N - r_1 of fiber k, shape (3,)."""
        return self._vec3(_lib.lib.hf_fiber_end_to_end, k)

    def fiber_angles(self, k: int) -> Tuple[float, float]:
        """(theta, phi) of fiber k in radians; UndefinedError for a one-bead fiber."""
        th, ph = ctypes.c_double(), ctypes.c_double()
        self._check_plain(_lib.lib.hf_fiber_angles(self._h, _index(k, "k"), ctypes.byref(th),
                                                   ctypes.byref(ph)))
        return th.value, ph.value

    def fiber_theta_tilde(self, k: int) -> float:
        """Projected angle theta~ of fiber k in the xz plane, in [0, pi) radians."""
        tt = ctypes.c_double()
        self._check_plain(_lib.lib.hf_fiber_theta_tilde(self._h, _index(k, "k"), ctypes.byref(tt)))
        return tt.value

    def pair_separation(self, i: int, j: int) -> Tuple[float, float, float]:
        """(dH, dZ, dtheta) of fibers i and j: horizontal and vertical centre
        distances and theta_i - theta_j (radians)."""
        a, b, c = ctypes.c_double(), ctypes.c_double(), ctypes.c_double()
        self._check_plain(_lib.lib.hf_pair_separation(self._h, _index(i, "i"), _index(j, "j"),
                                                      ctypes.byref(a), ctypes.byref(b), ctypes.byref(c)))
        return a.value, b.value, c.value

    def pair_end_distance(self, i: int, j: int) -> float:
        """Closest distance between the end beads of fibers i and j."""
        d = ctypes.c_double()
        self._check_plain(_lib.lib.hf_pair_end_distance(self._h, _index(i, "i"), _index(j, "j"),
                                                        ctypes.byref(d)))
        return d.value

    def pair_aligned_residuals(self, i: int, j: int) -> np.ndarray:
        """The four residuals of the paper's aligned configuration, shape (4,)."""
        r = np.empty(4)
        self._check_plain(_lib.lib.hf_pair_aligned_residuals(self._h, _index(i, "i"), _index(j, "j"),
                                                             _lib.dptr(r)))
        return r


def _index(k: Any, name: str) -> int:
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 0:
        raise ValueError(f"{name} must be an integer >= 0, got {k!r}")
    return int(k)


