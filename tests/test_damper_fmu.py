"""mrdamper_fmu.fmu.DamperFMU: the direct ctypes path of the per-step calls (set_inputs, output,
outputs_into, do_step, and the bound setter/getter/row_writer) against fmpy's own wrappers, and its
status handling: every status but fmi2OK and fmi2Warning raises FMIError with the FMU's message."""

from __future__ import annotations

import io
import math
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
try:
    import mrdamper_fmu as mr
except ModuleNotFoundError:  # not pip-installed: use the package from the repository
    sys.path.insert(0, str(ROOT / "python"))
    import mrdamper_fmu as mr
from mrdamper_fmu.fmu import BW_REAL_OUTPUTS, INPUTS, OUTPUTS, DamperFMU, FMIError

H = 2.5e-4
N = 600  # steps: 0.15 s, a few reversals of the motion and voltage changes
SV = {**mr.preset("spencer1997"), "identifier_source": 2}


def _inputs(k: int) -> tuple[float, float, float, float]:
    t = k * H
    w = 2 * math.pi * 7.0
    return (0.004 * math.sin(w * t), 0.004 * w * math.cos(w * t), 1.5 * (0.5 + 0.5 * math.sin(2 * math.pi * 11 * t)),
            30.0 * math.cos(w * t))


def _open(fmu_path, **kw) -> DamperFMU:
    return DamperFMU(fmu_path, SV, inputs0=(0.0, 0.0, 0.0, 0.0), log_stream=io.StringIO(), **kw)


def _slow_run(fmu_path, im: int) -> np.ndarray:
    """The reference: every call through fmpy's FMU2Slave wrappers (fmpy checks the status)."""
    d = DamperFMU(fmu_path, {**SV, "identifier_model": im}, inputs0=(0.0, 0.0, 0.0, 0.0), log_stream=io.StringIO())
    f = d._fmu
    vr_in = [d.value_reference(n) for n in INPUTS[:4]]
    vr_out = [d.value_reference(n) for n in OUTPUTS]
    vr_f = [d.value_reference("F")]
    rows = np.zeros((N + 1, len(OUTPUTS) + 2))
    try:
        for k in range(N + 1):
            x, xd, v, fm = _inputs(k)
            f.setReal(vr_in[:2], [x, xd])
            rows[k, -2] = f.getReal(vr_f)[0]
            f.setReal(vr_in, [x, xd, v, fm])
            rows[k, :-2] = f.getReal(vr_out)
            if k < N:
                f.doStep(k * H, H)
                rows[k, -1] = f.getReal(vr_f)[0]
    finally:
        d.close()
    return rows


@pytest.mark.parametrize("im", [1, 2, 3])
def test_bound_calls_equal_fmpys_wrappers(fmu_path, im):
    """setter/getter/row_writer and do_step give, bit for bit, what fmpy's wrappers give."""
    ref = _slow_run(fmu_path, im)
    d = DamperFMU(fmu_path, {**SV, "identifier_model": im}, inputs0=(0.0, 0.0, 0.0, 0.0), log_stream=io.StringIO())
    rows = np.zeros((N + 1, len(OUTPUTS)))
    extra = np.zeros((N + 1, 2))
    set_motion, set_rest = d.setter("x", "xdot"), d.setter("v", "F_measured")
    get_F, write = d.getter("F"), d.row_writer(rows)
    try:
        for k in range(N + 1):
            x, xd, v, fm = _inputs(k)
            set_motion(x, xd)
            extra[k, 0] = get_F()
            set_rest(v, fm)
            write(k)
            if k < N:
                d.do_step(H, k * H)
                extra[k, 1] = get_F()
    finally:
        d.close()
    assert np.max(np.abs(rows[:, 0])) > 50.0  # a real force history
    assert rows.tobytes() == ref[:, :-2].tobytes()
    assert extra.tobytes() == ref[:, -2:].tobytes()


def test_public_methods_equal_fmpys_wrappers(fmu_path):
    """set_inputs, output, outputs_into, outputs_array, outputs, do_step (the API other code uses)."""
    ref = _slow_run(fmu_path, 2)
    d = DamperFMU(fmu_path, {**SV, "identifier_model": 2}, inputs0=(0.0, 0.0, 0.0, 0.0), log_stream=io.StringIO())
    rows = np.zeros((N + 1, len(OUTPUTS)))
    strided = np.zeros((len(OUTPUTS), N + 1))  # outputs_into a non-contiguous view: the copying branch
    try:
        for k in range(N + 1):
            x, xd, v, fm = _inputs(k)
            d.set_inputs(x, xd, 0.0 if k == 0 else _inputs(k - 1)[2])
            assert d.output("F") == ref[k, -2]
            d.set_inputs(x, xd, v, fm)
            d.outputs_into(rows[k])
            d.outputs_into(strided[:, k])
            if k % 100 == 0:
                a = d.outputs_array()
                assert a.tobytes() == rows[k].tobytes()
                assert d.outputs() == dict(zip(OUTPUTS, rows[k].tolist()))
                assert d.output("x") == x and d.output("F_measured") == fm  # inputs are echoed
            if k < N:
                d.do_step(H)  # from d.time
                assert d.time == pytest.approx((k + 1) * H, abs=1e-15)
                assert d.output("F") == ref[k, -1]
    finally:
        d.close()
    assert rows.tobytes() == ref[:, :-2].tobytes()
    assert np.ascontiguousarray(strided.T).tobytes() == ref[:, :-2].tobytes()


def test_getter_setter_forms(fmu_path):
    with _open(fmu_path) as d:
        set3 = d.setter("x", "xdot", "v")
        set3(0.001, 0.02, 1.0)
        assert d.getter("x", "xdot", "v")() == (0.001, 0.02, 1.0)
        assert d.getter("v")() == 1.0
        with pytest.raises(TypeError, match="expected 3 values"):
            set3(0.001, 0.02)
        with pytest.raises(KeyError, match="'nope' is not a variable"):
            d.getter("nope")
        with pytest.raises(TypeError, match="identifier_model is a Integer variable"):
            d.setter("identifier_model")
        with pytest.raises(ValueError):
            d.getter()
        with pytest.raises(ValueError, match="C-contiguous float64"):
            d.row_writer(np.zeros((3, len(OUTPUTS)), dtype=np.float32))
        with pytest.raises(ValueError, match="C-contiguous float64"):
            d.row_writer(np.zeros((len(OUTPUTS), 3)).T)
        w = d.row_writer(np.zeros((3, len(OUTPUTS))))
        with pytest.raises(IndexError):
            w(3)
        with pytest.raises(IndexError):
            w(-1)


def test_bouc_wen_outputs_and_f_desired(fmu_path):
    """The Bouc-Wen bank's outputs through the direct calls (docs/model.md §8): set_inputs with
    F_desired (with or without F_measured) sets exactly what fmpy's setReal sets, integer /
    integer_getter read bw_selected as fmpy's getInteger does, and row_writer(rows, names) reads
    any Real outputs (here OUTPUTS + BW_REAL_OUTPUTS) as fmpy's getReal does."""
    names = OUTPUTS + BW_REAL_OUTPUTS
    sv = {**SV, "identifier_model": 3}
    d = DamperFMU(fmu_path, sv, inputs0=(0.0, 0.0, 0.0, 0.0, 0.0), log_stream=io.StringIO())
    ref = DamperFMU(fmu_path, sv, inputs0=(0.0, 0.0, 0.0, 0.0, 0.0), log_stream=io.StringIO())
    f = ref._fmu
    vr = [ref.value_reference(n) for n in names]
    vr_in = [ref.value_reference(n) for n in INPUTS]
    vr_sel = [ref.value_reference("bw_selected")]
    rows, rows_ref = np.zeros((N + 1, len(names))), np.zeros((N + 1, len(names)))
    write, sel = d.row_writer(rows, names), d.integer_getter("bw_selected")
    selected = []
    try:
        for k in range(N + 1):
            x, xd, v, fm = _inputs(k)
            fd = 300.0 * math.sin(0.05 * k)
            if k % 2:
                d.set_inputs(x, xd, v, fm, fd)
            else:
                d.set_inputs(x, xd, v, fm)
                d.set_inputs(x, xd, v, None, fd)  # F_desired without F_measured
            f.setReal(vr_in, [x, xd, v, fm, fd])
            write(k)
            rows_ref[k] = f.getReal(vr)
            selected.append(sel())
            assert selected[-1] == d.integer("bw_selected") == f.getInteger(vr_sel)[0]
            assert d.output("F_desired") == fd
            if k < N:
                d.do_step(H, k * H)
                f.doStep(k * H, H)
        with pytest.raises(TypeError, match="not an Integer"):
            d.integer("F")
        with pytest.raises(TypeError, match="not an Integer"):
            d.integer_getter("bw_rho")
        with pytest.raises(KeyError):
            d.integer_getter("nope")
        with pytest.raises(TypeError, match="bw_selected is a Integer variable"):
            d.row_writer(np.zeros((1, 1)), ["bw_selected"])
    finally:
        d.close()
        ref.close()
    assert rows.tobytes() == rows_ref.tobytes()
    assert selected[0] == 1 and set(selected) <= set(range(1, 7))
    assert np.any(rows[:, names.index("bw_theta_23")] != 0.0)
    with pytest.raises(FMIError, match="closed"):
        sel()


def test_refused_calls_raise_with_the_fmus_message(fmu_path):
    """The FMU's own refusals, through each direct call: FMIError worded as fmpy's exception, with
    the message the FMU logged; the instance stays usable after a rejected call."""
    d = _open(fmu_path)
    try:
        with pytest.raises(FMIError) as e:
            d.setter("x")(float("nan"))
        assert str(e.value).startswith("fmi2SetReal failed with status 3 (error): "), str(e.value)
        assert "input x = NaN is not finite" in str(e.value)
        with pytest.raises(FMIError, match=r"^fmi2SetReal failed with status 3 \(error\): .*xdot = inf"):
            d.set_inputs(0.0, float("inf"))
        with pytest.raises(FMIError, match=r"^fmi2GetReal failed with status 3 \(error\): .*unknown value reference 1001"):
            d.output("identifier_model")  # an Integer's value reference, asked for as a Real
        with pytest.raises(FMIError, match=r"^fmi2DoStep failed with status 3 \(error\): .*t = 0.5"):
            d.do_step(H, 0.5)  # not the current communication point
        assert d.time == 0.0  # a refused step does not advance the time
        d.set_inputs(0.001, 0.01, 1.0, 0.0)  # nothing above changed the instance
        d.do_step(H)
        assert d.time == H and np.isfinite(d.output("F"))
    finally:
        d.close()


@pytest.mark.parametrize("status", [2, 3, 4, 5, 7, -1])
def test_every_status_but_ok_and_warning_raises(fmu_path, status):
    """Each direct call checks its status: the FMU's functions replaced by stubs returning ``status``
    (fmi2Discard, Error, Fatal, Pending, and codes outside the range) raise; 0 and 1 do not."""
    def stub(code):
        def f(*args):
            return code
        return f

    d = _open(fmu_path)
    try:
        real = {k: getattr(d, k) for k in ("_raw_set_real", "_raw_get_real", "_raw_do_step", "_raw_set_der",
                                           "_raw_get_integer")}
        rows = np.zeros((2, len(OUTPUTS)))
        for code, raises in ((0, False), (1, False), (status, True)):
            for k in real:
                setattr(d, k, stub(code))
            calls = {
                "set_inputs": lambda: d.set_inputs(0.0, 0.0, 0.0, 0.0),
                "set_input_derivatives": lambda: d.set_input_derivatives(0.0, 0.0),
                "do_step": lambda: d.do_step(H, d.time),
                "output": lambda: d.output("F"),
                "outputs_into": lambda: d.outputs_into(rows[0]),
                "outputs_array": d.outputs_array,
                "getter": d.getter("F"),
                "setter": lambda: d.setter("v")(1.0),
                "row_writer": lambda: d.row_writer(rows)(1),
                "integer": lambda: d.integer("bw_selected"),
                "integer_getter": d.integer_getter("bw_selected"),
                "set_inputs F_desired": lambda: d.set_inputs(0.0, 0.0, 0.0, None, 1.0),
            }
            for name, call in calls.items():
                if raises:
                    with pytest.raises(FMIError, match=rf"failed with status {status} ") as e:
                        call()
                    assert e.value.__cause__ is not None, name
                else:
                    call()
        for k, f in real.items():
            setattr(d, k, f)
    finally:
        d.close()


def test_a_warning_is_logged_not_raised(fmu_path):
    """fmi2Warning (a negative voltage: fmi2SetReal returns it, once per run) is not an error: the
    call returns, the FMU's warning reaches the log stream once, without logging=True (the
    helpers switch logStatusWarning on), and debug logging stays off."""
    log = io.StringIO()
    with DamperFMU(fmu_path, SV, inputs0=(0.0, 0.0, 0.0, 0.0), log_stream=log) as d:
        for _ in range(3):
            d.setter("v")(-1.0)
            d.do_step(H)
        assert np.isfinite(d.output("F"))
        assert {c for _, c, _ in d.log} == {"logStatusWarning"}, d.log
    assert log.getvalue().count("warning: a negative voltage v was set") == 1, log.getvalue()


def test_closed_instance_raises_instead_of_calling_the_fmu(fmu_path):
    d = _open(fmu_path)
    get_F, set_v, write = d.getter("F"), d.setter("v"), d.row_writer(np.zeros((1, len(OUTPUTS))))
    d.close()
    for call in (get_F, lambda: set_v(1.0), lambda: write(0), lambda: d.do_step(H), lambda: d.output("F"),
                 lambda: d.set_inputs(0.0, 0.0), d.outputs_array, lambda: d.set_input_derivatives(0.0, 0.0)):
        with pytest.raises(FMIError, match="closed"):
            call()


def test_fmpys_own_functions_are_untouched(fmu_path):
    """The direct calls use their own ctypes function objects: fmpy's keep their argtypes and work."""
    with _open(fmu_path) as d:
        fm = d._fmu._functions["fmi2GetReal"]
        assert fm is not d._raw_get_real and fm.argtypes != d._raw_get_real.argtypes
        d.set_inputs(0.001, 0.01, 1.0)
        assert d._fmu.getReal([d.value_reference("F")])[0] == d.output("F")
