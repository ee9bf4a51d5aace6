"""examples/noise_study.py: the sensor-noise study of the three identifiers.

One quick run (experiment 1 of spencer1997, all three identifiers, full length, about 7 s) checks
the pipeline: without noise it must reproduce the CLI's own NRMSE (so the samples fed to
``mrdamper identify`` and the alignment of its a-priori F̂ are right), the noise-free numbers must
be those docs/model.md §7/§8 measured on an independent implementation, model 3 with 2 % noise must
stay under the issue's target, and the error against the noisy force must be what an a-priori
prediction gives. The noise itself is checked on synthetic data.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from fmu_harness import ROOT, load_script

PCT = 0.01


ns = load_script("examples/noise_study.py")


@pytest.fixture(scope="module")
def quick(cli_path):
    res, _ = ns.run_study(cli_path, quick=True, log=lambda *_: None)
    return res["cases"]["paper-exp1"]["spencer1997"]


def test_quick_is_the_target_case_with_the_default_noise(quick):
    assert set(quick["identifiers"]) == {"paper", "bank", "bw"}
    assert ns.DEFAULT_NOISE == 0.02
    # window 6-36 s at Ts = 1 ms: samples 6.000 .. 35.999 (the row at 36 s is never sampled)
    assert quick["samples"] == 30000
    assert quick["sigma_F"] == pytest.approx(0.02 * quick["rms_F"], rel=1e-12)
    assert quick["sigma_xdot"] == pytest.approx(0.02 * quick["rms_xdot"], rel=1e-12)
    # experiment 1: ẋ = 1.15 cm · 8.6π · cos(8.6πt), RMS = amplitude/√2 over whole periods
    assert quick["rms_xdot"] == pytest.approx(0.0115 * 8.6 * math.pi / math.sqrt(2), rel=1e-3)


@pytest.mark.parametrize("ident", ["paper", "bank", "bw"])
def test_zero_noise_reproduces_the_cli(quick, ident):
    """identify on the clean samples gives the NRMSE simulate prints (its own error window)."""
    row = quick["identifiers"][ident]
    assert row["noise_free_cli"] is not None, "simulate printed no NRMSE"
    assert row["zero_noise_vs_clean"] == pytest.approx(row["noise_free_cli_csv"], rel=1e-12, abs=0)
    # the printed value has 3 decimals in %
    assert abs(row["zero_noise_vs_clean"] - row["noise_free_cli"]) <= 0.0005 * PCT + 1e-12


@pytest.mark.parametrize("ident, spec", [("bank", 1.42), ("bw", 0.54)])
def test_noise_free_matches_the_independent_implementation(quick, ident, spec):
    """docs/model.md §7 (bank, 1.42 %) and §8 (model 3, 0.54 %): exp. 1 of spencer1997 on the
    1 ms grid, measured on an independent implementation, quoted to 2 decimals."""
    assert abs(quick["identifiers"][ident]["zero_noise_vs_clean"] - spec * PCT) <= 0.005 * PCT


def test_model3_with_noise_meets_the_target(quick):
    """The target: model 3 on spencer1997 exp. 1 with 2 % noise ≤ 2.5 %. docs/model.md §8 measured
    2.0 % on an independent implementation (0.54 % without noise); here seeds 1-6 and 18 gave
    1.82-1.86 %. The noise must cost something (below 1 % it did not reach the identifier)."""
    bw = quick["identifiers"]["bw"]
    assert 1.0 * PCT <= bw["noisy_vs_clean"] <= 2.5 * PCT
    # and it is still the best of the three on the noisy data
    others = [quick["identifiers"][i]["noisy_vs_clean"] for i in ("paper", "bank")]
    assert bw["noisy_vs_clean"] < min(others)


@pytest.mark.parametrize("ident", ["paper", "bank", "bw"])
def test_noisy_error_is_that_of_an_a_priori_prediction(quick, ident):
    """Against the noisy force it was fed, an a-priori F̂ (independent of its sample's noise n)
    has NRMSE² ≈ (NRMSE_clean² + rms(n)²/rms(F)²)·rms(F)²/rms(F + n)²: checks that F̂ is
    compared with its own sample in both references (one sample off would add about 4 %: the
    RMS of F's change per ms on experiment 1 of spencer1997)."""
    row = quick["identifiers"][ident]
    assert row["noisy_vs_fed"] > row["noisy_vs_clean"] * 0.99  # the unpredictable noise adds up
    assert row["noisy_vs_fed"] >= 0.02 * 0.99 * 0.99  # at least the 2 % force noise
    assert row["noisy_vs_fed_spread"] > 0
    assert abs(row["noisy_vs_fed"] - row["noisy_vs_fed_expected"]) <= 5 * row["noisy_vs_fed_spread"]


def test_noise_definition():
    """Standard deviation = level·RMS of the signal over the run, zero mean, white, each signal
    its own stream, reproducible from the seed, another per case."""
    n = 200_000
    t = np.arange(n) * 1e-3
    sig = 3.0 + 2.0 * np.sin(7.0 * t)  # RMS = sqrt(9 + 2)
    rng_f, rng_x = ns.case_streams(18, 0)
    noisy, sigma = ns.add_noise(sig, 0.02, rng_f)
    assert sigma == pytest.approx(0.02 * math.sqrt(np.mean(sig**2)), rel=1e-12)
    assert sigma == pytest.approx(0.02 * math.sqrt(11.0), rel=1e-3)
    e = noisy - sig
    se = 1.0 / math.sqrt(n)
    assert np.std(e) == pytest.approx(sigma, rel=4 * se)
    assert abs(np.mean(e)) <= 4 * sigma * se
    assert abs(np.corrcoef(e[1:], e[:-1])[0, 1]) <= 4 * se  # white
    e2 = ns.add_noise(sig, 0.02, rng_x)[0] - sig
    assert abs(np.corrcoef(e, e2)[0, 1]) <= 4 * se  # F and ẋ independent
    again = ns.add_noise(sig, 0.02, ns.case_streams(18, 0)[0])[0]
    assert np.array_equal(again, noisy)
    other_case = ns.add_noise(sig, 0.02, ns.case_streams(18, 1)[0])[0]
    other_seed = ns.add_noise(sig, 0.02, ns.case_streams(19, 0)[0])[0]
    assert not np.array_equal(other_case, noisy) and not np.array_equal(other_seed, noisy)
    clean, zero = ns.add_noise(sig, 0.0, rng_f)
    assert zero == 0.0 and np.array_equal(clean, sig)


def test_alignment_helpers():
    """Row i + 1 carries the a-priori prediction of the sample at t_i; the window is over sample
    times, the last row never sampled."""
    t = np.arange(11) * ns.TS
    run = {"F_hat": np.arange(11.0), "F_error": np.full(11, 0.5)}
    f_hat, target = ns.a_priori(run)
    assert np.array_equal(f_hat, np.arange(1.0, 11.0))
    assert np.array_equal(target, np.arange(1.0, 11.0) + 0.5)
    mask = ns.sample_window(t, (0.002, 0.010))
    assert mask.shape == (10,) and np.array_equal(np.flatnonzero(mask), np.arange(2, 10))


def test_options(cli_path, tmp_path):
    assert ns.DEFAULT_OUT.is_relative_to(ROOT / "target")
    with pytest.raises(SystemExit):
        ns.main(["--cli", str(cli_path), "--write-docs", "--quick"])
    with pytest.raises(SystemExit):
        ns.main(["--cli", str(tmp_path / "missing"), "--out-dir", str(tmp_path)])
    with pytest.raises(SystemExit):
        ns.main(["--cli", str(cli_path), "--noise", "-0.1", "--out-dir", str(tmp_path)])
