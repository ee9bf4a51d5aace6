"""The Bouc-Wen bank (identifier_model = 3, docs/model.md §8) and the general inverse (F_hat_v0,
dF_hat_dv, d2F_hat_dv2, u_hat, v_inverse; the last section of docs/interface.md) through the FMU,
against the independent numpy implementation of §8 in tests/bw_reference.py.

The runs go through the helpers' ``mr.simulate`` (fmpy's FMU2Slave underneath, the per-step calls
as direct ctypes calls), with the row convention of tests/fmu_harness.py: at each communication
point t_i = i·Ts set the inputs (x, xdot, v, F_measured, F_desired), read every output (row i),
then fmi2DoStep(t_i, t_{i+1} − t_i). With the communication step equal to the sample period,
sample k (at t_k) uses the inputs of row k and fits the F of row k (identifier_source = 1; F
depends directly on the inputs) or the F_measured of row k (= 2); its a-priori F_hat, F_error,
bw_theta, bw_rho and bw_selected are read in row k+1; the steady-voltage map (F_hat_v0,
dF_hat_dv, d2F_hat_dv2), u_hat and v_inverse of row k are those sample k will use.

Tolerances, measured (the numbers in the assertions' messages are printed with ``-s`` too):

- FMU vs bw_reference on experiment 1 (36 s): max |ΔF̂| = 1.6e-12·RMS(F) (alvarez2002) and
  1.2e-12·RMS(F) (spencer1997), RMS(ΔF̂) 3e-13 / 1.4e-13; the same m* at every sample; the
  steady-voltage map within 5e-12·RMS(F) (per volt, per volt²); the final θ̂ to 2e-12 of max|θs|.
  Asserted: max |ΔF̂| ≤ 1e-9·RMS(F) (the brief's bound, 600× above the measured floor).
- Inverse identity F_hat(k+1) = F_hat_v0 + dF_hat_dv·u_hat + ½·d2F_hat_dv2·u_hat² (all read at
  t_k): relative to S_k = Σ_i |U_i·θ̂_i|, the sum of the magnitudes of the terms of the F̂ the
  FMU computes (its rounding scale; model 1 from the FMU's θ̂ and ẑ, models 2 and 3 from the
  references' regressors, which equal the FMU's to ~1e-12), asserted ≤ 1e-12·S_k + 1e-12 N.
  Measured (3 s, a voltage jumping every sample): max residual/S_k = 2.7e-16 (model 1),
  1.9e-16 (model 2), 5.0e-16 (model 3); 4.6e-13, 4.3e-12, 6.8e-13 N.
- v_inverse = bw_reference.v_inverse of the FMU's own three coefficients, F_desired, v_max and
  F_fit, to 1e-12 V (measured: equal, bit for bit, on every row of all three models).
- Known θ (36 s of experiment 1, one ρ): θ̂ → θ to 1.9e-15 relative (2-norm, physical units).

The FMU runs are cached per module (``runs``) and shared between the tests (about 25 s in all,
most of it the numpy reference on the two 36 s runs).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

import bank_reference as bkr
import bw_reference as br
from test_fmu_bank import sliding_values

ROOT = Path(__file__).resolve().parent.parent
try:
    import mrdamper_fmu as mr
except ModuleNotFoundError:  # not pip-installed: use the package from the repository
    sys.path.insert(0, str(ROOT / "python"))
    import mrdamper_fmu as mr

TS = 1e-3
WINDOW = (6.0, 36.0)
BROADBAND_WINDOW = (5.0, 20.0)
PRESETS = ("alvarez2002", "spencer1997")
BW_THETA = [f"bw_theta_{i}" for i in range(1, 24)]
RECOVERED = ("yield_force", "post_yield_damping", "stiffness_hat", "force_offset")

# (a) NRMSE limits; measured through the FMU: exp. 1 0.2870 % / 0.5370 %, broadband 0.863 % /
# 1.350 % (the spec's independent implementation: 0.29 / 0.54 and 0.86 / 1.35 %).
EXP1_LIMIT = {"alvarez2002": 0.0035, "spencer1997": 0.0065}
BROADBAND_LIMIT = {"alvarez2002": 0.010, "spencer1997": 0.015}
GRID_LIMIT = 0.007
# (d) FMU vs reference
F_HAT_TOL = 1e-9  # max |ΔF̂| / RMS(F)
MAP_TOL = 1e-9  # max |Δ coefficient| / RMS(F) (per V, per V²)
THETA_TOL = 1e-9  # max |Δθs| / max |θs| at the end
# (c)
IDENTITY_RTOL = 1e-12
V_INVERSE_ATOL = 1e-12  # V
# (e) known θ
KNOWN_RHO = 3e-5
KNOWN_THETA_TOL = 1e-9  # relative 2-norm of θ̂ − θ at the end of 36 s (measured 1.9e-15)


def f_desired_signal(t):
    """A force demand that crosses the damper's range (used only by v_inverse)."""
    return 400.0 * np.sin(2 * np.pi * 0.7 * t) + 150.0 * np.cos(2 * np.pi * 3.3 * t)


def jumping_voltage(n: int, seed: int = 20020721) -> np.ndarray:
    """A voltage jumping every sample, uniform in [−0.5, 2.5] V (one sample in six negative, to be
    clamped): a map read at the wrong voltage, or an unclamped v, fails the identity."""
    return np.random.default_rng(seed).uniform(-0.5, 2.5, size=n)


def flat_map(f_desired, v0, d1, d2, v_max) -> np.ndarray:
    """§8's 'no voltage sensitivity': max − min of F̂_ss over [0, v_max] ≤ 1e-3·(|F_d| + |v0| + 1)."""
    out = np.empty(len(v0), dtype=bool)
    for k in range(len(v0)):
        vm = float(v_max[k]) if np.ndim(v_max) else float(v_max)
        c = [0.0, vm]
        if d2[k] != 0.0 and 0.0 < -d1[k] / d2[k] < vm:
            c.append(-d1[k] / d2[k])
        vals = [v0[k] + d1[k] * x + 0.5 * d2[k] * x * x for x in c]
        out[k] = max(vals) - min(vals) <= br.flat_tolerance(float(f_desired[k]), float(v0[k]))
    return out


class Runs:
    """FMU runs (and their numpy references), cached for the module."""

    def __init__(self, fmu_path):
        self.fmu = fmu_path
        self._cache: dict = {}

    def _get(self, key, make):
        if key not in self._cache:
            self._cache[key] = make()
        return self._cache[key]

    def simulate(self, key, t, x, xdot, v, params, F_measured=None, F_desired=None):
        return self._get(key, lambda: mr.simulate(t, x, xdot, v, F_measured, F_desired, start_values=params,
                                                  fmu=self.fmu, progress=False))

    def exp1(self, preset, extra=None, key=None):
        """Experiment 1 (36 s) with the Bouc-Wen bank and a moving F_desired."""
        t = mr.time_grid(36.0, TS)
        x, xdot, v = mr.paper_exp1_inputs(t)
        params = {**mr.preset(preset), "identifier_model": 3, **(extra or {})}
        return self.simulate(key or f"exp1-{preset}", t, x, xdot, v, params, F_desired=f_desired_signal(t))

    def exp1_reference(self, preset) -> br.BwRun:
        def make():
            r = self.exp1(preset)
            return br.run(r["x"], r["xdot"], r["v"], r["F"], f_desired=r["F_desired"])

        return self._get(f"exp1-{preset}-reference", make)

    def broadband(self, preset):
        return self._get(f"broadband-{preset}", lambda: mr.run_broadband(preset, fmu=self.fmu, progress=False,
                                                                           identifier="bw"))

    def jumping(self, model: int, seconds: float = 3.0, extra=None, key=None, F_desired=None):
        """3 s of experiment 1's motion, the voltage of jumping_voltage(), spencer1997, random F_desired."""
        t = mr.time_grid(seconds, TS)
        x, xdot, _ = mr.paper_exp1_inputs(t)
        v = jumping_voltage(len(t))
        fd = np.random.default_rng(7).normal(0.0, 600.0, len(t)) if F_desired is None else F_desired
        params = {**mr.preset("spencer1997"), "identifier_model": model, **(extra or {})}
        return self.simulate(key or f"jumping-{model}", t, x, xdot, v, params, F_desired=fd)


@pytest.fixture(scope="module")
def runs(fmu_path) -> Runs:
    return Runs(fmu_path)


def n_samples(r) -> int:
    return len(r["time"]) - 1


def sample(r, name):
    """An output of samples 0..n−1 (rows 1..n)."""
    return np.asarray(r[name])[1:]


def at_instant(r, name):
    """An output read at t_k with the inputs of t_k set, before sample k (rows 0..n−1)."""
    return np.asarray(r[name])[:-1]


def rms(a) -> float:
    return float(np.sqrt(np.mean(np.asarray(a) ** 2)))


# --------------------------------------------------------------------------------------------
# (a) accuracy


@pytest.mark.parametrize("preset", PRESETS)
def test_exp1_nrmse(preset, runs):
    """Experiment 1, 6-36 s: NRMSE ≤ 0.35 % (alvarez2002), ≤ 0.65 % (spencer1997)."""
    r = runs.exp1(preset)
    e = mr.nrmse_exp1(r)
    print(f"\n{preset}: bw exp. 1 NRMSE {100 * e:.4f} %")
    assert e <= EXP1_LIMIT[preset], f"{preset}: exp. 1 NRMSE {100 * e:.3f} % > {100 * EXP1_LIMIT[preset]:.2f} %"
    assert np.all(np.isfinite(np.column_stack([r[n] for n in mr.CSV_HEADER])))


@pytest.mark.parametrize("preset", PRESETS)
def test_broadband_nrmse(preset, runs):
    """The broadband scenario, 5-20 s: NRMSE ≤ 1.0 % / 1.5 %."""
    r = runs.broadband(preset)
    e = mr.nrmse_broadband(r)
    print(f"\n{preset}: bw broadband NRMSE {100 * e:.4f} %")
    assert e <= BROADBAND_LIMIT[preset], f"{preset}: broadband NRMSE {100 * e:.3f} %"


def test_lambda_p0_grid(runs):
    """λ ∈ {0.995, 0.999} × bw_P0 ∈ {10, 100, 1000} on spencer1997's experiment 1: every NRMSE
    ≤ 0.7 % (measured 0.5968-0.5969 % at λ = 0.995, 0.5370 % at 0.999), and each setting changes
    the run (it is not ignored)."""
    default = runs.exp1("spencer1997")
    lines, worst = [], 0.0
    for lam in (0.995, 0.999):
        for p0 in (10.0, 100.0, 1000.0):
            r = default if (lam, p0) == (0.999, 100.0) else runs.exp1(
                "spencer1997", {"lambda": lam, "bw_P0": p0}, key=f"grid-{lam}-{p0}")
            e = mr.nrmse_exp1(r)
            worst = max(worst, e)
            lines.append(f"λ = {lam}, P0 = {p0:g}: {100 * e:.4f} %")
            if r is not default:
                assert not np.array_equal(r["F_hat"], default["F_hat"]), f"λ = {lam}, P0 = {p0}: no effect"
            assert e <= GRID_LIMIT, f"λ = {lam}, P0 = {p0}: NRMSE {100 * e:.3f} % > 0.7 %"
    print("\n" + "\n".join(lines))


# --------------------------------------------------------------------------------------------
# (b) what the bank recovers


def test_recovered_quantities_are_the_plants(runs):
    """spencer1997, experiment 1: F_y and c of §8 from the final bw_theta (the reported model) at
    0, 1, 2.25 V within 5 % of the plant's high-velocity sliding values (test_fmu_bank's
    ``sliding_values``, derived from Spencer's Eqs. 1a-1c), f0 within 1 N of −k1·x0 = −71.5 N.
    Measured: F_y 86.3 / 489.0 / 984.6 N (plant 83.9 / 495.2 / 998.1), c 1948 / 2282 / 2688 N·s/m
    (1955 / 2257 / 2626), f0 −71.54 N; the reported ρ 3e-5 (the plant's 1/c1(u) = 3.53-3.45e-5)."""
    r = runs.exp1("spencer1997")
    p = mr.PRESETS["spencer1997"]
    theta = mr.final_bw_theta(r)
    lines = []
    for v in (0.0, 1.0, 2.25):
        got = mr.bw_recovered(theta, v)
        plant = sliding_values(p, v)
        for name in ("yield_force", "post_yield_damping"):
            value, ref = float(got[name]), plant[name]
            lines.append(f"{name}({v:g} V) = {value:.1f} (plant {ref:.1f}, {100 * (value / ref - 1):+.2f} %)")
            assert abs(value - ref) <= 0.05 * abs(ref), lines[-1]
    f0 = float(mr.bw_recovered(theta, 0.0)["force_offset"])
    lines.append(f"f0 = {f0:.3f} N (plant {-p['k1'] * p['x0']:.3f})")
    print("\n" + "\n".join(lines))
    assert abs(f0 - (-p["k1"] * p["x0"])) <= 1.0, lines[-1]
    assert mr.final_bw_rho(r) in br.RHOS and 2.5e-5 <= mr.final_bw_rho(r) <= 3.5e-5


@pytest.mark.parametrize("preset", PRESETS)
def test_recovered_outputs_are_the_formulas_of_the_reported_model(preset, runs):
    """yield_force, post_yield_damping, stiffness_hat, force_offset on every row are §8's formulas
    of that row's bw_theta at the û its sample used (u_hat read before the sample), to 1e-12 of
    the sum of the terms' magnitudes; bw_rho is the ρ of bw_selected."""
    r = runs.exp1(preset)
    theta = np.column_stack([sample(r, n) for n in BW_THETA])
    u = at_instant(r, "u_hat")
    w = br.W_TERMS
    fy_terms = np.column_stack([theta[:, w], theta[:, br.WU_TERMS] * u[:, None],
                                theta[:, br.WUU_TERMS] * (u * u)[:, None]])
    c_terms = np.column_stack([theta[:, br.XD], theta[:, br.XDU] * u, theta[:, br.XDUU] * u * u])
    for name, terms in (("yield_force", fy_terms), ("post_yield_damping", c_terms)):
        d = sample(r, name) - terms.sum(axis=1)
        bound = 1e-12 * np.abs(terms).sum(axis=1) + 1e-12
        assert np.all(np.abs(d) <= bound), f"{preset}: {name} is not §8's formula at u_hat"
    assert np.array_equal(sample(r, "stiffness_hat"), theta[:, br.X])
    assert np.array_equal(sample(r, "force_offset"), theta[:, br.ONE])
    sel = sample(r, "bw_selected").astype(int)
    assert np.array_equal(sample(r, "bw_rho"), np.asarray(br.RHOS)[sel - 1])
    # the helper's formulas (python/mrdamper_fmu) are the same
    rec = mr.recovered(r, float(u[-1]), "bw")
    assert float(rec["yield_force"]) == pytest.approx(float(r["yield_force"][-1]), rel=1e-12, abs=1e-9)
    assert float(rec["post_yield_damping"]) == pytest.approx(float(r["post_yield_damping"][-1]), rel=1e-12)


# --------------------------------------------------------------------------------------------
# (c) the general inverse, all three models


def identity_scale(model: int, r) -> np.ndarray:
    """S_k = Σ_i |U_i·θ̂_i| of the F̂ of sample k (its rounding scale)."""
    n = n_samples(r)
    x, xdot, v = (np.asarray(r[k])[:n] for k in ("x", "xdot", "v"))
    target = np.asarray(r["F"])[:n]
    if model == 1:
        th = np.column_stack([at_instant(r, f"theta{i}") for i in range(1, 5)])
        z = at_instant(r, "z_hat")
        vc, a = np.maximum(v, 0.0), np.abs(xdot)
        terms = np.column_stack([th[:, 0] * z * vc, th[:, 1] * a * z, th[:, 2] * a * z * vc, th[:, 3] * xdot])
        return np.abs(terms).sum(axis=1)
    if model == 2:
        return bkr.run_held(x, xdot, v, target).term_magnitude
    return br.run(x, xdot, v, target).term_magnitude


@pytest.mark.parametrize("model", [1, 2, 3])
def test_inverse_identity(model, runs):
    """At each communication point (a sample instant), with its inputs set: F_hat after the step
    = F_hat_v0 + dF_hat_dv·u_hat + ½·d2F_hat_dv2·u_hat², to 1e-12·S_k (S_k: the sum of the
    magnitudes of the terms of F̂). u_hat = max(v, 0) and d2F_hat_dv2 = 0 for models 1, 2; for
    model 3 u_hat is the identifier's filtered voltage, û_{k+1} = a·û_k + (1 − a)·max(v_k, 0),
    a = exp(−η̂·Ts). The voltage jumps every sample (negative one sample in six), so the map read
    with the command v instead of û (model 3), without its square term, or with the previous
    sample's v (models 1, 2) fails almost everywhere (checked)."""
    r = runs.jumping(model)
    n = n_samples(r)
    v0, d1, d2, u = (at_instant(r, k) for k in ("F_hat_v0", "dF_hat_dv", "d2F_hat_dv2", "u_hat"))
    f_hat = sample(r, "F_hat")
    pred = v0 + d1 * u + 0.5 * d2 * u * u
    scale = identity_scale(model, r)
    res = np.abs(f_hat - pred)
    bound = IDENTITY_RTOL * scale + 1e-12
    k = int(np.argmax(res / np.maximum(scale, 1e-300)))
    print(f"\nidentifier_model {model}: max |F_hat − F̂_ss(u_hat)| = {res.max():.2e} N, "
          f"max/S_k = {np.max(res / np.maximum(scale, 1.0)):.2e}, max/max|F_hat| = {res.max() / np.max(np.abs(f_hat)):.2e}")
    assert np.all(res <= bound), (
        f"identifier_model {model}: the identity fails at {int(np.sum(res > bound))} of {n} samples; "
        f"worst sample {k}: {f_hat[k]!r} vs {pred[k]!r} (S = {scale[k]:.3g})")
    v = np.asarray(r["v"])[:n]
    vc = np.maximum(v, 0.0)
    if model in (1, 2):
        assert np.array_equal(u, vc), "u_hat must be max(v, 0) of the current input for models 1, 2"
        assert np.all(d2 == 0.0)
        wrong = np.abs(f_hat[1:] - (v0[1:] + d1[1:] * vc[:-1])) > bound[1:]
        assert wrong.mean() > 0.9
    else:
        a = math.exp(-br.ETA_HAT * TS)
        u_all = np.asarray(r["u_hat"])
        assert u_all[0] == 0.0
        np.testing.assert_allclose(u_all[1:], a * u_all[:-1] + (1 - a) * vc, rtol=1e-14, atol=1e-15)
        assert np.median(np.abs(0.5 * d2 * u * u)) > 0.1, "the square term is negligible: the test would prove nothing"
        with_v = np.abs(f_hat - (v0 + d1 * vc + 0.5 * d2 * vc * vc)) > bound
        no_square = np.abs(f_hat - (v0 + d1 * u)) > bound
        assert with_v.mean() > 0.9 and no_square.mean() > 0.9


@pytest.mark.parametrize("model", [1, 2, 3])
def test_v_inverse_is_the_argmin(model, runs):
    """v_inverse on every row = §8's argmin over [0, v_max] of |F̂_ss(v) − F_desired| (the
    smallest root where F̂_ss reaches F_desired, ties to the smaller v), computed by
    bw_reference.v_inverse from the row's own F_hat_v0, dF_hat_dv, d2F_hat_dv2, F_desired and
    F_fit = F, to 1e-12 V; rows where the map is flat (θ̂ ≈ 0 at the start) take the
    clipped-optimal fallback. A brute force over 20 001 voltages confirms the argmin on every
    20th row."""
    r = runs.jumping(model)
    fd, fit = np.asarray(r["F_desired"]), np.asarray(r["F"])
    v0, d1, d2, vi = (np.asarray(r[k]) for k in ("F_hat_v0", "dF_hat_dv", "d2F_hat_dv2", "v_inverse"))
    v_max = 2.25
    expected = np.array([br.v_inverse(float(fd[k]), float(v0[k]), float(d1[k]), float(d2[k]), v_max, float(fit[k]))
                         for k in range(len(vi))])
    d = np.abs(vi - expected)
    flat = flat_map(fd, v0, d1, d2, v_max)
    print(f"\nidentifier_model {model}: max |v_inverse − reference| = {d.max():.2e} V over {len(vi)} rows "
          f"({int(flat.sum())} with the fallback, {int(np.sum(flat & (vi == v_max)))} of them at v_max)")
    assert np.all(d <= V_INVERSE_ATOL), f"worst row {int(np.argmax(d))}: {vi[np.argmax(d)]!r} vs {expected[np.argmax(d)]!r}"
    assert flat[0] and 0 < flat.sum() < len(flat) // 2, "θ̂ = 0 at the start: the first rows take the fallback"
    assert np.all((vi >= 0.0) & (vi <= v_max))
    if model == 3:
        # the cases of §8's argmin met on this run (seeded; measured 23 and 2): v_inverse at the
        # vertex of F̂_ss (F_desired beyond its extremum), and two roots in [0, v_max] (the smaller)
        with np.errstate(divide="ignore", invalid="ignore"):
            vertex = np.where(d2 != 0.0, -d1 / d2, np.nan)
        at_vertex = int(np.sum(~flat & (vi == vertex) & (vi > 0) & (vi < v_max)))
        a, b, c = 0.5 * d2, d1, v0 - fd
        disc = b * b - 4 * a * c
        two = 0
        for k in np.flatnonzero((a != 0) & (disc > 0) & ~flat):
            r = np.roots([a[k], b[k], c[k]]).real
            two += int(np.sum((r >= 0) & (r <= v_max)) == 2)
        print(f"  v_inverse at the vertex on {at_vertex} rows; two roots in range on {two}")
        assert at_vertex >= 5 and two >= 1
    grid = np.linspace(0.0, v_max, 20001)
    for k in np.flatnonzero(~flat)[::20]:
        g = np.abs(v0[k] + d1[k] * grid + 0.5 * d2[k] * grid * grid - fd[k])
        got = abs(v0[k] + d1[k] * vi[k] + 0.5 * d2[k] * vi[k] ** 2 - fd[k])
        assert got <= g.min() + 1e-9 * (abs(fd[k]) + abs(v0[k]) + 1.0), (k, vi[k], grid[np.argmin(g)])


@pytest.mark.parametrize("model", [1, 2, 3])
def test_v_inverse_fallback_uses_the_fitted_force_and_v_max(model, runs):
    """θ̂ = 0 frozen: F̂_ss is flat at every row, and v_inverse is the clipped-optimal rule, v_max
    if (F_desired − F_fit)·F_fit > 0 else 0, with F_fit = F_measured under identifier_source = 2
    (not the plant's F); v_max is tunable (2.25 V, then 1.3 V, then 0 V: set during the run)."""
    n = 600
    t = mr.time_grid((n - 1) * TS, TS)
    x, xdot, v = mr.paper_exp1_inputs(t)
    rng = np.random.default_rng(model)
    fm = rng.normal(0.0, 300.0, n)
    fd = rng.normal(0.0, 300.0, n)
    params = {**mr.preset("spencer1997"), "identifier_model": model, "identifier_source": 2,
              "identification_enabled": False}
    rows = {k: np.empty(n) for k in ("v_inverse", "F", "F_hat_v0", "dF_hat_dv", "d2F_hat_dv2")}
    v_max = np.where(np.arange(n) < 200, 2.25, np.where(np.arange(n) < 400, 1.3, 0.0))
    with mr.DamperFMU(runs.fmu, params, inputs0=(x[0], xdot[0], v[0], fm[0], fd[0])) as dmp:
        get = dmp.getter(*rows)
        set_vmax = dmp.setter("v_max")
        for i in range(n):
            if i in (200, 400):
                set_vmax(float(v_max[i]))
            dmp.set_inputs(x[i], xdot[i], v[i], fm[i], fd[i])
            for k, val in zip(rows, get()):
                rows[k][i] = val
            if i + 1 < n:
                dmp.do_step(TS, t[i])
    assert np.all(rows["dF_hat_dv"] == 0.0) and np.all(rows["d2F_hat_dv2"] == 0.0)
    expected = np.where((fd - fm) * fm > 0.0, v_max, 0.0)
    assert np.array_equal(rows["v_inverse"], expected)
    with_plant_force = np.where((fd - rows["F"]) * rows["F"] > 0.0, v_max, 0.0)
    assert np.mean(with_plant_force[:400] != expected[:400]) > 0.2, "F_fit must be F_measured, not F"
    assert np.any(expected[:200] == 2.25) and np.any(expected[200:400] == 1.3) and np.all(expected[400:] == 0.0)


def test_f_desired_changes_v_inverse_only(runs):
    """docs/interface.md: F, F_hat and the identifier never depend on F_desired. The same
    jumping-voltage run of model 3 with another F_desired gives every other output bit for bit;
    and within one communication point a new F_desired changes v_inverse at once (a direct
    dependency) and nothing else."""
    base = runs.jumping(3)
    other_fd = np.random.default_rng(99).normal(0.0, 600.0, len(base["time"]))
    other = runs.jumping(3, key="jumping-3-other-fd", F_desired=other_fd)
    for name in mr.CSV_HEADER:
        if name in ("F_desired", "v_inverse"):
            continue
        assert np.array_equal(base[name], other[name]), f"{name} depends on F_desired"
    assert np.mean(base["v_inverse"] != other["v_inverse"]) > 0.3  # (the rest at 0 or v_max in both)
    t = mr.time_grid(0.2, TS)
    x, xdot, v = mr.paper_exp1_inputs(t)
    names = ("F", "F_hat", "F_hat_v0", "dF_hat_dv", "d2F_hat_dv2", "u_hat", "v_inverse")
    with mr.DamperFMU(runs.fmu, {**mr.preset("spencer1997"), "identifier_model": 3},
                      inputs0=(x[0], xdot[0], v[0], 0.0, 0.0)) as d:
        get = d.getter(*names)
        changed = 0
        for i in range(len(t)):
            d.set_inputs(x[i], xdot[i], v[i], None, -500.0)
            a = get()
            d.set_inputs(x[i], xdot[i], v[i], None, 500.0)
            b = get()
            assert a[:-1] == b[:-1], i
            changed += a[-1] != b[-1]
            if i + 1 < len(t):
                d.do_step(TS, t[i])
    assert changed > len(t) // 2


# --------------------------------------------------------------------------------------------
# (d) the FMU against the independent implementation


@pytest.mark.parametrize("preset", PRESETS)
def test_fmu_matches_reference_on_exp1(preset, runs):
    """Experiment 1 (36 s): the FMU's F_hat on every sample equals bw_reference.run on the FMU's own
    sampled inputs and plant force to ≤ 1e-9·RMS(F) (max over the samples), bw_selected equals the
    reference's m* on every sample, F_error = F − F_hat, u_hat, the steady-voltage map and
    v_inverse (read at t_{k+1}) agree, and so does the final θ̂ (scaled)."""
    r = runs.exp1(preset)
    ref = runs.exp1_reference(preset)
    n = n_samples(r)
    target = np.asarray(r["F"])[:n]
    scale = rms(target)
    f_hat = sample(r, "F_hat")
    d = f_hat - ref.f_hat[:n]
    worst = float(np.max(np.abs(d))) / scale
    print(f"\n{preset}: max |F_hat − reference| = {worst:.2e}·RMS(F), RMS {rms(d) / scale:.2e}·RMS(F) "
          f"(RMS(F) = {scale:.1f} N)")
    assert worst <= F_HAT_TOL, f"{preset}: F_hat differs from bw_reference by {worst:.2e}·RMS(F) at sample {int(np.argmax(np.abs(d)))}"
    sel = sample(r, "bw_selected").astype(int)
    bad = np.flatnonzero(sel != ref.selected[:n])
    counts = np.bincount(sel, minlength=len(br.RHOS) + 1)[1:].tolist()
    print(f"{preset}: samples per reported model {counts}")
    assert bad.size == 0, f"{preset}: bw_selected differs from the reference at {bad.size} samples, first {bad[:5]}"
    assert r["bw_selected"][0] == 1  # before the first sample
    assert len(set(sel.tolist())) > 1, "the selection never switched: the comparison would prove little"
    np.testing.assert_array_equal(sample(r, "F_error"), target - f_hat)
    np.testing.assert_array_equal(at_instant(r, "u_hat"), ref.u_hat[:n])
    # read at t_{k+1}, right after sample k: rows 1..n = reference rows 0..n−1
    for name, expected in (("F_hat_v0", ref.f_hat_v0), ("dF_hat_dv", ref.df_hat_dv), ("d2F_hat_dv2", ref.d2f_hat_dv2)):
        dd = np.max(np.abs(sample(r, name) - expected[:n])) / scale
        assert dd <= MAP_TOL, f"{preset}: {name} differs by {dd:.2e}·RMS(F)"
    dv = np.abs(sample(r, "v_inverse") - ref.v_inverse[:n])
    # the reference's v_inverse is that of its own (≈1e-12 different) coefficients: equal to the
    # FMU's except where a root is ill-conditioned; the exact check is test_v_inverse_is_the_argmin
    assert np.mean(dv <= 1e-9) > 0.99 and np.max(dv) < 1e-6, f"{preset}: v_inverse max diff {dv.max():.2e} V"
    got = np.array([r[k][-1] for k in BW_THETA]) * br.term_scales() / br.F_REF
    exp = ref.theta[n - 1] * br.term_scales() / br.F_REF
    dth = float(np.max(np.abs(got - exp))) / float(np.max(np.abs(exp)))
    assert dth <= THETA_TOL, f"{preset}: final bw_theta differs by {dth:.2e} of max|θs|"
    assert r["bw_rho"][-1] == br.RHOS[ref.selected[n - 1] - 1]


def test_between_samples_the_map_uses_the_inputs_of_the_point(runs):
    """Communication step Ts/2 (2 s of experiment 1, spencer1997): a sample at every other point.
    At the points between two samples F_hat and bw_selected are the latest sample's, and the
    steady-voltage map is that of the model the next sample reports (argmin J after the latest
    update, its θ̂ and observer states after the latest sample) at the x, ẋ set at that very
    point (bw_reference.steady_map); v_inverse is its argmin (exactly)."""
    h = TS / 2
    t = mr.time_grid(2.0, h)
    x, xdot, v = mr.paper_exp1_inputs(t)
    fd = 300.0 * np.sin(7.0 * t)
    r = runs.simulate("half-step", t, x, xdot, v, {**mr.preset("spencer1997"), "identifier_model": 3}, F_desired=fd)
    even = np.arange(0, len(t), 2)  # the sample instants
    ref = br.run(x[even], xdot[even], v[even], np.asarray(r["F"])[even], f_desired=fd[even])
    k = np.arange(len(even) - 1)
    mid = 2 * k + 1  # the point after sample k, before sample k + 1
    scale = rms(np.asarray(r["F"])[even])
    v0, d1, d2 = br.steady_map(ref.theta_next[k], ref.w_next[k], x[mid], xdot[mid])
    for name, expected in (("F_hat_v0", v0), ("dF_hat_dv", d1), ("d2F_hat_dv2", d2)):
        dd = np.max(np.abs(np.asarray(r[name])[mid] - expected)) / scale
        assert dd <= MAP_TOL, f"{name} between samples differs by {dd:.2e}·RMS(F)"
    assert np.array_equal(np.asarray(r["u_hat"])[mid], ref.u_hat_next[k])
    assert np.max(np.abs(np.asarray(r["F_hat"])[mid] - ref.f_hat[k])) <= F_HAT_TOL * scale
    assert np.array_equal(np.asarray(r["F_hat"])[mid], np.asarray(r["F_hat"])[mid + 1])
    assert np.array_equal(np.asarray(r["bw_selected"])[mid].astype(int), ref.selected[k])
    vi = [br.v_inverse(float(fd[i]), float(r["F_hat_v0"][i]), float(r["dF_hat_dv"][i]), float(r["d2F_hat_dv2"][i]),
                       2.25, float(r["F"][i])) for i in mid]
    assert np.array_equal(np.asarray(r["v_inverse"])[mid], vi)


def test_non_default_settings_take_effect_as_in_the_reference(runs):
    """Non-default bw_rate_1..6, bw_rho_1..6, bw_eta, bw_selection_time, bw_P0,
    bw_covariance_trace_max and λ (5 s of experiment 1's motion with the jumping voltage,
    alvarez2002) change F̂ exactly as in the reference (same bound)."""
    st = br.BwSettings(rates=(1500.0, 4000.0, 9000.0, 25000.0, 60000.0, 90000.0),
                       rhos=(1.0e-5, 1.8e-5, 2.2e-5, 2.9e-5, 3.6e-5, 5.0e-5), eta_hat=150.0,
                       selection_time=0.2, p0=30.0, trace_max=2e4, forgetting_factor=0.998)
    params = {**{f"bw_rate_{j + 1}": r for j, r in enumerate(st.rates)},
              **{f"bw_rho_{m + 1}": r for m, r in enumerate(st.rhos)},
              "bw_eta": st.eta_hat, "bw_selection_time": st.selection_time, "bw_P0": st.p0,
              "bw_covariance_trace_max": st.trace_max, "lambda": st.forgetting_factor}
    t = mr.time_grid(5.0, TS)
    x, xdot, _ = mr.paper_exp1_inputs(t)
    v = jumping_voltage(len(t), seed=5)
    r = runs.simulate("bw-settings", t, x, xdot, v, {**mr.preset("alvarez2002"), "identifier_model": 3, **params})
    n = n_samples(r)
    target = np.asarray(r["F"])[:n]
    ref = br.run(x[:n], xdot[:n], v[:n], target, st)
    default = br.run(x[:n], xdot[:n], v[:n], target)
    scale = rms(target)
    d = np.max(np.abs(sample(r, "F_hat") - ref.f_hat)) / scale
    assert ref.capped.any(), "the lowered trace cap should act"
    assert d <= F_HAT_TOL, f"F_hat differs from the reference by {d:.2e}·RMS(F)"
    assert np.array_equal(sample(r, "bw_selected").astype(int), ref.selected)
    assert np.max(np.abs(default.f_hat - ref.f_hat)) > 1e3 * F_HAT_TOL * scale
    np.testing.assert_array_equal(at_instant(r, "u_hat"), ref.u_hat)


def test_dropouts_dead_zone_and_freezing_as_in_the_reference(runs):
    """identifier_source = 2 fed the plant's own force with dropouts (NaN: no RLS, no J update,
    F_error = 0), a still stretch (ẋ = 0 for 0.3 s: the dead zone holds θ̂ and P, J and the
    observers go on) and identification switched off at t = 3.5 s (tunable: θ̂ and m* held from
    there, the filter and the observers go on): F_hat and bw_selected as bw_reference's, sample by
    sample, through the same states."""
    n = 5001
    t = mr.time_grid((n - 1) * TS, TS)
    x, xdot, _ = mr.paper_exp1_inputs(t)
    still = (t >= 2.0) & (t < 2.3)
    k0 = int(np.argmax(still))
    x = np.where(still, x[k0], x)
    xdot = np.where(still, 0.0, xdot)
    v = jumping_voltage(n, seed=3)
    plant = runs.simulate("dropouts-plant", t, x, xdot, v, {**mr.preset("spencer1997"), "identifier_model": 3})
    fm = np.array(plant["F"])
    drop = np.zeros(n, dtype=bool)
    drop[[100, 101, 102, 1500, 2222, 2223, 4000]] = True
    drop[3000:3050] = True
    fm[drop] = np.nan
    freeze_at = 3500
    params = {**mr.preset("spencer1997"), "identifier_model": 3, "identifier_source": 2}
    rows = {k: np.empty(n) for k in ("F_hat", "F_error", "bw_theta_23")}
    sel = np.empty(n)
    with mr.DamperFMU(runs.fmu, params, inputs0=(x[0], xdot[0], v[0], fm[0])) as d:
        get, get_sel = d.getter(*rows), d.integer_getter("bw_selected")
        for i in range(n):
            if i == freeze_at:
                d.set({"identification_enabled": False})
            d.set_inputs(x[i], xdot[i], v[i], fm[i])
            for k, val in zip(rows, get()):
                rows[k][i] = val
            sel[i] = get_sel()
            if i + 1 < n:
                d.do_step(TS, t[i])
    bank = br.BwBank()
    f_hat = np.empty(n - 1)
    selected = np.empty(n - 1, dtype=int)
    for k in range(n - 1):
        if k == freeze_at:
            bank.settings.enabled = False
        out = bank.sample(float(x[k]), float(xdot[k]), float(max(v[k], 0.0)), float(fm[k]))
        f_hat[k], selected[k] = out.f_hat, out.selected
    scale = rms(np.asarray(plant["F"]))
    d = np.max(np.abs(rows["F_hat"][1:] - f_hat)) / scale
    assert bank.dropout_samples == drop[:-1].sum() and bank.dead_zone_samples >= 250
    assert d <= F_HAT_TOL, f"F_hat differs from the reference by {d:.2e}·RMS(F)"
    assert np.array_equal(sel[1:].astype(int), selected)
    assert np.all(rows["F_error"][1:][drop[:-1]] == 0.0)
    # frozen: θ̂ and m* held (the observers still move: F̂ keeps changing)
    assert np.all(rows["bw_theta_23"][freeze_at + 1:] == rows["bw_theta_23"][freeze_at + 1])
    assert np.all(sel[freeze_at + 1:] == sel[freeze_at + 1]) and np.ptp(rows["F_hat"][freeze_at + 1:]) > 100


@pytest.mark.parametrize("ts,excitation_min", [(2e-3, 1.0), (5e-4, 0.0), (1e-3, 1e5)],
                         ids=["Ts=2ms", "Ts=0.5ms-no-dead-zone", "wide-dead-zone"])
def test_sample_period_and_dead_zone_as_in_the_reference(ts, excitation_min, runs):
    """sample_period (the filter's a = exp(−η̂·Ts), the selection's α = exp(−Ts/τ), the observer
    steps r·d·Ts) and excitation_min (the dead zone over the three ẋ·Q terms) act as in the
    reference: 3 s of experiment 1's motion, the jumping voltage, communication step = Ts."""
    t = mr.time_grid(3.0, ts)
    x, xdot, _ = mr.paper_exp1_inputs(t)
    v = jumping_voltage(len(t), seed=1)
    params = {**mr.preset("spencer1997"), "identifier_model": 3, "sample_period": ts, "excitation_min": excitation_min}
    r = runs.simulate(f"ts-{ts}-{excitation_min}", t, x, xdot, v, params)
    n = n_samples(r)
    ref = br.run(x[:n], xdot[:n], v[:n], np.asarray(r["F"])[:n],
                 br.BwSettings(sample_period=ts, excitation_min=excitation_min))
    d = np.max(np.abs(sample(r, "F_hat") - ref.f_hat)) / rms(r["F"])
    assert d <= F_HAT_TOL, f"F_hat differs from the reference by {d:.2e}·RMS(F)"
    assert np.array_equal(sample(r, "bw_selected").astype(int), ref.selected)
    assert np.array_equal(at_instant(r, "u_hat"), ref.u_hat)
    if excitation_min > 1.0:
        assert ref.bank.dead_zone_samples > 10


# --------------------------------------------------------------------------------------------
# (e) a known θ


@pytest.fixture(scope="module")
def known(runs):
    """36 s of experiment 1's inputs; the force of one frozen model-3 model (ρ = 3e-5,
    θ = bw_reference.THETA_KNOWN, its own drive), generated by bw_reference."""
    t = mr.time_grid(36.0, TS)
    x, xdot, v = mr.paper_exp1_inputs(t)
    gen = br.run(x, xdot, v, np.zeros(len(t)),
                 br.BwSettings(rhos=(KNOWN_RHO,), enabled=False, theta_start=tuple(br.THETA_KNOWN)))
    return t, x, xdot, v, gen.f_hat


def test_known_theta_is_identified(known, runs):
    """The generated force fed to the FMU as F_measured (identifier_source = 2), every bw_rho_m
    = 3e-5 (six copies of one model): from θ̂ = 0 the reported θ̂ converges to the θ that
    generated it (relative 2-norm error ≤ 1e-9 at 36 s; measured 1.9e-15; the spec's 2e-10)."""
    t, x, xdot, v, f = known
    params = {**mr.preset("spencer1997"), "identifier_model": 3, "identifier_source": 2,
              **{f"bw_rho_{m}": KNOWN_RHO for m in range(1, 7)}}
    r = runs.simulate("known-theta", t, x, xdot, v, params, F_measured=f)
    theta = np.array(mr.final_bw_theta(r))
    err = float(np.linalg.norm(theta - br.THETA_KNOWN) / np.linalg.norm(br.THETA_KNOWN))
    elem = float(np.max(np.abs(theta / br.THETA_KNOWN - 1)))
    i10 = int(round(10.0 / TS))
    err10 = float(np.linalg.norm(np.array([r[k][i10] for k in BW_THETA]) - br.THETA_KNOWN)
                  / np.linalg.norm(br.THETA_KNOWN))
    print(f"\nknown θ: relative error {err:.2e} at 36 s (largest element {elem:.2e}), {err10:.2e} at 10 s")
    assert err <= KNOWN_THETA_TOL, f"θ̂ is {err:.2e} off θ"
    assert np.all(sample(r, "bw_selected") == 1) and np.all(sample(r, "bw_rho") == KNOWN_RHO)
    # the force it fits is F_measured, not the plant's
    np.testing.assert_allclose(sample(r, "F_hat") + sample(r, "F_error"), f[:-1], rtol=1e-12, atol=1e-9)


def test_frozen_fmu_generates_the_reference_force(known, runs):
    """The same model frozen in the FMU (mr.frozen_start_values(THETA_KNOWN, rho=3e-5): θ̂(0) =
    θ for all models, every ρ = 3e-5, identification off) predicts the force bw_reference
    generated, on every sample (≤ 1e-9·RMS), reporting model 1 with θ̂ held exactly."""
    t, x, xdot, v, f = known
    n = 6000
    params = {**mr.preset("spencer1997"), **mr.frozen_start_values(br.THETA_KNOWN, rho=KNOWN_RHO)}
    assert params["identifier_model"] == 3 and params["identification_enabled"] is False
    r = runs.simulate("known-frozen", t[:n + 1], x[:n + 1], xdot[:n + 1], v[:n + 1], params)
    d = np.max(np.abs(sample(r, "F_hat") - f[:n])) / rms(f[:n])
    assert d <= F_HAT_TOL, f"frozen F_hat differs from the generator by {d:.2e}·RMS"
    assert np.all(sample(r, "bw_selected") == 1)
    for i, name in enumerate(BW_THETA):
        np.testing.assert_allclose(r[name], br.THETA_KNOWN[i], rtol=1e-13, err_msg=name)


def test_frozen_exp2_is_the_reference(runs):
    """mr.run_paper_exp2 with exp. 1's final_bw_theta and final_bw_rho (what the CLI's exp. 2
    does): identification off, bw_selected = 1, bw_rho = the ρ identified, θ̂ held, and F̂ equal to
    bw_reference frozen at the same θ and ρ on exp. 2's inputs (≤ 1e-9·RMS(F))."""
    exp1 = runs.exp1("spencer1997")
    theta, rho = mr.final_bw_theta(exp1), mr.final_bw_rho(exp1)
    with pytest.raises(ValueError, match="rho"):
        mr.run_paper_exp2("spencer1997", theta, fmu=runs.fmu)
    exp2 = runs._get("exp2-spencer1997", lambda: mr.run_paper_exp2(
        "spencer1997", theta, rho=rho, fmu=runs.fmu, progress=False))
    n = n_samples(exp2)
    assert np.all(sample(exp2, "bw_selected") == 1) and np.all(exp2["bw_rho"] == rho)
    ref = br.run(exp2["x"][:n], exp2["xdot"][:n], exp2["v"][:n], exp2["F"][:n],
                 br.BwSettings(rhos=(rho,), enabled=False, theta_start=tuple(theta)))
    d = np.max(np.abs(sample(exp2, "F_hat") - ref.f_hat)) / rms(exp2["F"][:n])
    e = mr.nrmse_exp2(exp2)
    print(f"\nspencer1997 exp. 2 frozen: NRMSE {' / '.join(f'{100 * x:.3f}' for x in e)} %, "
          f"max |F_hat − reference| {d:.2e}·RMS(F)")
    assert d <= F_HAT_TOL
    assert all(x < 0.05 for x in e)


# --------------------------------------------------------------------------------------------
# the other models' outputs


def test_outputs_of_the_other_models_stay_put(runs):
    """docs/interface.md: under model 3 the paper's θ̂, σ's, a's, z_hat and bank_theta_* stay at
    their start values (0); under models 1 and 2 every bw_* output is 0 (bw_selected too)."""
    bw = runs.jumping(3)
    for name in (*mr.THETA, "sigma0", "sigma1", "a0", "a1", "z_hat", *mr.BANK_THETA):
        assert np.all(bw[name] == bw[name][0]), f"identifier_model 3: {name} moved"
    for name in (*mr.THETA, "z_hat", *mr.BANK_THETA):
        assert np.all(bw[name] == 0.0), name
    for model in (1, 2):
        r = runs.jumping(model)
        for name in (*BW_THETA, "bw_rho", "bw_selected"):
            assert np.all(r[name] == 0.0), f"identifier_model {model}: {name} is not 0"


def test_start_values_are_the_references_defaults(model_description):
    """The FMU's start values of the Bouc-Wen bank are the defaults of docs/model.md §8 that
    bw_reference.py uses (rates, ρ, η̂, τ, P0, trace cap, θ̂(0) = 0, v_max = 2.25 V)."""
    md = {v.name: v for v in model_description.modelVariables}
    st = br.BwSettings()
    expected = {**{f"bw_rate_{j + 1}": r for j, r in enumerate(st.rates)},
                **{f"bw_rho_{m + 1}": r for m, r in enumerate(st.rhos)},
                **{f"bw_theta_start_{i}": 0.0 for i in range(1, 24)},
                "bw_eta": st.eta_hat, "bw_selection_time": st.selection_time, "bw_P0": st.p0,
                "bw_covariance_trace_max": st.trace_max, "v_max": 2.25, "lambda": st.forgetting_factor,
                "sample_period": st.sample_period, "excitation_min": st.excitation_min}
    for name, value in expected.items():
        assert md[name].causality == "parameter" and float(md[name].start) == value, (name, md[name].start)
    assert md["v_max"].variability == "tunable"
    assert tuple(mr.BW_RATES) == st.rates and tuple(mr.BW_RHOS) == st.rhos
