"""The Python helpers (python/mrdamper_fmu) against the Rust reference CLI: the presets, runs from
arrays and from a CSV, the CSV format and the NRMSE definitions of the core."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
try:
    import mrdamper_fmu as mr
except ModuleNotFoundError:  # the package not pip-installed: use it from the repository
    sys.path.insert(0, str(ROOT / "python"))
    import mrdamper_fmu as mr


def _cli_csv(cli_path, tmp_path, *args) -> dict:
    out = tmp_path / f"cli_{abs(hash(args))}.csv"
    done = subprocess.run([str(cli_path), *args, "--quiet", "--out", str(out)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return mr.read_csv(out)


def _assert_columns_match(actual: dict, expected: dict, rtol: float, names=mr.CSV_HEADER):
    """|a − b| ≤ rtol·max|b| column by column (the column's scale), all finite."""
    bad = []
    for name in names:
        a, b = np.asarray(actual[name]), np.asarray(expected[name])
        assert a.shape == b.shape, f"{name}: {a.shape} != {b.shape}"
        assert np.all(np.isfinite(a)), f"{name}: non-finite values"
        scale = max(float(np.max(np.abs(b))), 1e-300)
        err = float(np.max(np.abs(a - b))) / scale
        if err > rtol:
            bad.append(f"{name}: max |diff|/scale = {err:.3e}")
    assert not bad, "; ".join(bad)


def test_presets_are_the_rust_presets(cli_path):
    """The Python copy of the presets equals the Rust source (`mrdamper presets`) exactly."""
    import json

    done = subprocess.run([str(cli_path), "presets"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout) == mr.PRESETS


def test_preset_dicts_have_exactly_the_plant_parameters():
    for name in mr.PRESET_NAMES:
        assert set(mr.preset(name)) == set(mr.PLANT_PARAMETERS), name
    assert mr.preset("alvarez2002") is not mr.PRESETS["alvarez2002"]  # a copy
    with pytest.raises(ValueError):
        mr.preset("spencer1996")


def test_alvarez2002_is_the_fmu_default(fmu_path):
    defaults = mr.default_start_values(fmu_path)
    for k, v in mr.preset("alvarez2002").items():
        assert defaults[k] == v, f"{k}: modelDescription start {defaults[k]} != preset {v}"


@pytest.mark.parametrize("preset", mr.PRESET_NAMES)
def test_preset_dict_reproduces_cli_preset(preset, fmu_path, cli_path, tmp_path):
    """The start-value dict through the FMU = `mrdamper simulate --preset NAME` (experiment 1, all
    columns). A wrong or missing parameter in the dict changes the plant force at once."""
    ref = _cli_csv(cli_path, tmp_path, "simulate", "--scenario", "paper-exp1", "--preset", preset)
    res = mr.run_paper_exp1(preset, fmu=fmu_path, progress=False)
    _assert_columns_match(res, ref, rtol=1e-12)
    assert mr.nrmse_exp1(res) == pytest.approx(mr.nrmse_exp1(ref), rel=1e-12)


def test_simulate_csv_matches_cli_inputs(fmu_path, cli_path, tmp_path):
    """Arbitrary inputs from a CSV (two voltage steps, a chirp-like motion, 0.5 ms steps) through
    simulate_csv and through `mrdamper simulate --inputs` with the spencer1997 preset."""
    t = np.arange(0, 2001) * 5e-4
    w = 2 * np.pi * (2.0 + 2.0 * t)
    x = 0.008 * np.sin(w * t)
    xdot = 0.008 * (2 * np.pi * (2.0 + 4.0 * t)) * np.cos(w * t)
    v = np.where(t < 0.4, 0.0, np.where(t < 0.7, 2.0, 0.8))
    inputs = tmp_path / "inputs.csv"
    mr.write_csv({"time": t, "x": x, "xdot": xdot, "v": v}, inputs, columns=("time", "x", "xdot", "v"))
    back = mr.read_csv(inputs)
    assert np.array_equal(back["x"], x) and np.array_equal(back["time"], t)  # lossless text
    ref = _cli_csv(cli_path, tmp_path, "simulate", "--inputs", str(inputs), "--preset", "spencer1997")
    res = mr.simulate_csv(inputs, start_values=mr.preset("spencer1997"), fmu=fmu_path, progress=False)
    _assert_columns_match(res, ref, rtol=1e-12)
    assert set(res) == set(mr.CSV_HEADER)


def test_nrmse_definitions_match_the_core_summary(cli_path, tmp_path):
    """NRMSE from the rows (python helpers) = the core's own accumulation (the CLI summary)."""
    res = _cli_csv(cli_path, tmp_path, "simulate", "--scenario", "paper-exp1")
    summary = subprocess.run([str(cli_path), "simulate", "--scenario", "paper-exp1"],
                             capture_output=True, text=True, check=True).stdout
    core = float(summary.split("force NRMSE over 6-36 s:")[1].split("%")[0])
    assert 100 * mr.nrmse_exp1(res) == pytest.approx(core, abs=6e-4)


def test_progress_bar_writes_only_when_enabled():
    import io

    buf = io.StringIO()
    with mr.Progress(10, "x", enabled=True, stream=buf, interval=0) as p:
        for i in range(10):
            p.update(i)
    assert "100.0 %" in buf.getvalue()
    buf = io.StringIO()
    with mr.Progress(10, "x", enabled=False, stream=buf) as p:
        p.update(5)
    assert buf.getvalue() == ""


# ---------------------------------------------------------------------------------------------
# what a new user sees when something is wrong


def test_simulate_csv_names_file_line_and_column(tmp_path, fmu_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("time,x,xdot,v\n0,0,0,0\n0.001,abc,0,0\n")
    with pytest.raises(ValueError) as e:
        mr.simulate_csv(bad, fmu=fmu_path)
    assert str(e.value) == f"{bad}: line 3: column 'x': 'abc' is not a number"
    semicolons = tmp_path / "semicolons.csv"
    semicolons.write_text("time;x;xdot;v\n0;0;0;0\n0.001;0;0;0\n")
    with pytest.raises(ValueError, match="line 1: .*not comma-separated"):
        mr.simulate_csv(semicolons, fmu=fmu_path)


def test_a_refused_start_value_gives_one_clear_error(fmu_path):
    """The FMU's message is said once: in the FMIError (not also on the log stream, and not with
    the function name twice), and the half-built instance is freed without fmi2Terminate (illegal
    before initialization: it would log an error of its own)."""
    import gc
    import io

    made = []

    class Recorded(mr.DamperFMU):
        def __init__(self, *args, **kw):
            made.append(self)
            super().__init__(*args, **kw)

    log = io.StringIO()
    with pytest.raises(mr.FMIError) as e:
        Recorded(fmu_path, start_values={"lambda": -1.0}, log_stream=log)
    text = str(e.value)
    assert text.startswith("fmi2SetReal failed with status 3 (error): "), text
    assert "(error).:" not in text and text.count("lambda = -1") == 1, text
    assert text.count("fmi2SetReal") == 1, text
    assert log.getvalue() == ""
    (half,) = made
    half.close()
    gc.collect()
    errors = [m for s, _, m in half.log if s >= 2]
    assert len(errors) == 1 and "lambda = -1" in errors[0], half.log
