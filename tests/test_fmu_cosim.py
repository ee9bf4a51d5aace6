"""Co-simulation semantics through fmpy: input derivatives, tunable parameters during the run,
independent instances, fmi2Reset, importer-accumulated time and the status queries."""

from __future__ import annotations

import math

import numpy as np
from fmpy.fmi2 import fmi2LastSuccessfulTime, fmi2Terminated

from fmu_harness import INPUTS, OUTPUTS, PRESETS, THETA, bits, column_mismatches

COL = {name: k for k, name in enumerate(OUTPUTS)}


def rel_l2(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


# --------------------------------------------------------------------------------------------
# input derivatives (fmi2SetRealInputDerivatives, order 1)

A, W = 0.0115, 8.6 * math.pi  # experiment 1's displacement
WV = 1.2 * math.pi


def trajectory(t: float):
    """x, xdot, xddot, v, vdot. v = 1 + 0.8 sin(1.2 pi t) stays >= 0.2 V, so no linear
    extension over a 10 ms step can reach a negative voltage (which would be clamped)."""
    s, c = math.sin(W * t), math.cos(W * t)
    return (A * s, A * W * c, -A * W * W * s, 1.0 + 0.8 * math.sin(WV * t), 0.8 * WV * math.cos(WV * t))


H = 0.01  # coarse communication step: 10 ms, 23 steps per displacement period
DURATION = 3.0
COARSE = [k * H for k in range(int(round(DURATION / H)) + 1)]


def coarse_run(damper, with_derivatives: bool) -> np.ndarray:
    traj = [trajectory(t) for t in COARSE]
    inputs = [(x, xd, v) for x, xd, _, v, _ in traj]
    derivs = [(xdd, vd) for _, _, xdd, _, vd in traj] if with_derivatives else None
    d = damper("derivatives" if with_derivatives else "held")
    rows = d.simulate(COARSE, inputs, derivatives=derivs)
    assert not d.errors(), d.errors()
    return rows


def fine_run(damper, substeps: int) -> np.ndarray:
    """The same within-step trajectory as the derivative run (xdot and v linear, x quadratic
    from each coarse point) given as held inputs at `substeps` points per coarse step.
    Returns the rows at the coarse points."""
    times, inputs = [], []
    for k, t_k in enumerate(COARSE[:-1]):
        x, xd, xdd, v, vd = trajectory(t_k)
        for j in range(substeps):
            tau = j * (H / substeps)
            times.append(t_k + tau if j else t_k)
            inputs.append((x + xd * tau + 0.5 * xdd * tau * tau, xd + xdd * tau, v + vd * tau))
    x, xd, _, v, _ = trajectory(COARSE[-1])
    times.append(COARSE[-1])
    inputs.append((x, xd, v))
    d = damper(f"fine-{substeps}")
    rows = d.simulate(times, inputs)
    assert not d.errors(), d.errors()
    return rows[::substeps]


def test_input_derivatives_equal_a_finer_held_run(damper):
    """With derivatives, the FMU follows the linear (x: quadratic) extension inside the step.
    A run that holds the same trajectory at N points per step converges to it with the hold
    error, which is first order in the hold interval: at N = 50 the difference must be about
    1/50 of the coarse held run's difference (measured 1/60; asserted: below 1/25), and N = 10
    must be 5 times worse than N = 50 (measured 4.9-5.2; asserted: between 4 and 6.5)."""
    with_derivs = coarse_run(damper, True)
    held = coarse_run(damper, False)
    fine50 = fine_run(damper, 50)
    fine10 = fine_run(damper, 10)
    assert with_derivs.shape == held.shape == fine50.shape == fine10.shape
    for name in ("F", "y", "z", "u", "z_hat", "F_hat", *THETA):
        k = COL[name]
        e_held = rel_l2(held[:, k], with_derivs[:, k])
        e50 = rel_l2(fine50[:, k], with_derivs[:, k])
        e10 = rel_l2(fine10[:, k], with_derivs[:, k])
        assert e_held > 1e-3, f"{name}: derivatives changed nothing (rel. L2 vs held {e_held:.2e})"
        assert e50 < e_held / 25, f"{name}: N=50 held run off by {e50:.2e}, held coarse {e_held:.2e}"
        assert 4.0 < e10 / e50 < 6.5, f"{name}: not first-order convergence: N=10 {e10:.2e}, N=50 {e50:.2e}"


def test_input_derivatives_apply_to_the_next_step_only(damper):
    x, xd, xdd, v, vd = trajectory(0.1)
    times = [0.0, H, 2 * H, 3 * H]
    inputs = [(x, xd, v)] * 4

    def run(second: tuple[float, float] | None):
        d = damper("next-only")
        d.initialize(None, inputs[0])
        rows = [d.outputs()]
        for i in range(3):
            if i == 0:
                d.set_input_derivatives(xdd, vd)
            elif i == 1 and second is not None:
                d.set_input_derivatives(*second)
            d.do_step(times[i], times[i + 1] - times[i])
            d.set_inputs(inputs[i + 1])
            rows.append(d.outputs())
        return np.array(rows)

    not_set = run(None)
    zeroed = run((0.0, 0.0))
    again = run((xdd, vd))
    assert np.array_equal(bits(not_set), bits(zeroed)), "derivatives leaked into the second step"
    assert not np.array_equal(bits(not_set[2:]), bits(again[2:]))
    assert np.array_equal(bits(not_set[:2]), bits(again[:2]))


def test_f_measured_derivative_extends_the_identifier_target(damper):
    """identifier_source = 2 with a derivative on F_measured: the samples inside a 10 ms step see
    F_measured_k + dF_k * tau. The row read at t_{k+1} carries the step's last sample
    (tau = 9 ms), whose target is F_hat + F_error."""

    def fm(t):
        return 800.0 * math.sin(2 * math.pi * 3.0 * t) + 200.0

    def dfm(t):
        return 800.0 * 2 * math.pi * 3.0 * math.cos(2 * math.pi * 3.0 * t)

    def run(with_derivative: bool) -> np.ndarray:
        d = damper("dF" if with_derivative else "F-held")
        x, xd, _, _, _ = trajectory(0.0)
        d.initialize({"identifier_source": 2}, (x, xd, 1.0, fm(0.0)))
        rows = []
        for i, t in enumerate(COARSE):
            x, xd, _, _, _ = trajectory(t)
            d.set_inputs((x, xd, 1.0, fm(t)))
            rows.append(d.outputs())
            if i + 1 < len(COARSE):
                if with_derivative:
                    d.fmu.setRealInputDerivatives([d.vr("F_measured")], [1], [dfm(t)])
                d.do_step(t, COARSE[i + 1] - t)
        assert not d.errors(), d.errors()
        return np.array(rows)

    target_tau = 0.009
    expected_ext = np.array([fm(t) + dfm(t) * target_tau for t in COARSE[:-1]])
    expected_held = np.array([fm(t) for t in COARSE[:-1]])
    for with_derivative, expected in ((True, expected_ext), (False, expected_held)):
        rows = run(with_derivative)
        target = rows[1:, COL["F_hat"]] + rows[1:, COL["F_error"]]
        np.testing.assert_allclose(target, expected, rtol=1e-9, atol=1e-6 * np.max(np.abs(expected)))
    assert np.max(np.abs(expected_ext - expected_held)) > 100.0  # the two cases are far apart


# --------------------------------------------------------------------------------------------
# tunable parameters changed during the run


def test_identification_frozen_mid_run(cli, damper):
    table = cli.exp1().head(15001)
    times, inputs = table.col("time").tolist(), table.cols(INPUTS).tolist()
    k = 10000  # t = 10 s
    assert times[k] == 10.0
    d = damper("freeze")

    def freeze(dd):
        dd.set({"identification_enabled": False})
        assert dd.get("identification_enabled") is False

    rows = d.simulate(times, inputs, hooks={k: freeze})
    # up to the freeze it is the CLI's run
    problems = column_mismatches(rows[: k + 1], table.cols(OUTPUTS)[: k + 1], OUTPUTS)
    assert not problems, problems
    theta = rows[:, [COL[n] for n in THETA]]
    # theta moved in the second before the freeze and not at all after it
    assert not np.all(bits(theta[k - 1000 : k + 1]) == bits(theta[k]))
    assert np.all(bits(theta[k:]) == bits(theta[k])), "theta changed after identification_enabled = false"
    # the observer and F_hat keep running, and the plant is untouched
    f_hat = rows[k + 1 :, COL["F_hat"]]
    assert len(np.unique(f_hat)) > 0.9 * len(f_hat)
    assert np.std(f_hat) > 0.5 * np.std(table.col("F_hat")[k + 1 :])
    assert not np.array_equal(bits(f_hat), bits(table.col("F_hat")[k + 1 :]))
    for name in ("F", "z", "y", "u"):
        assert np.array_equal(bits(rows[:, COL[name]]), bits(table.col(name))), name
    assert not d.errors(), d.errors()


def test_identification_resumed_after_freeze(cli, damper):
    table = cli.exp1().head(6001)
    times, inputs = table.col("time").tolist(), table.cols(INPUTS).tolist()
    d = damper("resume")
    rows = d.simulate(
        times,
        inputs,
        hooks={
            3000: lambda dd: dd.set({"identification_enabled": False}),
            4000: lambda dd: dd.set({"identification_enabled": True}),
        },
    )
    theta = rows[:, [COL[n] for n in THETA]]
    assert np.all(bits(theta[3000:4001]) == bits(theta[3000]))
    assert not np.all(bits(theta[4001:]) == bits(theta[4000]))


def test_lambda_tuned_mid_run(cli, damper):
    table = cli.exp1().head(6001)
    times, inputs = table.col("time").tolist(), table.cols(INPUTS).tolist()
    d = damper("lambda")
    rows = d.simulate(times, inputs, hooks={3000: lambda dd: dd.set({"lambda": 0.99})})
    assert d.get("lambda") == 0.99
    ref = table.cols(OUTPUTS)
    problems = column_mismatches(rows[:3001], ref[:3001], OUTPUTS)
    assert not problems, problems
    # the sample at t = 3 s (in the step from 3 s) is the first with lambda = 0.99
    theta, theta_ref = rows[3001:, 3:7], ref[3001:, 3:7]
    assert np.all(np.any(bits(theta) != bits(theta_ref), axis=1)), "lambda changed nothing"
    assert not d.errors(), d.errors()


# --------------------------------------------------------------------------------------------
# independent instances


def test_interleaved_instances_equal_separate_runs(cli, damper):
    table = cli.exp1().head(2001)
    times = table.col("time").tolist()
    base = table.cols(INPUTS).tolist()
    scaled = [(0.6 * x, 0.6 * xd, 2.0 - v, f, fd) for x, xd, v, f, fd in base]
    configs = [
        ("a", {}, base),
        ("b", dict(PRESETS["spencer1997"]), base),
        ("c", {"lambda": 0.995, "sample_period": 0.0007, "kappa_min": 0.0}, scaled),
        ("d", {}, base),  # the same as "a": must not share anything with it either
    ]
    separate = {}
    for name, params, inputs in configs:
        d = damper(f"separate-{name}")
        separate[name] = d.simulate(times, inputs, params)
        d.close()

    inst = {name: damper(f"interleaved-{name}") for name, _, _ in configs}
    for name, params, inputs in configs:  # all initialized before any steps
        inst[name].initialize(params, inputs[0], times[0])
    rows = {name: np.empty_like(separate[name]) for name in inst}
    for i in range(len(times)):
        for name, _, inputs in configs if i % 2 == 0 else reversed(configs):
            d = inst[name]
            if d.freed:
                continue
            d.set_inputs(inputs[i])
            rows[name][i] = d.outputs()
            if i + 1 < len(times):
                d.do_step(times[i], times[i + 1] - times[i])
        if i == 1000:  # freeing one instance mid-run leaves the others alone
            inst["d"].close()
            rows["d"][i + 1 :] = separate["d"][i + 1 :]
    for name in inst:
        assert np.array_equal(bits(rows[name]), bits(separate[name])), f"instance {name} differs"
        assert not inst[name].errors(), inst[name].errors()
    assert np.array_equal(bits(separate["a"]), bits(separate["d"]))
    assert not np.array_equal(bits(separate["a"]), bits(separate["b"]))


# --------------------------------------------------------------------------------------------
# fmi2Reset


def test_reset_then_rerun_equals_fresh_run(cli, damper):
    table = cli.exp1().head(1501)
    times, inputs = table.col("time").tolist(), table.cols(INPUTS).tolist()
    fresh = damper("fresh").simulate(times, inputs)
    d = damper("reset")
    # a run that changes everything it can: fixed and tunable parameters, derivatives
    d.simulate(
        times[:700],
        inputs[:700],
        {"lambda": 0.995, "c0a": 2500.0, "sample_period": 0.0005, "theta1_start": 1e6},
        hooks={300: lambda dd: dd.set({"identification_enabled": False})},
        derivatives=[(1.0, 2.0)] * 700,
    )
    d.fmu.reset()
    again = d.simulate(times, inputs)
    assert np.array_equal(bits(again), bits(fresh)), "after fmi2Reset the run differs from a fresh one"
    for name, start in (("lambda", 0.999), ("c0a", 2020.0), ("sample_period", 0.001), ("theta1_start", 0.0)):
        assert d.get(name) == start, f"{name} not back at its start value after reset"
    assert d.get("identification_enabled") is True
    # reset after terminate, too
    d.fmu.terminate()
    d.fmu.reset()
    assert np.array_equal(bits(d.simulate(times, inputs)), bits(fresh))
    assert not d.errors(), d.errors()


# --------------------------------------------------------------------------------------------
# time as importers keep it; status queries


def test_accumulated_communication_points_are_accepted(cli, damper):
    """Importers accumulate t += h: the FMU accepts a communication point within its tolerance
    and steps from it (the master's time, not the FMU's own sum of step sizes, places the
    identifier samples). Given the CLI's step sizes, a communication point drifting by < 1e-9 s
    changes the plant within the integrator's tolerance only, and the identifier takes the same
    samples from the same forces."""
    table = cli.exp1().head(5001)
    times, inputs = table.col("time").tolist(), table.cols(INPUTS).tolist()
    d = damper("accumulated")
    d.initialize(None, inputs[0], 0.0)
    t_master = 0.0
    rows = [d.outputs()]
    drift = []
    for i in range(1, len(inputs)):
        d.do_step(t_master, times[i] - times[i - 1])
        t_master += 0.001
        drift.append(abs(t_master - times[i]))
        d.set_inputs(inputs[i])
        rows.append(d.outputs())
    assert 0.0 < max(drift) < 1e-9, max(drift)
    rows = np.array(rows)
    for name in ("F", "y", "z", "u"):
        assert rel_l2(rows[:, COL[name]], table.col(name)) < 1e-6, name
    # each row's sample is the CLI row's: its target force (F_hat + F_error) agrees to rounding
    target = rows[:, COL["F_hat"]] + rows[:, COL["F_error"]]
    expected = table.col("F_hat") + table.col("F_error")
    assert np.max(np.abs(target - expected)) <= 1e-6 * np.max(np.abs(expected))
    assert not d.errors(), d.errors()


def test_constant_step_importer_loop_agrees_within_the_integrator_tolerance(cli, damper):
    """The usual importer loop (t += h, h = 0.001 exactly) gives steps that differ from the
    CLI's t_{i+1} - t_i in the last bits: a different problem for the adaptive integrator, so
    the plant agrees within its error bound (docs/model.md §4: 1e-6 relative L2), not bitwise."""
    table = cli.exp1().head(5001)
    inputs = table.cols(INPUTS).tolist()
    d = damper("importer")
    d.initialize(None, inputs[0], 0.0)
    t, h = 0.0, 0.001
    rows = [d.outputs()]
    for i in range(1, len(inputs)):
        d.do_step(t, h)
        t += h
        d.set_inputs(inputs[i])
        rows.append(d.outputs())
    rows = np.array(rows)
    assert np.all(np.isfinite(rows))
    for name in ("F", "y", "z", "u"):
        assert rel_l2(rows[:, COL[name]], table.col(name)) < 1e-6, name
    assert not d.errors(), d.errors()


def test_status_queries(cli, damper):
    table = cli.exp1().head(101)
    times, inputs = table.col("time").tolist(), table.cols(INPUTS).tolist()
    d = damper("status")
    d.simulate(times, inputs)
    assert abs(d.fmu.getRealStatus(fmi2LastSuccessfulTime) - times[-1]) <= 1e-12
    assert d.fmu.getBooleanStatus(fmi2Terminated) is False
