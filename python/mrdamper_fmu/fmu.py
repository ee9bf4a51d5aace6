"""Loading and driving MRDamper.fmu (FMI 2.0 Co-Simulation) or MRDamper-fmi3.fmu (FMI 3.0) through fmpy.

``DamperFMU`` wraps one fmpy ``FMU2Slave`` (or ``FMU3Slave``) instance with the calls a
co-simulation master needs (set inputs, do a step, read outputs), with the same API for both FMI
versions: the two FMUs share names and value references, and their outputs are bit-identical.
fmpy instantiates, initializes and terminates the FMU; the per-step calls (``fmi2SetReal``,
``fmi2GetReal``, ``fmi2GetInteger``, ``fmi2DoStep``, ``fmi2SetRealInputDerivatives``, or
``fmi3SetFloat64``, ``fmi3GetFloat64``, ``fmi3GetInt32``, ``fmi3DoStep``) go to the FMU's functions
through ctypes directly, on pre-built buffers and cached value references, without fmpy's wrappers
(in about half the time of a call through them). Every status they return is checked; anything but
OK or Warning raises ``FMIError`` with the FMU's logged message, and the FMU's warnings
(``logStatusWarning``, enabled by default) are shown once each as ``FMUWarning``.
``setter``, ``getter``, ``integer_getter`` and ``row_writer`` are the fastest form (one bound
function per call site). Variable names are those of docs/interface.md: ``OUTPUTS`` are the Real
outputs of identifier models 1 and 2 (and the plant), ``BW_OUTPUTS`` those of the Bouc-Wen bank
(identifier_model = 3, docs/model.md §8) and the general inverse, with the Integer ``bw_selected``.
"""

from __future__ import annotations

import atexit
import os
import shutil
import tempfile
import warnings
from ctypes import c_bool, c_double, c_int, c_size_t, c_uint, c_void_p, pointer
from pathlib import Path
from typing import Iterable, Mapping, Sequence

import numpy as np

# The inputs, in the CLI's column order; F_desired (docs/model.md §8) only feeds v_inverse.
INPUTS = ("x", "xdot", "v", "F_measured", "F_desired")
# The Real outputs of the paper's identifier and the observer bank (one fmi2GetReal: the rows of
# ``outputs_array``, ``outputs_into``, ``row_writer``); the Bouc-Wen bank's are BW_OUTPUTS.
OUTPUTS = (
    "F", "F_hat", "F_error", "theta1", "theta2", "theta3", "theta4",
    "sigma0", "sigma1", "a0", "a1", "z_hat", "z", "y", "u",
    *(f"bank_theta_{i}" for i in range(1, 21)),
    "yield_force", "post_yield_damping", "stiffness_hat", "force_offset", "F_hat_v0", "dF_hat_dv",
)
BANK_THETA = tuple(f"bank_theta_{i}" for i in range(1, 21))
THETA = ("theta1", "theta2", "theta3", "theta4")
# The Bouc-Wen bank (identifier_model = 3, docs/model.md §8) and the general inverse, in the
# CLI's column order: θ̂ of the reported model m*, its ρ, m* itself (an Integer output), û, the
# second derivative of the steady-voltage map and its inverse.
BW_THETA = tuple(f"bw_theta_{i}" for i in range(1, 24))
BW_OUTPUTS = (*BW_THETA, "bw_rho", "bw_selected", "u_hat", "d2F_hat_dv2", "v_inverse")
INTEGER_OUTPUTS = ("bw_selected",)
BW_REAL_OUTPUTS = tuple(n for n in BW_OUTPUTS if n not in INTEGER_OUTPUTS)
# The reference CLI's CSV header (time, the inputs, the outputs).
CSV_HEADER = ("time",) + INPUTS + OUTPUTS + BW_OUTPUTS

FMU_FILENAME = "MRDamper.fmu"


class FMUNotFoundError(FileNotFoundError):
    pass


def repository_root() -> Path | None:
    """The repository this package sits in (python/mrdamper_fmu/ → ../..), if it looks like one."""
    here = Path(__file__).resolve().parent.parent.parent
    return here if (here / "Cargo.toml").is_file() else None


def default_fmu_path() -> Path:
    """``$MRDAMPER_FMU``, else target/fmu/MRDamper.fmu of the enclosing repository or of the
    current directory or one of its parents."""
    env = os.environ.get("MRDAMPER_FMU")
    if env:
        return Path(env)
    candidates = []
    root = repository_root()
    if root is not None:
        candidates.append(root / "target" / "fmu" / FMU_FILENAME)
    cwd = Path.cwd().resolve()
    for d in (cwd, *cwd.parents):
        candidates.append(d / "target" / "fmu" / FMU_FILENAME)
    for c in candidates:
        if c.is_file():
            return c
    return candidates[0] if candidates else Path("target/fmu") / FMU_FILENAME


def require_fmu(path: str | os.PathLike | None = None) -> Path:
    p = Path(path) if path is not None else default_fmu_path()
    if not p.is_file():
        raise FMUNotFoundError(
            f"{p} not found: build it with `python packaging/build_fmu.py` from the repository root "
            "or set MRDAMPER_FMU to the path of MRDamper.fmu"
        )
    return p


class _Extracted:
    """An FMU unzipped once per process (per path and modification time)."""

    _cache: dict[tuple[str, int], "_Extracted"] = {}

    def __init__(self, path: Path):
        import fmpy

        self.path = path
        self.model_description = fmpy.read_model_description(str(path))
        self.dir = tempfile.mkdtemp(prefix="MRDamper_fmu_")
        fmpy.extract(str(path), unzipdir=self.dir)
        self.variables = {v.name: v for v in self.model_description.modelVariables}

    @classmethod
    def get(cls, path: Path) -> "_Extracted":
        p = path.resolve()
        key = (str(p), p.stat().st_mtime_ns)
        if key not in cls._cache:
            cls._cache[key] = cls(p)
        return cls._cache[key]

    @classmethod
    def cleanup(cls):
        for e in cls._cache.values():
            shutil.rmtree(e.dir, ignore_errors=True)
        cls._cache.clear()


atexit.register(_Extracted.cleanup)


def model_description(path: str | os.PathLike | None = None):
    """fmpy's ModelDescription of the FMU."""
    return _Extracted.get(require_fmu(path)).model_description


def variable_kind(var) -> str:
    """"Real", "Integer" or "Boolean": the FMI 2.0 type name of a variable of either FMI version
    (FMI 3.0 calls them Float64, Int32, Boolean)."""
    try:
        return _KINDS[var.type]
    except KeyError:
        raise TypeError(f"{var.name}: unsupported type {var.type}") from None


_KINDS = {"Real": "Real", "Float64": "Real", "Integer": "Integer", "Int32": "Integer", "Boolean": "Boolean"}


def default_start_values(path: str | os.PathLike | None = None) -> dict[str, float]:
    """The start values of every parameter in the FMU's modelDescription.xml."""
    out = {}
    for v in model_description(path).modelVariables:
        if v.causality == "parameter" and v.start is not None:
            out[v.name] = {"Real": float, "Integer": int, "Boolean": lambda s: str(s).lower() in ("true", "1")}[
                variable_kind(v)](v.start)
    return out


class FMIError(RuntimeError):
    pass


class FMUWarning(UserWarning):
    """A warning the FMU reported (log category ``logStatusWarning``), e.g. a negative voltage
    treated as 0 V. Shown once per message (Python's default warning filter); silence them with
    ``warnings.simplefilter("ignore", mrdamper_fmu.FMUWarning)``."""


# the registry of the FMU warnings already shown (see DamperFMU._show_warnings)
_WARNING_REGISTRY: dict = {}

# The log categories the helpers switch on by default: the FMU's warnings and errors (errors are
# reported whatever the setting; naming them keeps them on should that change). Debug logging
# (logEvents, logCalls) stays off unless ``logging=True``.
DEFAULT_LOG_CATEGORIES = ("logStatusWarning", "logStatusError")

# The FMI 3.0 names of the per-step functions (a refused call's FMIError names the function called).
_FMI3_NAMES = {"fmi2SetReal": "fmi3SetFloat64", "fmi2GetReal": "fmi3GetFloat64",
               "fmi2GetInteger": "fmi3GetInt32", "fmi2DoStep": "fmi3DoStep"}


def _status_text(function: str, status: int) -> str:
    """fmpy's wording of a refused call, without its full stop: "fmi2DoStep failed with status 3 (error)"."""
    from fmpy.fmi1 import FMICallException

    return str(FMICallException(function=function, status=status)).rstrip(".")


class DamperFMU:
    """One instance of MRDamper.fmu (FMI 2.0) or MRDamper-fmi3.fmu (FMI 3.0), initialized and
    ready to step from ``start_time``.

    >>> with DamperFMU(start_values=preset("spencer1997")) as d:
    ...     d.set_inputs(x=0.0, xdot=0.1, v=1.0)
    ...     d.do_step(1e-3)
    ...     d.output("F")

    ``start_values`` sets parameters (by interface name) before initialization; ``inputs0``
    (x, xdot, v, F_measured[, F_desired], a sequence or a mapping by name) are set during
    initialization (y(0) = x(0)). ``time`` is the current
    communication point; ``do_step(h)`` advances it by h.

    The FMU's warnings (``logStatusWarning``) are on: each distinct message is shown once, as an
    ``FMUWarning`` through Python's ``warnings`` (or, given ``log_stream``, written there as
    "[name] warning: message"). Its errors are the text of the ``FMIError`` the refused call
    raises. ``logging=True`` also switches on the FMU's debug logging (every category: events and
    a trace of every call, kept in ``log``). ``log`` holds every message received, as
    (status, category, message).
    """

    def __init__(self, path: str | os.PathLike | None = None, start_values: Mapping | None = None,
                 *, name: str = "damper", start_time: float = 0.0,
                 inputs0: Mapping | Sequence | None = None, logging: bool = False,
                 log_stream=None):
        # close() (also from __del__ when this raises) needs these first
        self._fmu = None
        self._closed = False
        # terminate is legal only once initialization is done (FMI state machines)
        self._initialized = False
        self.path = require_fmu(path)
        ex = _Extracted.get(self.path)
        self.model_description = ex.model_description
        self.variables = ex.variables
        self.fmi_version = str(self.model_description.fmiVersion)
        if self.fmi_version.startswith("3"):
            self._v3 = True
        elif self.fmi_version.startswith("2"):
            self._v3 = False
        else:
            raise FMIError(f"{self.path.name} is an FMI {self.fmi_version} FMU: the helpers support FMI 2.0 and 3.0")
        if self.model_description.coSimulation is None:
            raise FMIError(f"{self.path.name} has no Co-Simulation interface")
        self.name = name
        self.log: list[tuple[int, str, str]] = []
        self._log_stream = log_stream
        # warnings received during a call, shown when it returns (not from inside the logger
        # callback: an exception there, e.g. from a "-W error" filter, would be lost in ctypes)
        self._pending: list[str] = []
        self._shown: set[str] = set()
        # self.log[:_reported] is already in an FMIError's text (each message is reported once)
        self._reported = 0
        if self._v3:
            self._instantiate_fmi3(ex, logging)
        else:
            self._instantiate_fmi2(ex, logging)
        self._c = self._fmu.component
        self._cc = c_void_p(self._c)
        categories = [c.name for c in self.model_description.logCategories]
        wanted = [c for c in DEFAULT_LOG_CATEGORIES if c in categories]
        if not logging and wanted:
            self._guard(lambda: self._fmu.setDebugLogging(True, wanted))
        self._bind_functions()
        self._sizes = [c_size_t(i) for i in range(len(OUTPUTS) + 1)]
        self._vr_cache: dict[str, int] = {}

        vr = self.value_reference
        # x, xdot, v, F_measured[, F_desired] (an FMU before docs/model.md §8 has no F_desired)
        self._has_f_desired = "F_desired" in self.variables
        names_in = INPUTS if self._has_f_desired else INPUTS[:4]
        self._in_vr = (c_uint * len(names_in))(*[vr(n) for n in names_in])
        self._in_val = (c_double * len(names_in))()
        # x, xdot, v, F_desired: F_desired set without F_measured
        self._in_vr_fd = (c_uint * 4)(*[vr(n) for n in (*INPUTS[:3], names_in[-1])])
        self._int_vr = (c_uint * 1)()
        self._int_val = (c_int * 1)()
        self._out_vr = (c_uint * len(OUTPUTS))(*[vr(n) for n in OUTPUTS])
        self._out_val = (c_double * len(OUTPUTS))()
        self._out_np = np.frombuffer(self._out_val, dtype=np.float64)  # a view of _out_val
        self._one_vr = (c_uint * 1)()
        self._one_val = (c_double * 1)()
        self._der_vr = (c_uint * 2)(vr("xdot"), vr("v"))
        self._der_order = (c_int * 2)(1, 1)
        self._der_val = (c_double * 2)()

        self.start_time = float(start_time)
        self.time = float(start_time)
        if self._v3:
            # FMI 3.0 has no fmi3SetupExperiment: the start time comes with fmi3EnterInitializationMode
            if start_values:
                self.set(start_values)
            self._guard(lambda: self._fmu.enterInitializationMode(startTime=self.start_time))
        else:
            self._guard(lambda: self._fmu.setupExperiment(startTime=self.start_time))
            if start_values:
                self.set(start_values)
            self._guard(self._fmu.enterInitializationMode)
        if inputs0 is not None:
            if isinstance(inputs0, Mapping):
                self.set(dict(inputs0))
            else:
                self.set_inputs(*inputs0)
        self._guard(self._fmu.exitInitializationMode)
        self._initialized = True

    def _instantiate_fmi2(self, ex, logging: bool):
        from fmpy import calloc, free
        from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                               fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)

        self._logger = fmi2CallbackLoggerTYPE(self._on_log2)
        cb = fmi2CallbackFunctions()
        cb.logger = self._logger
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self._callbacks = cb
        md = self.model_description
        self._fmu = FMU2Slave(guid=md.guid, unzipDirectory=ex.dir,
                              modelIdentifier=md.coSimulation.modelIdentifier, instanceName=self.name)
        self._instantiate(lambda: self._fmu.instantiate(callbacks=cb, loggingOn=logging))

    def _instantiate_fmi3(self, ex, logging: bool):
        from fmpy.fmi3 import FMU3Slave

        md = self.model_description
        self._fmu = FMU3Slave(guid=md.guid, unzipDirectory=ex.dir,
                              modelIdentifier=md.coSimulation.modelIdentifier, instanceName=self.name)
        # fmpy keeps the ctypes callback it makes of _on_log3 alive (FMU3Slave.logMessage)
        self._instantiate(lambda: self._fmu.instantiate(loggingOn=logging, logMessage=self._on_log3))

    def _instantiate(self, call):
        try:
            call()
        except Exception as e:  # fmpy: "Failed to instantiate FMU"; the FMU logged why
            function = "fmi3InstantiateCoSimulation" if self._v3 else "fmi2Instantiate"
            raise FMIError(self._with_messages(f"{function} failed", function)) from e

    def _bind_functions(self):
        """The per-step functions, called without fmpy's wrappers, with the FMI 2.0 signatures
        (for FMI 3.0, thin adapters to the fmi3 functions)."""
        # ``dll[name]`` makes a new function object each time (``dll.name`` would be fmpy's own,
        # whose argtypes must stay as they are). They have no argtypes: every argument is passed as
        # a ctypes instance of its C type (the component as c_void_p, counts as c_size_t, times as
        # c_double, arrays for the pointers), which ctypes hands over as it is; converting through
        # argtypes costs about as much as the call itself. A Python int or float passed by mistake
        # is an ArgumentError, not a wrong call.
        dll = self._fmu.dll
        if not self._v3:
            self._raw_set_real = self._bind(dll, "fmi2SetReal")
            self._raw_get_real = self._bind(dll, "fmi2GetReal")
            self._raw_do_step = self._bind(dll, "fmi2DoStep")
            self._raw_set_der = self._bind(dll, "fmi2SetRealInputDerivatives")
            self._raw_get_integer = self._bind(dll, "fmi2GetInteger")
            self._true = c_int(1)  # noSetFMUStatePriorToCurrentPoint
            self._t_c, self._h_c = c_double(), c_double()
            return
        set_f64, get_f64 = self._bind(dll, "fmi3SetFloat64"), self._bind(dll, "fmi3GetFloat64")
        get_i32, step = self._bind(dll, "fmi3GetInt32"), self._bind(dll, "fmi3DoStep")
        # fmi3Set/GetFloat64 and fmi3GetInt32 take nValues after the values: one per scalar here
        self._raw_set_real = lambda c, vr, n, val: set_f64(c, vr, n, val, n)
        self._raw_get_real = lambda c, vr, n, val: get_f64(c, vr, n, val, n)
        self._raw_get_integer = lambda c, vr, n, val: get_i32(c, vr, n, val, n)
        # fmi3DoStep's outputs (event handling needed, terminate, early return, last successful
        # time): this FMU has no events and never returns early (modelDescription.xml)
        flags = [pointer(c_bool()) for _ in range(3)]
        last = pointer(c_double())
        self._raw_do_step = lambda c, t, h, no_prior: step(c, t, h, no_prior, *flags, last)
        # FMI 3.0 has no input derivatives: inputs are held over a step, which is what zero
        # derivatives mean in FMI 2.0 (set_input_derivatives refuses any other value)
        self._raw_set_der = lambda c, vr, n, order, val: 0
        self._true = c_bool(True)
        self._t_c, self._h_c = c_double(), c_double()

    # -- logging and errors ------------------------------------------------------------------

    def _on_log2(self, env, instance, status, category, message):
        # the FMU escapes '%' as '%%' for FMI 2.0's printf-style logger
        self._record(status, category, (message.decode("utf-8", "replace") if message else "").replace("%%", "%"))

    def _on_log3(self, env, status, category, message):
        self._record(status, category, message.decode("utf-8", "replace") if message else "")

    def _record(self, status, category, msg: str):
        cat = category.decode("utf-8", "replace") if category else ""
        self.log.append((int(status), cat, msg))
        if int(status) == 1:
            self._pending.append(msg)

    def _show_warnings(self):
        """Shows the warnings received since the last call, each distinct message once."""
        pending, self._pending = self._pending, []
        for msg in pending:
            if msg in self._shown:
                continue
            self._shown.add(msg)
            if self._log_stream is not None:
                self._log_stream.write(f"[{self.name}] warning: {msg}\n")
            else:
                # attributed to the FMU file (no Python source line to show) and kept in one
                # registry, so that Python's default filter shows each message once per process,
                # not once per instance or call site
                warnings.warn_explicit(f"{self.name}: {msg}", FMUWarning, filename=str(self.path), lineno=0,
                                       module=__name__, registry=_WARNING_REGISTRY)

    def _with_messages(self, text: str, function: str) -> str:
        """``text`` followed by the errors the FMU logged since the last FMIError (each one once,
        without the function name the FMU starts it with: ``text`` has it)."""
        new, self._reported = self.log[self._reported:], len(self.log)
        self._show_warnings()
        msgs = []
        for s, _, m in new:
            if s < 2:
                continue
            if m.startswith(function + ": "):
                m = m[len(function) + 2:]
            if m not in msgs:
                msgs.append(m)
        return f"{text}: {'; '.join(msgs)}" if msgs else text

    def _guard(self, call):
        from fmpy.fmi1 import FMICallException

        try:
            result = call()
        except FMICallException as e:
            # fmpy's text is "fmi2DoStep failed with status 3 (error)."; the FMU's own message
            # (through the logger) says why
            raise FMIError(self._with_messages(str(e).rstrip("."), e.function)) from e
        if self._pending:
            self._show_warnings()
        return result

    @staticmethod
    def _bind(dll, name):
        f = dll[name]
        f.argtypes = None
        f.restype = c_int  # fmi2Status / fmi3Status
        return f

    def _check(self, function: str, status: int):
        """A direct call returned ``status`` (not OK): shows its warnings if it is a Warning,
        else raises the FMIError of a refused call."""
        if status == 1:
            self._show_warnings()
            return
        raise self._refused(function, status)

    def _refused(self, function: str, status: int) -> FMIError:
        """The FMIError of a direct call that returned ``status`` (not OK or Warning), with the
        FMU's own messages (through the logger), worded as ``_guard`` words fmpy's exceptions."""
        from fmpy.fmi1 import FMICallException

        if self._v3:
            function = _FMI3_NAMES.get(function, function)
        err = FMIError(self._with_messages(_status_text(function, status), function))
        err.__cause__ = FMICallException(function=function, status=status)
        return err

    def _closed_error(self) -> FMIError:
        return FMIError(f"{self.name}: the FMU instance is closed")

    # -- variables -----------------------------------------------------------------------------

    def value_reference(self, name: str) -> int:
        try:
            return self.variables[name].valueReference
        except KeyError:
            raise KeyError(f"{name!r} is not a variable of {self.path.name}") from None

    # fmpy's setters and getters by kind, per FMI version
    _SETTERS = {False: {"Real": "setReal", "Integer": "setInteger", "Boolean": "setBoolean"},
                True: {"Real": "setFloat64", "Integer": "setInt32", "Boolean": "setBoolean"}}
    _GETTERS = {False: {"Real": "getReal", "Integer": "getInteger", "Boolean": "getBoolean"},
                True: {"Real": "getFloat64", "Integer": "getInt32", "Boolean": "getBoolean"}}
    _CONVERT = {"Real": float, "Integer": int, "Boolean": bool}

    def set(self, values: Mapping):
        """Sets variables by name with the setter of their type (Real, Integer, Boolean; FMI 3.0:
        Float64, Int32, Boolean)."""
        for name, value in values.items():
            var = self.variables.get(name)
            if var is None:
                raise KeyError(f"{name!r} is not a variable of {self.path.name}")
            kind = variable_kind(var)
            setter = getattr(self._fmu, self._SETTERS[self._v3][kind])
            r, x = var.valueReference, self._CONVERT[kind](value)
            self._guard(lambda: setter([r], [x]))

    def get(self, name: str):
        var = self.variables.get(name)
        if var is None:
            raise KeyError(f"{name!r} is not a variable of {self.path.name}")
        kind = variable_kind(var)
        getter = getattr(self._fmu, self._GETTERS[self._v3][kind])
        r = var.valueReference
        return self._CONVERT[kind](self._guard(lambda: getter([r]))[0])

    # -- the fast path of a co-simulation step ----------------------------------------------------
    #
    # Direct ctypes calls; a status other than OK = 0 and Warning = 1 (Discard, Error, Fatal,
    # Pending, or a code outside the FMI range; the codes are the same in FMI 2.0 and 3.0) raises
    # FMIError, a Warning shows the FMU's warning. ``if status:`` costs the OK path one test. A
    # closed instance raises instead of calling the FMU.

    def _cached_vr(self, name: str) -> int:
        """``value_reference(name)``, remembered."""
        vr = self._vr_cache.get(name)
        if vr is None:
            vr = self._vr_cache[name] = self.value_reference(name)
        return vr

    def _real_vr(self, name: str) -> int:
        var = self.variables.get(name)
        if var is not None and variable_kind(var) != "Real":
            raise TypeError(f"{name} is a {variable_kind(var)} variable, not a Real")
        return self._cached_vr(name)

    def set_inputs(self, x: float, xdot: float, v: float = 0.0, F_measured: float | None = None,
                   F_desired: float | None = None):
        """Sets x, xdot, v (and F_measured, F_desired if given) for the current communication
        point, with one fmi2SetReal. F_desired (the force a controller wants) only changes the
        output v_inverse (docs/model.md §8)."""
        if self._closed:
            raise self._closed_error()
        iv = self._in_val
        iv[0] = x
        iv[1] = xdot
        iv[2] = v
        n = 3
        vrs = self._in_vr
        if F_desired is not None:
            if not self._has_f_desired:
                raise KeyError(f"'F_desired' is not a variable of {self.path.name}")
            if F_measured is not None:
                iv[3] = F_measured
                iv[4] = F_desired
                n = 5
            else:
                iv[3] = F_desired
                vrs = self._in_vr_fd
                n = 4
        elif F_measured is not None:
            iv[3] = F_measured
            n = 4
        status = self._raw_set_real(self._cc, vrs, self._sizes[n], iv)
        if status:
            self._check("fmi2SetReal", status)

    def set_input_derivatives(self, xddot: float = 0.0, vdot: float = 0.0):
        """First-order input derivatives for the next step (d xdot/dt, dv/dt). FMI 3.0 has no
        input derivatives (inputs are held over a step): there only zeros are accepted."""
        if self._closed:
            raise self._closed_error()
        if self._v3 and (xddot != 0.0 or vdot != 0.0):
            raise FMIError(f"{self.path.name} is an FMI 3.0 FMU: FMI 3.0 has no input derivatives "
                           "(inputs are held over a step); use the FMI 2.0 FMU to interpolate them")
        self._der_val[0] = xddot
        self._der_val[1] = vdot
        status = self._raw_set_der(self._cc, self._der_vr, self._sizes[2], self._der_order, self._der_val)
        if status:
            self._check("fmi2SetRealInputDerivatives", status)

    def do_step(self, h: float, t: float | None = None):
        """fmi2DoStep (fmi3DoStep) from ``t`` (default: the current time) over ``h``."""
        if self._closed:
            raise self._closed_error()
        t0 = self.time if t is None else t
        self._t_c.value = t0
        self._h_c.value = h
        status = self._raw_do_step(self._cc, self._t_c, self._h_c, self._true)
        if status:
            self._check("fmi2DoStep", status)
        self.time = t0 + h

    def _get_all(self):
        """All outputs (order ``OUTPUTS``) into ``self._out_val`` (``self._out_np`` views it)."""
        if self._closed:
            raise self._closed_error()
        status = self._raw_get_real(self._cc, self._out_vr, self._sizes[len(OUTPUTS)], self._out_val)
        if status:
            self._check("fmi2GetReal", status)

    def outputs_array(self) -> np.ndarray:
        """All outputs, in the order of ``OUTPUTS``."""
        self._get_all()
        return self._out_np.copy()

    def outputs_into(self, row: np.ndarray):
        """Writes all outputs (order ``OUTPUTS``) into ``row`` (a float64 array of length ``len(OUTPUTS)``)."""
        self._get_all()
        row[:] = self._out_np

    def outputs(self) -> dict[str, float]:
        return dict(zip(OUTPUTS, self.outputs_array().tolist()))

    def output(self, name: str) -> float:
        """One Real variable (fast path: the value reference is cached, one direct fmi2GetReal)."""
        if self._closed:
            raise self._closed_error()
        vr = self._vr_cache.get(name)
        self._one_vr[0] = vr if vr is not None else self._cached_vr(name)
        status = self._raw_get_real(self._cc, self._one_vr, self._sizes[1], self._one_val)
        if status:
            self._check("fmi2GetReal", status)
        return self._one_val[0]

    def integer(self, name: str) -> int:
        """One Integer variable, e.g. ``bw_selected`` (one direct fmi2GetInteger)."""
        if self._closed:
            raise self._closed_error()
        var = self.variables.get(name)
        if var is None:
            raise KeyError(f"{name!r} is not a variable of {self.path.name}")
        if variable_kind(var) != "Integer":
            raise TypeError(f"{name} is a {variable_kind(var)} variable, not an Integer")
        self._int_vr[0] = self._cached_vr(name)
        status = self._raw_get_integer(self._cc, self._int_vr, self._sizes[1], self._int_val)
        if status:
            self._check("fmi2GetInteger", status)
        return int(self._int_val[0])

    def integer_getter(self, *names: str):
        """Like ``getter`` for Integer variables (``bw_selected``): a function of no arguments
        returning the int (one name) or a tuple of ints, one fmi2GetInteger per call."""
        if not names:
            raise ValueError("integer_getter() needs at least one variable name")
        for x in names:
            var = self.variables.get(x)
            if var is None:
                raise KeyError(f"{x!r} is not a variable of {self.path.name}")
            if variable_kind(var) != "Integer":
                raise TypeError(f"{x} is a {variable_kind(var)} variable, not an Integer")
        n = len(names)
        vr = (c_uint * n)(*[self._cached_vr(x) for x in names])
        val = (c_int * n)()
        raw, cc, cn, check = self._raw_get_integer, self._cc, c_size_t(n), self._check

        def get():
            if self._closed:
                raise self._closed_error()
            status = raw(cc, vr, cn, val)
            if status:
                check("fmi2GetInteger", status)
            return val[0] if n == 1 else tuple(val)

        get.__qualname__ = f"DamperFMU.integer_getter{names}"
        return get

    def getter(self, *names: str):
        """A function of no arguments that reads the Real variables ``names`` with one fmi2GetReal
        and returns the value (one name) or a tuple of the values (several), e.g.
        ``get_F = d.getter("F")``; ``get_F()``. Its buffers are its own, so getters and the other
        methods may be used in any order."""
        if not names:
            raise ValueError("getter() needs at least one variable name")
        n = len(names)
        vr = (c_uint * n)(*[self._real_vr(x) for x in names])
        val = (c_double * n)()
        raw, cc, cn, check = self._raw_get_real, self._cc, c_size_t(n), self._check

        def get():
            if self._closed:
                raise self._closed_error()
            status = raw(cc, vr, cn, val)
            if status:
                check("fmi2GetReal", status)
            return val[0] if n == 1 else tuple(val)

        get.__qualname__ = f"DamperFMU.getter{names}"
        return get

    def setter(self, *names: str):
        """A function ``set(*values)`` that sets the Real variables ``names`` (inputs, or tunable
        parameters) with one fmi2SetReal, e.g. ``set_motion = d.setter("x", "xdot")``;
        ``set_motion(0.001, 0.02)``. Only the named variables are sent to the FMU."""
        if not names:
            raise ValueError("setter() needs at least one variable name")
        n = len(names)
        vr = (c_uint * n)(*[self._real_vr(x) for x in names])
        val = (c_double * n)()
        raw, cc, cn, check = self._raw_set_real, self._cc, c_size_t(n), self._check

        if n == 1:
            def set_(a):
                if self._closed:
                    raise self._closed_error()
                val[0] = a
                status = raw(cc, vr, cn, val)
                if status:
                    check("fmi2SetReal", status)
        elif n == 2:
            def set_(a, b):
                if self._closed:
                    raise self._closed_error()
                val[0] = a
                val[1] = b
                status = raw(cc, vr, cn, val)
                if status:
                    check("fmi2SetReal", status)
        else:
            def set_(*values):
                if len(values) != n:
                    raise TypeError(f"expected {n} values ({', '.join(names)}), got {len(values)}")
                if self._closed:
                    raise self._closed_error()
                val[:] = values
                status = raw(cc, vr, cn, val)
                if status:
                    check("fmi2SetReal", status)

        set_.__qualname__ = f"DamperFMU.setter{names}"
        return set_

    def row_writer(self, rows: np.ndarray, names: Sequence[str] | None = None):
        """A function ``write(k)`` that reads all outputs (order ``OUTPUTS``; or the Real
        variables ``names``, e.g. ``OUTPUTS + BW_REAL_OUTPUTS``) with one fmi2GetReal straight
        into ``rows[k]``; ``rows`` must be a writeable C-contiguous float64 array of shape
        (n, len(OUTPUTS)) (or (n, len(names))); the function holds a reference to it."""
        if names is None:
            m, vr = len(OUTPUTS), self._out_vr
        else:
            names = tuple(names)
            if not names:
                raise ValueError("row_writer() needs at least one variable name")
            m = len(names)
            vr = (c_uint * m)(*[self._real_vr(x) for x in names])
        if not (isinstance(rows, np.ndarray) and rows.dtype == np.float64 and rows.ndim == 2
                and rows.shape[1] == m and rows.flags.c_contiguous and rows.flags.writeable):
            raise ValueError(f"rows must be a writeable C-contiguous float64 array of shape (n, {m})")
        nrows = rows.shape[0]
        base = rows.ctypes.data
        stride = rows.strides[0]
        raw, cc, cm, check = self._raw_get_real, self._cc, c_size_t(m), self._check
        dest = c_void_p()

        def write(k: int):
            if not 0 <= k < nrows:
                raise IndexError(f"row {k} out of range 0..{nrows - 1}")
            if self._closed:
                raise self._closed_error()
            dest.value = base + k * stride
            status = raw(cc, vr, cm, dest)
            if status:
                check("fmi2GetReal", status)

        write.rows = rows  # keeps the memory alive
        return write

    # -- FMU state --------------------------------------------------------------------------

    # (fmpy's FMU2Slave has the FMI 3.0 spellings getFMUState etc. as aliases)

    def get_state(self):
        return self._guard(self._fmu.getFMUState)

    def set_state(self, state, time: float):
        self._guard(lambda: self._fmu.setFMUState(state))
        self.time = time

    def free_state(self, state):
        self._guard(lambda: self._fmu.freeFMUState(state))

    # -- lifecycle ------------------------------------------------------------------------------

    def close(self):
        if self._closed:
            return
        self._closed = True
        if self._fmu is None:
            return
        if self._initialized:
            try:
                self._fmu.terminate()
            except Exception:
                pass
        try:
            self._fmu.freeInstance()
        except Exception:
            pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __del__(self):
        try:
            self.close()
        except Exception:
            pass
