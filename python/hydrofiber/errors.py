"""Exceptions: every failure status of the C library becomes a :class:`Error`.

Each status code has its own subclass (``DomainError`` for ``HF_EDOMAIN``, ...),
so that ``except hydrofiber.DomainError`` catches exactly the configurations
the model refuses. The exception carries the code and the library's message.
Arrays of the wrong shape, dtype, layout or with non-finite values are refused
before any C call with :class:`ValueError`, not with these.
"""
from __future__ import annotations

from typing import Dict, Optional, Type

from . import _lib

__all__ = [
    "Error", "InvalidArgumentError", "OutOfMemoryError", "DimensionError", "NotSupportedError",
    "NumericError", "NoConvergenceError", "StepError", "UserStopError", "LapackError",
    "VersionError", "DomainError", "UndefinedError", "FileError", "ParseError",
    "OutputExistsError", "OutputTooLargeError", "error_class",
]


class Error(Exception):
    """A failure reported by libhydrofiber.

    Attributes:
        code: the C status (negative ``hf_status`` value, e.g. -11 for HF_EDOMAIN).
        name: the status name, e.g. ``"HF_EDOMAIN"``.
        message: the library's message (the handle's last error, or at
            creation the message of ``hf_*_create_ex``), or its description of
            the code when the library recorded none.
    """

    code: int = 0
    name: str = "HF_OK"

    def __init__(self, message: str, code: Optional[int] = None) -> None:
        if code is not None:
            self.code = code
        self.message = message
        super().__init__(message)

    def __str__(self) -> str:
        return f"{self.message} [{self.name}: {_lib.strerror(self.code)}]"


class InvalidArgumentError(Error):
    """HF_EINVAL: invalid argument (out of range, unknown name, non-finite)."""
    code, name = -1, "HF_EINVAL"


class OutOfMemoryError(Error):
    """HF_ENOMEM: an allocation failed."""
    code, name = -2, "HF_ENOMEM"


class DimensionError(Error):
    """HF_EDIM: inconsistent sizes or indices."""
    code, name = -3, "HF_EDIM"


class NotSupportedError(Error):
    """HF_ENOTSUP: the operation is not supported by this object (e.g. grand matrix of "rp")."""
    code, name = -4, "HF_ENOTSUP"


class NumericError(Error):
    """HF_ENUMERIC: a factorisation or solve failed."""
    code, name = -5, "HF_ENUMERIC"


class NoConvergenceError(Error):
    """HF_ENOCONV: an iteration did not converge."""
    code, name = -6, "HF_ENOCONV"


class StepError(Error):
    """HF_ESTEP: step size underflow, or a fixed step was refused."""
    code, name = -7, "HF_ESTEP"


class UserStopError(Error):
    """HF_EUSER: a callback asked to stop (returned a negative value)."""
    code, name = -8, "HF_EUSER"


class LapackError(Error):
    """HF_ELAPACK: LAPACK reported an error."""
    code, name = -9, "HF_ELAPACK"


class VersionError(Error):
    """HF_EVERSION: header and library versions are incompatible."""
    code, name = -10, "HF_EVERSION"


class DomainError(Error):
    """HF_EDOMAIN: configuration outside the model (bond outside its window,
    overlapping spheres under "multipole", non-finite values)."""
    code, name = -11, "HF_EDOMAIN"


class UndefinedError(Error):
    """HF_EUNDEFINED: the requested quantity is undefined here (e.g. the angle of a one-bead fiber)."""
    code, name = -12, "HF_EUNDEFINED"


class FileError(Error):
    """HF_EIO: a file could not be read or written."""
    code, name = -13, "HF_EIO"


class ParseError(Error):
    """HF_EPARSE: malformed input text (scene file, positions, checkpoint)."""
    code, name = -14, "HF_EPARSE"


class OutputExistsError(Error, FileExistsError):
    """HF_EEXIST: an output folder holds a previous run's files and neither
    ``overwrite`` nor ``resume`` was given (the rule of ``hydrofiber run``)."""
    code, name = -15, "HF_EEXIST"


class OutputTooLargeError(Error):
    """HF_ENOSPC: the planned output exceeds 1 GB or the free space (``allow_large=True`` forces it)."""
    code, name = -16, "HF_ENOSPC"


_BY_CODE: Dict[int, Type[Error]] = {
    c.code: c for c in (InvalidArgumentError, OutOfMemoryError, DimensionError, NotSupportedError,
                        NumericError, NoConvergenceError, StepError, UserStopError, LapackError,
                        VersionError, DomainError, UndefinedError, FileError, ParseError,
                        OutputExistsError, OutputTooLargeError)
}


def error_class(code: int) -> Type[Error]:
    """The exception class of a C status code (``Error`` itself for codes this
    version of the package does not know)."""
    return _BY_CODE.get(code, Error)


def make_error(code: int, message: str) -> Error:
    """An exception instance for a failed C call."""
    cls = error_class(code)
    if cls is Error:
        e = Error(message, code)
        e.name = f"status {code}"
        return e
    return cls(message)
