"""The Python helpers' own behaviour around the FMU: the FMI 3.0 FMU through the same API as the
FMI 2.0 one (bit-identical outputs), the FMU's warnings shown by default and once, debug logging
off by default, errors said once, and simulate()'s inputs checked by name."""

from __future__ import annotations

import io
import math
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
try:
    import mrdamper_fmu as mr
except ModuleNotFoundError:  # not pip-installed: use the package from the repository
    sys.path.insert(0, str(ROOT / "python"))
    import mrdamper_fmu as mr

H = 1e-3
NEGATIVE_V = "a negative voltage v was set"


@pytest.fixture(scope="module")
def fmu3_path(fmu_path) -> Path:
    # fmu_path (conftest) builds both FMUs when they are missing; the FMI 3.0 one sits beside it
    p = fmu_path.parent / "MRDamper-fmi3.fmu"
    assert p.is_file(), f"{p} was not built"
    return p


def _motion(t):
    w = 2 * math.pi * 3.0
    return 0.008 * np.sin(w * t), 0.008 * w * np.cos(w * t), 1.1 + np.sin(2 * math.pi * 1.7 * t)


# -- FMI 3.0 ------------------------------------------------------------------------------------


@pytest.mark.parametrize("identifier", ["paper", "bank", "bw"])
def test_fmi3_gives_the_fmi2_outputs_bit_for_bit(fmu_path, fmu3_path, identifier):
    """The same short run through both FMUs (one binary, one core): every column identical."""
    t = mr.time_grid(0.4, H)
    x, xdot, v = _motion(t)
    fd = 200.0 * np.sin(5.0 * t)
    sv = mr.preset("spencer1997")
    a = mr.simulate(t, x, xdot, v, F_desired=fd, start_values=sv, identifier=identifier, fmu=fmu_path)
    b = mr.simulate(t, x, xdot, v, F_desired=fd, start_values=sv, identifier=identifier, fmu=fmu3_path)
    assert list(a) == list(b) == list(mr.CSV_HEADER)
    assert np.max(np.abs(a["F"])) > 100.0 and np.max(np.abs(a["F_hat"])) > 10.0  # a real run
    differ = [name for name in a if a[name].tobytes() != b[name].tobytes()]
    assert not differ, differ


def test_fmi3_damper_api(fmu_path, fmu3_path):
    """DamperFMU's methods on the FMI 3.0 FMU give what they give on the FMI 2.0 FMU: inputs and
    outputs, Integer and Boolean variables, the bound forms, FMU states; refused calls name the
    FMI 3.0 function; input derivatives other than zero are refused (FMI 3.0 has none)."""
    seen = {}
    for path in (fmu_path, fmu3_path):
        with mr.DamperFMU(path, {**mr.preset("spencer1997"), "identifier_model": 3},
                          inputs0=(0.0, 0.0, 0.0, 0.0), log_stream=io.StringIO()) as d:
            rows = np.zeros((50, len(mr.OUTPUTS)))
            write, get_sel, set_v = d.row_writer(rows), d.integer_getter("bw_selected"), d.setter("v")
            sel = []
            d.set_input_derivatives(0.0, 0.0)  # zeros: held inputs, the same in both versions
            for k in range(50):
                x, xdot, v = (float(a) for a in _motion(np.float64(k * H)))
                d.set_inputs(x, xdot, 0.0, 10.0 * k)
                set_v(v)
                write(k)
                sel.append(get_sel())
                if k == 25:
                    state, t_state = d.get_state(), d.time
                d.do_step(H)
            after = d.outputs_array()
            d.set_state(state, t_state)  # back to k = 25: the same steps give the same outputs
            for k in range(25, 50):
                x, xdot, v = (float(a) for a in _motion(np.float64(k * H)))
                d.set_inputs(x, xdot, v, 10.0 * k)
                d.do_step(H)
            assert d.outputs_array().tobytes() == after.tobytes()
            d.free_state(state)
            d.set({"lambda": 0.99, "identification_enabled": False})
            got = (d.get("lambda"), d.get("identification_enabled"), d.get("identifier_model"),
                   d.integer("bw_selected"), d.output("F"))
            with pytest.raises(mr.FMIError) as refused:
                d.do_step(H, 123.0)  # not the current communication point
            seen[d.fmi_version] = (rows, sel, got, str(refused.value))
            if d.fmi_version.startswith("3"):
                with pytest.raises(mr.FMIError, match="FMI 3.0 has no input derivatives"):
                    d.set_input_derivatives(1.0, 0.0)
    (rows2, sel2, got2, err2), (rows3, sel3, got3, err3) = seen["2.0"], seen["3.0"]
    assert np.max(np.abs(rows2[:, 0])) > 10.0
    assert rows2.tobytes() == rows3.tobytes() and sel2 == sel3 and got2 == got3
    assert got2[:3] == (0.99, False, 3)
    assert err2.startswith("fmi2DoStep failed with status 3 (error): "), err2
    assert err3.startswith("fmi3DoStep failed with status 3 (error): "), err3
    assert err2.split(": ", 1)[1] == err3.split(": ", 1)[1]  # the FMU's own message, the same


def test_default_start_values_of_both_versions(fmu_path, fmu3_path):
    """FMI 3.0 calls the types Float64, Int32, Boolean: the same parameters and values."""
    a, b = mr.default_start_values(fmu_path), mr.default_start_values(fmu3_path)
    assert a == b
    assert a["identifier_model"] == 1 and isinstance(a["identifier_model"], int)
    assert a["identification_enabled"] is True and isinstance(a["lambda"], float)


# -- the FMU's warnings and logging ---------------------------------------------------------------


def test_negative_voltage_warning_is_shown_by_default_exactly_once(fmu_path):
    """README: negative voltages act as 0 V "with one warning". Through the helpers with Python's
    default warning filters: shown (without logging=True), once, however many runs and
    instances set a negative voltage."""
    code = f"""
import numpy as np, mrdamper_fmu as mr
t = mr.time_grid(0.05, 1e-3)
for _ in range(2):
    mr.simulate(t, 0.0, 0.01, -1.0, fmu={str(fmu_path)!r})
with mr.DamperFMU({str(fmu_path)!r}) as d:
    for k in range(5):
        d.set_inputs(0.0, 0.01, -2.0)
        d.do_step(1e-3)
print("ran")
"""
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "ran"
    assert done.stderr.count(NEGATIVE_V) == 1, done.stderr
    assert "FMUWarning" in done.stderr, done.stderr


@pytest.mark.parametrize("version", ["2.0", "3.0"])
def test_each_instance_warns_once_per_message(fmu_path, fmu3_path, version):
    """Even with the "always" filter (every warnings.warn shown), one FMUWarning per message and
    instance: the helpers do not repeat what the FMU said."""
    path = fmu_path if version == "2.0" else fmu3_path
    t = mr.time_grid(0.05, H)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        mr.simulate(t, 0.0, 0.01, np.where(t > 0.01, -1.0, 0.5), fmu=path)
    ours = [w for w in caught if issubclass(w.category, mr.FMUWarning)]
    assert len(ours) == 1, [str(w.message) for w in caught]
    assert NEGATIVE_V in str(ours[0].message)


def test_debug_logging_stays_off_by_default(fmu_path):
    """By default only logStatusWarning and logStatusError are on; logging=True switches on every
    category (mode changes under logEvents, the call trace under logCalls)."""
    def categories(**kw):
        with mr.DamperFMU(fmu_path, log_stream=io.StringIO(), **kw) as d:
            d.set_inputs(0.0, 0.01, -1.0)
            d.do_step(H)
            with pytest.raises(mr.FMIError):
                d.do_step(-1.0)
            return {c for _, c, _ in d.log}

    assert categories() == {"logStatusWarning", "logStatusError"}
    assert categories(logging=True) >= {"logEvents", "logCalls", "logStatusWarning", "logStatusError"}


def test_warnings_can_be_silenced_by_category(fmu_path):
    t = mr.time_grid(0.02, H)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        warnings.simplefilter("ignore", mr.FMUWarning)
        mr.simulate(t, 0.0, 0.01, -1.0, fmu=fmu_path)
    assert not [w for w in caught if issubclass(w.category, mr.FMUWarning)]


# -- errors ----------------------------------------------------------------------------------


def test_fmi_error_says_the_fmus_message_once(fmu_path, capfd):
    """A refused call: the FMU's message once in the FMIError (the function named once, nothing
    printed besides), and a later FMIError of the same instance does not repeat an earlier one's."""
    with mr.DamperFMU(fmu_path) as d:
        with pytest.raises(mr.FMIError) as first:
            d.do_step(-1.0)
        with pytest.raises(mr.FMIError) as second:
            d.do_step(H, 0.5)
        with pytest.raises(mr.FMIError) as third:
            d.set({"lambda": 7.0})  # through fmpy's wrapper
    one, two, three = str(first.value), str(second.value), str(third.value)
    assert one.startswith("fmi2DoStep failed with status 3 (error): "), one
    assert one.count("communicationStepSize = -1") == 1 and one.count("fmi2DoStep") == 1, one
    assert two.startswith("fmi2DoStep failed with status 3 (error): ") and "0.5" in two, two
    assert "communicationStepSize" not in two, two
    assert three.startswith("fmi2SetReal failed with status 3 (error): "), three
    assert three.count("lambda = 7") == 1 and three.count("fmi2SetReal") == 1, three
    assert "0.5" not in three and "communicationStepSize" not in three, three
    out, err = capfd.readouterr()
    assert out == "" and err == "", (out, err)


# -- simulate()'s inputs ---------------------------------------------------------------------


@pytest.mark.parametrize("bad, named", [
    ({"x": np.zeros(10)}, ["x has 10 values"]),
    ({"v": np.zeros(5), "F_desired": np.zeros(12)}, ["v has 5 values", "F_desired has 12 values"]),
    ({"F_measured": np.zeros((11, 2))}, ["F_measured has shape (11, 2)"]),
])
def test_inputs_of_other_lengths_are_named(fmu_path, bad, named):
    t = mr.time_grid(0.01, H)  # 11 points
    args = {"x": np.zeros(11), "xdot": 0.01, "v": 1.0, **bad}
    with pytest.raises(ValueError) as e:
        mr.simulate(t, args.pop("x"), args.pop("xdot"), fmu=fmu_path, **args)
    text = str(e.value)
    assert "time has 11 points" in text, text
    for n in named:
        assert n in text, text
    for ok in {"x", "xdot", "v", "F_measured", "F_desired"} - set(bad):
        assert f" {ok} has" not in text, text


def test_scalars_are_held(fmu_path):
    """A scalar input is the same run as the array of that value."""
    t = mr.time_grid(0.05, H)
    a = mr.simulate(t, 0.001, 0.02, 1.5, fmu=fmu_path)
    b = mr.simulate(t, np.full(len(t), 0.001), np.full(len(t), 0.02), np.full(len(t), 1.5), fmu=fmu_path)
    assert a["F"].tobytes() == b["F"].tobytes() and np.all(a["v"] == 1.5)
