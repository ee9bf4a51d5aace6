"""FMU state: get/set rollback, serialization into a fresh process, corrupted blobs, and the
fmi2FreeFMUstate call of Reference-FMUs' fmusim v0.0.39."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from ctypes import POINTER, addressof, byref, c_char, c_size_t, c_uint64, cast

import numpy as np
import pytest
from fmpy.fmi2 import fmi2Error, fmi2FMUstate, fmi2OK, fmi2Warning

from fmu_harness import INPUTS, ROOT, FMICallException, bits, write_csv


@pytest.fixture
def run_data(cli):
    table = cli.exp1().head(3001)
    return table.col("time").tolist(), table.cols(INPUTS).tolist()


def with_f_desired(inputs):
    """The inputs with a moving F_desired (the column is 0 in the CLI's scenarios): v_inverse,
    the only output that depends on it, then changes from row to row."""
    return [[*row[:4], 400.0 * np.sin(0.013 * i)] for i, row in enumerate(inputs)]


# identifier_model: 1 (the paper's, the FMU's default), 2 (the bank), 3 (the Bouc-Wen bank of
# docs/model.md §8, whose state holds six models' θ̂, P, observers, selection costs and û)
MODELS = [1, 2, 3]


@pytest.mark.parametrize("model", MODELS)
def test_get_set_state_rolls_back_bit_for_bit(model, damper, run_data):
    times, inputs = run_data
    params = None if model == 1 else {"identifier_model": model}
    if model == 3:
        inputs = with_f_desired(inputs)
    integers = model == 3  # bw_selected too
    reference = damper("reference").simulate(times, inputs, params, integers=integers)

    d = damper("rollback")
    d.initialize(params, inputs[0], times[0])
    head = d.run(times, inputs, 0, 1000, integers=integers)
    state = d.get_state()
    first = d.run(times, inputs, 1000, 3000, integers=integers)
    # taking the state changed nothing
    assert np.array_equal(bits(np.vstack([head, first[1:]])), bits(reference))

    # wander off: tunable parameters changed, input derivatives set, more steps
    d.set({"identification_enabled": False, "lambda": 0.99, "v_max": 1.1})
    d.set_input_derivatives(3.0, -1.0)
    d.do_step(times[3000], 0.01)

    d.set_state(state)
    second = d.run(times, inputs, 1000, 3000, integers=integers)
    assert np.array_equal(bits(second), bits(first)), "continuation after fmi2SetFMUstate differs"
    assert d.get("identification_enabled") is True and d.get("lambda") == 0.999 and d.get("v_max") == 2.25

    # the same state a second time; then a state overwritten in place (fmi2GetFMUstate on it)
    d.set_state(state)
    third = d.run(times, inputs, 1000, 2000, integers=integers)
    assert np.array_equal(bits(third), bits(first[:1001]))
    d.get_state(into=state)
    d.run(times, inputs, 2000, 2500)
    d.set_state(state)
    fourth = d.run(times, inputs, 2000, 3000, integers=integers)
    assert np.array_equal(bits(fourth), bits(first[1000:]))
    d.free_state(state)
    assert not d.errors(), d.errors()


@pytest.mark.parametrize("model", MODELS)
def test_state_of_one_instance_restores_in_another(model, damper, run_data):
    times, inputs = run_data
    integers = model == 3
    if model == 3:
        inputs = with_f_desired(inputs)
    a = damper("a")
    a.initialize({"identifier_model": model}, inputs[0], times[0])
    a.run(times, inputs, 0, 800)
    state_blob = a.serialize(a.get_state())
    expected = a.run(times, inputs, 800, 1600, integers=integers)
    b = damper("b")
    # a different configuration (another identifier model too), overwritten by the state
    b.initialize({"lambda": 0.9, "identifier_model": 1 + model % 3, "bw_rho_2": 7e-5}, inputs[0], times[0])
    b.set_state(b.deserialize(state_blob))
    assert np.array_equal(bits(b.run(times, inputs, 800, 1600, integers=integers)), bits(expected))


CHILD = textwrap.dedent(
    """
    import sys
    import numpy as np
    import fmpy
    sys.path.insert(0, {tests!r})
    from fmu_harness import Damper, INPUTS, read_csv

    fmu_dir, blob_path, inputs_path, out_path, first = sys.argv[1:6]
    first = int(first)
    table = read_csv(inputs_path)
    times, inputs = table.col("time").tolist(), table.cols(INPUTS).tolist()
    d = Damper(fmu_dir, fmpy.read_model_description(fmu_dir), name="fresh-process")
    d.initialize(None, inputs[0], times[0])
    with open(blob_path, "rb") as f:
        blob = f.read()
    state = d.deserialize(blob)
    d.set_state(state)
    d.free_state(state)
    rows = d.run(times, inputs, first, len(times) - 1, integers=True)
    np.save(out_path, rows)
    assert not d.errors(), d.errors()
    d.close()
    print("child ok")
    """
)


@pytest.mark.parametrize("model", MODELS)
def test_serialized_state_restores_in_a_fresh_process(model, damper, run_data, fmu_dir, tmp_path):
    times, inputs = run_data
    if model == 3:
        inputs = with_f_desired(inputs)
    d = damper("serialize")
    # non-default fixed parameters and tunable ones changed during the run are part of the state
    params = {"sample_period": 0.0007, "identifier_model": model}
    if model == 3:
        params.update({"bw_rho_3": 2.7e-5, "bw_eta": 170.0, "bw_selection_time": 0.3})
    d.initialize(params, inputs[0], times[0])
    d.run(times, inputs, 0, 1200)
    d.set({"lambda": 0.997, "v_max": 1.9})
    state = d.get_state()
    blob = d.serialize(state)
    assert len(blob) == d.serialized_size(state) > 0
    expected = d.run(times, inputs, 1200, 2400, integers=True)
    d.free_state(state)

    blob_path = tmp_path / "state.bin"
    blob_path.write_bytes(blob)
    inputs_path = write_csv(
        tmp_path / "inputs.csv",
        ["time", *INPUTS],
        [times[:2401], *zip(*inputs[:2401])],
    )
    out_path = tmp_path / "rows.npy"
    script = tmp_path / "child.py"
    script.write_text(CHILD.format(tests=str(ROOT / "tests")))
    done = subprocess.run(
        [sys.executable, str(script), fmu_dir, str(blob_path), str(inputs_path), str(out_path), "1200"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0 and "child ok" in done.stdout, done.stdout + done.stderr
    assert np.array_equal(bits(np.load(out_path)), bits(expected)), "fresh process continued differently"


def _corrupt(blob: bytes, how: str) -> bytes:
    b = bytearray(blob)
    if how.startswith("flip-"):
        pos = {"flip-first": 0, "flip-byte-4": 4, "flip-middle": len(b) // 2, "flip-last": len(b) - 1}[how]
        b[pos] ^= 0x5A
        return bytes(b)
    if how == "truncate-half":
        return bytes(b[: len(b) // 2])
    if how == "truncate-one":
        return bytes(b[:-1])
    if how == "extend-one":
        return bytes(b) + b"\x00"
    if how == "header-only":
        return bytes(b[:8])
    if how == "empty":
        return b""
    if how == "garbage":
        return bytes(range(256)) * 8
    raise ValueError(how)


CORRUPTIONS = [
    "flip-first",
    "flip-byte-4",
    "flip-middle",
    "flip-last",
    "truncate-half",
    "truncate-one",
    "extend-one",
    "header-only",
    "empty",
    "garbage",
]


@pytest.mark.parametrize("how", CORRUPTIONS)
def test_corrupted_blob_is_refused(how, damper, run_data):
    times, inputs = run_data
    d = damper(f"corrupt-{how}")
    d.initialize(None, inputs[0], times[0])
    d.run(times, inputs, 0, 500)
    state = d.get_state()
    blob = d.serialize(state)
    expected = d.run(times, inputs, 500, 600)
    bad = _corrupt(blob, how)
    assert bad != blob
    d.clear_log()
    with pytest.raises(FMICallException) as refused:
        d.deserialize(bad)
    assert refused.value.status == fmi2Error
    assert d.errors(), "no error message was logged"
    # the process lives on, and the instance restarts from a valid state as the standard allows
    d.set_state(state)
    assert np.array_equal(bits(d.run(times, inputs, 500, 600)), bits(expected))
    # the intact blob still deserializes
    good = d.deserialize(blob)
    d.set_state(good)
    assert np.array_equal(bits(d.run(times, inputs, 500, 600)), bits(expected))


# --------------------------------------------------------------------------------------------
# fmusim v0.0.39: fmi2FreeFMUstate(S, FMUState) with the state itself


def as_address(value: int):
    """The integer ``value`` as the ``fmi2FMUstate*`` argument itself (what fmusim passes)."""
    return cast(value, POINTER(fmi2FMUstate))


def free_refused(d, argument, *needles: str):
    d.clear_log()
    with pytest.raises(FMICallException) as refused:
        d.fmu.fmi2FreeFMUstate(d.c, argument)
    assert refused.value.status == fmi2Error
    errors = d.errors()
    assert len(errors) == 1, errors
    for needle in needles:
        assert needle in errors[0].message, errors[0].message


def test_fmusim_frees_a_state_passed_as_itself(damper, run_data):
    """The C fmusim of Reference-FMUs v0.0.39 (fmusim/FMIUtil.c, FMIRestoreFMUStateFromFile
    line 630 and FMISaveFMUStateToFile line 703) holds the state in a ``void* FMUState`` and
    calls ``FMI2FreeFMUstate(S, FMUState)``: the state itself where its address is expected.
    The FMU recognizes one of its own live states, frees it, logs a warning and answers fmi2OK
    (fmusim stops at any status above fmi2OK); everything else that is not the address of a
    variable holding one of its states is still refused."""
    times, inputs = run_data
    d = damper("fmusim")
    other = damper("other")
    d.initialize(None, inputs[0], times[0])
    other.initialize(None, inputs[0], times[0])
    d.run(times, inputs, 0, 300)
    state = d.get_state()
    keep = d.get_state()
    blob = d.serialize(keep)
    expected = d.run(times, inputs, 300, 400)
    foreign = other.get_state()
    d.clear_log()

    # the fmusim call, exactly: the state's value as the fmi2FMUstate* argument
    assert d.fmu.fmi2FreeFMUstate(d.c, as_address(state.value)) == fmi2OK
    warnings = [r for r in d.log if r.status == fmi2Warning]
    assert len(warnings) == 1 and warnings[0].category == "logStatusWarning", d.log
    message = warnings[0].message
    assert "fmi2FreeFMUstate was given the FMU state" in message, message
    assert "itself instead of its address" in message and "freed it anyway" in message, message
    assert hex(state.value) in message, message
    assert not d.errors(), d.errors()

    # it is freed: a second free (as fmi2FMUstate*, the standard's form) and a restore are refused
    free_refused(d, byref(state), "was not issued by this instance or was already freed")
    d.clear_log()
    with pytest.raises(FMICallException):
        d.set_state(state)
    assert d.errors()

    # still refused: another instance's state (passed itself, or in the variable), a pointer to
    # memory holding garbage, a garbage value in the variable, NULL
    free_refused(d, as_address(foreign.value), "points to an FMU state (of another instance?)")
    free_refused(d, byref(foreign), "was not issued by this instance")
    garbage = (c_uint64 * 4)(*[0x5A5A5A5A5A5A5A58] * 4)
    free_refused(d, as_address(addressof(garbage)), "was not issued by this instance")
    assert list(garbage) == [0x5A5A5A5A5A5A5A58] * 4, "a refused call writes nothing"
    free_refused(d, byref(fmi2FMUstate(0xDEADBEEF)), "was not issued by this instance")
    free_refused(d, None, "FMUstate is NULL")

    # the other states are intact and usable
    other.set_state(foreign)
    assert d.serialize(keep) == blob
    d.set_state(keep)
    assert np.array_equal(bits(d.run(times, inputs, 300, 400)), bits(expected))
    d.free_state(keep)
    other.free_state(foreign)
    assert not other.errors(), other.errors()


def test_fmusim_free_with_logging_off_is_ok_and_silent(damper, run_data):
    """With debug logging off the warning message is not passed on (logStatusWarning is a debug
    category); the state is freed all the same and the call answers fmi2OK."""
    times, inputs = run_data
    d = damper("quiet", logging_on=False)
    d.initialize(None, inputs[0], times[0])
    state = d.get_state()
    d.clear_log()
    assert d.fmu.fmi2FreeFMUstate(d.c, as_address(state.value)) == fmi2OK
    assert d.log == []
    free_refused(d, byref(state), "was already freed")


@pytest.mark.parametrize("model", MODELS)
def test_fmusim_state_file_round_trip(model, damper, run_data):
    """fmusim v0.0.39's --final-fmu-state-file, then --initial-fmu-state-file, call for call
    (fmusim/FMIUtil.c FMISaveFMUStateToFile and FMIRestoreFMUStateFromFile, FMI2CSSimulation.c):
    its CALL macro stops at any status above fmi2OK, so every call must answer exactly fmi2OK.
    The restore comes right after fmi2Instantiate, before any set-up or initialization (fmusim
    skips both with an initial state), and the continuation's rows equal those of one
    uninterrupted run bit for bit."""
    times, inputs = run_data
    params = {"identifier_model": model}
    middle, last = 1500, 3000
    expected = damper("uninterrupted").simulate(times, inputs, params)

    first = damper("first-run")
    first.initialize(params, inputs[0], times[0])
    first.run(times, inputs, 0, middle)
    first.do_step(times[middle], times[middle + 1] - times[middle])
    # FMISaveFMUStateToFile: get, size, serialize, free(S, FMUState) with the state itself
    state = fmi2FMUstate()
    assert first.fmu.fmi2GetFMUstate(first.c, byref(state)) == fmi2OK
    size = c_size_t()
    assert first.fmu.fmi2SerializedFMUstateSize(first.c, state, byref(size)) == fmi2OK
    buffer = (c_char * size.value)()
    assert first.fmu.fmi2SerializeFMUstate(first.c, state, buffer, size) == fmi2OK
    assert first.fmu.fmi2FreeFMUstate(first.c, as_address(state.value)) == fmi2OK
    blob = bytes(buffer)
    assert not first.errors(), first.errors()

    second = damper("second-run")
    # FMIRestoreFMUStateFromFile: deserialize, set, free(S, FMUState) with the state itself
    restored = fmi2FMUstate()
    data = (c_char * len(blob)).from_buffer_copy(blob)
    assert second.fmu.fmi2DeSerializeFMUstate(second.c, data, len(blob), byref(restored)) == fmi2OK
    assert second.fmu.fmi2SetFMUstate(second.c, restored) == fmi2OK
    assert second.fmu.fmi2FreeFMUstate(second.c, as_address(restored.value)) == fmi2OK
    rows = second.run(times, inputs, middle + 1, last)
    assert not second.errors(), second.errors()
    assert np.array_equal(bits(rows), bits(expected[middle + 1 : last + 1]))
