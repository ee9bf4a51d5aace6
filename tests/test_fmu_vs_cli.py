"""The FMU adds nothing to the numbers: runs through fmpy equal the Rust reference CLI.

Every comparison is on every output column with |a - b| <= 1e-12 * max(|b|, max |column|),
same inputs, same communication points (the CLI's time column, passed to fmi2DoStep as is).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from fmu_harness import (
    BW_THETA,
    CLI_HEADER,
    INPUTS,
    INTEGER_OUTPUTS,
    OUTPUTS,
    PRESETS,
    THETA,
    bits,
    column_mismatches,
    write_csv,
)

RTOL = 1e-12


def plant(preset: str) -> dict:
    return dict(PRESETS[preset])


def assert_matches(rows, table, what, first_row=0):
    """Every Real output to RTOL; rows read with ``integers=True`` carry INTEGER_OUTPUTS
    (bw_selected) after them, which must equal the CLI's exactly."""
    m = len(OUTPUTS)
    expected = table.cols(OUTPUTS)[first_row : first_row + len(rows)]
    problems = column_mismatches(rows[:, :m], expected, OUTPUTS, RTOL)
    if rows.shape[1] > m:
        ints = table.cols(INTEGER_OUTPUTS)[first_row : first_row + len(rows)]
        for k, name in enumerate(INTEGER_OUTPUTS):
            bad = np.flatnonzero(rows[:, m + k] != ints[:, k])
            if bad.size:
                problems.append(f"{name}: {bad.size} rows differ, first {int(bad[0])}: "
                                f"{rows[bad[0], m + k]!r} vs {ints[bad[0], k]!r}")
    assert not problems, f"{what}: FMU differs from the CLI:\n  " + "\n  ".join(problems)


def exp1_inputs(t: float):
    """docs/model.md §5 experiment 1, evaluated like the CLI does (src/model/scenario.rs)."""
    a, w, wv = 0.0115, 8.6 * math.pi, 1.2 * math.pi
    return (a * math.sin(w * t), a * w * math.cos(w * t), abs(math.sin(wv * t)))


# --------------------------------------------------------------------------------------------
# the paper's experiments


BANK_THETA = [f"bank_theta_{i}" for i in range(1, 21)]


@pytest.mark.parametrize("preset", ["alvarez2002", "spencer1997"])
def test_paper_exp1_with_the_bank_matches_cli(preset, cli, damper):
    """identifier_model = 2 (docs/model.md §7) through the FMU and `mrdamper --identifier bank`."""
    table = cli.exp1(preset, "bank")
    times = table.col("time").tolist()
    d = damper(f"exp1-bank-{preset}")
    rows = d.simulate(times, table.cols(INPUTS).tolist(), {**plant(preset), "identifier_model": 2})
    assert_matches(rows, table, f"paper-exp1 {preset}, bank")
    assert not d.errors(), d.errors()
    # the bank identified, the paper identifier did not run
    col = {name: k for k, name in enumerate(OUTPUTS)}
    assert np.all(rows[-1, [col[n] for n in BANK_THETA]] != 0.0)
    assert np.all(rows[:, [col[n] for n in THETA]] == 0.0)


@pytest.mark.parametrize("preset", ["alvarez2002", "spencer1997"])
def test_paper_exp2_with_the_bank_matches_cli(preset, cli, damper):
    """The bank frozen at the end of experiment 1 through bank_theta_start_1..20."""
    theta = cli.exp1(preset, "bank").cols(BANK_THETA)[-1].tolist()
    table = cli.exp2(preset, "bank")
    params = {**plant(preset), "identifier_model": 2, "identification_enabled": False}
    params.update({f"bank_theta_start_{k + 1}": theta[k] for k in range(20)})
    d = damper(f"exp2-bank-{preset}")
    rows = d.simulate(table.col("time").tolist(), table.cols(INPUTS).tolist(), params)
    assert_matches(rows, table, f"paper-exp2 {preset}, bank")
    assert not d.errors(), d.errors()


@pytest.mark.parametrize("preset", ["alvarez2002", "spencer1997"])
def test_paper_exp1_with_the_bw_bank_matches_cli(preset, cli, damper):
    """identifier_model = 3 (docs/model.md §8) through the FMU and `mrdamper --identifier bw`:
    every output, bw_selected included."""
    table = cli.exp1(preset, "bw")
    times = table.col("time").tolist()
    d = damper(f"exp1-bw-{preset}")
    rows = d.simulate(times, table.cols(INPUTS).tolist(), {**plant(preset), "identifier_model": 3}, integers=True)
    assert_matches(rows, table, f"paper-exp1 {preset}, bw")
    assert not d.errors(), d.errors()
    col = {name: k for k, name in enumerate(OUTPUTS)}
    assert np.all(rows[-1, [col[n] for n in BW_THETA]] != 0.0)
    assert np.all(rows[:, [col[n] for n in (*THETA, *BANK_THETA)]] == 0.0)
    assert len(set(rows[1:, -1].tolist())) > 1, "the reported model never switched"


@pytest.mark.parametrize("preset", ["alvarez2002", "spencer1997"])
def test_paper_exp2_with_the_bw_bank_matches_cli(preset, cli, damper):
    """The Bouc-Wen bank frozen at the end of experiment 1 as the CLI freezes it: θ̂(0) = the
    reported model's bw_theta for every model, every bw_rho_m = the reported bw_rho."""
    last = cli.exp1(preset, "bw")
    theta = last.cols(BW_THETA)[-1].tolist()
    rho = float(last.col("bw_rho")[-1])
    table = cli.exp2(preset, "bw")
    params = {**plant(preset), "identifier_model": 3, "identification_enabled": False}
    params.update({f"bw_theta_start_{k + 1}": theta[k] for k in range(23)})
    params.update({f"bw_rho_{m}": rho for m in range(1, 7)})
    d = damper(f"exp2-bw-{preset}")
    rows = d.simulate(table.col("time").tolist(), table.cols(INPUTS).tolist(), params, integers=True)
    assert_matches(rows, table, f"paper-exp2 {preset}, bw")
    assert not d.errors(), d.errors()


@pytest.mark.parametrize("preset", ["alvarez2002", "spencer1997"])
def test_paper_exp1_matches_cli(preset, cli, damper):
    table = cli.exp1(preset)
    assert table.header == list(CLI_HEADER)
    assert len(table) == 36001
    times = table.col("time").tolist()
    assert times == [i * 0.001 for i in range(36001)], "scenario grid is t_i = i*h"
    d = damper(f"exp1-{preset}")
    # alvarez2002 runs on the FMU's start values; spencer1997 sets all 14 plant parameters.
    params = {} if preset == "alvarez2002" else plant(preset)
    rows = d.simulate(times, table.cols(INPUTS).tolist(), params)
    assert_matches(rows, table, f"paper-exp1 {preset}")
    assert not d.errors(), d.errors()
    # the identifier did identify (theta moved away from theta_start = 0)
    assert np.all(rows[-1, 3:7] != 0.0)


@pytest.mark.parametrize("preset", ["alvarez2002", "spencer1997"])
def test_paper_exp2_matches_cli(preset, cli, damper):
    theta = cli.exp1(preset).cols(THETA)[-1].tolist()
    table = cli.exp2(preset)
    assert len(table) == 12001
    params = plant(preset)
    params.update({f"theta{k + 1}_start": theta[k] for k in range(4)})
    params["identification_enabled"] = False
    d = damper(f"exp2-{preset}")
    rows = d.simulate(table.col("time").tolist(), table.cols(INPUTS).tolist(), params)
    assert_matches(rows, table, f"paper-exp2 {preset}")
    # frozen: theta is exp1's final theta on every row, bit for bit
    assert np.all(bits(rows[:, 3:7]) == bits(np.array(theta))[None, :])
    assert set(np.unique(table.col("v"))) == {0.75, 1.5, 2.25}


# --------------------------------------------------------------------------------------------
# variable communication steps


def irregular_grid(start: float, duration: float, seed: int) -> list[float]:
    """Steps from 0.1 ms to 3.3 ms (several identifier samples in one step, or none), plus a few
    special ones: one exactly Ts, one tiny (1 us), one ending 1e-13 s (< 1e-9*Ts) before a sample instant."""
    rng = np.random.default_rng(seed)
    times = [start]
    special = {5: 1e-3, 17: 1e-6, 40: 2.5e-3}
    while times[-1] < start + duration:
        k = len(times)
        h = special.get(k, float(rng.uniform(0.1e-3, 3.3e-3)))
        if k == 60:  # land just short of the next sample instant start + m*Ts
            m = math.floor((times[-1] - start) / 1e-3) + 2
            h = (start + m * 1e-3 - 1e-13) - times[-1]
        times.append(times[-1] + h)
    return times


@pytest.mark.parametrize("identifier,model", [("paper", 1), ("bw", 3)])
@pytest.mark.parametrize("start", [0.0, 0.25])
def test_variable_step_sizes_match_cli(start, identifier, model, cli, damper, tmp_path):
    """Irregular communication steps; for the Bouc-Wen bank (a discrete-time identifier: samples
    inside a step use the inputs as extended inside it) bw_selected too."""
    times = irregular_grid(start, 3.0, seed=2002)
    steps = np.diff(times)
    assert steps.min() < 1e-3 / 2 and steps.max() > 3e-3  # samples: none in some steps, 3 in others
    inputs = [exp1_inputs(t) for t in times]
    path = write_csv(tmp_path / "irregular.csv", ["time", "x", "xdot", "v"], [times, *zip(*inputs)])
    table = cli.table("simulate", "--inputs", path, "--identifier", identifier)
    assert table.col("time").tolist() == times, "the CSV round trip must keep the exact times"
    d = damper("irregular")
    rows = d.simulate(times, inputs, {"identifier_model": model}, integers=model == 3)
    assert_matches(rows, table, f"irregular steps from t = {start}, {identifier}")
    assert not d.errors(), d.errors()


# --------------------------------------------------------------------------------------------
# parameters set before initialization


def _inputs_csv(cli, tmp_path, seconds: float = 3.0, name: str = "exp1-head.csv"):
    """The first `seconds` of experiment 1 (the CLI's own rows) as an --inputs file."""
    table = cli.exp1().head(int(round(seconds / 1e-3)) + 1)
    cols = [table.col(n) for n in ("time", "x", "xdot", "v")]
    return write_csv(tmp_path / name, ["time", "x", "xdot", "v"], cols), table


THETA0 = [3.0e6, 2.0e8, 5.0e7, 5000.0]
P0 = [1e9, 3e13, 2e14, 5e9]

PARAMETER_CASES = {
    "lambda": ({"lambda": 0.995}, ["--lambda", "0.995"]),
    "sigma2": ({"sigma2": 2100.0}, ["--sigma2", "2100"]),
    "lambda+sigma2": ({"lambda": 0.997, "sigma2": 2000.0}, ["--lambda", "0.997", "--sigma2", "2000"]),
    "sample_period": ({"sample_period": 0.0005}, ["--sample-period", "0.0005"]),
    "sample_period_coarse": ({"sample_period": 0.0017}, ["--sample-period", "0.0017"]),
    "theta_start": (
        {f"theta{k + 1}_start": THETA0[k] for k in range(4)},
        ["--theta-start", ",".join(map(repr, THETA0))],
    ),
    "P0": ({f"P0_{k + 1}": P0[k] for k in range(4)}, ["--p0", ",".join(map(repr, P0))]),
    "sigma1_min": ({"sigma1_min": 50.0}, ["--sigma1-min", "50"]),
    "kappa_min": ({"kappa_min": 0.0}, ["--kappa-min", "0"]),
    "covariance_trace_max": ({"covariance_trace_max": 2.0}, ["--trace-max", "2"]),
    "tolerance": ({"tolerance": 1e-10}, ["--tolerance", "1e-10"]),
    "excitation_min_off": ({"excitation_min": 0.0}, ["--excitation-min", "0"]),
    "excitation_min_wide": ({"excitation_min": 1e6}, ["--excitation-min", "1e6"]),
    "freeze": (
        {"identification_enabled": False, **{f"theta{k + 1}_start": THETA0[k] for k in range(4)}},
        ["--freeze", "--theta-start", ",".join(map(repr, THETA0))],
    ),
    "bank": ({"identifier_model": 2}, ["--identifier", "bank"]),
    "bank_settings": (
        {"identifier_model": 2, "bank_rate_1": 2000.0, "bank_rate_2": 8000.0, "bank_rate_3": 25000.0,
         "bank_rate_4": 90000.0, "bank_P0": 20.0, "bank_covariance_trace_max": 3000.0, "lambda": 0.998},
        ["--identifier", "bank", "--bank-rates", "2000,8000,25000,90000", "--bank-p0", "20",
         "--bank-trace-max", "3000", "--lambda", "0.998"],
    ),
    "bank_freeze": ({"identifier_model": 2, "identification_enabled": False}, ["--identifier", "bank", "--freeze"]),
    "bw": ({"identifier_model": 3}, ["--identifier", "bw"]),
    "bw_settings": (
        {"identifier_model": 3, "bw_rate_1": 1500.0, "bw_rate_2": 4000.0, "bw_rate_3": 9000.0, "bw_rate_4": 25000.0,
         "bw_rate_5": 60000.0, "bw_rate_6": 90000.0, "bw_rho_1": 1e-5, "bw_rho_2": 1.8e-5, "bw_rho_3": 2.2e-5,
         "bw_rho_4": 2.9e-5, "bw_rho_5": 3.6e-5, "bw_rho_6": 5e-5, "bw_eta": 150.0, "bw_selection_time": 0.2,
         "bw_P0": 30.0, "bw_covariance_trace_max": 2e4, "lambda": 0.998},
        ["--identifier", "bw", "--bw-rates", "1500,4000,9000,25000,60000,90000",
         "--bw-rhos", "1e-5,1.8e-5,2.2e-5,2.9e-5,3.6e-5,5e-5", "--bw-eta", "150", "--bw-selection-time", "0.2",
         "--bw-p0", "30", "--bw-trace-max", "2e4", "--lambda", "0.998"],
    ),
    "bw_freeze": ({"identifier_model": 3, "identification_enabled": False}, ["--identifier", "bw", "--freeze"]),
    "plant": (
        {"c0a": 2500.0, "k1": 800.0, "x0": 0.05, "n": 1.5, "eta": 120.0},
        ["--param", "c0a=2500", "--param", "k1=800", "--param", "x0=0.05", "--param", "n=1.5", "--param", "eta=120"],
    ),
}


@pytest.mark.parametrize("case", list(PARAMETER_CASES))
def test_parameters_set_before_initialization_take_effect(case, cli, damper, tmp_path):
    params, options = PARAMETER_CASES[case]
    path, _ = _inputs_csv(cli, tmp_path)
    default = cli.table("simulate", "--inputs", path)
    table = cli.table("simulate", "--inputs", path, *options)
    # the setting changes the run at all (otherwise this case would prove nothing)
    assert not np.array_equal(bits(table.cols(OUTPUTS)), bits(default.cols(OUTPUTS))), case
    d = damper(f"params-{case}")
    rows = d.simulate(table.col("time").tolist(), table.cols(INPUTS[:3]).tolist(), params)
    assert_matches(rows, table, f"parameters {params}")
    # the values read back are the values set
    for name, value in params.items():
        assert d.get(name) == value, name
    assert not d.errors(), d.errors()


def test_parameters_set_in_initialization_mode_take_effect(cli, damper, tmp_path):
    """Parameters may also be set between enter and exit of initialization mode."""
    path, _ = _inputs_csv(cli, tmp_path, seconds=2.0)
    table = cli.table("simulate", "--inputs", path, "--lambda", "0.995", "--sample-period", "0.0005")
    times, inputs = table.col("time").tolist(), table.cols(INPUTS[:3]).tolist()
    d = damper("init-mode")
    d.fmu.setupExperiment(startTime=0.0)
    d.fmu.enterInitializationMode()
    d.set({"lambda": 0.995, "sample_period": 0.0005})
    d.set_inputs(inputs[0])
    d.fmu.exitInitializationMode()
    assert_matches(d.run(times, inputs), table, "parameters set in initialization mode")


# --------------------------------------------------------------------------------------------
# identifier_source = 2: the identifier fits F_measured


def _measured_csv(cli, tmp_path, seconds=5.0, dropouts=False):
    table = cli.exp1().head(int(round(seconds / 1e-3)) + 1)
    t = table.col("time")
    # the plant's own force, scaled, offset by a hum and a deterministic "noise"
    rng = np.random.default_rng(7)
    f = 1.1 * table.col("F") + 30.0 * np.sin(2 * np.pi * 7.0 * t) + rng.normal(0.0, 5.0, len(t))
    if dropouts:
        f[[100, 101, 102, 2500, 4000]] = np.nan
    cols = [t, table.col("x"), table.col("xdot"), table.col("v"), f]
    name = "measured-dropouts.csv" if dropouts else "measured.csv"
    return write_csv(tmp_path / name, ["time", "x", "xdot", "v", "F_measured"], cols)


def test_identifier_source_measured_matches_cli(cli, damper, tmp_path):
    path = _measured_csv(cli, tmp_path)
    table = cli.table("simulate", "--inputs", path, "--source", "measured")
    plant_source = cli.table("simulate", "--inputs", path)
    d = damper("measured")
    rows = d.simulate(table.col("time").tolist(), table.cols(INPUTS).tolist(), {"identifier_source": 2})
    assert_matches(rows, table, "identifier_source = 2")
    assert d.get("identifier_source") == 2
    # F_measured really drove the identifier: theta differs from fitting the plant force
    theta_measured, theta_plant = rows[-1, 3:7], plant_source.cols(THETA)[-1]
    assert np.all(np.abs(theta_measured - theta_plant) > 1e-3 * np.abs(theta_plant))
    # and F_hat + F_error is the measured force of the previous sample (h = Ts)
    target = rows[1:, 1] + rows[1:, 2]
    np.testing.assert_allclose(target, table.col("F_measured")[:-1], rtol=1e-12, atol=1e-9)
    assert not d.errors(), d.errors()


def test_identifier_source_measured_with_dropouts_matches_cli(cli, damper, tmp_path):
    """A non-finite F_measured is a dropout (modelDescription): the sample is skipped, as in the CLI."""
    path = _measured_csv(cli, tmp_path, dropouts=True)
    table = cli.table("simulate", "--inputs", path, "--source", "measured")
    d = damper("dropouts")
    rows = d.simulate(table.col("time").tolist(), table.cols(INPUTS).tolist(), {"identifier_source": 2})
    assert_matches(rows, table, "identifier_source = 2 with dropouts")
    assert not d.errors(), d.errors()


@pytest.mark.parametrize("source", ["plant", "measured"])
@pytest.mark.parametrize("identifier,model", [("paper", 1), ("bank", 2), ("bw", 3)])
def test_f_desired_and_v_max_match_cli(identifier, model, source, cli, damper, tmp_path):
    """An --inputs CSV with an F_desired column, and --v-max (docs/model.md §8): v_inverse, u_hat,
    d2F_hat_dv2 and every other output equal the CLI's, for each identifier model and force
    source (the fallback's F_fit is F or F_measured)."""
    table = cli.exp1().head(3001)
    t = table.col("time")
    rng = np.random.default_rng(11)
    fd = 500.0 * np.sin(2 * np.pi * 1.3 * t) + rng.normal(0.0, 100.0, len(t))
    fm = 1.05 * table.col("F") + rng.normal(0.0, 20.0, len(t))
    cols = [t, table.col("x"), table.col("xdot"), table.col("v"), fm, fd]
    path = write_csv(tmp_path / f"fd-{identifier}-{source}.csv", ["time", *INPUTS], cols)
    options = ["--identifier", identifier, "--v-max", "1.7"] + (["--source", "measured"] if source == "measured" else [])
    out = cli.table("simulate", "--inputs", path, *options)
    assert np.array_equal(out.col("F_desired"), fd) and np.array_equal(out.col("F_measured"), fm)
    params = {"identifier_model": model, "v_max": 1.7, **({"identifier_source": 2} if source == "measured" else {})}
    d = damper(f"fd-{identifier}-{source}")
    rows = d.simulate(out.col("time").tolist(), out.cols(INPUTS).tolist(), params, integers=True)
    assert_matches(rows, out, f"F_desired, v_max 1.7, {identifier}, {source}")
    assert not d.errors(), d.errors()
    vi = rows[:, OUTPUTS.index("v_inverse")]
    assert np.all((vi >= 0.0) & (vi <= 1.7)) and np.any(vi == 1.7) and np.any((vi > 0.0) & (vi < 1.7))


def test_measured_source_fed_the_plant_force_reproduces_the_plant_source(cli, damper):
    """With h = Ts the sample at t_i uses the inputs set for t_i, so feeding back row i's F as
    F_measured must give exactly the plant-source run (F depends directly on the inputs)."""
    table = cli.exp1().head(3001)
    inputs = np.column_stack([table.cols(INPUTS[:3]), table.col("F")]).tolist()
    d = damper("feedback")
    rows = d.simulate(table.col("time").tolist(), inputs, {"identifier_source": 2})
    assert_matches(rows, table, "F_measured = F")


# --------------------------------------------------------------------------------------------
# the README's main command's driver


def test_example_driver_reproduces_cli_exp1(cli, fmu_path):
    """examples/run_paper_exp1.py (run by scripts/paper) computes experiment 1's inputs itself:
    they must be the CLI's, its final theta the CLI's, its NRMSE the CLI's."""
    from fmu_harness import load_script

    example = load_script("examples/run_paper_exp1.py")
    assert example.PRESETS == PRESETS

    table = cli.exp1("alvarez2002")
    result = example.run_exp1(str(fmu_path), "alvarez2002")
    assert result["time"] == table.col("time").tolist()
    assert np.array_equal(bits(np.array(result["inputs"])), bits(table.cols(INPUTS[:3])))
    np.testing.assert_allclose(result["theta"], table.cols(THETA)[-1], rtol=RTOL)
    summary = cli.summary("simulate", "--scenario", "paper-exp1")
    expected = f"force NRMSE over 6-36 s: {100 * result['nrmse']:.3f} %"
    assert expected in summary, f"{expected!r} not in CLI summary:\n{summary}"
    assert 0.01 < result["nrmse"] < 0.05
