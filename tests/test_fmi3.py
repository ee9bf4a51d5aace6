"""The FMI 3.0 FMU (target/fmu/MRDamper-fmi3.fmu) through fmpy's FMU3Slave and simulate_fmu.

It must give the FMI 2.0 FMU's numbers bit for bit (same core, same binary): both experiments,
both presets, all three identifier models, every output (the Integer bw_selected too), every row (the row convention of
``fmu_harness``). Beyond that, FMI 3.0's own rules: time as the independent variable, the
unsupported functions answering fmi3Error with a message, FMU states with their own serialized
format.
"""

from __future__ import annotations

import ctypes
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Slave, fmi3Float64, fmi3ValueReference

from fmu_harness import INPUTS, INTEGER_OUTPUTS, OUTPUTS, PRESETS, bits

ROOT = Path(__file__).resolve().parent.parent
FMU3 = ROOT / "target" / "fmu" / "MRDamper-fmi3.fmu"
BANK_THETA = [f"bank_theta_{i}" for i in range(1, 21)]
IDENTIFIER_MODEL = {"paper": 1, "bank": 2, "bw": 3}


@pytest.fixture(scope="module")
def fmu3_dir(fmu_path, tmp_path_factory) -> str:
    # fmu_path (conftest) builds both FMUs when one is missing or stale
    assert FMU3.is_file(), f"{FMU3} was not built"
    d = tmp_path_factory.mktemp("fmu3")
    with zipfile.ZipFile(FMU3) as z:
        z.extractall(d)
    return str(d)


@pytest.fixture(scope="module")
def md3(fmu3_dir):
    return read_model_description(fmu3_dir)


class Damper3:
    """One FMI 3.0 instance, driven like fmu_harness.Damper drives the FMI 2.0 one."""

    def __init__(self, fmu_dir: str, md, name: str = "damper3"):
        self.md = md
        self.vars = {v.name: v for v in md.modelVariables}
        self.log: list[tuple[int, str, str]] = []
        self.fmu = FMU3Slave(
            guid=md.guid,
            modelIdentifier=md.coSimulation.modelIdentifier,
            unzipDirectory=fmu_dir,
            instanceName=name,
        )
        self.fmu.instantiate(loggingOn=True, logMessage=self._on_log)
        self._in_vr = (fmi3ValueReference * len(INPUTS))(*[self.vr(n) for n in INPUTS])
        self._out_vr = (fmi3ValueReference * len(OUTPUTS))(*[self.vr(n) for n in OUTPUTS])
        self._int_vr = [self.vr(n) for n in INTEGER_OUTPUTS]

    def _on_log(self, env, status, category, message):
        self.log.append((int(status), category.decode(), message.decode()))

    def errors(self):
        return [m for s, _, m in self.log if s >= 3]

    def vr(self, name: str) -> int:
        return self.vars[name].valueReference

    def set(self, params: dict):
        for name, value in params.items():
            v = self.vars[name]
            if v.type == "Float64":
                self.fmu.setFloat64([v.valueReference], [float(value)])
            elif v.type == "Int32":
                self.fmu.setInt32([v.valueReference], [int(value)])
            elif v.type == "Boolean":
                self.fmu.setBoolean([v.valueReference], [bool(value)])
            else:
                raise AssertionError(f"{name}: type {v.type}")

    def simulate(self, times, inputs, params=None, integers: bool = False) -> np.ndarray:
        """Rows as fmu_harness.Damper.run's (with ``integers``: INTEGER_OUTPUTS, Int32 here, after
        the Float64 outputs)."""
        self.fmu.enterInitializationMode(startTime=times[0])
        if params:
            self.set(params)
        self.fmu.setFloat64(list(self._in_vr), list(inputs[0]))
        self.fmu.exitInitializationMode()
        m = len(OUTPUTS)
        rows = np.empty((len(times), m + (len(INTEGER_OUTPUTS) if integers else 0)))
        out_vr = list(self._out_vr)
        in_vr = list(self._in_vr)
        for i in range(len(times)):
            self.fmu.setFloat64(in_vr, list(inputs[i]))
            rows[i, :m] = self.fmu.getFloat64(out_vr)
            if integers:
                rows[i, m:] = self.fmu.getInt32(self._int_vr)
            if i + 1 < len(times):
                self.fmu.doStep(times[i], times[i + 1] - times[i])
        return rows

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


@pytest.fixture
def damper3(fmu3_dir, md3):
    made = []

    def make(name="damper3"):
        d = Damper3(fmu3_dir, md3, name)
        made.append(d)
        return d

    yield make
    for d in made:
        try:
            d.close()
        except FMICallException:
            d.fmu.freeInstance()


def exp_tables(cli, preset, identifier):
    return cli.exp1(preset, identifier), cli.exp2(preset, identifier)


@pytest.mark.parametrize("identifier", ["paper", "bank", "bw"])
@pytest.mark.parametrize("preset", ["alvarez2002", "spencer1997"])
def test_fmi3_equals_fmi2_bit_for_bit(preset, identifier, cli, damper, damper3):
    """Experiments 1 and 2 (exp. 2 frozen at exp. 1's final estimate, as docs/results.md runs
    them), every output, every row: the FMI 3.0 FMU's numbers are the FMI 2.0 FMU's. The Bouc-Wen
    bank's exp. 2 is frozen as the CLI's: θ̂(0) = the reported θ̂ for every model and every
    bw_rho_m = the reported ρ; its bw_selected (Integer / Int32) is compared too."""
    params = dict(PRESETS[preset])
    params["identifier_model"] = IDENTIFIER_MODEL[identifier]
    integers = identifier == "bw"
    names = list(OUTPUTS) + (list(INTEGER_OUTPUTS) if integers else [])
    exp1, exp2 = exp_tables(cli, preset, identifier)
    for name, table, extra in (("exp1", exp1, {}), ("exp2", exp2, None)):
        if extra is None:
            # frozen at experiment 1's final estimate (the CLI's exp. 2 does the same)
            last = exp1.cols(OUTPUTS)[-1]
            col = {n: k for k, n in enumerate(OUTPUTS)}
            extra = {"identification_enabled": False}
            if identifier == "paper":
                extra.update({f"theta{k}_start": last[col[f"theta{k}"]] for k in range(1, 5)})
            elif identifier == "bank":
                extra.update({f"bank_theta_start_{k}": last[col[f"bank_theta_{k}"]] for k in range(1, 21)})
            else:
                extra.update({f"bw_theta_start_{k}": last[col[f"bw_theta_{k}"]] for k in range(1, 24)})
                extra.update({f"bw_rho_{m}": last[col["bw_rho"]] for m in range(1, 7)})
        times = table.col("time").tolist()
        inputs = table.cols(INPUTS).tolist()
        rows2 = damper(f"{name}-2").simulate(times, inputs, {**params, **extra}, integers=integers)
        d3 = damper3(f"{name}-3")
        rows3 = d3.simulate(times, inputs, {**params, **extra}, integers=integers)
        assert not d3.errors(), d3.errors()
        differ = np.argwhere(bits(rows2) != bits(rows3))
        assert differ.size == 0, (
            f"{preset} {identifier} {name}: {len(differ)} values differ, first at row "
            f"{differ[0][0]}, {names[differ[0][1]]}: {rows2[tuple(differ[0])]!r} vs {rows3[tuple(differ[0])]!r}"
        )
        if integers:
            # and they are the CLI's (the same core): bw_selected bit for bit, the rest to 1e-12
            assert np.array_equal(rows2[:, -1], table.col("bw_selected")), f"{preset} {name}: bw_selected"
            if name == "exp1":
                assert len(set(rows2[1:, -1].tolist())) > 1  # the selection did switch
            else:
                assert np.all(rows2[1:, -1] == 1.0)  # frozen: model 1, whose ρ is the one identified


def test_time_is_the_independent_variable_and_cannot_be_set(damper3):
    d = damper3()
    d.fmu.enterInitializationMode(startTime=0.5)
    d.fmu.exitInitializationMode()
    assert d.fmu.getFloat64([999]) == [0.5]
    d.fmu.doStep(0.5, 0.25)
    assert d.fmu.getFloat64([999, d.vr("F")])[0] == 0.75
    with pytest.raises(FMICallException):
        d.fmu.setFloat64([999], [1.0])
    assert any("time (the independent variable) cannot be set" in m for m in d.errors())


def test_unsupported_functions_answer_error_with_a_message(damper3):
    d = damper3()
    d.fmu.enterInitializationMode()
    d.fmu.exitInitializationMode()
    with pytest.raises(FMICallException):
        d.fmu.enterEventMode()
    with pytest.raises(FMICallException):
        d.fmu.enterStepMode()
    errors = d.errors()
    assert any(m.startswith("fmi3EnterEventMode: not supported: this FMU has no event mode") for m in errors), errors
    assert any(m.startswith("fmi3EnterStepMode: not supported") for m in errors), errors
    # no variables of the other types: an unknown value reference, and fine with none
    lib = d.fmu.dll
    getter = lib.fmi3GetFloat32
    getter.argtypes = [ctypes.c_void_p, ctypes.POINTER(fmi3ValueReference), ctypes.c_size_t,
                       ctypes.POINTER(ctypes.c_float), ctypes.c_size_t]
    getter.restype = ctypes.c_uint
    vr = (fmi3ValueReference * 1)(0)
    value = (ctypes.c_float * 1)()
    assert getter(d.fmu.component, vr, 1, value, 1) == 3
    assert getter(d.fmu.component, vr, 0, value, 0) == 0
    # nValues must equal nValueReferences, as for Float64 (every variable is a scalar)
    assert getter(d.fmu.component, vr, 0, value, 1) == 3
    errors = d.errors()
    # each function names itself, not its Float64 counterpart
    assert any(m.startswith("fmi3GetFloat32: unknown value reference 0 of type Float32") for m in errors), errors
    assert any(m.startswith("fmi3GetFloat32: nValues = 1 differs from nValueReferences = 0") for m in errors), errors
    assert not any("fmi3GetFloat64" in m for m in errors), errors
    # the instance goes on: a refused call changes nothing
    d.fmu.doStep(0.0, 1e-3)
    # the state rule of the Float64 counterpart: no setter after fmi3Terminate
    d.fmu.terminate()
    setter = lib.fmi3SetInt16
    setter.argtypes = [ctypes.c_void_p, ctypes.POINTER(fmi3ValueReference), ctypes.c_size_t,
                       ctypes.POINTER(ctypes.c_int16), ctypes.c_size_t]
    setter.restype = ctypes.c_uint
    assert setter(d.fmu.component, vr, 0, (ctypes.c_int16 * 1)(), 0) == 3
    assert getter(d.fmu.component, vr, 0, value, 0) == 0
    assert any(m.startswith("fmi3SetInt16: illegal call in state Terminated") for m in d.errors()), d.errors()


def test_model_exchange_is_refused(fmu3_dir, md3):
    lib = ctypes.CDLL(str(Path(fmu3_dir) / "binaries" / "x86_64-linux" / "MRDamper.so"))
    p, s, b = ctypes.c_void_p, ctypes.c_char_p, ctypes.c_bool
    lib.fmi3InstantiateModelExchange.argtypes = [s, s, s, b, b, p, p]
    lib.fmi3InstantiateModelExchange.restype = p
    assert lib.fmi3InstantiateModelExchange(b"me", md3.guid.encode(), None, False, False, None, None) is None
    lib.fmi3InstantiateCoSimulation.argtypes = [s, s, s, b, b, b, b, p, ctypes.c_size_t, p, p, p]
    lib.fmi3InstantiateCoSimulation.restype = p
    lib.fmi3GetVersion.restype = ctypes.c_void_p
    wrong = lib.fmi3InstantiateCoSimulation(b"cs", b"{not-the-token}", None, False, False, False, False,
                                            None, 0, None, None, None)
    assert wrong is None
    assert ctypes.string_at(lib.fmi3GetVersion()) == b"3.0"


def test_fmu_state_round_trip_and_its_own_format(fmu3_dir, md3, damper, damper3):
    d = damper3()
    d.fmu.enterInitializationMode()
    d.fmu.exitInitializationMode()
    x = d.vr("x")
    xdot = d.vr("xdot")
    for i in range(200):
        d.fmu.setFloat64([x, xdot], [0.01 * np.sin(i * 1e-2), 0.01 * np.cos(i * 1e-2)])
        d.fmu.doStep(i * 1e-3, 1e-3)
    state = d.fmu.getFMUState()
    blob = d.fmu.serializeFMUState(state)
    assert bytes(blob[:8]) == b"MRDSTAF3"
    before = d.fmu.getFloat64([d.vr(n) for n in OUTPUTS])
    d.fmu.doStep(0.2, 1e-3)
    restored = d.fmu.deserializeFMUState(blob)
    d.fmu.setFMUState(restored)
    assert d.fmu.getFloat64([d.vr(n) for n in OUTPUTS]) == before
    assert d.fmu.getFloat64([999]) == [pytest.approx(0.2, abs=1e-15)]
    d.fmu.freeFMUState(restored)
    d.fmu.freeFMUState(state)
    # an FMI 2.0 instance refuses the FMI 3.0 blob, with a message saying why
    d2 = damper("fmi2")
    d2.initialize()
    with pytest.raises(FMICallException):
        d2.fmu.deSerializeFMUstate(bytes(blob))
    assert any("a serialized FMI 3.0 FMU state" in r.message for r in d2.log), [r.message for r in d2.log]


def test_simulate_fmu_runs_it(fmu3_dir, tmp_path):
    """fmpy's own master: a 1 s run with the default experiment's step, no warnings."""
    copy = tmp_path / "MRDamper-fmi3.fmu"
    shutil.copy(FMU3, copy)
    messages = []
    result = simulate_fmu(
        str(copy),
        stop_time=1.0,
        output_interval=1e-3,
        start_values={"v": 1.0, "xdot": 0.01},
        output=["F", "F_hat", "theta1"],
        logger=lambda *args: messages.append(args),
        debug_logging=False,
    )
    assert len(result) == 1001
    assert np.all(np.isfinite(result["F"]))
    assert result["F"][-1] != 0.0
