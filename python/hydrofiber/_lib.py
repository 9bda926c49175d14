"""Loading the shared library and declaring the C prototypes (ctypes).

The library is looked up, in this order:

1. the environment variable ``HYDROFIBER_LIBRARY`` (a path to the shared
   library, e.g. ``/opt/hf/lib/libhydrofiber.so.0.3``);
2. ``_libpath.py`` beside this file, written by CMake: the library the package
   was installed (or built) with;
3. ``pkg-config --variable=libdir hydrofiber`` (honours ``PKG_CONFIG_PATH``);
4. the dynamic linker's search path (``ctypes.util.find_library``).

Every C call made through ctypes releases the GIL for its duration; callbacks
from C into Python (forces, observers, progress) take it back while they run.
"""
from __future__ import annotations

import ctypes
import ctypes.util
import os
import shutil
import subprocess
from ctypes import POINTER, c_char_p, c_double, c_int, c_size_t, c_void_p
from typing import List, Optional, Tuple

ENV_LIBRARY = "HYDROFIBER_LIBRARY"

_dp = POINTER(c_double)
_pp = POINTER(c_void_p)
_sp = POINTER(c_size_t)
_ip = POINTER(c_int)
_cpp = POINTER(c_char_p)

class RunStatus(ctypes.Structure):
    """hf_run_status (scene.h): the state handed to hf_scene_run_checked's progress callback."""
    _fields_ = [("struct_size", c_size_t), ("t", c_double), ("t_start", c_double),
                ("t_end", c_double), ("steps", c_size_t), ("rejected", c_size_t),
                ("mobility_evals", c_size_t), ("beads", c_size_t), ("stop_dend", c_double),
                ("dend", c_double)]


#: C callback types (system.h, stepper.h, scene.h).
FORCE_FN = ctypes.CFUNCTYPE(c_int, c_double, c_size_t, _dp, _dp, c_void_p)
OBSERVER_FN = ctypes.CFUNCTYPE(c_int, c_void_p, c_double, c_size_t, c_void_p)
PROGRESS_FN = ctypes.CFUNCTYPE(c_int, c_double, c_double, c_void_p)
RUN_PROGRESS_FN = ctypes.CFUNCTYPE(c_int, POINTER(RunStatus), c_void_p)

# name: (restype, argtypes). Only functions of the public headers.
_PROTOTYPES = {
    # common.h
    "hf_strerror": (c_char_p, [c_int]),
    "hf_version_string": (c_char_p, []),
    "hf_version": (None, [_ip, _ip, _ip]),
    # system.h
    "hf_system_create": (c_int, [_pp]),
    "hf_system_create_ex": (c_int, [_pp, c_char_p, c_size_t]),
    "hf_system_destroy": (None, [_pp]),
    "hf_system_last_error": (c_int, [c_void_p, _cpp]),
    "hf_system_set_radius": (c_int, [c_void_p, c_double]),
    "hf_system_set_viscosity": (c_int, [c_void_p, c_double]),
    "hf_system_radius": (c_double, [c_void_p]),
    "hf_system_viscosity": (c_double, [c_void_p]),
    "hf_system_add_fiber": (c_int, [c_void_p, c_size_t, _dp]),
    "hf_system_add_straight_fiber": (c_int, [c_void_p, _dp, c_double, c_double, c_size_t, c_double]),
    "hf_system_num_beads": (c_size_t, [c_void_p]),
    "hf_system_num_fibers": (c_size_t, [c_void_p]),
    "hf_system_fiber_range": (c_int, [c_void_p, c_size_t, _sp, _sp]),
    "hf_system_positions": (_dp, [c_void_p]),
    "hf_system_set_positions": (c_int, [c_void_p, _dp]),
    "hf_system_set_force_fn": (c_int, [c_void_p, FORCE_FN, c_void_p]),
    "hf_system_forces": (c_int, [c_void_p, c_double, _dp, _dp]),
    "hf_system_energy": (c_int, [c_void_p, _dp, _dp]),
    "hf_system_force_jacobian": (c_int, [c_void_p, _dp, _dp]),
    "hf_system_force_jvp": (c_int, [c_void_p, _dp, _dp, _dp]),
    # potential.h
    "hf_system_add_fene": (c_int, [c_void_p, c_double, c_double, c_double]),
    "hf_system_add_harmonic": (c_int, [c_void_p, c_double, c_double]),
    "hf_system_add_bending": (c_int, [c_void_p, c_double, c_double]),
    "hf_system_add_constant_force": (c_int, [c_void_p, _dp]),
    "hf_system_add_contact_repulsion": (c_int, [c_void_p, c_double, c_double]),
    "hf_system_num_potentials": (c_size_t, [c_void_p]),
    "hf_system_clear_potentials": (c_int, [c_void_p]),
    # observables.h
    "hf_fiber_centre": (c_int, [c_void_p, c_size_t, _dp]),
    "hf_fiber_end_to_end": (c_int, [c_void_p, c_size_t, _dp]),
    "hf_fiber_angles": (c_int, [c_void_p, c_size_t, _dp, _dp]),
    "hf_fiber_theta_tilde": (c_int, [c_void_p, c_size_t, _dp]),
    "hf_pair_separation": (c_int, [c_void_p, c_size_t, c_size_t, _dp, _dp, _dp]),
    "hf_pair_end_distance": (c_int, [c_void_p, c_size_t, c_size_t, _dp]),
    "hf_pair_aligned_residuals": (c_int, [c_void_p, c_size_t, c_size_t, _dp]),
    # mobility.h
    "hf_mobility_create": (c_int, [_pp, c_char_p, c_double, c_double]),
    "hf_mobility_create_ex": (c_int, [_pp, c_char_p, c_double, c_double, c_char_p, c_size_t]),
    "hf_mobility_destroy": (None, [_pp]),
    "hf_mobility_name": (c_char_p, [c_void_p]),
    "hf_mobility_last_error": (c_int, [c_void_p, _cpp]),
    "hf_mobility_apply": (c_int, [c_void_p, c_size_t, _dp, _dp, _dp]),
    "hf_mobility_matrix": (c_int, [c_void_p, c_size_t, _dp, _dp]),
    "hf_mobility_grand_matrix": (c_int, [c_void_p, c_size_t, _dp, _dp]),
    "hf_mobility_set_order": (c_int, [c_void_p, c_int]),
    "hf_mobility_order": (c_int, [c_void_p]),
    "hf_mobility_set_lubrication": (c_int, [c_void_p, c_int]),
    "hf_mobility_lubrication": (c_int, [c_void_p]),
    "hf_mobility_set_lubrication_tolerance": (c_int, [c_void_p, c_double]),
    "hf_mobility_lubrication_cutoff": (c_double, [c_void_p]),
    "hf_mobility_lubrication_achieved_tolerance": (c_double, [c_void_p]),
    "hf_mobility_num_evaluations": (c_size_t, [c_void_p]),
    "hf_mobility_set_solver": (c_int, [c_void_p, c_char_p]),
    "hf_mobility_solver": (c_char_p, [c_void_p, c_size_t]),
    "hf_mobility_solver_iterations": (c_int, [c_void_p]),
    "hf_mobility_set_solver_tolerance": (c_int, [c_void_p, c_double]),
    "hf_mobility_solver_tolerance": (c_double, [c_void_p]),
    "hf_mobility_far_field_order": (c_int, [c_void_p]),
    "hf_mobility_set_threads": (c_int, [c_void_p, c_int]),
    "hf_mobility_threads": (c_int, [c_void_p]),
    # stepper.h
    "hf_stepper_create": (c_int, [_pp, c_char_p, c_void_p, c_void_p]),
    "hf_stepper_create_ex": (c_int, [_pp, c_char_p, c_void_p, c_void_p, c_char_p, c_size_t]),
    "hf_stepper_destroy": (None, [_pp]),
    "hf_stepper_name": (c_char_p, [c_void_p]),
    "hf_stepper_order": (c_int, [c_void_p]),
    "hf_stepper_is_adaptive": (c_int, [c_void_p]),
    "hf_stepper_last_error": (c_int, [c_void_p, _cpp]),
    "hf_stepper_set_dt": (c_int, [c_void_p, c_double]),
    "hf_stepper_set_tolerances": (c_int, [c_void_p, c_double, c_double]),
    "hf_stepper_set_dt_limits": (c_int, [c_void_p, c_double, c_double]),
    "hf_stepper_set_max_steps": (c_int, [c_void_p, c_size_t]),
    "hf_stepper_set_stop_end_distance": (c_int, [c_void_p, c_double]),
    "hf_stepper_set_dense_output": (c_int, [c_void_p, c_int]),
    "hf_stepper_dense_output": (c_int, [c_void_p]),
    "hf_stepper_set_gap_floor": (c_int, [c_void_p, c_double]),
    "hf_stepper_gap_floor": (c_double, [c_void_p]),
    "hf_stepper_gap_stop": (c_int, [c_void_p, _sp, _sp, _dp, _dp, _cpp]),
    "hf_stepper_reset": (c_int, [c_void_p]),
    "hf_stepper_step": (c_int, [c_void_p, _dp, c_double]),
    "hf_stepper_integrate": (c_int, [c_void_p, _dp, c_double, c_double, OBSERVER_FN, c_void_p]),
    "hf_stepper_stop_reason": (c_int, [c_void_p]),
    "hf_stepper_num_steps": (c_size_t, [c_void_p]),
    "hf_stepper_num_rejected": (c_size_t, [c_void_p]),
    "hf_stepper_num_force_evals": (c_size_t, [c_void_p]),
    "hf_stepper_num_mobility_evals": (c_size_t, [c_void_p]),
    "hf_stepper_last_dt": (c_double, [c_void_p]),
    "hf_stepper_set_mobility_reuse": (c_int, [c_void_p, c_int]),
    "hf_stepper_mobility_reuse": (c_int, [c_void_p]),
    "hf_stepper_num_jacobian_evals": (c_size_t, [c_void_p]),
    "hf_stepper_num_linear_solves": (c_size_t, [c_void_p]),
    "hf_stepper_num_mobility_matrices": (c_size_t, [c_void_p]),
    "hf_stepper_num_mobility_reuses": (c_size_t, [c_void_p]),
    "hf_stepper_save_checkpoint": (c_int, [c_void_p, c_double, c_char_p]),
    "hf_stepper_load_checkpoint": (c_int, [c_void_p, _dp, c_char_p]),
    # scene.h
    "hf_scene_create": (c_int, [_pp]),
    "hf_scene_create_ex": (c_int, [_pp, c_char_p, c_size_t]),
    "hf_scene_destroy": (None, [_pp]),
    "hf_scene_last_error": (c_int, [c_void_p, _cpp]),
    "hf_scene_load_file": (c_int, [c_void_p, c_char_p]),
    "hf_scene_parse_string": (c_int, [c_void_p, c_char_p, c_char_p]),
    "hf_scene_set": (c_int, [c_void_p, c_char_p, c_char_p]),
    "hf_scene_get": (c_int, [c_void_p, c_char_p, c_char_p, c_size_t]),
    "hf_scene_num_fibers": (c_size_t, [c_void_p]),
    "hf_scene_build_system": (c_int, [c_void_p, _pp]),
    "hf_scene_build_mobility": (c_int, [c_void_p, _pp]),
    "hf_scene_build_stepper": (c_int, [c_void_p, c_void_p, c_void_p, _pp]),
    "hf_scene_run": (c_int, [c_void_p, c_char_p, PROGRESS_FN, c_void_p, _dp, _ip]),
    "hf_scene_resume": (c_int, [c_void_p, c_char_p, PROGRESS_FN, c_void_p, _dp, _ip]),
    "hf_scene_write_file": (c_int, [c_void_p, c_char_p]),
    # (sig_atomic_t is int on the platforms this package supports)
    "hf_scene_run_checked": (c_int, [c_void_p, c_char_p, c_int, _ip, RUN_PROGRESS_FN, c_void_p, _dp, _ip]),
}

def _pkg_config_candidates() -> List[str]:
    exe = shutil.which("pkg-config")
    if exe is None:
        return []
    try:
        libdir = subprocess.run([exe, "--variable=libdir", "hydrofiber"], capture_output=True,
                                text=True, timeout=10, check=True).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return []
    if not libdir:
        return []
    found = sorted((n for n in _listdir(libdir) if n.startswith("libhydrofiber.so")), key=len)
    return [os.path.join(libdir, n) for n in found]


def _listdir(d: str) -> List[str]:
    try:
        return os.listdir(d)
    except OSError:
        return []


def _candidates() -> List[Tuple[str, str]]:
    """(where it came from, path) in the order they are tried."""
    env = os.environ.get(ENV_LIBRARY)
    if env:
        return [(ENV_LIBRARY, env)]  # explicit: no silent fallback
    out: List[Tuple[str, str]] = []
    try:
        from . import _libpath  # written by CMake at build and install time
        out.append(("_libpath.py", _libpath.library_path()))
    except ImportError:
        pass
    out += [("pkg-config", p) for p in _pkg_config_candidates()]
    name = ctypes.util.find_library("hydrofiber")
    if name:
        out.append(("find_library", name))
    return out


def _load() -> Tuple[ctypes.CDLL, str]:
    tried = []
    for origin, path in _candidates():
        try:
            return ctypes.CDLL(path), path
        except OSError as e:
            tried.append(f"{origin}: {path}: {e}")
    detail = "; ".join(tried) if tried else "no candidate found"
    raise ImportError(
        "hydrofiber: cannot load the shared library libhydrofiber (" + detail + "). Install the "
        "library with CMake (cmake --install, which records its path in the package), or set "
        f"{ENV_LIBRARY}=/path/to/libhydrofiber.so.N, or make pkg-config find hydrofiber.pc. "
        "A build with -DHF_BUILD_SHARED=OFF has no shared library.")


lib, path = _load()
for _name, (_res, _args) in _PROTOTYPES.items():
    try:
        _f = getattr(lib, _name)
    except AttributeError:
        raise ImportError(f"hydrofiber: {path} has no function {_name}: too old a library") from None
    _f.restype = _res
    _f.argtypes = _args


def strerror(status: int) -> str:
    """The library's description of a status code."""
    return lib.hf_strerror(status).decode()


def last_error(getter: ctypes._CFuncPtr, handle: Optional[int]) -> Tuple[int, str]:
    """Status and message of the last failure recorded on a handle."""
    msg = c_char_p()
    code = getter(handle, ctypes.byref(msg))
    return code, (msg.value.decode(errors="replace") if msg.value else "")


def create(fn: ctypes._CFuncPtr, *args: object) -> Tuple[int, Optional[int], str]:
    """Call a ``hf_*_create_ex`` function: (status, handle or None, its message)."""
    out = c_void_p()
    buf = ctypes.create_string_buffer(512)  # holds every message (the headers' size)
    rc = fn(ctypes.byref(out), *args, buf, len(buf))
    return rc, out.value, buf.value.decode(errors="replace")


def dptr(a) -> "ctypes._Pointer":
    """A double* to the data of a C-contiguous float64 numpy array."""
    return a.ctypes.data_as(_dp)
