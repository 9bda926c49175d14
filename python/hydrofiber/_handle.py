"""The common life cycle of the classes that own a C handle."""
from __future__ import annotations

import ctypes
import threading
import weakref
from typing import Any, Callable, Dict, Optional

from . import _lib
from .errors import Error, make_error

_count_lock = threading.Lock()
_live: Dict[str, int] = {}


def live_handles() -> Dict[str, int]:
    """Number of C handles currently alive, by kind ("system", "mobility", ...).

    For leak checks: every handle created by this package is counted until its
    C destroy function has run (close(), the context manager, or the finaliser).
    """
    with _count_lock:
        return {k: v for k, v in _live.items() if v}


def _destroy(kind: str, destroy: Callable[[Any], None], ptr: int) -> None:
    destroy(ctypes.byref(ctypes.c_void_p(ptr)))
    with _count_lock:
        _live[kind] -= 1


class Handle:
    """Base of the classes that own one C handle.

    The handle is destroyed by :meth:`close` (idempotent), at the end of a
    ``with`` block, or, as a safety net, when the object is garbage collected.
    Using a closed object raises :class:`hydrofiber.Error` (HF_EINVAL) instead
    of touching freed memory.
    """

    _kind = "handle"  # also names the C functions: hf_<kind>_destroy, hf_<kind>_last_error

    def _own(self, ptr: Optional[int]) -> None:
        self._ptr = ptr
        self._finalizer = None
        if ptr:
            with _count_lock:
                _live[self._kind] = _live.get(self._kind, 0) + 1
            self._finalizer = weakref.finalize(self, _destroy, self._kind,
                                              getattr(_lib.lib, f"hf_{self._kind}_destroy"), ptr)

    @property
    def closed(self) -> bool:
        """True once the C handle has been destroyed."""
        return not getattr(self, "_ptr", None)

    def close(self) -> None:
        """Destroy the C handle now (safe to call more than once)."""
        fin = getattr(self, "_finalizer", None)
        self._ptr = None
        if fin is not None:
            fin()

    def __enter__(self):
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    @property
    def _h(self) -> int:
        """The live C pointer; raises when closed."""
        p = getattr(self, "_ptr", None)
        if not p:
            raise make_error(-1, f"this {type(self).__name__} is closed")
        return p

    def _fail(self, status: int, context: str = "") -> Error:
        code, msg = _lib.last_error(getattr(_lib.lib, f"hf_{self._kind}_last_error"), self._ptr)
        if code != status or not msg:  # nothing recorded for this failure: a stale message misleads
            msg = _lib.strerror(status)
        return make_error(status, f"{context}: {msg}" if context else msg)

    def _check(self, status: int, context: str = "") -> None:
        if status != 0:
            raise self._fail(status, context)
