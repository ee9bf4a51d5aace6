"""The observer-bank identifier (docs/model.md §7; its variables in docs/interface.md) through fmpy, against the
independent numpy implementation in tests/bank_reference.py.

Row convention (tests/fmu_harness.py): at each communication point t_i = i·Ts set the inputs,
read the outputs (row i), then fmi2DoStep(t_i, t_{i+1} − t_i). With the communication step equal to the
sample period, sample k (at t_k) uses the inputs of row k and its target is the F of row k (F
depends directly on the inputs); its a-priori prediction F_hat, F_error, θ̂ and the recovered
quantities are read in row k+1; F_hat_v0 and dF_hat_dv of row k are the inverse model the sample
k will use (θ̂(k−1), ẑ_j(t_k), x_k, ẋ_k).

Every FMU run is cached per module (``runs``): the two experiment-1 runs are shared by the tests
of the F̂ match, θ̂, NRMSE and recovered quantities. The tests test_reference_* and
test_sliding_values_* validate the numpy reference on the plant (they need only the plant output
F) and pass on the FMU without the bank; the rest need the bank interface and fail with a message
naming the missing variables until it lands.

Tolerances (measured with bank_reference.py, see the docstrings): the bank's RLS is ill-conditioned
(cond(P) ≈ 6e8 at the end of experiment 1), so round-off-level differences between two correct
implementations grow for a few seconds and then stay at a floor: max |ΔF̂| ≈ 7e-10·RMS(F) and
RMS(ΔF̂) ≈ 1.2e-10·RMS(F) for reorderings of the same formulas (BLAS vs exactly rounded sums,
upper-triangle mirroring vs outer(Pu, Pu), column-wise P·u), up to 1.3e-9 / 2.6e-10 with the
algebraically equal Joseph-form covariance update. So "1e-9 relative" is asserted on the RMS of
the difference (RMS(ΔF̂) ≤ 1e-9·RMS(F), 4-8× above the floor) and every sample within
1e-8·RMS(F) (8-14× above it). A real deviation is far larger: λ off by 1e-9 gives a max of
5.7e-8, κ_4 = 100001 instead of 100000 1.2e-6, the dead zone off 4.9e-5, the target one sample
late 0.66 (all relative to RMS(F), spencer1997).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import numpy as np
import pytest
from fmpy.fmi2 import fmi2Error, fmi2Real, fmi2ValueReference

import bank_reference as br
from fmu_harness import PRESETS, Damper, FMICallException

TS = 1e-3
AMPLITUDE, OMEGA, VOLTAGE_OMEGA = 0.0115, 8.6 * math.pi, 1.2 * math.pi  # docs/model.md §5, experiment 1
WINDOW = (6.0, 36.0)  # s, NRMSE window (samples t_k in it)

BANK_THETA = [f"bank_theta_{i}" for i in range(1, br.N_TERMS + 1)]
RECOVERED = ["yield_force", "post_yield_damping", "stiffness_hat", "force_offset"]
INVERSE = ["F_hat_v0", "dF_hat_dv"]
PAPER_OUTPUTS = ["theta1", "theta2", "theta3", "theta4", "sigma0", "sigma1", "a0", "a1", "z_hat"]
BANK_PARAMETERS = [
    "identifier_model",
    "bank_rate_1",
    "bank_rate_2",
    "bank_rate_3",
    "bank_rate_4",
    "bank_P0",
    "bank_covariance_trace_max",
]
BANK_OUTPUTS = [*INVERSE, *RECOVERED, *BANK_THETA]
# Read on every row when available (the plant-only validation runs read what the FMU has).
READ = ["F", "F_hat", "F_error", *BANK_OUTPUTS, *PAPER_OUTPUTS]

# The max and RMS bounds on |F̂_FMU − F̂_numpy| / RMS(F) (module docstring).
F_HAT_MAX_TOL = 1e-8
F_HAT_RMS_TOL = 1e-9
# θ̂ at the end, compared on the scaled θs (the RLS's own coordinates): max |Δθs_i| ≤ 1e-8·max|θs|.
# Measured floor 0.9-4.3e-10 (the same reorderings); elementwise-relative differences of the
# physical θ reach 4.5e-7 on the small, poorly determined components, which is why they are not
# compared one by one. F_y, c, k: relative 1e-8 (floor ≤ 3.3e-10); f0: 1e-6 N (floor 7e-9 N).
THETA_TOL = 1e-8
RECOVERED_RTOL = 1e-8
OFFSET_ATOL = 1e-6
# F̂ = F̂_0 + ∂F̂/∂v·v in the FMU's own arithmetic: 20 products and sums, each rounding ≤ 1.1e-16
# of the sum of the terms' magnitudes; 1e-12 leaves a margin of ~100.
INVERSE_RTOL = 1e-12

NRMSE_LIMIT = {"alvarez2002": 0.009, "spencer1997": 0.016}
# Measured with bank_reference.py on the current FMU's plant force (held inputs, 1 ms):
# 0.8255 % and 1.4228 %; docs/model.md §7 reports 0.83 % and 1.42 %.
NRMSE_SPEC = {"alvarez2002": 0.0083, "spencer1997": 0.0142}


def exp1_inputs(seconds: float = 36.0, voltage=None) -> np.ndarray:
    """(n+1, 3): x, ẋ, v at t_i = i·Ts, evaluated like the CLI and tests/test_fmu_vs_cli.py."""
    n = int(round(seconds / TS))
    rows = []
    for i in range(n + 1):
        t = i * 0.001
        v = abs(math.sin(VOLTAGE_OMEGA * t)) if voltage is None else voltage(i, t)
        rows.append((AMPLITUDE * math.sin(OMEGA * t), AMPLITUDE * OMEGA * math.cos(OMEGA * t), v))
    return np.array(rows)


def random_voltage(seed: int = 20020721):
    """A voltage that jumps every sample, uniform in [−0.5, 2.5] V (one sample in six negative,
    to be clamped): the inverse-model test must notice a ∂F̂/∂v used with the wrong v."""
    values = np.random.default_rng(seed).uniform(-0.5, 2.5, size=100_000)
    return lambda i, t: float(values[i])


# --------------------------------------------------------------------------------------------
# FMU runs, cached per module


def missing_message(names) -> str:
    return (
        "MRDamper.fmu lacks the observer-bank interface of docs/interface.md: "
        f"no variable(s) {', '.join(names)}"
    )


@dataclass
class Run:
    name: str
    params: dict
    inputs: np.ndarray  # (n+1, 3), row i at t_i
    out: dict[str, np.ndarray]  # the outputs read in each row (n+1 values each)
    settings: br.BankSettings = field(default_factory=br.BankSettings)
    _reference: br.BankRun | None = None

    @property
    def n(self) -> int:
        """Samples processed: 0..n−1 (the last row is not stepped)."""
        return len(self.inputs) - 1

    @property
    def target(self) -> np.ndarray:
        """F of rows 0..n−1: the target of samples 0..n−1."""
        return self.out["F"][: self.n]

    def require(self, *names: str):
        missing = [n for n in names if n not in self.out]
        assert not missing, missing_message(missing)

    def sample(self, name: str) -> np.ndarray:
        """An output of samples 0..n−1 (rows 1..n: the values of the latest sample)."""
        self.require(name)
        return self.out[name][1:]

    def at_instant(self, name: str) -> np.ndarray:
        """An output read at t_k after setting the inputs, before sample k (rows 0..n−1)."""
        self.require(name)
        return self.out[name][: self.n]

    @property
    def reference(self) -> br.BankRun:
        """The numpy bank fed with this run's inputs and plant force."""
        if self._reference is None:
            x, xdot, v = self.inputs[: self.n].T
            self._reference = br.run_held(x, xdot, v, self.target, self.settings)
        return self._reference

    @property
    def rms_f(self) -> float:
        return float(np.sqrt(np.mean(self.target**2)))

    def window(self) -> np.ndarray:
        t = np.arange(self.n) * TS
        return (t >= WINDOW[0]) & (t <= WINDOW[1])


class Runs:
    def __init__(self, fmu_dir, md):
        self.fmu_dir = fmu_dir
        self.md = md
        self.names = {v.name for v in md.modelVariables}
        self._cache: dict[str, Run] = {}

    def has_bank(self) -> bool:
        return all(n in self.names for n in (*BANK_PARAMETERS, *BANK_OUTPUTS))

    def require_bank(self):
        missing = [n for n in (*BANK_PARAMETERS, *BANK_OUTPUTS) if n not in self.names]
        assert not missing, missing_message(missing)

    def get(self, key: str, params: dict, inputs: np.ndarray, settings: br.BankSettings | None = None) -> Run:
        if key not in self._cache:
            self._cache[key] = self._drive(key, params, inputs, settings or br.BankSettings())
        return self._cache[key]

    def _drive(self, key, params, inputs, settings) -> Run:
        unknown = [n for n in params if n not in self.names]
        assert not unknown, missing_message(unknown)
        names = [n for n in READ if n in self.names]
        d = Damper(self.fmu_dir, self.md, name=key)
        try:
            d.initialize(params, tuple(inputs[0]), 0.0)
            m = len(names)
            vr = (fmi2ValueReference * m)(*[d.vr(n) for n in names])
            val = (fmi2Real * m)()
            get, c = d.fmu.fmi2GetReal, d.c
            rows = np.empty((len(inputs), m))
            last = len(inputs) - 1
            # The grid's own step sizes (as in Damper.run): t_i + (t_{i+1} − t_i) lands exactly on
            # t_{i+1}, while t_i + Ts misses it by an ulp at 1 point in 4, enough to move a
            # sample's ẑ by ~1e-11 relative and spoil the exact inverse-model identity.
            times = [i * 0.001 for i in range(last + 1)]
            for i in range(last + 1):
                d.set_inputs(tuple(inputs[i]))
                get(c, vr, m, val)
                rows[i] = val[:]
                if i < last:
                    d.do_step(times[i], times[i + 1] - times[i])
            errors = d.errors()
        finally:
            d.close()
        assert not errors, f"{key}: {errors}"
        out = {n: rows[:, k] for k, n in enumerate(names)}
        return Run(key, dict(params), inputs, out, settings)

    # -- the runs of the tests

    def exp1(self, preset: str) -> Run:
        """Experiment 1, 36 s; with the bank (identifier_model = 2) when the FMU has it."""
        params = dict(PRESETS[preset])
        if "identifier_model" in self.names:
            params["identifier_model"] = 2
        return self.get(f"exp1-{preset}", params, exp1_inputs())

    def jumping_voltage(self, model: int) -> Run:
        """3 s of experiment 1's motion with the voltage of random_voltage(), alvarez2002."""
        params = {**PRESETS["alvarez2002"], "identifier_model": model}
        return self.get(f"jumping-v-model{model}", params, exp1_inputs(3.0, random_voltage()))


@pytest.fixture(scope="module")
def runs(fmu_dir, model_description) -> Runs:
    return Runs(fmu_dir, model_description)


def worst(d: np.ndarray, scale) -> str:
    k = int(np.argmax(np.abs(d) / scale))
    return f"worst at sample {k} (t = {k * TS:.3f} s)"


# --------------------------------------------------------------------------------------------
# the reference on the current plant (needs only the plant force F)


@pytest.mark.parametrize("preset", ["alvarez2002", "spencer1997"])
def test_reference_reproduces_the_spec_on_the_plant_force(preset, runs):
    """bank_reference.py on experiment 1's plant force reproduces docs/model.md §7's NRMSE (two
    digits: measured 0.8255 % and 1.4228 %), and the dead zone holds exactly the 7 samples at
    t = 2.5, 7.5, ..., 32.5 s, where ẋ ≈ 1e-16 m/s."""
    run = runs.exp1(preset)
    ref = run.reference
    nrmse = br.nrmse(ref.f_hat, run.target, run.window())
    assert abs(nrmse - NRMSE_SPEC[preset]) < 1e-4, f"{preset}: reference NRMSE {100 * nrmse:.4f} %"
    assert np.flatnonzero(ref.dead_zone).tolist() == [2500 + 5000 * j for j in range(7)]
    assert not ref.capped.any(), "the trace cap is not expected to act on experiment 1"


def test_reference_sample_by_sample_equals_the_vectorised_run(runs):
    """ObserverBank.sample/advance (scalar observer steps) and run_held (precomputed observers
    and regressors) are two codings of the same algorithm: they agree to the round-off floor
    (measured 1.5e-10·RMS(F) over these 10 s)."""
    run = runs.exp1("spencer1997")
    n = 10_000
    x, xdot, v = run.inputs[:n].T
    vec = br.run_held(x, xdot, v, run.target[:n])
    bank = br.ObserverBank()
    f_hat = np.empty(n)
    for k in range(n):
        f0, dfdv = bank.inverse_model(x[k], xdot[k])
        f_hat[k] = bank.sample(x[k], xdot[k], v[k], run.target[k])
        assert abs(f_hat[k] - (f0 + dfdv * max(v[k], 0.0))) <= 1e-13 * (vec.term_magnitude[k] + 1.0)
        bank.advance(xdot[k])
    rms_f = float(np.sqrt(np.mean(run.target[:n] ** 2)))
    assert np.max(np.abs(f_hat - vec.f_hat)) <= F_HAT_MAX_TOL * rms_f
    assert np.array_equal(bank.z, vec.bank.z)


def sliding_values(p: dict, v: float) -> dict:
    """The Spencer plant's high-velocity sliding values at a constant voltage v (u = v).

    From docs/model.md §1: in steady sliding ż = 0 with z at its bound, z = z_b·sgn(ẋ − ẏ),
    z_b = (A/(γ+β))^(1/n) (Eq. 1b with sgn z = sgn(ẋ − ẏ): |z|ⁿ(γ + β) = A). Eq. (1a) gives
    (c0+c1)·ẏ = α·z + c0·ẋ + k0·(x − y), so by Eq. (1c)

        F = c1·ẏ + k1·(x − x0) = r·(α·z + c0·ẋ + k0·(x − y)) + k1·(x − x0),  r = c1/(c0+c1).

    ẋ − ẏ = (c1·ẋ − α·z − k0·(x − y))/(c0+c1) has the sign of ẋ at high velocity, so
    z = z_b·sgn ẋ.
    y relaxes with the time constant (c0+c1)/k0 ≈ 6.5 s ≫ the 0.23 s period of the motion, so
    x − y ≈ x − ȳ with ȳ ≈ mean(x) = 0. Hence, at high frequency and velocity,

        F ≈ r·α·z_b·sgn ẋ + (c0·c1/(c0+c1))·ẋ + (r·k0 + k1)·x − k1·x0,

    which is the bank's model in sliding (ẑ_j → sgn ẋ/κ_j): F_y = r·α·z_b, c = c0·c1/(c0+c1),
    k = r·k0 + k1, f0 = −k1·x0.
    """
    alpha = p["alpha_a"] + p["alpha_b"] * v
    c0 = p["c0a"] + p["c0b"] * v
    c1 = p["c1a"] + p["c1b"] * v
    z_bound = (p["A"] / (p["gamma"] + p["beta"])) ** (1.0 / p["n"])
    r = c1 / (c0 + c1)
    return {
        "yield_force": r * alpha * z_bound,
        "post_yield_damping": c0 * c1 / (c0 + c1),
        "stiffness": r * p["k0"] + p["k1"],
        "force_offset": -p["k1"] * p["x0"],
    }


def test_sliding_values_reproduce_the_spec_brackets():
    """The derivation above gives the plant values of docs/model.md §7 for spencer1997:
    F_y 84/495/998 N, c 1955/2257/2626 N·s/m at 0/1/2.25 V, k ≈ 4870 N/m, f0 −71.5 N."""
    p = PRESETS["spencer1997"]
    for v, fy, c in ((0.0, 84, 1955), (1.0, 495, 2257), (2.25, 998, 2626)):
        s = sliding_values(p, v)
        assert abs(s["yield_force"] - fy) < 0.5, (v, s)
        assert abs(s["post_yield_damping"] - c) < 0.5, (v, s)
    assert abs(sliding_values(p, 0.0)["stiffness"] - 4870) < 10
    assert abs(sliding_values(p, 0.0)["force_offset"] - (-71.5)) < 0.05


def test_reference_recovers_the_sliding_values(runs):
    """spencer1997, experiment 1 (held inputs): the reference's F_y(0), F_y(1), c(0), c(1) are
    within 10 % of the plant's sliding values and f0 within 5 N of −k1·x0. Measured: F_y 88.0 /
    482.6 N (sliding 83.9 / 495.2), c 1948 / 2309 N·s/m (1955 / 2257), f0 −70.83 N (−71.5).
    (docs/model.md §7's 90/469 N, 1939/2361 N·s/m, k 4330 N/m, f0 −70.9 N are the continuous-input
    case: the reference gives exactly those, 90.1/469.1/942.9 and 1939/2361/2889, on a plant driven
    with first-order input derivatives.)"""
    run = runs.exp1("spencer1997")
    p = PRESETS["spencer1997"]
    theta = run.reference.bank.theta
    for v in (0.0, 1.0):
        got = br.recovered(theta, br.KAPPA, v)
        plant = sliding_values(p, v)
        for name, value in (("yield_force", got.yield_force), ("post_yield_damping", got.post_yield_damping)):
            assert abs(value - plant[name]) <= 0.10 * abs(plant[name]), (
                f"{name}({v} V) = {value:.1f}, plant {plant[name]:.1f}"
            )
    f0 = br.recovered(theta, br.KAPPA, 0.0).force_offset
    assert abs(f0 - (-p["k1"] * p["x0"])) <= 5.0, f"f0 = {f0:.2f} N"


# --------------------------------------------------------------------------------------------
# the FMU's bank against the reference


def test_bank_parameter_start_values(model_description):
    """The reference's defaults are the FMU's start values (docs/interface.md)."""
    md = {v.name: v for v in model_description.modelVariables}
    missing = [n for n in BANK_PARAMETERS if n not in md]
    assert not missing, missing_message(missing)
    expected = {
        "identifier_model": 1,
        "bank_rate_1": br.KAPPA[0],
        "bank_rate_2": br.KAPPA[1],
        "bank_rate_3": br.KAPPA[2],
        "bank_rate_4": br.KAPPA[3],
        "bank_P0": br.BankSettings().p0,
        "bank_covariance_trace_max": br.BankSettings().trace_max,
        # shared with §3, used by the reference with these values
        "lambda": br.BankSettings().forgetting_factor,
        "sample_period": br.BankSettings().sample_period,
        "excitation_min": br.BankSettings().excitation_min,
    }
    for name, value in expected.items():
        start = md[name].start
        assert start is not None and float(start) == value, f"{name}: start {start!r}, expected {value}"
        assert md[name].causality == "parameter", name
    assert md["identifier_model"].type == "Integer"
    for name in BANK_OUTPUTS:
        assert md[name].causality == "output" and md[name].type == "Real", name


def assert_f_hat_matches(run: Run, what: str):
    ref = run.reference
    f_hat = run.sample("F_hat")
    assert np.all(np.isfinite(f_hat)), f"{what}: non-finite F_hat"
    d = f_hat - ref.f_hat
    rms_f = run.rms_f
    worst_max = float(np.max(np.abs(d))) / rms_f
    rms = float(np.sqrt(np.mean(d**2))) / rms_f
    assert rms <= F_HAT_RMS_TOL and worst_max <= F_HAT_MAX_TOL, (
        f"{what}: F_hat differs from bank_reference.py: RMS {rms:.2e}, max {worst_max:.2e} "
        f"(× RMS(F) = {rms_f:.1f} N; bounds {F_HAT_RMS_TOL:g}, {F_HAT_MAX_TOL:g}), {worst(d, 1.0)}"
    )
    # F_error is the identifier target (the plant force F read at the sample instant) minus F̂.
    f_error = run.sample("F_error")
    expected = run.target - f_hat
    bound = 1e-12 * (np.abs(run.target) + np.abs(f_hat)) + 1e-12
    bad = np.abs(f_error - expected) > bound
    assert not bad.any(), f"{what}: F_error != F(t_k) - F_hat at {int(bad.sum())} samples, first {int(np.argmax(bad))}"


@pytest.mark.parametrize("preset", ["alvarez2002", "spencer1997"])
def test_fmu_f_hat_matches_reference(preset, runs):
    """a) Experiment 1, identifier_model = 2: F̂ on every sample equals the reference's (module
    docstring: RMS ≤ 1e-9·RMS(F), every sample ≤ 1e-8·RMS(F)), and so does the inverse model
    (F_hat_v0 in N, dF_hat_dv in N/V, both against RMS(F) and RMS(F)/1 V)."""
    runs.require_bank()
    run = runs.exp1(preset)
    assert_f_hat_matches(run, f"exp1 {preset}")
    ref, rms_f = run.reference, run.rms_f
    for name, expected in (("F_hat_v0", ref.f_hat_v0), ("dF_hat_dv", ref.df_hat_dv)):
        got = run.at_instant(name)
        d = got - expected
        assert np.all(np.isfinite(got)), f"{name}: non-finite"
        assert np.max(np.abs(d)) <= F_HAT_MAX_TOL * rms_f, (
            f"exp1 {preset}: {name} differs from the reference by up to "
            f"{np.max(np.abs(d)) / rms_f:.2e}·RMS(F), {worst(d, 1.0)}"
        )


@pytest.mark.parametrize("preset", ["alvarez2002", "spencer1997"])
def test_fmu_theta_matches_reference(preset, runs):
    """a) bank_theta_1..20 at the end of experiment 1 (physical, unscaled) equal the reference's,
    compared as θs = θ·s/F_ref: max |Δθs| ≤ 1e-8·max|θs| (module constants)."""
    runs.require_bank()
    run = runs.exp1(preset)
    got = np.array([run.out[n][-1] for n in BANK_THETA])
    expected = run.reference.bank.theta
    assert np.all(np.isfinite(got))
    scales = br.term_scales()
    got_s, expected_s = got * scales / br.F_REF, expected * scales / br.F_REF
    d = np.abs(got_s - expected_s)
    bound = THETA_TOL * np.max(np.abs(expected_s))
    bad = np.flatnonzero(d > bound)
    assert bad.size == 0, f"exp1 {preset}: bank_theta differs: " + "; ".join(
        f"bank_theta_{i + 1} ({br.TERM_NAMES[i]}) {got[i]!r} vs {expected[i]!r} (Δθs {d[i]:.2e} > {bound:.2e})"
        for i in bad
    )


@pytest.mark.parametrize("preset", ["alvarez2002", "spencer1997"])
def test_fmu_nrmse(preset, runs):
    """a) The FMU's own F̂ fits experiment 1 to NRMSE ≤ 0.9 % / 1.6 % over 6-36 s
    (reference: 0.83 % / 1.42 %)."""
    runs.require_bank()
    run = runs.exp1(preset)
    nrmse = br.nrmse(run.sample("F_hat"), run.target, run.window())
    assert nrmse <= NRMSE_LIMIT[preset], f"{preset}: NRMSE {100 * nrmse:.3f} % > {100 * NRMSE_LIMIT[preset]:.1f} %"


@pytest.mark.parametrize("model", [1, 2])
def test_inverse_model_is_exact(model, runs):
    """b) At a sample instant, after the inputs are set, F_hat_v0 + dF_hat_dv·max(v, 0) is the
    F_hat the step will predict, to rounding: |Δ| ≤ 1e-12·Σ|U_i·θ_i| (the sum of the magnitudes
    of the terms of F̂; paper model: from the FMU's theta1..4 and z_hat; bank: the reference's
    regressor, which depends on the inputs only, with the FMU's bank_theta). The voltage jumps
    every sample and is negative in one sample of six (clamped), so a ∂F̂/∂v evaluated at another
    sample's v, or an unclamped v, fails by orders of magnitude (checked below)."""
    runs.require_bank()
    run = runs.jumping_voltage(model)
    n = run.n
    v = np.maximum(run.inputs[:n, 2], 0.0)
    f0, dfdv = run.at_instant("F_hat_v0"), run.at_instant("dF_hat_dv")
    f_hat = run.sample("F_hat")
    x, xdot = run.inputs[:n, 0], run.inputs[:n, 1]
    if model == 1:
        th = np.column_stack([run.at_instant(f"theta{i}") for i in range(1, 5)])
        z = run.at_instant("z_hat")
        a = np.abs(xdot)
        terms = np.column_stack([th[:, 0] * z * v, th[:, 1] * a * z, th[:, 2] * a * z * v, th[:, 3] * xdot])
    else:
        theta = np.column_stack([run.at_instant(name) for name in BANK_THETA])
        terms = run.reference.regressor * theta
    scale = np.abs(terms).sum(axis=1)
    predicted = f0 + dfdv * v
    d = f_hat - predicted
    bound = INVERSE_RTOL * scale + 1e-12
    bad = np.abs(d) > bound
    k_worst = int(np.argmax(np.abs(d) / bound))
    assert not bad.any(), (
        f"identifier_model {model}: F_hat != F_hat_v0 + dF_hat_dv*max(v,0) at {int(bad.sum())} of {n} samples; "
        f"{worst(d, bound)}: {f_hat[k_worst]!r} vs {predicted[k_worst]!r}"
    )
    # The test has teeth: ∂F̂/∂v matters, and the previous sample's v would fail almost everywhere.
    assert np.median(np.abs(dfdv * v)) > 1.0, "dF_hat_dv*v is negligible: the test would prove nothing"
    wrong = np.abs(f_hat[1:] - (f0[1:] + dfdv[1:] * v[:-1])) > bound[1:]
    assert wrong.mean() > 0.9
    unclamped = np.abs(f_hat - (f0 + dfdv * run.inputs[:n, 2])) > bound
    assert unclamped[run.inputs[:n, 2] < 0].mean() > 0.9


@pytest.mark.parametrize("preset", ["alvarez2002", "spencer1997"])
def test_fmu_recovered_outputs_match_reference(preset, runs):
    """c) yield_force, post_yield_damping (at the latest sample's v), stiffness_hat and
    force_offset at the end of experiment 1 equal the reference's (relative 1e-8; f0 1e-6 N),
    and on every row they are the §7 formulas applied to the FMU's own bank_theta and the v of
    the latest sample (relative 1e-12 of the sum of the magnitudes of the terms)."""
    runs.require_bank()
    run = runs.exp1(preset)
    ref = run.reference
    v_last = float(ref.v[-1])
    expected = ref.recovered(v_last)
    got = {n: float(run.out[n][-1]) for n in RECOVERED}
    for name, value, tol in (
        ("yield_force", expected.yield_force, RECOVERED_RTOL * abs(expected.yield_force)),
        ("post_yield_damping", expected.post_yield_damping, RECOVERED_RTOL * abs(expected.post_yield_damping)),
        ("stiffness_hat", expected.stiffness, RECOVERED_RTOL * abs(expected.stiffness)),
        ("force_offset", expected.force_offset, OFFSET_ATOL),
    ):
        assert abs(got[name] - value) <= tol, (
            f"{preset}: {name} = {got[name]!r}, reference {value!r} (v = {v_last:.4f} V)"
        )

    theta = np.column_stack([run.sample(name) for name in BANK_THETA])  # θ̂(k), k = 0..n−1
    v = np.maximum(run.inputs[: run.n, 2], 0.0)
    kappa = np.array(br.KAPPA)
    fy_terms = np.column_stack([theta[:, br.Z_TERMS] / kappa, theta[:, br.ZV_TERMS] * v[:, None] / kappa])
    c_terms = np.column_stack(
        [
            theta[:, br.XD],
            theta[:, br.XDV] * v,
            -theta[:, br.AZ_TERMS] / kappa,
            -theta[:, br.AZV_TERMS] * v[:, None] / kappa,
        ]
    )
    for name, terms in (("yield_force", fy_terms), ("post_yield_damping", c_terms)):
        d = run.sample(name) - terms.sum(axis=1)
        bound = 1e-12 * np.abs(terms).sum(axis=1) + 1e-12
        assert np.all(np.abs(d) <= bound), f"{preset}: {name} is not the §7 formula of bank_theta, {worst(d, bound)}"
    for name, index in (("stiffness_hat", br.X), ("force_offset", br.ONE)):
        assert np.array_equal(run.sample(name), theta[:, index]), f"{preset}: {name} != bank_theta_{index + 1}"


def test_fmu_force_offset_is_the_spring_preload(runs):
    """c) spencer1997: the FMU's force_offset at the end of experiment 1 is within 5 N of
    −k1·x0 = −71.5 N (reference: −70.83 N)."""
    runs.require_bank()
    run = runs.exp1("spencer1997")
    p = PRESETS["spencer1997"]
    f0 = float(run.out["force_offset"][-1])
    assert abs(f0 - (-p["k1"] * p["x0"])) <= 5.0, f"force_offset = {f0:.2f} N, −k1·x0 = {-p['k1'] * p['x0']:.2f} N"


def test_fmu_trace_cap_and_clamped_voltage(runs):
    """The trace cap (not reached on experiment 1) and v < 0 → 0: 20 s of experiment 1's motion at
    v = −0.5 V. The v terms of U vanish, their covariance grows as λ^−k and the cap scales P from
    sample 7006 on (13 000 capped samples in the reference). The FMU must equal the reference
    with v clamped to 0. (Measured round-off floor here: 7e-14·RMS(F).)"""
    runs.require_bank()
    run = runs.get(
        "v-negative",
        {**PRESETS["spencer1997"], "identifier_model": 2},
        exp1_inputs(20.0, lambda i, t: -0.5),
    )
    assert run.reference.capped.sum() > 10_000
    assert_f_hat_matches(run, "v = -0.5 V")
    got = np.array([run.out[n][-1] for n in BANK_THETA])
    expected = run.reference.bank.theta
    d = np.abs(got - expected) * br.term_scales() / br.F_REF
    assert np.all(d <= THETA_TOL * np.max(np.abs(expected * br.term_scales() / br.F_REF))), (got, expected)


def test_fmu_bank_parameters_take_effect(runs):
    """Non-default bank_rate_1..4, bank_P0, bank_covariance_trace_max and λ (5 s of experiment
    1, alvarez2002) change F̂ exactly as in the reference. (Tolerances as for experiment 1.)"""
    runs.require_bank()
    settings = br.BankSettings(
        kappa=(2000.0, 7000.0, 25000.0, 80000.0), p0=30.0, trace_max=5e4, forgetting_factor=0.998
    )
    params = {
        **PRESETS["alvarez2002"],
        "identifier_model": 2,
        "bank_rate_1": settings.kappa[0],
        "bank_rate_2": settings.kappa[1],
        "bank_rate_3": settings.kappa[2],
        "bank_rate_4": settings.kappa[3],
        "bank_P0": settings.p0,
        "bank_covariance_trace_max": settings.trace_max,
        "lambda": settings.forgetting_factor,
    }
    run = runs.get("bank-parameters", params, exp1_inputs(5.0), settings)
    assert run.reference.capped.any(), "the lowered trace cap should act"
    assert_f_hat_matches(run, "non-default bank parameters")
    default = br.run_held(*run.inputs[: run.n].T, run.target)
    assert np.max(np.abs(default.f_hat - run.reference.f_hat)) > 1e3 * F_HAT_MAX_TOL * run.rms_f


def test_fmu_outputs_of_the_other_model_stay_put(runs):
    """docs/interface.md: with the bank the paper's θ̂, σ's, a's and z_hat stay at their start values;
    with the paper model bank_theta_* stay 0, stiffness_hat = force_offset = 0, and yield_force =
    θ̂1·v/κ(v) and post_yield_damping the steady-sliding slope of Eq. 6 with the observer's
    rate, θ̂4 − (θ̂2 + θ̂3·v)/κ(v) (§3: σ̂1 = max(θ̂4 − σ2, σ1_min), κ = max((θ̂2 + θ̂3·v)/σ̂1,
    κ_min)), at the latest sample's v. This is docs/interface.md's θ̂4 − σ̂1 while κ > κ_min; below,
    the clamped κ is the rate the observer runs with, so it is what steady sliding gives."""
    runs.require_bank()
    bank = runs.exp1("alvarez2002")
    for name in PAPER_OUTPUTS:
        values = bank.out[name]
        assert np.all(values == values[0]), f"identifier_model 2: {name} moved from {values[0]!r}"
    for name in ("theta1", "theta2", "theta3", "theta4", "z_hat"):
        assert bank.out[name][0] == 0.0, f"identifier_model 2: {name} = {bank.out[name][0]!r}, start 0"

    paper = runs.jumping_voltage(1)
    for name in (*BANK_THETA, "stiffness_hat", "force_offset"):
        assert np.all(paper.out[name] == 0.0), f"identifier_model 1: {name} is not 0"
    sigma2, sigma1_min, kappa_min = 2060.0, 100.0, 4000.0  # the FMU's start values (docs/interface.md)
    th = np.column_stack([paper.sample(f"theta{i}") for i in range(1, 5)])
    v = np.maximum(paper.inputs[: paper.n, 2], 0.0)
    sigma1_hat = np.maximum(th[:, 3] - sigma2, sigma1_min)
    kappa = np.maximum((th[:, 1] + th[:, 2] * v) / sigma1_hat, kappa_min)
    np.testing.assert_allclose(paper.sample("yield_force"), th[:, 0] * v / kappa, rtol=1e-12, atol=1e-9)
    slope = th[:, 3] - (th[:, 1] + th[:, 2] * v) / kappa
    np.testing.assert_allclose(paper.sample("post_yield_damping"), slope, rtol=1e-12, atol=1e-9)
    unclamped = kappa > kappa_min
    assert unclamped.any() and (~unclamped).any(), "both branches of the κ clamp are exercised"
    np.testing.assert_allclose(
        paper.sample("post_yield_damping")[unclamped], (th[:, 3] - sigma1_hat)[unclamped], rtol=1e-9
    )


# --------------------------------------------------------------------------------------------
# refused values


def names_it(name: str, message: str) -> bool:
    return re.search(rf"(?<![A-Za-z0-9_]){re.escape(name)}(?![A-Za-z0-9_])", message) is not None


@pytest.mark.parametrize("mode", ["instantiated", "initialization"])
@pytest.mark.parametrize("value", [0, 4])
def test_invalid_identifier_model_is_refused(value, mode, fmu_dir, model_description):
    """d) identifier_model outside {1, 2, 3} (3 = the Bouc-Wen bank of docs/model.md §8) gives fmi2Error, at fmi2SetInteger or at the latest at
    fmi2ExitInitializationMode, with a logged message naming identifier_model."""
    names = {v.name for v in model_description.modelVariables}
    assert "identifier_model" in names, missing_message(["identifier_model"])
    d = Damper(fmu_dir, model_description, name=f"identifier_model-{value}")
    try:
        d.fmu.setupExperiment(startTime=0.0)
        if mode == "initialization":
            d.fmu.enterInitializationMode()
        d.clear_log()
        try:
            d.set({"identifier_model": value})
        except FMICallException as raised:
            status = raised.status
        else:
            if mode == "instantiated":
                d.fmu.enterInitializationMode()
            d.set_inputs((0.0, 0.0, 0.0))
            with pytest.raises(FMICallException) as raised:
                d.fmu.exitInitializationMode()
            status = raised.value.status
        assert status == fmi2Error, f"status {status}, expected fmi2Error"
        errors = d.errors()
        assert errors, "fmi2Error without a logged message"
        assert any(names_it("identifier_model", r.message) for r in errors), (
            f"no message names identifier_model: {errors}"
        )
    finally:
        d.close()
