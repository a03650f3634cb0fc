"""A fixed-step, multi-rate co-simulation master on fmpy's low-level FMI 2.0 API.

A system is a list of blocks — FMU components, table blocks (signals known in
advance: the reference trajectory, the disturbance schedule) and Python blocks
(an estimator) — and connections from one block's
output to another's input, by variable name (``"plant.eta[3]"``). All signals
live in one float vector; every block reads its inputs from it and writes its
outputs into it, through index arrays resolved once, so a step makes no Python
objects beyond what ctypes needs. The step loop itself runs in C
(:mod:`cosim.stepper`): it calls the FMUs' FMI functions directly, copies table
rows, and calls back into Python only for Python blocks.

Stepping: the macro step is the smallest block step; every block steps at its own
period, a whole multiple of it. ``order="gauss-seidel"`` (default) steps the due
blocks one after the other in the given order, each reading the outputs the
previous ones have just produced: with the controller before the plant, the
plant sees the wrench the controller computed at the start of the step, as a
sampled controller does. ``order="jacobi"`` gives every block (FMU or Python)
the signals as they were at the start of the macro step, so a controller's
command reaches the plant one step late.
"""

from __future__ import annotations

import ctypes
import functools
import math
import signal
import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import (
    FMU2Slave,
    defaultCallbacks,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)

from cosim import stepper

_STATUS = ("ok", "warning", "discard", "error", "fatal", "pending")
_PROGRESS_EVERY = 1000  # macro steps per C call; progress and Ctrl-C are handled between calls


class CosimError(RuntimeError):
    """An FMU call failed; names the block, call, time and the FMU's log.

    ``result`` holds what was recorded up to the failure (or None).
    """

    def __init__(self, message: str, result: Any = None) -> None:
        super().__init__(message)
        self.result = result


@dataclass
class FmuBlock:
    """An FMU component of the system.

    Parameters
    ----------
    name : str
        Block name, the prefix of its signals (``name.variable``).
    fmu : path
        The ``.fmu`` file.
    step : float
        Communication step, s.
    parameters : dict
        Start values to set before initialisation, by variable name.
    held_outputs : bool
        The block is sampled: the outputs a step from t produces hold over
        [t, t + step) (a controller's command), so they are recorded at t. Otherwise
        outputs after the step are the values at t + step (a plant's state).
    """

    name: str
    fmu: Path
    step: float
    parameters: dict[str, Any] = field(default_factory=dict)
    held_outputs: bool = False


@dataclass
class PythonBlock:
    """A block computed in Python: ``fn(t, inputs, outputs)`` fills ``outputs`` in place.

    ``inputs`` is an array and ``outputs`` a numpy view, in the order of
    ``input_names`` and ``output_names``. It runs every ``step`` seconds, in its
    place in the order. With ``held_outputs`` (default) the outputs it writes at t
    are the values at t (a signal source, a filter); otherwise they are values at
    t + step, as for :class:`FmuBlock`.
    """

    name: str
    step: float
    output_names: Sequence[str]
    fn: Callable[[float, np.ndarray, np.ndarray], None]
    input_names: Sequence[str] = ()
    held_outputs: bool = True


@dataclass
class TableBlock:
    """A signal known in advance: row j of ``values`` holds the outputs from t = j·step on.

    The last row holds to the end of the run. The stepper copies a row per step,
    so a tabulated reference costs no Python call. Its outputs are held values.
    """

    name: str
    step: float
    output_names: Sequence[str]
    values: np.ndarray
    held_outputs: bool = field(default=True, init=False)

    def __post_init__(self) -> None:
        self.values = _table_values(self)


def _table_values(b: TableBlock) -> np.ndarray:
    v = np.array(b.values, dtype=float, order="C")
    if v.ndim != 2 or v.shape[0] < 1 or v.shape[1] != len(b.output_names):
        raise ValueError(f"{b.name}: values must be (rows >= 1, {len(b.output_names)}),"
                         f" got shape {np.shape(b.values)}")
    if not np.isfinite(v).all():
        raise ValueError(f"{b.name}: values must be finite")
    return v


@dataclass(frozen=True)
class Connection:
    """``source`` output feeds ``target`` input, both as ``block.variable``."""

    source: str
    target: str


@dataclass
class CosimResult:
    """Recorded signals: ``t`` (n,) and ``values`` (n, len(names))."""

    t: np.ndarray
    names: list[str]
    values: np.ndarray

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.values[:, self.names.index(name)]
        except ValueError:
            raise KeyError(f"{name!r} was not recorded") from None

    def block(self, prefix: str, count: int = 6) -> np.ndarray:
        """Columns ``prefix[1]`` .. ``prefix[count]`` as an (n, count) array."""
        return np.column_stack([self[f"{prefix}[{i}]"] for i in range(1, count + 1)])


@functools.lru_cache(maxsize=16)
def _unpacked(path: str, mtime_ns: int, size: int) -> tuple[Any, str]:
    """The model description and the unpacked directory of an FMU file, once per version.

    Unpacking and parsing cost ~40 ms per FMU; a campaign builds a system per run.
    The file's time and size are part of the key, so a rebuilt FMU is read again.
    """
    del mtime_ns, size  # only part of the cache key
    return read_model_description(path), extract(path)


class _Fmu:
    """One FMU instance with its value references and ctypes buffers resolved once."""

    def __init__(self, block: FmuBlock, index: dict[str, int]) -> None:
        self.block = block
        self.name = block.name
        self.log: list[str] = []
        path = Path(block.fmu)
        if not path.is_file():
            raise FileNotFoundError(f"{block.name}: no such FMU {path}")
        stat = path.stat()
        self.md, self.unzipdir = _unpacked(str(path.resolve()), stat.st_mtime_ns, stat.st_size)
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.slave = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=self.unzipdir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=block.name,
        )
        # A logger of our own per instance: fmpy's logger proxy is one per process.
        self._logger = fmi2CallbackLoggerTYPE(self._on_log)
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = self._logger
        self.callbacks.allocateMemory = defaultCallbacks.allocateMemory
        self.callbacks.freeMemory = defaultCallbacks.freeMemory
        self.inputs: list[str] = []
        self.outputs = [v.name for v in self.md.modelVariables
                        if v.causality == "output" and v.type == "Real"]
        self.index = index

    def _on_log(self, env, instance, status, category, message) -> None:
        text = message.decode("utf-8", "replace").replace("%%", "%") if message else ""
        self.log.append(f"[{_STATUS[status] if 0 <= status < 6 else status}] {text}")

    def real(self, name: str):
        v = self.vars.get(name)
        if v is None:
            raise KeyError(f"{self.name}: the FMU has no variable {name!r}")
        return v

    def bind(self, signals: np.ndarray) -> None:
        """Resolve value references and make ctypes arrays that alias ``signals``."""
        self.fns = self.slave._functions
        self.in_vr = (ctypes.c_uint * len(self.inputs))(*[self.real(n).valueReference
                                                           for n in self.inputs])
        self.in_buf = (ctypes.c_double * len(self.inputs))()
        self.in_np = np.ctypeslib.as_array(self.in_buf) if self.inputs else np.zeros(0)
        self.in_idx = np.array([self.index[f"{self.name}.{n}"] for n in self.inputs],
                               dtype=np.intp)
        # outputs are read straight into their slice of the signal vector
        first = self.index[f"{self.name}.{self.outputs[0]}"] if self.outputs else 0
        self.out_slice = slice(first, first + len(self.outputs))
        self.out_vr = (ctypes.c_uint * len(self.outputs))(*[self.real(n).valueReference
                                                             for n in self.outputs])
        self.out_ptr = signals[self.out_slice].ctypes.data_as(ctypes.POINTER(ctypes.c_double))
        self.n_in = len(self.inputs)
        self.n_out = len(self.outputs)

    def check(self, rc: int, call: str, t: float) -> None:
        if rc > 1:
            log = "; ".join(self.log[-5:]) or "no log message"
            raise CosimError(f"{self.name}: {call} failed at t = {t:.6g} s "
                             f"(status {_STATUS[rc] if rc < 6 else rc}): {log}")


class Cosimulation:
    """A system of blocks and connections, stepped at a fixed macro step.

    Parameters
    ----------
    blocks : sequence of FmuBlock | PythonBlock | TableBlock
        In execution order.
    connections : sequence of Connection
    order : {"gauss-seidel", "jacobi"}
    record : sequence of str, optional
        Signals to record (``block.variable``); default every signal.
    record_period : float, optional
        Recording interval (a multiple of the macro step); default the macro step.
    """

    def __init__(
        self,
        blocks: Sequence[FmuBlock | PythonBlock | TableBlock],
        connections: Sequence[Connection],
        order: str = "gauss-seidel",
        record: Sequence[str] | None = None,
        record_period: float | None = None,
    ) -> None:
        if order not in ("gauss-seidel", "jacobi"):
            raise ValueError(f"order: expected 'gauss-seidel' or 'jacobi', got {order!r}")
        names = [b.name for b in blocks]
        if len(set(names)) != len(names):
            raise ValueError(f"block names must be unique, got {names}")
        self.order = order
        self.macro = min(b.step for b in blocks)
        if not self.macro > 0.0:
            raise ValueError("every block step must be positive")
        self.ratios = [_ratio(b.name, b.step, self.macro) for b in blocks]
        self.record_every = 1 if record_period is None else _ratio("record_period",
                                                                     record_period, self.macro)
        # signal layout: every block's outputs, contiguous per block
        self.index: dict[str, int] = {}
        self._fmus: list[_Fmu | None] = []
        layout: list[str] = []
        # An FMU's outputs are read each step only if something uses them: a
        # connection or the recording (with record=None, everything is recorded).
        used = None if record is None else {c.source for c in connections} | set(record)
        for b in blocks:
            if isinstance(b, FmuBlock):
                fmu = _Fmu(b, self.index)
                if used is not None:
                    fmu.outputs = [n for n in fmu.outputs if f"{b.name}.{n}" in used]
                outs = fmu.outputs
            else:
                fmu = None
                outs = list(b.output_names)
            self._fmus.append(fmu)
            for n in outs:
                self.index[f"{b.name}.{n}"] = len(layout)
                layout.append(f"{b.name}.{n}")
        # inputs: each connected input gets a signal slot equal to its source
        self._sources: dict[str, int] = {}
        by_name = dict(zip(names, range(len(blocks)), strict=True))
        for c in connections:
            if c.source not in self.index:
                raise KeyError(f"connection {c.source} -> {c.target}: no output {c.source!r}")
            block, _, var = c.target.partition(".")
            if block not in by_name:
                raise KeyError(f"connection {c.source} -> {c.target}: no block {block!r}")
            fmu = self._fmus[by_name[block]]
            if fmu is not None:
                v = fmu.real(var)
                if v.causality != "input":
                    raise ValueError(f"connection {c.source} -> {c.target}: {c.target} is not "
                                     "an input")
                fmu.inputs.append(var)
            self._sources[c.target] = self.index[c.source]
        self.blocks = list(blocks)
        self.layout = layout
        self.signals = np.zeros(len(layout))
        self._prev = np.zeros(len(layout))
        # Python blocks read their inputs where the C loop's FMU blocks do: in
        # Jacobi order the start-of-step copy it keeps in _prev.
        self._py_source = self._prev if order == "jacobi" else self.signals
        self._cs_run = stepper.cs_run()  # before any FMU starts: a missing build fails first
        for fmu in self._fmus:
            if fmu is not None:
                # inputs read from their source slots
                fmu.index = {f"{fmu.name}.{n}": self._sources[f"{fmu.name}.{n}"]
                             for n in fmu.inputs} | self.index
                fmu.bind(self.signals)
        self._py_in = []
        self._py_out = []
        # Checked again (and copied) here: the C loop reads rows x outputs doubles.
        self._tables = {i: _table_values(b) for i, b in enumerate(blocks)
                        if isinstance(b, TableBlock)}
        for b in blocks:
            if isinstance(b, TableBlock):
                first = self.index[f"{b.name}.{b.output_names[0]}"] if b.output_names else 0
                self._py_out.append(slice(first, first + len(b.output_names)))
                self._py_in.append(None)
            elif isinstance(b, PythonBlock):
                first = self.index[f"{b.name}.{b.output_names[0]}"] if b.output_names else 0
                self._py_out.append(slice(first, first + len(b.output_names)))
                idx = [self._sources.get(f"{b.name}.{n}", -1) for n in b.input_names]
                missing = [n for n, i in zip(b.input_names, idx, strict=True) if i < 0]
                if missing:
                    raise KeyError(f"{b.name}: inputs not connected: {missing}")
                self._py_in.append(np.array(idx, dtype=int))
            else:
                self._py_in.append(None)
                self._py_out.append(None)
        self.record_names = list(layout if record is None else record)
        unknown = [n for n in self.record_names if n not in self.index]
        if unknown:
            raise KeyError(f"record: unknown signals {unknown}")
        held = set()
        for b in blocks:
            if b.held_outputs:
                held.update(n for n in self.record_names if n.startswith(f"{b.name}."))
        cols = np.arange(len(self.record_names), dtype=np.intp)
        is_held = np.array([n in held for n in self.record_names], dtype=bool)
        # recorded before the macro step (values at t) and after it (held from t)
        sig = np.array([self.index[n] for n in self.record_names], dtype=np.intp)
        self._rec_before = (cols[~is_held], sig[~is_held])
        self._rec_after = (cols[is_held], sig[is_held])

    # ---- running -----------------------------------------------------------

    def _python_step(self, i: int, t: float, source: np.ndarray | None = None) -> None:
        if source is None:
            source = self._py_source
        b = self.blocks[i]
        b.fn(t, source[self._py_in[i]], self.signals[self._py_out[i]])

    def run(self, t_final: float, progress: Callable[[float], None] | None = None, *,
            timing: bool = False) -> CosimResult:
        """Simulate from 0 to ``t_final``; FMU failures raise :class:`CosimError`.

        The step loop runs in C (:mod:`cosim.stepper`), 1000 macro steps per
        call; ``progress(t)`` is called between them. Ctrl-C (SIGINT, in the main
        thread) stops the run at the next block step and raises
        KeyboardInterrupt. With ``timing``, ``self.fmi_seconds`` is the wall time
        spent inside the FMI calls. When ``t_final`` is not a multiple of the
        recording period, the last row is the last recording instant before it.
        """
        n_steps = round(t_final / self.macro)
        if n_steps < 1 or abs(n_steps * self.macro - t_final) > 1e-9 * max(1.0, t_final):
            raise ValueError(f"t_final = {t_final} must be a whole number of macro steps "
                             f"({self.macro} s)")
        n_rows = n_steps // self.record_every + 1
        t_rec = np.zeros(n_rows)
        rec = np.zeros((n_rows, len(self.record_names)))
        state = stepper.State()
        self.fmi_seconds = 0.0
        self._interrupted = False
        previous_handler = None
        if threading.current_thread() is threading.main_thread():
            # While C runs, a SIGINT that raises would escape a Python block's
            # callback, where ctypes can only print it; flag it and stop instead.
            previous_handler = signal.signal(signal.SIGINT, self._on_sigint)
        try:
            self._initialize(t_final)
            system, _keep = self._plan(t_rec, rec, timing)
            while state.k <= n_steps:
                if progress is not None and state.k < n_steps:
                    progress(state.k * self.macro)
                rc = self._cs_run(ctypes.byref(system), n_steps, state.k + _PROGRESS_EVERY,
                                  ctypes.byref(state))
                if self._interrupted:
                    raise KeyboardInterrupt
                if rc != stepper.DONE:
                    self._failed(rc, state)
        except CosimError as exc:
            exc.result = CosimResult(t_rec[:state.row], self.record_names, rec[:state.row])
            raise
        finally:
            if previous_handler is not None:
                signal.signal(signal.SIGINT, previous_handler)
            self.fmi_seconds = state.fmi_seconds
            self._terminate()
        return CosimResult(t_rec[:state.row], self.record_names, rec[:state.row])

    def _plan(self, t_rec: np.ndarray, rec: np.ndarray, timing: bool):
        """The C stepper's system for this run, and the objects it points into."""
        keep: list[Any] = []

        def ptr(array, ctype=ctypes.c_double):
            keep.append(array)
            return stepper.pointer(array, ctype)

        blocks = (stepper.Block * len(self.blocks))()
        for i, (b, f) in enumerate(zip(self.blocks, self._fmus, strict=True)):
            c = blocks[i]
            c.ratio = self.ratios[i]
            c.step = b.step
            if f is not None:
                fns = f.fns
                c.kind = stepper.FMU
                c.component = f.slave.component
                c.set_real = stepper.address(fns["fmi2SetReal"])
                c.do_step = stepper.address(fns["fmi2DoStep"])
                c.get_real = stepper.address(fns["fmi2GetReal"])
                c.n_in, c.n_out = f.n_in, f.n_out
                c.in_vr = ctypes.cast(f.in_vr, ctypes.POINTER(ctypes.c_uint))
                c.in_idx = ptr(f.in_idx, ctypes.c_ssize_t)
                c.in_buf = ctypes.cast(f.in_buf, ctypes.POINTER(ctypes.c_double))
                c.out_vr = ctypes.cast(f.out_vr, ctypes.POINTER(ctypes.c_uint))
                c.out_first = f.out_slice.start
            elif isinstance(b, TableBlock):
                c.kind = stepper.TABLE
                c.n_out = len(b.output_names)
                c.out_first = self._py_out[i].start
                c.table = ptr(self._tables[i])
                c.n_rows = len(self._tables[i])
            else:
                c.kind = stepper.PYTHON
        sys_ = stepper.System()
        sys_.n_blocks = len(self.blocks)
        sys_.blocks = blocks
        sys_.jacobi = self.order == "jacobi"
        sys_.macro = self.macro
        sys_.n_signals = len(self.signals)
        sys_.signals = ptr(self.signals)
        sys_.prev = ptr(self._prev)
        self._py_error: BaseException | None = None
        callback = stepper.PYTHON_FN(self._callback)
        keep += [blocks, callback]
        sys_.python = callback
        sys_.record_every = self.record_every
        sys_.n_cols = len(self.record_names)
        (bc, bs), (ac, as_) = self._rec_before, self._rec_after
        sys_.n_before, sys_.n_after = len(bc), len(ac)
        sys_.before_col, sys_.before_sig = ptr(bc, ctypes.c_ssize_t), ptr(bs, ctypes.c_ssize_t)
        sys_.after_col, sys_.after_sig = ptr(ac, ctypes.c_ssize_t), ptr(as_, ctypes.c_ssize_t)
        sys_.t_rec, sys_.rec = ptr(t_rec), ptr(rec)
        sys_.n_rows_cap = len(t_rec)
        sys_.timing = int(timing)
        return sys_, keep

    def _on_sigint(self, signum: int, frame: Any) -> None:
        self._interrupted = True

    def _callback(self, i: int, t: float) -> int:
        # An exception must not cross the C loop: keep it, stop, raise it in run().
        if self._interrupted:
            return 1
        try:
            self._python_step(i, t)
        except BaseException as exc:  # re-raised by _failed, outside the C loop
            self._py_error = exc
            return 1
        return 0

    def _failed(self, rc: int, state: stepper.State) -> None:
        name = self.blocks[state.block].name if 0 <= state.block < len(self.blocks) else None
        if rc == stepper.PYTHON_FAILED:
            exc, self._py_error = self._py_error, None
            if exc is not None:
                raise exc
            raise RuntimeError(f"{name}: the Python block stopped the run at t = {state.t:.6g} s "
                               "without an exception")
        f = self._fmus[state.block] if name is not None else None
        if rc == stepper.FMU_FAILED and f is not None:
            f.check(state.status, stepper.CALL_NAMES[state.call], state.t)
        reason = (stepper.REASONS[state.reason] if 0 <= state.reason < len(stepper.REASONS)
                  else f"reason {state.reason}")
        where = f"block {name!r}" if name is not None else "the system"
        raise RuntimeError(f"cosim stepper: bad plan for {where}: {reason} (result {rc})")

    def _initialize(self, t_final: float) -> None:
        for f in self._fmus:
            if f is not None:
                f.log.clear()  # a failure quotes this run's messages only
        for i, fmu in enumerate(self._fmus):
            # Python and table blocks produce their t = 0 outputs before the FMUs start
            if i in self._tables:
                self.signals[self._py_out[i]] = self._tables[i][0]
            elif fmu is None:
                self._python_step(i, 0.0, self.signals)
        for f in self._fmus:
            if f is None:
                continue
            f.slave.instantiate(callbacks=f.callbacks, loggingOn=False)
            f.check(f.fns["fmi2SetupExperiment"](f.slave.component, 0, 0.0, 0.0, 1, t_final),
                    "fmi2SetupExperiment", 0.0)
            for name, value in f.block.parameters.items():
                self._set_start(f, name, value)
            f.check(f.fns["fmi2EnterInitializationMode"](f.slave.component),
                    "fmi2EnterInitializationMode", 0.0)
            if f.n_in:
                self.signals.take(f.in_idx, out=f.in_np)
                f.check(f.fns["fmi2SetReal"](f.slave.component, f.in_vr, f.n_in, f.in_buf),
                        "fmi2SetReal", 0.0)
            f.check(f.fns["fmi2ExitInitializationMode"](f.slave.component),
                    "fmi2ExitInitializationMode", 0.0)
            if f.n_out:
                f.check(f.fns["fmi2GetReal"](f.slave.component, f.out_vr, f.n_out, f.out_ptr),
                        "fmi2GetReal", 0.0)

    def _set_start(self, f: _Fmu, name: str, value: Any) -> None:
        v = f.real(name)
        vr = (ctypes.c_uint * 1)(v.valueReference)
        if v.type == "Real":
            if not math.isfinite(float(value)):
                raise CosimError(f"{f.name}: parameter {name} = {value} is not finite")
            rc = f.fns["fmi2SetReal"](f.slave.component, vr, 1, (ctypes.c_double * 1)(value))
        elif v.type in ("Integer", "Enumeration"):
            rc = f.fns["fmi2SetInteger"](f.slave.component, vr, 1, (ctypes.c_int * 1)(int(value)))
        elif v.type == "Boolean":
            rc = f.fns["fmi2SetBoolean"](f.slave.component, vr, 1, (ctypes.c_int * 1)(bool(value)))
        else:
            raise CosimError(f"{f.name}: cannot set {name} of type {v.type}")
        f.check(rc, f"setting {name}", 0.0)

    def _terminate(self) -> None:
        for f in self._fmus:
            if f is None or getattr(f.slave, "component", None) is None:
                continue
            # Raw calls: a failed instance may refuse fmi2Terminate, and fmpy's
            # freeInstance would also unload the library we keep for the next run.
            f.fns["fmi2Terminate"](f.slave.component)
            f.fns["fmi2FreeInstance"](f.slave.component)
            f.slave.component = None


def _ratio(name: str, step: float, macro: float) -> int:
    r = round(step / macro)
    if r < 1 or abs(r * macro - step) > 1e-9 * step:
        raise ValueError(f"{name}: step {step} s is not a whole multiple of the macro step "
                         f"{macro} s")
    return r
