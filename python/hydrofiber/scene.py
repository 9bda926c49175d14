"""Scenes and runs like ``hydrofiber run`` (scene.h)."""
from __future__ import annotations

import csv
import ctypes
import os
import re
import tempfile
from typing import Any, Callable, Dict, Optional, Tuple, Union

import numpy as np

from . import _lib
from ._handle import Handle
from .errors import Error, OutputExistsError, make_error
from .mobility import Mobility
from .stepper import Stepper, StopReason
from .system import Pending, System, callback_result, guarded

__all__ = ["Scene", "run_scene", "read_observables", "read_run_record", "ProgressFn"]

PathLike = Union[str, "os.PathLike[str]"]

#: A progress callback ``fn(t, t_end)`` called after accepted steps; return a
#: true value to stop the run (UserStopError).
ProgressFn = Callable[[float, float], Optional[int]]

def _value_text(key: str, value: Any) -> str:
    """A Python value as the text of a scene line ``key = value``."""
    if isinstance(value, bool):
        return "on" if value else "off"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        return repr(float(value))  # the shortest decimal that reads back exactly
    if isinstance(value, str):
        return value
    raise ValueError(f"scene key {key!r}: value must be a str, int, float or bool, got {value!r}")


class Scene(Handle):
    """A scene (``hf_scene``): physical parameters, fibers and run settings.

    Args:
        path: a scene file to read (format in docs/guide.md §5), or None for
            the built-in defaults and no fibers.

    Keys are set and read as text, as in a scene file: ``scene["t_end"] = 300``
    or ``scene.set("mobility", "rp")``; ``scene["t_end"]`` gives ``"300"``.
    """

    _kind = "scene"

    def __init__(self, path: Optional[PathLike] = None) -> None:
        self._ptr = None
        rc, ptr, msg = _lib.create(_lib.lib.hf_scene_create_ex)
        if rc != 0:
            raise make_error(rc, msg or "cannot create a scene")
        self._own(ptr)
        self._pending = Pending()
        if path is not None:
            try:
                self.load(path)
            except BaseException:
                self.close()
                raise

    @classmethod
    def from_string(cls, text: str, name: str = "<string>") -> "Scene":
        """A scene read from the text of a scene file (``name`` labels messages)."""
        sc = cls()
        try:
            sc._check(_lib.lib.hf_scene_parse_string(sc._h, text.encode(), name.encode()))
        except BaseException:
            sc.close()
            raise
        return sc

    def load(self, path: PathLike) -> None:
        """Read a scene file: its keys override the current values, its fibers are appended."""
        self._check(_lib.lib.hf_scene_load_file(self._h, os.fsencode(path)))

    def set(self, key: str, value: Any) -> None:
        """Set one key, as the line ``key = value`` of a scene file would."""
        if not isinstance(key, str):
            raise ValueError(f"scene key must be a string, got {key!r}")
        self._check(_lib.lib.hf_scene_set(self._h, key.encode(), _value_text(key, value).encode()))

    def get(self, key: str) -> str:
        """The current value of a key, as it would be written in a scene file."""
        buf = ctypes.create_string_buffer(256)
        self._check(_lib.lib.hf_scene_get(self._h, key.encode(), buf, len(buf)))
        return buf.value.decode()

    __setitem__ = set
    __getitem__ = get

    @property
    def num_fibers(self) -> int:
        """Number of fibers in the scene."""
        return int(_lib.lib.hf_scene_num_fibers(self._h))

    def write(self, path: PathLike) -> None:
        """Write the scene (all keys and fibers) to a scene file."""
        self._check(_lib.lib.hf_scene_write_file(self._h, os.fsencode(path)))

    # ---- building the objects a run uses ----
    def build_system(self) -> System:
        """The system the scene describes (beads, radius, viscosity, potentials)."""
        out = ctypes.c_void_p()
        self._check(_lib.lib.hf_scene_build_system(self._h, ctypes.byref(out)))
        return System._wrap(out.value)

    def build_mobility(self) -> Mobility:
        """The scene's mobility evaluator."""
        out = ctypes.c_void_p()
        self._check(_lib.lib.hf_scene_build_mobility(self._h, ctypes.byref(out)))
        return Mobility._wrap(out.value)

    def build_stepper(self, system: System, mobility: Mobility) -> Stepper:
        """The scene's stepper (tolerances, dt, stop distance) for system and mobility."""
        out = ctypes.c_void_p()
        self._check(_lib.lib.hf_scene_build_stepper(self._h, system._h, mobility._h, ctypes.byref(out)))
        return Stepper._wrap(out.value, system, mobility)

    def build(self) -> Tuple[System, Mobility, Stepper]:
        """(system, mobility, stepper) of the scene, as hydrofiber run makes them."""
        system = self.build_system()
        mobility = self.build_mobility()
        return system, mobility, self.build_stepper(system, mobility)

    # ---- running ----
    def run(self, out: PathLike, progress: Optional[ProgressFn] = None, *,
            resume: bool = False) -> Tuple[float, StopReason]:
        """Run the scene into folder ``out`` (``hf_scene_run``; with resume,
        ``hf_scene_resume``), writing observables.csv, run.txt, final.scene.

        This is the C function as it is: it does not refuse a folder holding a
        previous run (see :func:`run_scene` for the safe entry). Returns
        (time reached, stop reason); raises hydrofiber.Error on failure (the
        files written so far are kept) or the exception ``progress`` raised.
        """
        fn = _lib.lib.hf_scene_resume if resume else _lib.lib.hf_scene_run
        prog_c = _lib.PROGRESS_FN()
        if progress is not None:
            if not callable(progress):
                raise ValueError(f"progress must be callable or None, got {progress!r}")
            trampoline = guarded(self._pending, 1, lambda t, t_end, _ud:
                                 1 if callback_result(progress(t, t_end), "progress") else 0)
            prog_c = _lib.PROGRESS_FN(trampoline)
        t_final, stop = ctypes.c_double(), ctypes.c_int()
        rc = fn(self._h, os.fsencode(out), prog_c, None, ctypes.byref(t_final), ctypes.byref(stop))
        if self._pending.exc is not None:
            self._pending.raise_if_any(rc, self._fail(rc) if rc else None)
        self._check(rc)
        return t_final.value, StopReason(stop.value)


    def run_checked(self, out: PathLike, *, overwrite: bool = False, resume: bool = False,
                    allow_large: bool = False,
                    progress: Optional[ProgressFn] = None) -> Tuple[float, StopReason]:
        """Run the scene into folder ``out`` as ``hydrofiber run`` does
        (``hf_scene_run_checked``): a folder holding a previous run's files is
        refused (:class:`OutputExistsError`, no file changed) unless
        ``overwrite`` (remove them first) or ``resume`` (continue from its
        checkpoint); an invalid initial state is refused (DomainError) and a
        planned output above 1 GB or the free space too (OutputTooLargeError)
        unless ``allow_large``. Returns (time reached, stop reason)."""
        if overwrite and resume:
            raise ValueError("give overwrite=True or resume=True, not both")
        policy = (2 if resume else 1 if overwrite else 0) | (16 if allow_large else 0)
        prog_c = _lib.RUN_PROGRESS_FN()
        if progress is not None:
            if not callable(progress):
                raise ValueError(f"progress must be callable or None, got {progress!r}")
            prog_c = _lib.RUN_PROGRESS_FN(guarded(self._pending, 1, lambda st, _ud: 1 if callback_result(
                progress(st.contents.t, st.contents.t_end), "progress") else 0))
        t_final, stop = ctypes.c_double(), ctypes.c_int()
        rc = _lib.lib.hf_scene_run_checked(self._h, os.fsencode(out), policy, None, prog_c, None,
                                           ctypes.byref(t_final), ctypes.byref(stop))
        if self._pending.exc is not None:
            self._pending.raise_if_any(rc, self._fail(rc) if rc else None)
        if rc == OutputExistsError.code:
            raise OutputExistsError(f"{self._fail(rc).message} (from Python: overwrite=True replaces "
                                    "them, resume=True continues that run)")
        self._check(rc)
        return t_final.value, StopReason(stop.value)


def read_observables(path: PathLike) -> Dict[str, np.ndarray]:
    """The columns of an observables.csv as 1-D float64 arrays, keyed by the
    header's names ("nan" cells, written where a quantity is undefined, become NaN)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        raise make_error(-14, f"{os.fspath(path)}: empty file, no header")
    names = rows[0]
    data = np.array([[float(v) for v in r] for r in rows[1:] if r], dtype=np.float64).reshape(-1, len(names))
    return {n: np.ascontiguousarray(data[:, i]) for i, n in enumerate(names)}


def read_run_record(path: PathLike) -> Dict[str, Any]:
    """The ``key = value`` lines of a run.txt, numbers as int or float, the rest as text."""
    rec: Dict[str, Any] = {}
    with open(path) as f:
        for line in f:
            if line.startswith("#") or "=" not in line:
                continue
            key, _, val = line.partition("=")
            key, val = key.strip(), val.strip()
            if key == "message":
                rec[key] = rec[key] + "; " + val if key in rec else val
                continue
            rec[key] = _number(key, re.split(r"\s+#\s", val, maxsplit=1)[0])
    return rec


# run.txt keys whose values are counts (the others that read as numbers are reals)
_INT_KEYS = {"steps", "rejected", "force_evals", "mobility_evals", "mobility_matrices",
             "mobility_reuses", "jacobian_evals", "linear_solves", "fibers", "beads",
             "stepper_order", "multipole_order", "lubrication_on", "order", "trajectory"}


def _number(key: str, text: str) -> Any:
    try:
        return int(text) if key in _INT_KEYS else float(text)
    except ValueError:
        return text


def run_scene(path: PathLike, out: Optional[PathLike] = None, *, overwrite: bool = False,
              resume: bool = False, allow_large: bool = False,
              progress: Optional[ProgressFn] = None, **overrides: Any) -> Dict[str, Any]:
    """Run a scene file like ``hydrofiber run`` and return its observables.

    Args:
        path: the scene file.
        out: folder for the run's files (observables.csv, run.txt,
            final.scene, ...); None runs in a temporary folder that is removed.
            A folder holding a previous run's files is refused
            (:class:`OutputExistsError`, no file changed) unless
            ``overwrite=True`` (those files are removed first, no other) or
            ``resume=True`` (continue from its checkpoint, as
            ``hydrofiber run --resume``): ``hf_scene_run_checked``.
        allow_large: run even when the planned output exceeds 1 GB or the free
            space (else :class:`OutputTooLargeError`).
        progress: optional ``fn(t, t_end)`` called after accepted steps; a true
            return value stops the run (UserStopError).
        **overrides: scene keys and values, e.g. ``t_end=300, dt_out=10,
            mobility="rp"`` (applied after the file, as the CLI's options).

    Returns:
        A dict of 1-D float64 numpy arrays keyed by the observables.csv column
        names (``t``, ``xc1``, ..., ``thetat1``, ..., and for two fibers ``dH``,
        ``dZ``, ``dtheta``, ``dend``, ``res_*``; angles in degrees, as the
        file), read back from the file the C run wrote (12 significant
        digits), plus ``"stats"``: the run record run.txt as a dict
        (``steps``, ``t_final``, ``stop_reason``, ``cpu_seconds``, ...).

    Raises:
        hydrofiber.Error: the scene or the run failed (its ``result``
            attribute then holds what was written, or None).
    """
    if overwrite and resume:
        raise ValueError("give overwrite=True or resume=True, not both")
    if out is None and (overwrite or resume):
        raise ValueError("resume and overwrite need out=DIR")
    with Scene(path) as sc:
        for key, value in overrides.items():
            sc.set(key, value)
        kw = dict(overwrite=overwrite, resume=resume, allow_large=allow_large, progress=progress)
        if out is None:
            with tempfile.TemporaryDirectory(prefix="hydrofiber-") as tmp:
                return _run_and_read(sc, tmp, kw)
        return _run_and_read(sc, out, kw)


def _run_and_read(sc: Scene, out: PathLike, kw: Dict[str, Any]) -> Dict[str, Any]:
    try:
        sc.run_checked(out, **kw)
    except OutputExistsError:
        raise
    except Error as e:
        e.result = _read_result(out, partial=True)
        raise
    res = _read_result(out)
    assert res is not None
    return res


def _read_result(out: PathLike, partial: bool = False) -> Optional[Dict[str, Any]]:
    csv_path, txt_path = os.path.join(out, "observables.csv"), os.path.join(out, "run.txt")
    if partial and not (os.path.exists(csv_path) and os.path.exists(txt_path)):
        return None
    res: Dict[str, Any] = dict(read_observables(csv_path))
    res["stats"] = read_run_record(txt_path)
    return res
