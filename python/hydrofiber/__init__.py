"""hydrofiber: elastic fibers settling in Stokes flow — Python over libhydrofiber's C API.

A thin layer (ctypes, numpy) over the shared library: every number comes from
the C library, nothing is computed twice. Start with::

    import hydrofiber as hf
    mob = hf.Mobility("multipole", radius=0.5, viscosity=1/3.141592653589793, order=3)
    M = mob.matrix(x)                        # x: (M, 3) float64 bead centres -> (3M, 3M)
    res = hf.run_scene("S1.scene", t_end=300, dt_out=10)   # dict of numpy arrays + "stats"

Classes: :class:`Mobility`, :class:`System` (potentials: :class:`Fene`,
:class:`Harmonic`, :class:`Bending`, :class:`ConstantForce`,
:class:`ContactRepulsion`; a Python force callback), :class:`Stepper` (step,
integrate with a Python observer), :class:`Scene`; errors: :class:`Error` and a
subclass per status code. ``library_path`` is the shared library in use,
``scenes_dir()`` the installed scene files (S1–S4). See docs/consumers/python.md.
"""
from __future__ import annotations

import os
from typing import Optional, Tuple

from . import _lib
from ._handle import live_handles
from .errors import (DimensionError, DomainError, Error, FileError, InvalidArgumentError,
                     LapackError, NoConvergenceError, NotSupportedError, NumericError,
                     OutOfMemoryError, OutputExistsError, OutputTooLargeError, ParseError, StepError, UndefinedError,
                     UserStopError, VersionError, error_class)
from .mobility import MODELS, Mobility
from .scene import Scene, read_observables, read_run_record, run_scene
from .stepper import STEPPERS, Integration, Stepper, StopReason
from .system import Bending, ConstantForce, ContactRepulsion, Fene, Harmonic, Potential, System

#: Path of the shared library this package uses.
library_path: str = _lib.path

#: Version of the loaded C library, "MAJOR.MINOR.PATCH".
__version__: str = _lib.lib.hf_version_string().decode()


def version() -> Tuple[int, int, int]:
    """(major, minor, patch) of the loaded C library."""
    import ctypes
    a, b, c = ctypes.c_int(), ctypes.c_int(), ctypes.c_int()
    _lib.lib.hf_version(ctypes.byref(a), ctypes.byref(b), ctypes.byref(c))
    return a.value, b.value, c.value


def strerror(code: int) -> str:
    """The library's English description of a status code."""
    return _lib.strerror(int(code))


def scenes_dir() -> Optional[str]:
    """Folder of the scene files S1–S4 installed with the library
    (``<prefix>/share/hydrofiber/scenes``), or None when not found."""
    try:
        from . import _libpath
        d = _libpath.scenes_dir()
    except ImportError:
        d = os.path.join(os.path.dirname(os.path.dirname(library_path)), "share", "hydrofiber", "scenes")
    return d if d and os.path.isdir(d) else None


__all__ = [
    "Mobility", "MODELS", "System", "Potential", "Fene", "Harmonic", "Bending", "ConstantForce",
    "ContactRepulsion", "Stepper", "STEPPERS", "StopReason", "Integration", "Scene", "run_scene",
    "read_observables", "read_run_record", "Error", "InvalidArgumentError",
    "OutOfMemoryError", "DimensionError", "NotSupportedError", "NumericError",
    "NoConvergenceError", "StepError", "UserStopError", "LapackError", "VersionError",
    "DomainError", "UndefinedError", "FileError", "ParseError", "OutputExistsError", "OutputTooLargeError",
    "error_class", "library_path", "version", "strerror", "scenes_dir", "live_handles",
]
