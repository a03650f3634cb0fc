"""ctypes binding of the master's step loop in C (``cosim/native/stepper.c``).

:class:`cosim.master.Cosimulation` plans a run and fills these structures; the C
loop executes it. The structures mirror ``stepper.h`` field for field.
"""

from __future__ import annotations

import ctypes
import functools
import importlib.resources
from pathlib import Path

FMU, PYTHON, TABLE = 0, 1, 2
SET_REAL, DO_STEP, GET_REAL, CALLBACK = 0, 1, 2, 3
DONE, FMU_FAILED, PYTHON_FAILED, BAD_PLAN = 0, 1, 2, 3
CALL_NAMES = ("fmi2SetReal", "fmi2DoStep", "fmi2GetReal", "Python block")

_c_double_p = ctypes.POINTER(ctypes.c_double)
_c_ssize_p = ctypes.POINTER(ctypes.c_ssize_t)
_c_uint_p = ctypes.POINTER(ctypes.c_uint)
PYTHON_FN = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_int, ctypes.c_double)


class Block(ctypes.Structure):
    """``cs_block``."""

    _fields_ = [
        ("kind", ctypes.c_int),
        ("ratio", ctypes.c_int),
        ("step", ctypes.c_double),
        ("component", ctypes.c_void_p),
        ("set_real", ctypes.c_void_p),
        ("do_step", ctypes.c_void_p),
        ("get_real", ctypes.c_void_p),
        ("n_in", ctypes.c_size_t),
        ("in_vr", _c_uint_p),
        ("in_idx", _c_ssize_p),
        ("in_buf", _c_double_p),
        ("n_out", ctypes.c_size_t),
        ("out_vr", _c_uint_p),
        ("out_first", ctypes.c_ssize_t),
        ("table", _c_double_p),
        ("n_rows", ctypes.c_ssize_t),
    ]


class System(ctypes.Structure):
    """``cs_system``."""

    _fields_ = [
        ("n_blocks", ctypes.c_int),
        ("blocks", ctypes.POINTER(Block)),
        ("jacobi", ctypes.c_int),
        ("macro", ctypes.c_double),
        ("signals", _c_double_p),
        ("python", PYTHON_FN),
        ("record_every", ctypes.c_ssize_t),
        ("n_cols", ctypes.c_ssize_t),
        ("n_before", ctypes.c_ssize_t),
        ("before_col", _c_ssize_p),
        ("before_sig", _c_ssize_p),
        ("n_after", ctypes.c_ssize_t),
        ("after_col", _c_ssize_p),
        ("after_sig", _c_ssize_p),
        ("t_rec", _c_double_p),
        ("rec", _c_double_p),
        ("n_rows_cap", ctypes.c_ssize_t),
        ("timing", ctypes.c_int),
    ]


class State(ctypes.Structure):
    """``cs_state``: where a run is, and what failed."""

    _fields_ = [
        ("k", ctypes.c_ssize_t),
        ("row", ctypes.c_ssize_t),
        ("block", ctypes.c_int),
        ("call", ctypes.c_int),
        ("status", ctypes.c_int),
        ("t", ctypes.c_double),
        ("fmi_seconds", ctypes.c_double),
    ]


class StepperNotFoundError(FileNotFoundError):
    """The compiled step loop is not installed."""


@functools.cache
def library_path() -> Path:
    """The installed ``cosim/_stepper`` shared library."""
    for entry in importlib.resources.files("cosim").iterdir():
        if entry.name.startswith("_stepper.") and entry.name.endswith((".so", ".dylib", ".dll")):
            return Path(str(entry))
    raise StepperNotFoundError(
        "cosim/_stepper is not installed: install the package with pip, which builds it")


@functools.cache
def cs_run():
    """``cs_run(system, n_steps, k_end, state)`` from the shared library."""
    fn = ctypes.CDLL(str(library_path())).cs_run
    fn.argtypes = [ctypes.POINTER(System), ctypes.c_ssize_t, ctypes.c_ssize_t,
                   ctypes.POINTER(State)]
    fn.restype = ctypes.c_int
    return fn


def address(fn) -> int:
    """The address of a ctypes foreign function, for a function-pointer field."""
    return ctypes.cast(fn, ctypes.c_void_p).value


def pointer(array, ctype=ctypes.c_double):
    """A ctypes pointer to a contiguous numpy array's data (the array must outlive it)."""
    if not array.flags["C_CONTIGUOUS"]:
        raise ValueError("the stepper needs contiguous arrays")
    return array.ctypes.data_as(ctypes.POINTER(ctype))
