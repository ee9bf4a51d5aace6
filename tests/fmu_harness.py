"""An exact, low-level driver of MRDamper.fmu for the tests, on top of fmpy's FMU2Slave.

Every FMI call goes through fmpy's ctypes wrappers, so a status above fmi2Warning raises
``fmpy.fmi1.FMICallException`` (with ``.status``). Each ``Damper`` instance installs its own
logger callback and ``componentEnvironment``, so the messages of one instance can be told from
those of another (and a message delivered with the wrong environment is recorded as such).

Row convention (shared with the Rust CLI, ``mrdamper simulate``): for each communication point
t_i, set the inputs for t_i, read all outputs (row i), then, unless i is the last point, call
``fmi2DoStep(t_i, t_{i+1} - t_i)``. Row 0 is read after ``fmi2ExitInitializationMode`` with the
inputs for t_0 set during initialization.
"""

from __future__ import annotations

import csv
import importlib.util
import itertools
from ctypes import byref, c_size_t
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable, Sequence

import numpy as np
from fmpy import calloc, free
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2Error,
    fmi2FMUstate,
    fmi2Integer,
    fmi2Real,
    fmi2True,
    fmi2ValueReference,
)

ROOT = Path(__file__).resolve().parent.parent

INPUTS = ("x", "xdot", "v", "F_measured", "F_desired")
# The outputs of identifier models 1 and 2 (and the plant), in the CLI's column order.
OUTPUTS_12 = (
    "F",
    "F_hat",
    "F_error",
    "theta1",
    "theta2",
    "theta3",
    "theta4",
    "sigma0",
    "sigma1",
    "a0",
    "a1",
    "z_hat",
    "z",
    "y",
    "u",
    *(f"bank_theta_{i}" for i in range(1, 21)),
    "yield_force",
    "post_yield_damping",
    "stiffness_hat",
    "force_offset",
    "F_hat_v0",
    "dF_hat_dv",
)
THETA = ("theta1", "theta2", "theta3", "theta4")
# The Bouc-Wen bank (identifier_model = 3) and the general inverse (docs/model.md §8), in the CLI's
# column order; bw_selected is the one Integer output.
BW_THETA = tuple(f"bw_theta_{i}" for i in range(1, 24))
BW_OUTPUTS = (*BW_THETA, "bw_rho", "bw_selected", "u_hat", "d2F_hat_dv2", "v_inverse")
INTEGER_OUTPUTS = ("bw_selected",)
# Every Real output (read with one fmi2GetReal per row): what ``Damper.outputs`` returns.
OUTPUTS = OUTPUTS_12 + tuple(n for n in BW_OUTPUTS if n not in INTEGER_OUTPUTS)
# The CLI's output header (src/io.rs output_header): time, the inputs, the outputs.
CLI_HEADER = ("time",) + INPUTS + OUTPUTS_12 + BW_OUTPUTS

# Plant parameter sets of docs/model.md §1, by interface name (SI units).
# The plant presets: the one Python copy lives in the helpers package (python/), which
# tests/test_examples_presets.py checks against `mrdamper presets`.
try:
    from mrdamper_fmu.presets import PRESETS
except ModuleNotFoundError:  # the package not pip-installed: use it from the repository
    import sys as _sys

    _sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "python"))
    from mrdamper_fmu.presets import PRESETS

__all__ = [
    "BW_OUTPUTS",
    "BW_THETA",
    "CLI_HEADER",
    "INTEGER_OUTPUTS",
    "OUTPUTS_12",
    "Damper",
    "FMICallException",
    "INPUTS",
    "LogRecord",
    "OUTPUTS",
    "PRESETS",
    "ROOT",
    "THETA",
    "Table",
    "bits",
    "column_mismatches",
    "read_csv",
    "write_csv",
]


# --------------------------------------------------------------------------------------------
# CSV


@dataclass
class Table:
    """A numeric CSV: header names and a float64 array (rows × columns), parsed with float()."""

    header: list[str]
    data: np.ndarray
    path: Path | None = None

    def __len__(self) -> int:
        return self.data.shape[0]

    def col(self, name: str) -> np.ndarray:
        return self.data[:, self.header.index(name)]

    def cols(self, names: Sequence[str]) -> np.ndarray:
        return self.data[:, [self.header.index(n) for n in names]]

    def head(self, rows: int) -> "Table":
        return Table(list(self.header), self.data[:rows].copy(), None)


def load_script(relative: str):
    """The module of a file of this repository that is not part of an importable package
    (examples/*.py, packaging/build_fmu.py), executed afresh at each call: tests patch its
    globals, and one test's patches must not reach another's."""
    path = ROOT / relative
    spec = importlib.util.spec_from_file_location(f"script_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def read_csv(path: Path | str) -> Table:
    """Reads a CSV of numbers; numpy's C parser (np.loadtxt), like Python's float(), gives the
    exact doubles of shortest round-trip text (checked bit for bit; it is ~2× faster on the
    CLI's 80-column CSVs). Anything it refuses is read cell by cell with float()."""
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = [h.strip() for h in next(reader)]
        body = [line for line in f if line.strip()]
    try:
        data = np.loadtxt(body, delimiter=",", dtype=np.float64, ndmin=2) if body else np.empty((0, len(header)))
        if data.shape != (len(body), len(header)):
            raise ValueError("ragged rows")
    except ValueError:
        rows = [[float(cell) for cell in row] for row in csv.reader(body) if row]
        data = np.array(rows, dtype=np.float64).reshape(-1, len(header))
    return Table(header, data, Path(path))


def write_csv(path: Path | str, header: Sequence[str], columns: Sequence[Iterable[float]]) -> Path:
    """Writes columns with repr() of each float (shortest round trip: the reader gets the same doubles)."""
    cols = [list(map(float, c)) for c in columns]
    n = len(cols[0])
    assert all(len(c) == n for c in cols), "ragged columns"
    with open(path, "w") as f:
        f.write(",".join(header) + "\n")
        for i in range(n):
            f.write(",".join(repr(c[i]) for c in cols) + "\n")
    return Path(path)


# --------------------------------------------------------------------------------------------
# comparisons


def bits(a: np.ndarray) -> np.ndarray:
    """The raw IEEE bits of a float64 array (for bit-for-bit comparisons, -0.0 != 0.0)."""
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


def column_mismatches(
    actual: np.ndarray,
    expected: np.ndarray,
    names: Sequence[str],
    rtol: float = 1e-12,
) -> list[str]:
    """Compares column by column: |a - b| <= rtol * max(|b|, scale), scale = the column's max |b|.

    Returns one line per failing column naming the worst row (empty list: all match). Non-finite
    values anywhere fail.
    """
    problems = []
    if actual.shape != expected.shape:
        return [f"shape {actual.shape} != expected {expected.shape}"]
    for k, name in enumerate(names):
        a = actual[:, k]
        b = expected[:, k]
        if not np.all(np.isfinite(a)):
            i = int(np.argmax(~np.isfinite(a)))
            problems.append(f"{name}: non-finite value {a[i]!r} at row {i}")
            continue
        if not np.all(np.isfinite(b)):
            i = int(np.argmax(~np.isfinite(b)))
            problems.append(f"{name}: non-finite reference value {b[i]!r} at row {i}")
            continue
        scale = float(np.max(np.abs(b))) if len(b) else 0.0
        bound = rtol * np.maximum(np.abs(b), scale)
        err = np.abs(a - b)
        bad = err > bound
        if np.any(bad):
            i = int(np.argmax(np.where(bad, err / np.where(bound > 0, bound, 1e-300), 0.0)))
            problems.append(
                f"{name}: {int(bad.sum())} rows differ; worst row {i}: {a[i]!r} vs {b[i]!r} "
                f"(|diff| = {err[i]:.3e}, bound {bound[i]:.3e})"
            )
    return problems


# --------------------------------------------------------------------------------------------
# the FMU


@dataclass
class LogRecord:
    env: int | None
    instance: str
    status: int
    category: str
    message: str  # with the FMU's %% escapes undone
    raw: str  # exactly as passed to the logger (a printf format string)


_environments = itertools.count(1)


@dataclass
class Damper:
    """One FMU instance with its own logger. Create through the ``damper`` fixture (freed after the test)."""

    fmu_dir: str
    md: object
    name: str = "damper"
    guid: str | None = None
    logging_on: bool = True
    instantiate_now: bool = True
    log: list[LogRecord] = field(default_factory=list)

    def __post_init__(self):
        md = self.md
        self.vars = {v.name: v for v in md.modelVariables}
        # A distinct, non-zero componentEnvironment per instance: the FMU must hand it back.
        self.env = 0x1000 + 16 * next(_environments)
        self._logger = fmi2CallbackLoggerTYPE(self._on_log)
        cb = fmi2CallbackFunctions()
        cb.logger = self._logger
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        cb.componentEnvironment = self.env
        self.callbacks = cb
        self.fmu = FMU2Slave(
            guid=self.guid if self.guid is not None else md.guid,
            modelIdentifier=md.coSimulation.modelIdentifier,
            unzipDirectory=self.fmu_dir,
            instanceName=self.name,
        )
        self._in_vr = (fmi2ValueReference * len(INPUTS))(*[self.vr(n) for n in INPUTS])
        self._in_val = (fmi2Real * len(INPUTS))()
        self._out_vr = (fmi2ValueReference * len(OUTPUTS))(*[self.vr(n) for n in OUTPUTS])
        self._out_val = (fmi2Real * len(OUTPUTS))()
        self._der_vr = (fmi2ValueReference * 2)(self.vr("xdot"), self.vr("v"))
        self._der_order = (fmi2Integer * 2)(1, 1)
        self._der_val = (fmi2Real * 2)()
        self.freed = False
        self.initialized = False
        if self.instantiate_now:
            self.instantiate()

    # -- logging

    def _on_log(self, env, instance, status, category, message):
        raw = message.decode("utf-8", "replace") if message else ""
        self.log.append(
            LogRecord(
                env=env,
                instance=instance.decode("utf-8", "replace") if instance else "",
                status=int(status),
                category=category.decode("utf-8", "replace") if category else "",
                message=raw.replace("%%", "%"),
                raw=raw,
            )
        )

    def errors(self) -> list[LogRecord]:
        return [r for r in self.log if r.status >= fmi2Error]

    def clear_log(self):
        self.log.clear()

    # -- lifecycle

    def instantiate(self):
        self.fmu.instantiate(callbacks=self.callbacks, loggingOn=self.logging_on)
        self.c = self.fmu.component

    def close(self):
        if self.freed:
            return
        self.freed = True
        if self.fmu.component is not None:
            self.fmu.fmi2FreeInstance(self.fmu.component)
        self.fmu.freeLibrary()

    # -- variables

    def vr(self, name: str) -> int:
        return self.vars[name].valueReference

    def set(self, values: dict):
        """Sets variables by name with the setter of their type (Real, Integer, Boolean)."""
        for name, value in values.items():
            var = self.vars[name]
            if var.type == "Real":
                self.fmu.setReal([var.valueReference], [float(value)])
            elif var.type == "Integer":
                self.fmu.setInteger([var.valueReference], [int(value)])
            elif var.type == "Boolean":
                self.fmu.setBoolean([var.valueReference], [bool(value)])
            else:
                raise TypeError(f"{name}: unsupported type {var.type}")

    def get(self, name: str):
        var = self.vars[name]
        if var.type == "Real":
            return self.fmu.getReal([var.valueReference])[0]
        if var.type == "Integer":
            return self.fmu.getInteger([var.valueReference])[0]
        if var.type == "Boolean":
            return bool(self.fmu.getBoolean([var.valueReference])[0])
        raise TypeError(f"{name}: unsupported type {var.type}")

    def set_inputs(self, values: Sequence[float]):
        """Sets the first len(values) inputs of INPUTS (x, xdot, v[, F_measured[, F_desired]])."""
        n = len(values)
        for k in range(n):
            self._in_val[k] = values[k]
        self.fmu.fmi2SetReal(self.c, self._in_vr, n, self._in_val)

    def set_input_derivatives(self, dxdot: float, dv: float):
        """fmi2SetRealInputDerivatives, order 1, on xdot (= xddot) and v."""
        self._der_val[0] = dxdot
        self._der_val[1] = dv
        self.fmu.fmi2SetRealInputDerivatives(self.c, self._der_vr, 2, self._der_order, self._der_val)

    def outputs(self) -> list[float]:
        self.fmu.fmi2GetReal(self.c, self._out_vr, len(OUTPUTS), self._out_val)
        return self._out_val[:]

    def integer_outputs(self) -> list[int]:
        """INTEGER_OUTPUTS (bw_selected), one fmi2GetInteger."""
        vr = [self.vr(n) for n in INTEGER_OUTPUTS]
        return list(self.fmu.getInteger(vr))

    def do_step(self, t: float, h: float):
        self.fmu.fmi2DoStep(self.c, t, h, fmi2True)

    # -- runs

    def initialize(self, params: dict | None = None, inputs: Sequence[float] | None = None, start_time: float = 0.0):
        """setupExperiment (no tolerance, no stop time) → parameters → enter init → inputs → exit init."""
        self.fmu.setupExperiment(startTime=start_time)
        if params:
            self.set(params)
        self.fmu.enterInitializationMode()
        if inputs is not None:
            self.set_inputs(inputs)
        self.fmu.exitInitializationMode()
        self.initialized = True

    def run(
        self,
        times: Sequence[float],
        inputs: Sequence[Sequence[float]],
        first: int = 0,
        last: int | None = None,
        hooks: dict[int, Callable[["Damper"], None]] | None = None,
        derivatives: Sequence[Sequence[float]] | None = None,
        integers: bool = False,
    ) -> np.ndarray:
        """Rows first..last (inclusive) of the row convention, continuing from the current state.

        The instance must stand at times[first]. Row i: set inputs[i], read the outputs; then, if
        i < last: run hooks[i] (if any), set derivatives[i] (if given), step to times[i+1]. It
        ends at times[last] with inputs[last] set and not stepped, so run(first=last) continues.
        Columns: OUTPUTS (Real); with ``integers`` also INTEGER_OUTPUTS (bw_selected, as floats)
        after them, read with fmi2GetInteger in the same row.
        """
        if last is None:
            last = len(times) - 1
        m = len(OUTPUTS)
        rows = np.empty((last - first + 1, m + (len(INTEGER_OUTPUTS) if integers else 0)))
        hooks = hooks or {}
        set_inputs, outputs, do_step = self.set_inputs, self.outputs, self.do_step
        if integers:
            ivr = (fmi2ValueReference * len(INTEGER_OUTPUTS))(*[self.vr(n) for n in INTEGER_OUTPUTS])
            ival = (fmi2Integer * len(INTEGER_OUTPUTS))()
            get_int, ni = self.fmu.fmi2GetInteger, len(INTEGER_OUTPUTS)
        for i in range(first, last + 1):
            set_inputs(inputs[i])
            if integers:
                rows[i - first, :m] = outputs()
                get_int(self.c, ivr, ni, ival)
                rows[i - first, m:] = ival[:]
            else:
                rows[i - first] = outputs()
            if i < last:
                hook = hooks.get(i)
                if hook is not None:
                    hook(self)
                if derivatives is not None:
                    self.set_input_derivatives(*derivatives[i])
                do_step(times[i], times[i + 1] - times[i])
        return rows

    def simulate(self, times, inputs, params=None, **kw) -> np.ndarray:
        """initialize(params, inputs[0], times[0]) then run over all of times."""
        self.initialize(params, inputs[0], times[0])
        return self.run(times, inputs, **kw)

    # -- FMU state

    def get_state(self, into: fmi2FMUstate | None = None) -> fmi2FMUstate:
        """fmi2GetFMUstate; with ``into`` an existing state is overwritten in place."""
        state = into if into is not None else fmi2FMUstate()
        self.fmu.fmi2GetFMUstate(self.c, byref(state))
        return state

    def set_state(self, state: fmi2FMUstate):
        self.fmu.fmi2SetFMUstate(self.c, state)

    def free_state(self, state: fmi2FMUstate):
        self.fmu.fmi2FreeFMUstate(self.c, byref(state))

    def serialize(self, state: fmi2FMUstate) -> bytes:
        return self.fmu.serializeFMUstate(state)

    def serialized_size(self, state: fmi2FMUstate) -> int:
        size = c_size_t()
        self.fmu.fmi2SerializedFMUstateSize(self.c, state, byref(size))
        return size.value

    def deserialize(self, blob: bytes) -> fmi2FMUstate:
        return self.fmu.deSerializeFMUstate(blob)
