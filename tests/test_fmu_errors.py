"""Every bad input of docs/interface.md gives fmi2Error with a logged message, and the process (and
the instance, after fmi2Reset or fmi2SetFMUstate as the standard allows) lives on."""

from __future__ import annotations

import math
import re
import subprocess
import sys
from ctypes import byref

import numpy as np
import pytest
from fmpy.fmi2 import (
    fmi2CoSimulation,
    fmi2Error,
    fmi2Integer,
    fmi2ModelExchange,
    fmi2OK,
    fmi2Real,
    fmi2True,
    fmi2ValueReference,
)

from fmu_harness import INPUTS, FMICallException, bits

NAN, INF = math.nan, math.inf
UNKNOWN_VR = 99999


def names_it(name: str, message: str) -> bool:
    return re.search(rf"(?<![A-Za-z0-9_]){re.escape(name)}(?![A-Za-z0-9_])", message) is not None


def expect_error(d, call, *names: str):
    """call() must raise with status fmi2Error (not fatal) and log an error naming each name."""
    d.clear_log()
    with pytest.raises(FMICallException) as raised:
        call()
    assert raised.value.status == fmi2Error, f"status {raised.value.status}, expected fmi2Error"
    errors = d.errors()
    assert errors, "fmi2Error without a logged message"
    for name in names:
        assert any(names_it(name, r.message) for r in errors), f"no message names {name!r}: {errors}"
    return errors


@pytest.fixture
def short(cli):
    table = cli.exp1().head(41)
    return table.col("time").tolist(), table.cols(INPUTS).tolist()


@pytest.fixture
def reference(short, damper):
    times, inputs = short
    d = damper("reference")
    rows = d.simulate(times, inputs)
    d.close()
    return rows


def assert_recovers_by_reset(d, short, reference):
    """After an error: fmi2Reset, then a normal run equals a fresh instance's."""
    times, inputs = short
    d.fmu.reset()
    rows = d.simulate(times, inputs)
    assert np.array_equal(bits(rows), bits(reference)), "after the error and fmi2Reset the run differs"


# --------------------------------------------------------------------------------------------
# invalid parameters

INVALID_PARAMETERS = [
    ("lambda", 0.0),
    ("lambda", 1.5),
    ("lambda", -0.5),
    ("lambda", NAN),
    ("sample_period", 0.0),
    ("sample_period", -1e-3),
    ("sample_period", INF),
    ("P0_1", -1.0),
    ("P0_3", 0.0),
    ("n", 0.5),
    ("n", 25.0),
    ("c0a", -1.0),
    ("c0a", NAN),
    ("c1b", -5.0),
    ("k0", -1.0),
    ("k1", INF),
    ("alpha_a", -1.0),
    ("gamma", 0.0),
    ("A", -1.0),
    ("eta", 0.0),
    ("sigma2", -1.0),
    ("sigma1_min", 0.0),
    ("kappa_min", -1.0),
    ("covariance_trace_max", 0.0),
    ("excitation_min", -1.0),  # modelDescription: >= 0
    ("excitation_min", NAN),
    ("tolerance", 0.0),
    ("tolerance", NAN),
    ("theta1_start", NAN),
    ("identifier_source", 0),
    ("identifier_source", 3),
    # the identifier model (1, 2 or 3) and the Bouc-Wen bank (docs/model.md §8, docs/interface.md)
    ("identifier_model", 0),
    ("identifier_model", 4),
    ("bw_rate_1", 0.0),
    ("bw_rate_6", NAN),
    ("bw_rho_1", 0.0),
    ("bw_rho_4", -3e-5),
    ("bw_rho_6", INF),
    ("bw_eta", -1.0),
    ("bw_eta", 0.0),
    ("bw_selection_time", 0.0),
    ("bw_P0", 0.0),
    ("bw_P0", NAN),
    ("bw_covariance_trace_max", -1.0),
    ("bw_theta_start_1", NAN),
    ("bw_theta_start_23", INF),
    ("v_max", -1.0),
    ("v_max", NAN),
]


@pytest.mark.parametrize("mode", ["instantiated", "initialization"])
@pytest.mark.parametrize("name,value", INVALID_PARAMETERS, ids=[f"{n}={v}" for n, v in INVALID_PARAMETERS])
def test_invalid_parameter_is_rejected(name, value, mode, damper, short, reference):
    d = damper(f"invalid-{name}")
    d.fmu.setupExperiment(startTime=0.0)
    if mode == "initialization":
        d.fmu.enterInitializationMode()
    d.clear_log()
    try:
        d.set({name: value})
    except FMICallException as raised:  # rejected at fmi2Set*
        assert raised.status == fmi2Error, f"status {raised.status}"
        errors = d.errors()
    else:  # accepted for now: then at the latest in fmi2ExitInitializationMode
        if mode == "instantiated":
            d.fmu.enterInitializationMode()
        d.set_inputs(short[1][0])
        errors = expect_error(d, d.fmu.exitInitializationMode)
    assert errors, "fmi2Error without a logged message"
    assert any(names_it(name, r.message) for r in errors), f"no message names {name}: {errors}"
    assert_recovers_by_reset(d, short, reference)


def test_invalid_tunable_value_during_the_run(damper, short, reference):
    times, inputs = short
    d = damper("tunable")
    d.initialize(None, inputs[0], times[0])
    d.run(times, inputs, 0, 20)
    state = d.get_state()
    expect_error(d, lambda: d.set({"lambda": 1.5}), "lambda")
    expect_error(d, lambda: d.set({"lambda": NAN}), "lambda")
    expect_error(d, lambda: d.set({"v_max": -1.0}), "v_max")
    expect_error(d, lambda: d.set({"v_max": NAN}), "v_max")
    d.set_state(state)
    assert d.get("lambda") == 0.999 and d.get("v_max") == 2.25
    rows = d.run(times, inputs, 20, 40)
    assert np.array_equal(bits(rows), bits(reference[20:]))


# --------------------------------------------------------------------------------------------
# non-finite inputs


@pytest.mark.parametrize("value", [NAN, INF, -INF], ids=["nan", "inf", "-inf"])
@pytest.mark.parametrize("name", ["x", "xdot", "v", "F_desired"])
def test_non_finite_input_is_rejected(name, value, damper, short, reference):
    times, inputs = short
    d = damper(f"input-{name}")
    d.initialize(None, inputs[0], times[0])
    d.run(times, inputs, 0, 20)
    state = d.get_state()
    d.clear_log()
    try:
        d.set({name: value})
    except FMICallException as raised:
        assert raised.status == fmi2Error
        errors = d.errors()
    else:  # accepted by fmi2SetReal: then the step must refuse it
        errors = expect_error(d, lambda: d.do_step(times[20], times[21] - times[20]))
    assert any(names_it(name, r.message) for r in errors), f"no message names {name}: {errors}"
    # restart from the stored state, as the standard allows after fmi2Error
    d.set_state(state)
    assert np.array_equal(bits(d.run(times, inputs, 20, 40)), bits(reference[20:]))


@pytest.mark.parametrize("name", ["x", "xdot", "v", "F_desired"])
def test_non_finite_input_at_initialization_is_rejected(name, damper, short, reference):
    times, inputs = short
    d = damper(f"init-input-{name}")
    d.fmu.setupExperiment(startTime=0.0)
    d.fmu.enterInitializationMode()
    d.set_inputs(inputs[0])
    d.clear_log()
    try:
        d.set({name: NAN})
    except FMICallException as raised:
        assert raised.status == fmi2Error
        errors = d.errors()
    else:
        errors = expect_error(d, d.fmu.exitInitializationMode)
    assert any(names_it(name, r.message) for r in errors), errors
    assert_recovers_by_reset(d, short, reference)


def test_non_finite_input_derivative_is_rejected(damper, short, reference):
    times, inputs = short
    d = damper("input-derivative")
    d.initialize(None, inputs[0], times[0])
    d.run(times, inputs, 0, 20)
    state = d.get_state()
    d.clear_log()
    try:
        d.set_input_derivatives(NAN, 0.0)
    except FMICallException as raised:
        assert raised.status == fmi2Error
        errors = d.errors()
    else:
        errors = expect_error(d, lambda: d.do_step(times[20], times[21] - times[20]))
    assert any("xdot" in r.message for r in errors), errors
    d.set_state(state)
    assert np.array_equal(bits(d.run(times, inputs, 20, 40)), bits(reference[20:]))


def test_bad_input_derivative_calls(damper, short):
    times, inputs = short
    d = damper("derivative-calls")
    d.initialize(None, inputs[0], times[0])
    vr = (fmi2ValueReference * 1)()
    order = (fmi2Integer * 1)()
    value = (fmi2Real * 1)(1.0)

    def call(vr_value, order_value):
        vr[0], order[0] = vr_value, order_value
        return lambda: d.fmu.fmi2SetRealInputDerivatives(d.c, vr, 1, order, value)

    expect_error(d, call(d.vr("xdot"), 2))  # only order 1 (maxOutputDerivativeOrder aside)
    expect_error(d, call(d.vr("xdot"), 0))
    expect_error(d, call(d.vr("F"), 1), "F")  # not an input
    expect_error(d, call(UNKNOWN_VR, 1), str(UNKNOWN_VR))


# --------------------------------------------------------------------------------------------
# communication steps


@pytest.mark.parametrize("h", [0.0, -1e-3, NAN, INF], ids=["zero", "negative", "nan", "inf"])
def test_bad_step_size_is_rejected(h, damper, short, reference):
    times, inputs = short
    d = damper("step-size")
    d.initialize(None, inputs[0], times[0])
    d.run(times, inputs, 0, 20)
    state = d.get_state()
    errors = expect_error(d, lambda: d.do_step(times[20], h))
    assert any("step" in r.message.lower() for r in errors), errors
    d.set_state(state)
    assert np.array_equal(bits(d.run(times, inputs, 20, 40)), bits(reference[20:]))


@pytest.mark.parametrize("offset", [0.5, -0.01, 1e-4])
def test_wrong_communication_point_is_rejected(offset, damper, short, reference):
    times, inputs = short
    d = damper("communication-point")
    d.initialize(None, inputs[0], times[0])
    d.run(times, inputs, 0, 20)
    expect_error(d, lambda: d.do_step(times[20] + offset, 1e-3))
    assert_recovers_by_reset(d, short, reference)


# --------------------------------------------------------------------------------------------
# instantiation


def test_wrong_guid_is_refused(damper):
    d = damper("wrong-guid", guid="{00000000-0000-0000-0000-000000000000}", instantiate_now=False)
    with pytest.raises(Exception, match="Failed to instantiate"):
        d.instantiate()
    assert d.fmu.component is None
    errors = d.errors()
    assert errors, "no message logged for the wrong GUID"
    assert any("guid" in r.message.lower() for r in errors), errors
    # the process lives on: a correct instance works
    ok = damper("after-wrong-guid")
    ok.initialize()
    assert np.isfinite(ok.outputs()).all()


PROXY_CHILD = """
import sys
from ctypes import byref
import fmpy
from fmpy import calloc, free
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
from fmpy.logging import addLoggerProxy

fmu_dir = sys.argv[1]
md = fmpy.read_model_description(fmu_dir)
messages = []
def logger(env, instance, status, category, message):
    messages.append(message.decode())
cb = fmi2CallbackFunctions()
cb.logger = fmi2CallbackLoggerTYPE(logger)
cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
addLoggerProxy(byref(cb))  # formats the message with vsnprintf, as a C importer's logger would
fmu = FMU2Slave(guid="{%s%s%s%n%n}", unzipDirectory=fmu_dir, modelIdentifier="MRDamper")
try:
    fmu.instantiate(callbacks=cb, loggingOn=True)
except Exception:
    pass
print(repr(messages))
assert any("{%s%s%s%n%n}" in m for m in messages), messages
print("child ok")
"""


def test_messages_are_escaped_for_printf_style_loggers(damper, fmu_dir, tmp_path):
    """The logger is variadic (printf style): text from the importer that the FMU echoes, here a
    GUID with conversion specifiers, must reach it escaped as '%%' - checked on the raw format
    string, and through fmpy's native proxy that formats it with vsnprintf (an unescaped %n
    would crash that process)."""
    bad_guid = "{%s%s%s%n%n}"
    d = damper("escape", guid=bad_guid, instantiate_now=False)
    with pytest.raises(Exception, match="Failed to instantiate"):
        d.instantiate()
    echoed = [r for r in d.errors() if bad_guid in r.message]
    assert echoed, f"the GUID is not echoed in the message: {d.errors()}"
    assert all("%" not in r.raw.replace("%%", "") for r in d.log), [r.raw for r in d.log]
    script = tmp_path / "proxy_child.py"
    script.write_text(PROXY_CHILD)
    done = subprocess.run([sys.executable, str(script), fmu_dir], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0 and "child ok" in done.stdout, done.stdout + done.stderr


def test_model_exchange_and_null_arguments_are_refused_at_instantiate(damper, model_description):
    d = damper("me", instantiate_now=False)
    resources = b"file:///nonexistent/resources"
    guid = model_description.guid.encode()
    me = d.fmu.fmi2Instantiate(b"me", fmi2ModelExchange, guid, resources, byref(d.callbacks), 0, 1)
    assert me is None, "a Co-Simulation-only FMU must refuse fmi2ModelExchange"
    assert d.errors(), "no message logged for fmi2ModelExchange"
    assert d.fmu.fmi2Instantiate(None, fmi2CoSimulation, guid, resources, byref(d.callbacks), 0, 1) is None
    assert d.fmu.fmi2Instantiate(b"n", fmi2CoSimulation, None, resources, byref(d.callbacks), 0, 1) is None
    assert d.fmu.fmi2Instantiate(b"n", fmi2CoSimulation, guid, resources, None, 0, 1) is None


# --------------------------------------------------------------------------------------------
# calls in a wrong state


def test_do_step_before_initialization_is_refused(damper, short, reference):
    d = damper("early-step")
    expect_error(d, lambda: d.do_step(0.0, 1e-3))
    d.fmu.setupExperiment(startTime=0.0)
    d.fmu.enterInitializationMode()
    expect_error(d, lambda: d.do_step(0.0, 1e-3))
    assert_recovers_by_reset(d, short, reference)


def test_initialization_calls_out_of_order_are_refused(damper, short, reference):
    d = damper("order")
    expect_error(d, d.fmu.exitInitializationMode)
    d.fmu.reset()
    d.fmu.setupExperiment(startTime=0.0)
    d.fmu.enterInitializationMode()
    expect_error(d, d.fmu.enterInitializationMode)
    assert_recovers_by_reset(d, short, reference)


@pytest.mark.parametrize("name,value", [("sample_period", 0.002), ("c0a", 2500.0), ("identifier_source", 2), ("P0_1", 1e9),
                                        ("identifier_model", 3), ("bw_rho_1", 2e-5), ("bw_theta_start_7", 1.0)])
def test_fixed_parameter_after_initialization_is_refused(name, value, damper, short, reference):
    times, inputs = short
    d = damper(f"fixed-{name}")
    d.initialize(None, inputs[0], times[0])
    d.run(times, inputs, 0, 20)
    state = d.get_state()
    expect_error(d, lambda: d.set({name: value}), name)
    d.set_state(state)
    assert np.array_equal(bits(d.run(times, inputs, 20, 40)), bits(reference[20:]))


def test_tunable_parameters_are_accepted_after_initialization(damper, short):
    times, inputs = short
    d = damper("tunable-ok")
    d.initialize(None, inputs[0], times[0])
    d.set({"lambda": 0.998, "identification_enabled": False, "v_max": 1.5})
    d.run(times, inputs)
    assert d.get("lambda") == 0.998 and d.get("identification_enabled") is False and d.get("v_max") == 1.5
    assert not d.errors(), d.errors()


def test_setting_an_output_is_refused(damper, short):
    times, inputs = short
    d = damper("set-output")
    d.initialize(None, inputs[0], times[0])
    expect_error(d, lambda: d.fmu.setReal([d.vr("F")], [1.0]), "F")


def test_do_step_after_terminate_is_refused(damper, short, reference):
    times, inputs = short
    d = damper("terminated")
    d.simulate(times, inputs)
    d.fmu.terminate()
    expect_error(d, lambda: d.do_step(times[-1], 1e-3))
    assert_recovers_by_reset(d, short, reference)


# --------------------------------------------------------------------------------------------
# value references, pointers, unsupported functions


def test_unknown_value_references_are_refused(damper, short):
    times, inputs = short
    d = damper("unknown-vr")
    d.initialize(None, inputs[0], times[0])
    vr = str(UNKNOWN_VR)
    expect_error(d, lambda: d.fmu.getReal([UNKNOWN_VR]), vr)
    expect_error(d, lambda: d.fmu.setReal([UNKNOWN_VR], [1.0]), vr)
    expect_error(d, lambda: d.fmu.getInteger([UNKNOWN_VR]), vr)
    expect_error(d, lambda: d.fmu.setInteger([UNKNOWN_VR], [1]), vr)
    expect_error(d, lambda: d.fmu.getBoolean([UNKNOWN_VR]), vr)
    expect_error(d, lambda: d.fmu.setBoolean([UNKNOWN_VR], [True]), vr)
    # value references are per type: the Integer and Boolean ones are not Reals
    expect_error(d, lambda: d.fmu.getReal([d.vr("identifier_source")]), str(d.vr("identifier_source")))
    expect_error(d, lambda: d.fmu.getReal([d.vr("identification_enabled")]), str(d.vr("identification_enabled")))
    # there are no String variables
    expect_error(d, lambda: d.fmu.getString([0]))
    # one bad reference among good ones fails the call
    expect_error(d, lambda: d.fmu.getReal([d.vr("F"), UNKNOWN_VR, d.vr("z")]), vr)
    # and nothing is broken: the instance keeps stepping
    d.run(times, inputs)
    assert np.isfinite(d.outputs()).all()


def test_null_arrays_and_components(damper, short):
    times, inputs = short
    d = damper("null")
    d.initialize(None, inputs[0], times[0])
    f = d.fmu
    values = (fmi2Real * 1)()
    vrs = (fmi2ValueReference * 1)(d.vr("F"))
    # zero-length calls may pass NULL arrays
    assert f.fmi2GetReal(d.c, None, 0, None) == fmi2OK
    assert f.fmi2SetReal(d.c, None, 0, None) == fmi2OK
    expect_error(d, lambda: f.fmi2GetReal(d.c, None, 1, values))
    expect_error(d, lambda: f.fmi2GetReal(d.c, vrs, 1, None))
    expect_error(d, lambda: f.fmi2SetReal(d.c, vrs, 1, None))
    expect_error(d, lambda: f.fmi2GetFMUstate(d.c, None))
    # a NULL instance cannot log, but must not crash
    for call in (
        lambda: f.fmi2DoStep(None, 0.0, 1e-3, fmi2True),
        lambda: f.fmi2GetReal(None, vrs, 1, values),
        lambda: f.fmi2Reset(None),
    ):
        with pytest.raises(FMICallException) as raised:
            call()
        assert raised.value.status == fmi2Error
    f.fmi2FreeInstance(None)  # a no-op
    d.run(times, inputs)
    assert np.isfinite(d.outputs()).all()


def test_unsupported_functions_answer_error_with_a_message(damper, short):
    times, inputs = short
    d = damper("unsupported")
    d.initialize(None, inputs[0], times[0])
    f = d.fmu
    expect_error(d, f.cancelStep)
    expect_error(d, lambda: f.getRealOutputDerivatives([d.vr("F")], [1]))
    expect_error(d, lambda: f.getDirectionalDerivative([d.vr("F")], [d.vr("x")], [1.0]))
    d.run(times, inputs)
    assert np.isfinite(d.outputs()).all()


# --------------------------------------------------------------------------------------------
# the messages themselves


def test_log_messages_are_well_formed(damper, model_description, short):
    """Messages reach the logger of their own instance (componentEnvironment, instanceName),
    under a declared category, already formatted: a '%' in them is escaped as '%%'."""
    times, inputs = short
    categories = {c.name for c in model_description.logCategories}
    a = damper("inst%s%n%d")
    b = damper("other")
    a.initialize(None, inputs[0], times[0])
    b.initialize(None, inputs[0], times[0])
    for d in (a, b):
        expect_error(d, lambda d=d: d.fmu.getReal([UNKNOWN_VR]))
        expect_error(d, lambda d=d: d.do_step(times[0], -1.0))
    for d in (a, b):
        assert d.log
        for r in d.log:
            assert r.env == d.env, f"message delivered with componentEnvironment {r.env}, not {d.env}"
            assert r.instance == d.name
            assert r.category in categories, f"undeclared category {r.category!r}"
            assert "%" not in r.raw.replace("%%", ""), f"unescaped % in {r.raw!r}"


def test_errors_are_logged_with_debug_logging_off(damper, short):
    """modelDescription: logStatusError messages are always reported to the logger."""
    times, inputs = short
    d = damper("quiet", logging_on=False)
    d.initialize(None, inputs[0], times[0])
    expect_error(d, lambda: d.fmu.getReal([UNKNOWN_VR]), str(UNKNOWN_VR))


def test_debug_logging_categories_are_honoured(damper, short):
    times, inputs = short
    d = damper("categories", logging_on=False)
    d.initialize(None, inputs[0], times[0])
    d.clear_log()
    d.fmu.setDebugLogging(True, ["logCalls"])
    d.run(times, inputs, 0, 3)
    calls = [r for r in d.log if r.category == "logCalls"]
    assert calls, "logCalls enabled but no call was logged"
    assert all(r.category == "logCalls" for r in d.log), {r.category for r in d.log}
    d.fmu.setDebugLogging(False, [])
    d.clear_log()
    d.run(times, inputs, 3, 6)
    assert not [r for r in d.log if r.category == "logCalls"], "logCalls still logged after switching off"
    # an unknown category is refused
    expect_error(d, lambda: d.fmu.setDebugLogging(True, ["noSuchCategory"]), "noSuchCategory")
