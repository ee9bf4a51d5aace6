"""examples/building.py and mrdamper_fmu.building: the three-story frame in OpenSeesPy coupled with
the FMU, on a few seconds of the (1/5 time-scaled) El Centro record."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fmu_harness import load_script

ROOT = Path(__file__).resolve().parent.parent
try:
    import mrdamper_fmu as mr
except ModuleNotFoundError:
    sys.path.insert(0, str(ROOT / "python"))
    import mrdamper_fmu as mr
from mrdamper_fmu import building as b
from mrdamper_fmu.groundmotion import G, el_centro, read_at2

DURATION = 2.0  # s of the scaled record: the strong part (0.4-1.2 s) and some decay
DT = 2.5e-4


@pytest.fixture(scope="module")
def quake():
    return el_centro("180").time_scaled(b.TIME_SCALE)


def test_at2_reader(tmp_path):
    g = el_centro("180")
    assert g.npts == 5372 and g.dt == pytest.approx(0.01)
    assert g.pga / G == pytest.approx(0.2808, abs=5e-4)  # PEER NGA RSN6 ELC180
    assert g.time_scaled(0.2).dt == pytest.approx(0.002)
    bad = tmp_path / "bad.AT2"
    bad.write_text("PEER\nx\nACCELERATION TIME SERIES IN UNITS OF G\nNPTS=   3, DT=   .0100 SEC\n 1.0 2.0\n")
    with pytest.raises(ValueError, match="NPTS = 3 but 2 values"):
        read_at2(bad)
    bad.write_text("PEER\nx\nVELOCITY TIME SERIES IN UNITS OF CM/S\nNPTS=   2, DT=   .0100 SEC\n 1.0 2.0\n")
    with pytest.raises(ValueError, match="units of g"):
        read_at2(bad)


def test_frame_network_reproduces_K_and_C():
    f = b.ShearFrame()
    K, C = f.assembled()
    assert np.array_equal(K, f.K) and np.array_equal(C, f.C)
    links = {(i, j): (k, c) for i, j, k, c in f.links()}
    assert links[(0, 1)] == pytest.approx((5.16e5, 125.0))
    assert links[(0, 2)] == pytest.approx((2000.0, 0.0), abs=1e-6)  # K is not a pure shear chain
    assert links[(1, 2)] == (6.84e5, 50.0) and links[(2, 3)] == (6.84e5, 50.0)
    freqs, _ = f.modes()
    assert freqs == pytest.approx([5.457, 15.81, 23.64], abs=0.01)


def test_opensees_equals_numpy_newmark(quake):
    bare = b.run_building(quake, dt=DT, duration=DURATION, damper=False)
    ref = b.newmark_reference(b.ShearFrame(), quake, DT, len(bare["time"]) - 1)
    assert b.max_relative_difference(bare, ref) < 1e-9


def test_zero_force_coupling_equals_bare_opensees(quake, fmu_path):
    """The FMU runs on the structure's motion (passive-on: it produces hundreds of N) but its force is
    multiplied by 0 before it is applied: the structure must not notice, to round-off."""
    bare = b.run_building(quake, dt=DT, duration=DURATION, damper=False)
    zero = b.run_building(quake, dt=DT, duration=DURATION, fmu=fmu_path, force_factor=0.0,
                          controller=b.ConstantVoltage(b.V_MAX))
    assert np.max(np.abs(zero["F"])) > 100.0  # the damper did compute a force
    for key in ("u", "v", "a_abs"):
        scale = np.max(np.abs(bare[key]))
        assert np.max(np.abs(zero[key] - bare[key])) <= 1e-12 * scale, key
    # and the coupling does apply it when asked: the full-force run differs
    on = b.run_building(quake, dt=DT, duration=DURATION, fmu=fmu_path, controller=b.ConstantVoltage(b.V_MAX))
    assert np.max(np.abs(on["u"] - bare["u"])) > 0.1 * np.max(np.abs(bare["u"]))
    # the force applied at t_k+1 is the FMU's force after the step from t_k
    np.testing.assert_allclose(on["F_applied"][2:], on["F"][2:], rtol=0.2, atol=20.0)


def _recreate_floor1_load(osf, force):
    """The damper's load as it was applied before the parameter: the pattern removed and re-created
    with the new nodal load."""
    ops = osf.ops
    ops.remove("loadPattern", osf.DAMPER_PATTERN)
    ops.pattern("Plain", osf.DAMPER_PATTERN, osf.DAMPER_SERIES)
    ops.load(1, float(force))


def test_damper_load_parameter_equals_a_recreated_pattern(quake):
    """OpenSeesFrame.set_floor1_force (updateParameter on the nodal load, the domain unchanged) gives
    the frame's response bit for bit as removing and re-creating the load pattern every step; and
    the force does reach floor 1."""
    n = 2000
    forces = [300.0 * math.sin(2 * math.pi * 9.0 * k * DT) * (1 + k / n) for k in range(n)]

    def run(apply, scale=1.0):
        osf = b.OpenSeesFrame(b.ShearFrame(), quake, DT)
        try:
            if apply is _recreate_floor1_load:
                osf.ops.remove("parameter", osf.DAMPER_PARAMETER)
            states = [osf.read_state()]
            for f in forces:
                apply(osf, scale * f)
                osf.step()
                states.append(osf.read_state())
            u, v, a = osf.state()
            assert u.tolist() == states[-1][:3] and v.tolist() == states[-1][3:6] and a.tolist() == states[-1][6:]
        finally:
            osf.close()
        return np.array(states)

    new = run(lambda osf, f: osf.set_floor1_force(f))
    old = run(_recreate_floor1_load)
    assert new.tobytes() == old.tobytes()
    zero = run(lambda osf, f: osf.set_floor1_force(f), scale=0.0)
    assert np.max(np.abs(new[:, 0] - zero[:, 0])) > 0.1 * np.max(np.abs(zero[:, 0]))  # the load acts


def _reference_run(quake, fmu_path, controller, duration, tared=True, fmu_start_values=None):
    """run_building's coupling spelled out with DamperFMU's plain methods, as it was written before
    the bound fast path: at every point all inputs set twice, F read three times, the damper's load
    pattern re-created every step (and for a controller that reads v_inverse, a third time before
    the controller, with this point's F_measured)."""
    frame = b.ShearFrame()
    nsteps = int(round(duration / DT))
    osf = b.OpenSeesFrame(frame, quake, DT)
    osf.ops.remove("parameter", osf.DAMPER_PARAMETER)
    sv = mr.preset("spencer1997")
    sv.update(fmu_start_values or {})
    f_rest = sv["k1"] * (0.0 - sv["x0"])
    if tared:
        sv["identifier_source"] = 2
    d = mr.DamperFMU(fmu_path, sv, start_time=0.0, inputs0=(0.0, 0.0, 0.0, 0.0))
    out = {k: [] for k in ("u", "v", "a", "volts", "f_desired", "model_used", "F_applied")}
    rows = np.zeros((nsteps + 1, len(mr.OUTPUTS)))
    f_next = 0.0
    try:
        for k in range(nsteps + 1):
            u, v, a = osf.state()
            f_now = d.output("F") - f_rest if k > 0 else 0.0
            v_prev = out["volts"][-1] if k > 0 else 0.0
            d.set_inputs(u[0], v[0], v_prev)
            f_meas = d.output("F") - f_rest
            if tared and getattr(controller, "needs_F_measured", False):
                d.set_inputs(u[0], v[0], v_prev, f_meas)
            volts = controller(k, k * DT, u, v, d, f_now) if k % 4 == 0 else v_prev
            d.set_inputs(u[0], v[0], volts, f_meas if tared else None)
            d.outputs_into(rows[k])
            for key, x in (("u", u), ("v", v), ("a", a), ("volts", volts), ("F_applied", f_next),
                           ("f_desired", getattr(controller, "f_d", np.nan)),
                           ("model_used", getattr(controller, "used_model", False))):
                out[key].append(x)
            if k == nsteps:
                break
            d.do_step(DT, k * DT)
            f_next = d.output("F") - f_rest
            _recreate_floor1_load(osf, -f_next)
            osf.step()
    finally:
        osf.close()
        d.close()
    res = {key: np.array(x) for key, x in out.items()}
    res["rows"] = rows
    return res


@pytest.mark.parametrize("case", ["passive-on", "semi-active", "semi-active-bank", "semi-active-bw", "clipped-optimal",
                                  "untared"])
def test_coupled_run_equals_the_plain_sequence_of_calls(quake, fmu_path, case):
    """run_building (bound setters/getters, each input sent once, the load through a parameter) gives
    bit for bit the numbers of the plain sequence of calls it replaces (``_reference_run``)."""
    frame = b.ShearFrame()
    kw = b.case_kwargs("semi-active-bank" if case == "untared" else case, frame)
    duration = 0.8  # into the strong part (0.4-1.2 s)
    r = b.run_building(quake, dt=DT, duration=duration, fmu=fmu_path, progress=False, frame=frame,
                       tared_identifier=case != "untared", **kw)
    ref = _reference_run(quake, fmu_path, b.case_kwargs("semi-active-bank" if case == "untared" else case,
                                                        frame)["controller"],
                         duration, tared=case != "untared", fmu_start_values=kw.get("fmu_start_values"))
    assert np.max(np.abs(r["F"])) > 50.0
    for key, ours in (("u", r["u"]), ("v", r["v"]), ("a", r["a_rel"]), ("volts", r["volts"]),
                      ("F_applied", r["F_applied"]), ("f_desired", r["f_desired"]), ("model_used", r["model_used"])):
        if key == "model_used" and case in b.V_INVERSE_CASES:
            continue  # derived after the run from the map's coefficients (test_semi_active_bw_...)
        assert ours.dtype == ref[key].dtype and ours.tobytes() == ref[key].tobytes(), key
    for j, name in enumerate(mr.OUTPUTS):
        col = r[name if name != "u" else "u_filter"]
        expected = ref["rows"][:, j] - r["F_rest"] if name == "F" else ref["rows"][:, j]  # F: from rest
        assert col.tobytes() == expected.tobytes(), name
    assert r["control_instant"].tolist() == [k % 4 == 0 for k in range(len(r["time"]))]
    assert r["time"].tobytes() == np.array([k * DT for k in range(len(r["time"]))]).tobytes()


@pytest.fixture(scope="module")
def building_run(fmu_path, tmp_path_factory):
    out = tmp_path_factory.mktemp("building")
    mod = load_script("examples/building.py")
    rc = mod.main(["--fmu", str(fmu_path), "--duration", str(DURATION), "--out-dir", str(out), "--quiet"])
    return rc, out, json.loads((out / "building.json").read_text())


def test_building_example_checks_pass(building_run):
    rc, out, res = building_run
    c = res["checks"]
    assert c["zero_force_vs_bare"]["max_relative_difference"] <= 1e-12
    assert c["opensees_vs_numpy_newmark"]["max_relative_difference"] <= 1e-9
    for case, v in c["step_halving"]["cases"].items():
        assert v["passed"], (case, v["max_relative_change"])
    assert rc == 0


@pytest.fixture(scope="module")
def inverse_runs(quake, fmu_path):
    """The two model-inverse cases (paper identifier, observer bank), as examples/building.py runs them."""
    gain = b.lqr_gain(b.ShearFrame(), 1.0, 0.0, 1e-12)
    return {im: b.run_building(quake, dt=DT, duration=DURATION, fmu=fmu_path, progress=False,
                               controller=b.ModelInverseController(gain), fmu_start_values={"identifier_model": im})
            for im in (1, 2)}


@pytest.mark.parametrize("im", [1, 2])
def test_semi_active_voltage_is_the_clipped_inverse_model(inverse_runs, im):
    """At every control instant where the model has a voltage sensitivity, the v set for the step
    is clip((f_d − F_hat_v0)/dF_hat_dv, 0, v_max) with the FMU's own outputs at that point (read
    after x, xdot and v of the point were set); in between, v is held."""
    r = inverse_runs[im]
    assert r["identifier_model"] == im
    ci, used, v = r["control_instant"], r["model_used"], r["volts"]
    k = np.nonzero(ci & used)[0]
    assert len(k) > 0.9 * np.count_nonzero(ci)  # the inverse decides almost everywhere
    a, g, fd = r["F_hat_v0"][k], r["dF_hat_dv"][k], r["f_desired"][k]
    assert np.all(np.abs(g) > 0)
    expected = np.clip((fd - a) / g, 0.0, b.V_MAX)
    np.testing.assert_allclose(v[k], expected, rtol=1e-12, atol=1e-12)
    assert np.mean((v[k] > 0) & (v[k] < b.V_MAX)) > 0.05  # not only the clip's ends
    assert np.any(g < 0) and np.any(g > 0)  # both signs of the sensitivity occur and are used as such
    held = np.nonzero(~ci)[0]
    np.testing.assert_array_equal(v[held], v[held - 1])
    # the fallback (no sensitivity) is Dyke's rule: only 0 or v_max
    fb = np.nonzero(ci & ~used)[0]
    assert np.all(np.isin(v[fb], (0.0, b.V_MAX)))


@pytest.mark.parametrize("im", [1, 2])
def test_inverse_model_is_the_identifier_prediction(inverse_runs, im):
    """Control instants are sample instants: the identifier's a-priori prediction after the step,
    F_hat, equals F_hat_v0 + dF_hat_dv·v for the v the controller set (docs/interface.md)."""
    r = inverse_runs[im]
    k = np.nonzero(r["control_instant"])[0]
    k = k[k + 1 < len(r["time"])]
    pred = r["F_hat_v0"][k] + r["dF_hat_dv"][k] * r["volts"][k]
    scale = np.max(np.abs(pred))
    assert scale > 100.0
    np.testing.assert_allclose(r["F_hat"][k + 1], pred, rtol=0, atol=1e-9 * scale)


def test_identifier_models_differ_as_selected(inverse_runs):
    paper, bank = inverse_runs[1], inverse_runs[2]
    assert np.all(paper["bank_theta_1"] == 0.0) and np.any(paper["theta1"] != 0.0)
    assert np.all(bank["theta1"] == 0.0) and np.any(bank["bank_theta_1"] != 0.0)
    assert np.any(bank["stiffness_hat"] != 0.0) and np.all(paper["stiffness_hat"] == 0.0)


@pytest.mark.parametrize("im", [1, 2])
def test_identified_sliding_reproduces_the_outputs(inverse_runs, im):
    """``identified_sliding`` (the curves of building_identified.png) evaluated at the latest
    sample's voltage is the FMU's yield_force and post_yield_damping."""
    r = inverse_runs[im]
    idx = np.arange(len(r["time"]))
    last = np.where(idx % 4 == 0, idx - 4, 4 * (idx // 4))  # the latest sample before row k
    ok = last >= 0
    s = b.identified_sliding(r, r["volts"][np.maximum(last, 0)])
    for key in ("yield_force", "post_yield_damping"):
        np.testing.assert_allclose(s[key][ok], r[key][ok], rtol=1e-12, atol=1e-9, err_msg=key)
        assert np.max(np.abs(r[key])) > 0


def test_bank_identifies_better_and_tracks_better(inverse_runs):
    paper, bank = inverse_runs[1], inverse_runs[2]
    assert b.identifier_nrmse(bank) < 0.8 * b.identifier_nrmse(paper)
    tp, tb = b.tracking_error(paper), b.tracking_error(bank)
    assert tb["rms_F_minus_F_desired_N"] < tp["rms_F_minus_F_desired_N"]
    assert 0.0 < tb["rms_F_minus_F_desired_N"] < tb["rms_F_desired_N"]
    # the metric is the definition: RMS over the points after t = 0 of F − f_d
    e = bank["F"][1:] - bank["f_desired"][1:]
    assert tb["rms_F_minus_F_desired_N"] == pytest.approx(np.sqrt(np.mean(e * e)), rel=1e-12)


def test_nrmse_after_a_window_is_the_definition(inverse_runs):
    r = inverse_runs[2]
    assert b.identifier_nrmse(r, 0.0) == b.identifier_nrmse(r)
    m = r["time"] > 1.0
    e, tgt = r["F_error"][m], (r["F_hat"] + r["F_error"])[m]
    assert b.identifier_nrmse(r, 1.0) == pytest.approx(np.sqrt(np.sum(e * e) / np.sum(tgt * tgt)), rel=1e-12)
    assert b.identifier_nrmse(r, 1.0) != b.identifier_nrmse(r)


def test_bank_regressors_reproduce_the_fmu_prediction(inverse_runs):
    """The rebuilt regressor of the best-fixed-θ bound is the FMU's: at each sample t_k, U(t_k)·θ̂ (θ̂
    before the sample) is the a-priori F_hat the FMU reports after the step."""
    r = inverse_runs[2]
    U = b.bank_regressors(r["x"], r["xdot"], r["volts"], DT)
    th = np.column_stack([r[f"bank_theta_{i}"] for i in range(1, 21)])
    k = np.arange(0, len(r["time"]) - 1, 4)
    pred = np.sum(U[k] * th[k], axis=1)
    assert np.max(np.abs(r["F_hat"][k + 1])) > 100.0
    np.testing.assert_allclose(pred, r["F_hat"][k + 1], rtol=0, atol=1e-6)
    # the best fixed θ is a least-squares fit: on its own data no worse than the final θ̂ held fixed,
    # and windows can only help
    full = b.best_fixed_fit_nrmse(U, r["F"], k)
    e = r["F"][k] - U[k] @ th[-1]
    assert full <= np.sqrt(np.sum(e * e) / np.sum(r["F"][k] ** 2))
    assert 0.0 < b.best_fixed_fit_nrmse(U, r["F"], k, r["time"], 0.5) <= full


@pytest.mark.parametrize("im", [1, 2])
def test_warm_start_starts_from_the_identified_theta(fmu_path, quake, im):
    """identify_damper (the damper alone, the building's load cell) then warm_start_values: the quake
    run starts from that θ̂ and keeps identifying."""
    x, xd, v = b.broadband_motion(2.0, DT, 0.05)
    ident = b.identify_damper(x, xd, v, dt=DT, fmu=fmu_path, fmu_start_values={"identifier_model": im})
    assert ident["start_values"]["identifier_source"] == 2
    k = np.arange(0, len(x) - 1, 4)  # samples every 1 ms, reported after the step: the tared load cell
    np.testing.assert_allclose(ident["F_hat"][k + 1] + ident["F_error"][k + 1], ident["F"][k], rtol=0, atol=1e-9)
    sv = b.warm_start_values(ident)
    names = ([f"theta{k}_start" for k in range(1, 5)] if im == 1 else [f"bank_theta_start_{i}" for i in range(1, 21)])
    assert sorted(sv) == sorted(names + ["identifier_model"]) and sv["identifier_model"] == im
    assert any(sv[n] != 0.0 for n in names)
    r = b.run_building(quake, dt=DT, duration=0.2, fmu=fmu_path, progress=False,
                       controller=b.ModelInverseController(b.lqr_gain(b.ShearFrame(), 1.0, 0.0, 1e-12)),
                       fmu_start_values=sv)
    th = [f"theta{k}" for k in range(1, 5)] if im == 1 else [f"bank_theta_{i}" for i in range(1, 21)]
    np.testing.assert_allclose([r[n][0] for n in th], [sv[n] for n in names], rtol=1e-12)
    assert any(r[n][-1] != r[n][0] for n in th)  # identification stays on
    assert np.mean(r["model_used"][r["control_instant"]]) > 0.95


@pytest.fixture(scope="module")
def bw_run(quake, fmu_path):
    """semi-active-bw (the Bouc-Wen bank, v from the FMU's v_inverse), as examples/building.py runs it."""
    frame = b.ShearFrame()
    return b.run_building(quake, dt=DT, duration=DURATION, fmu=fmu_path, progress=False, frame=frame,
                          **b.case_kwargs("semi-active-bw", frame))


class _SpyDamper:
    """Records what a controller asks of the FMU; v_inverse returns ``value``."""

    def __init__(self, value):
        self.value, self.calls, self.sent = value, [], []

    def setter(self, *names):
        self.calls.append(("setter", names))
        return lambda *x: self.sent.append((names, x))

    def getter(self, *names):
        self.calls.append(("getter", names))
        return lambda: self.value

    def __getattr__(self, name):  # any other access (output, outputs, set_inputs, …) is a failure
        raise AssertionError(f"the controller used DamperFMU.{name}")


def test_semi_active_bw_controller_only_writes_F_desired_and_reads_v_inverse():
    """VInverseController: f_d = −G·[u; u̇] into F_desired, then v_inverse returned as it is (no
    clipping, no inverse, no fallback of its own: even a value outside [0, v_max] passes through)."""
    frame = b.ShearFrame()
    kw = b.case_kwargs("semi-active-bw", frame)
    c = kw["controller"]
    assert type(c) is b.VInverseController and c.needs_F_measured
    assert kw["fmu_start_values"] == {"identifier_model": 3, "excitation_min": 0.0, "v_max": b.V_MAX}
    assert np.array_equal(c.gain, b.lqr_gain(frame, **b.LQR["semi-active-bank"]))  # the bank case's weights
    u, v = np.array([1e-3, 2e-3, 3e-3]), np.array([0.01, -0.02, 0.03])
    for value in (1.234, 7.5, -0.5):
        d = _SpyDamper(value)
        assert c(0, 0.0, u, v, d, 123.0) == value
        assert d.calls == [("setter", ("F_desired",)), ("getter", ("v_inverse",))]
        fd = -float(c.gain @ np.concatenate([u, v]))
        assert d.sent == [(("F_desired",), (fd,))] and c.f_d == fd
    d = _SpyDamper(0.5)
    c(4, 1e-3, u, v, d, 0.0)
    c(8, 2e-3, u, v, d, 0.0)
    assert d.calls.count(("getter", ("v_inverse",))) == 1  # bound once per FMU instance
    assert b.case_kwargs("semi-active-bw", frame, 2.0)["fmu_start_values"]["v_max"] == 2.0


def test_semi_active_bw_voltage_is_v_inverse(bw_run):
    """In the coupled run the v set at each control instant is the FMU's v_inverse of that point
    (read after x, xdot, F_measured and F_desired were set), held in between; and v_inverse is the
    argmin over [0, v_max] of |F̂_ss(v) − f_d| of docs/model.md §8 (an independent reference of it,
    ``steady_map_inverse``, with the fallback on this point's F_measured)."""
    r = bw_run
    assert r["identifier_model"] == 3 and r["start_values"]["identifier_source"] == 2
    ci = r["control_instant"]
    k = np.nonzero(ci)[0]
    assert r["volts"][k].tobytes() == r["v_inverse"][k].tobytes()
    held = np.nonzero(~ci)[0]
    np.testing.assert_array_equal(r["volts"][held], r["volts"][held - 1])
    assert np.all((r["volts"] >= 0.0) & (r["volts"] <= b.V_MAX))
    fd = r["f_desired"][k]
    assert np.all(np.isfinite(fd)) and np.max(np.abs(fd)) > 100.0
    ref = [b.steady_map_inverse(*a, v_max=b.V_MAX) for a in zip(fd, r["F_hat_v0"][k], r["dF_hat_dv"][k],
                                                                 r["d2F_hat_dv2"][k], r["F"][k])]
    np.testing.assert_allclose(r["v_inverse"][k], ref, rtol=0, atol=1e-9)
    used = r["model_used"][k]
    assert used.dtype == bool and np.mean(used) > 0.95 and not used[0]  # θ̂ = 0 at the start: the fallback
    assert np.all(np.isin(r["volts"][k][~used], (0.0, b.V_MAX)))
    inside = np.mean((r["volts"][k] > 0) & (r["volts"][k] < b.V_MAX))
    assert inside > 0.2  # not only bang-bang: the map's roots and vertices
    assert np.any(r["d2F_hat_dv2"][k] != 0.0)


def test_semi_active_bw_identity_and_identifier(bw_run, fmu_path):
    """The sample at each control instant predicts F̂_ss(û) (docs/interface.md's identity); the
    identifier never sees F_desired: the damper alone on the run's x, xdot, v (identify_damper, no
    F_desired) gives the run's F_hat, F_error and θ̂ bit for bit; the selected model's ρ, the
    recovered quantities and the NRMSE bound (BW_NRMSE_TARGET over the run; far below the bank's)."""
    r = bw_run
    k = np.nonzero(r["control_instant"])[0]
    k = k[k + 1 < len(r["time"])]
    pred = r["F_hat_v0"][k] + r["dF_hat_dv"][k] * r["u_hat"][k] + 0.5 * r["d2F_hat_dv2"][k] * r["u_hat"][k] ** 2
    assert np.max(np.abs(pred)) > 100.0
    np.testing.assert_allclose(r["F_hat"][k + 1], pred, rtol=0, atol=1e-9 * np.max(np.abs(pred)))
    alone = b.identify_damper(r["x"], r["xdot"], r["volts"], dt=DT, fmu=fmu_path,
                              fmu_start_values=b.identifier_start_values(3, {"v_max": b.V_MAX}))
    for name in ("F", "F_hat", "F_error", "u_hat", "bw_rho", *b.BW_THETA):
        assert alone[name].tobytes() == r[name].tobytes(), name
    # the selected model: its ρ is one of the bank's, and bw_selected at the end is its index
    assert set(np.unique(r["bw_selected"][1:])) <= set(range(1, 7)) and r["bw_selected"][-1] == r["bw_selected_final"]
    assert r["bw_rho"][-1] == b.BW_RHO[r["bw_selected_final"] - 1]
    # yield_force, post_yield_damping (§8, at the latest sample's û) and the bw_recovered of θ̂
    idx = np.arange(len(r["time"]))
    last = np.where(idx % 4 == 0, idx - 4, 4 * (idx // 4))
    ok = last >= 0
    s = b.identified_sliding(r, r["u_hat"][np.maximum(last, 0)])
    for key in ("yield_force", "post_yield_damping"):
        np.testing.assert_allclose(s[key][ok], r[key][ok], rtol=1e-12, atol=1e-9 * np.max(np.abs(r[key])), err_msg=key)
    np.testing.assert_array_equal(s["stiffness"], r["stiffness_hat"])
    np.testing.assert_array_equal(s["force_offset"], r["force_offset"])
    ex = load_script("examples/building.py")
    assert b.identifier_nrmse(r) <= ex.BW_NRMSE_TARGET


def test_semi_active_bw_is_finite_and_identifies_better(bw_run, inverse_runs):
    r, bank = bw_run, inverse_runs[2]
    for key in ("u", "v", "a_abs", "F", "F_hat", "F_error", "volts", "f_desired", "v_inverse", "u_hat", "d2F_hat_dv2",
                *b.BW_THETA):
        assert np.all(np.isfinite(r[key])), key
    assert b.identifier_nrmse(r) < 0.5 * b.identifier_nrmse(bank)
    t = b.tracking_error(r)
    assert 0.0 < t["rms_F_minus_F_desired_N"] < t["rms_F_desired_N"]


def test_semi_active_bw_equals_an_independent_bank_in_the_controller(bw_run, quake, fmu_path):
    """docs/model.md §8's closed loop as it describes its measurement: an independent implementation of
    the Bouc-Wen bank (tests/bw_reference.py, written from the specification) stepped inside the
    controller, its own static inverse choosing v, with the load cell's F_measured of the point;
    the FMU (identifier_model = 3 as well) only runs the plant. The run is semi-active-bw's: the same
    voltages, and the reference's a-priori predictions are the FMU's F_hat, to rounding."""
    import bw_reference

    frame = b.ShearFrame()
    gain = b.case_kwargs("semi-active-bw", frame)["controller"].gain

    class InController:
        needs_F_measured = True
        used_model = True

        def __init__(self):
            settings = bw_reference.BwSettings(excitation_min=b.IDENTIFIER_SETTINGS[3]["excitation_min"])
            self.bank, self.f_d, self.f_hat = bw_reference.BwBank(settings), float("nan"), []

        def __call__(self, k, t, u, v, damper, f_now):
            self.f_d = -float(gain @ np.concatenate([u, v]))
            f_meas = damper.output("F_measured")  # the load cell of this point, set before the call
            *_, volts = self.bank.inverse(u[0], v[0], self.f_d, f_meas, b.V_MAX)
            self.f_hat.append(self.bank.sample(u[0], v[0], volts, f_meas).f_hat)
            return volts

    c = InController()
    r = b.run_building(quake, dt=DT, duration=DURATION, fmu=fmu_path, progress=False, frame=frame, controller=c,
                       fmu_start_values={"identifier_model": 3})
    ci = np.nonzero(r["control_instant"])[0]
    np.testing.assert_allclose(r["volts"][ci], bw_run["volts"][ci], rtol=0, atol=1e-7)
    k = ci[ci + 1 < len(r["time"])]
    np.testing.assert_allclose(np.array(c.f_hat)[:len(k)], bw_run["F_hat"][k + 1], rtol=0, atol=1e-6)
    np.testing.assert_allclose(r["F"], bw_run["F"], rtol=0, atol=1e-6)


def test_bw_warm_start_values(bw_run, quake, fmu_path):
    sv = b.warm_start_values(bw_run)
    assert sorted(sv) == sorted([*b.BW_THETA_START, "identifier_model"]) and sv["identifier_model"] == 3
    assert [sv[n] for n in b.BW_THETA_START] == [float(bw_run[n][-1]) for n in b.BW_THETA]
    frame = b.ShearFrame()
    r = b.run_building(quake, dt=DT, duration=0.1, fmu=fmu_path, progress=False, frame=frame,
                       **b.case_kwargs("semi-active-bw", frame, fmu_start_values=sv))
    np.testing.assert_allclose([r[n][0] for n in b.BW_THETA], [sv[n] for n in b.BW_THETA_START], rtol=1e-12)
    assert np.mean(r["model_used"][r["control_instant"]]) > 0.95  # a warm start has a map at once


def test_steady_map_inverse_reference():
    smi = b.steady_map_inverse
    assert smi(300.0, 0.0, 200.0, 0.0, 0.0) == pytest.approx(1.5)  # affine: the quotient
    assert smi(1000.0, 0.0, 200.0, 0.0, 0.0) == b.V_MAX and smi(-10.0, 0.0, 200.0, 0.0, 0.0) == 0.0
    # F̂_ss(v) = 100 + 200·v − 100·v²: vertex at 1 V (200 N); f_d = 175 N is reached at 0.5 and 1.5 V
    assert smi(175.0, 100.0, 200.0, -200.0, 0.0) == pytest.approx(0.5)
    assert smi(250.0, 100.0, 200.0, -200.0, 0.0) == pytest.approx(1.0)  # above the vertex: the vertex
    assert smi(50.0, 100.0, 200.0, -200.0, 0.0) == pytest.approx(1 + math.sqrt(1.5))  # the root in range
    assert smi(40.0, 100.0, 200.0, -200.0, 0.0) == b.V_MAX  # not reached: the nearer end
    # no sensitivity: Dyke's rule on the fitted force
    assert smi(500.0, 20.0, 0.0, 0.0, 100.0) == b.V_MAX and smi(50.0, 20.0, 0.0, 0.0, 100.0) == 0.0
    assert smi(-500.0, 20.0, 0.0, 0.0, 100.0) == 0.0 and smi(-500.0, 20.0, 0.0, 0.0, -100.0) == b.V_MAX
    assert b.map_has_sensitivity(100.0, 0.0, 1.0, 0.0) and not b.map_has_sensitivity(100.0, 0.0, 1e-5, 0.0)
    # the range counts the vertex: a map that returns to its start value at v_max still moves
    assert b.steady_map_range(0.0, 2.25, -2.0, 2.25) == pytest.approx(2.25 ** 2 / 4)


def test_inverse_voltage_guard_and_sign():
    iv = b.inverse_voltage
    assert iv(100.0, 20.0, 40.0) == pytest.approx(2.0)
    assert iv(-100.0, -20.0, -40.0) == pytest.approx(2.0)  # negative sensitivity (ẑ < 0)
    assert iv(100.0, 20.0, -40.0) == 0.0  # the model says more voltage pushes the other way
    assert iv(1000.0, 20.0, 40.0) == b.V_MAX
    assert iv(100.0, 20.0, 0.0) is None and iv(100.0, 20.0, 1e-6) is None  # no sensitivity


def test_damper_reduces_first_story_drift(building_run):
    _, _, res = building_run
    p = res["cases"]
    d1 = {case: p[case]["drift"][0] for case in p}
    assert d1["passive-on"] < 0.5 * d1["uncontrolled"]
    assert d1["passive-off"] < d1["uncontrolled"]
    assert d1["passive-on"] < d1["passive-off"]
    assert d1["semi-active"] < d1["passive-off"]
    assert p["uncontrolled"]["damper_force"] == 0.0
    assert 100.0 < p["passive-on"]["damper_force"] < 1500.0
    assert p["passive-on"]["mean_voltage"] == pytest.approx(b.V_MAX)
    assert 0.0 < p["semi-active"]["mean_voltage"] < b.V_MAX
    assert d1["semi-active-bank"] < d1["passive-off"]
    assert d1["semi-active-bw"] < d1["passive-off"]
    for case in p:
        assert all(np.isfinite(p[case]["displacement"] + p[case]["drift"] + p[case]["acceleration"]))


def test_building_outputs_written(building_run):
    _, out, res = building_run
    for name in ("building_peaks", "building_histories", "building_identified", "building_damper"):
        p = out / f"{name}.png"
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 20_000, p
    assert not (out / "building_theta.png").exists()
    md = (out / "building.md").read_text()
    assert "| passive-on |" in md and "Step halving" in md
    assert res["duration_s"] == pytest.approx(DURATION)


def test_report_has_both_semi_active_cases(building_run):
    _, out, res = building_run
    p = res["cases"]
    assert p["semi-active"]["identifier_model"] == 1 and p["semi-active-bank"]["identifier_model"] == 2
    for case in ("semi-active", "semi-active-bank"):
        assert 0.0 < p[case]["rms_F_minus_F_desired_N"] < p[case]["rms_F_desired_N"]
        assert 0.0 < p[case]["identifier_nrmse"] < 1.0
        assert p[case]["model_used_fraction"] > 0.9
    assert p["semi-active-bank"]["identifier_nrmse"] < p["semi-active"]["identifier_nrmse"]
    req = res["bank_requirements"]
    assert req["bank_nrmse"]["value"] == p["semi-active-bank"]["identifier_nrmse"]
    assert req["bank_tracks_better"]["met"] == (p["semi-active-bank"]["rms_F_minus_F_desired_N"]
                                                < p["semi-active"]["rms_F_minus_F_desired_N"])
    md = (out / "building.md").read_text()
    for case in ("semi-active", "semi-active-bank", "passive-on", "clipped-optimal"):
        assert f"| {case} |" in md
    for case in ("semi-active", "semi-active-bank"):
        q = p[case]
        row = next(line for line in md.splitlines() if line.startswith(f"| {case} | ") and ("Eq. 6)" in line or "§7)" in line))
        assert f"{100 * q['identifier_nrmse']:.1f} %" in row and f"{q['rms_F_minus_F_desired_N']:.1f}" in row
    assert "RMS(F − f_d)" in md and "The observer bank's requirements in this loop" in md
    assert [row["smoothing_s"] for row in res["smoothing_scan"]][::2] == [0.0, 0.02, 0.04]
    for case in ("semi-active", "semi-active-bank"):
        assert 0.0 < p[case]["identifier_nrmse_after_1s"] < 1.0
    assert req["bank_nrmse"]["after_1s"] == p["semi-active-bank"]["identifier_nrmse_after_1s"]


def test_report_has_semi_active_bw(building_run):
    """semi-active-bw in the report: its row in the identifier table (Bouc-Wen bank, NRMSE, RMS(F − f_d)),
    its targets measured from the cases, and the robustness table (every run finite; the rows of
    El Centro itself are the cases')."""
    _, out, res = building_run
    p = res["cases"]
    q = p["semi-active-bw"]
    assert q["identifier_model"] == 3 and 0.0 < q["identifier_nrmse"] < 0.5 * p["semi-active-bank"]["identifier_nrmse"]
    assert 0.0 < q["rms_F_minus_F_desired_N"] < q["rms_F_desired_N"] and q["model_used_fraction"] > 0.95
    assert len(q["bw_theta_final"]) == 23 and 1 <= q["bw_selected_final"] <= 6
    assert sum(q["bw_selected_fraction"]) == pytest.approx(1.0, abs=1e-5)
    assert res["lqr"]["semi-active-bw"] == res["lqr"]["semi-active-bank"]
    md = (out / "building.md").read_text()
    row = next(line for line in md.splitlines() if line.startswith("| semi-active-bw | Bouc-Wen bank"))
    assert f"{100 * q['identifier_nrmse']:.1f} %" in row and f"{q['rms_F_minus_F_desired_N']:.1f}" in row
    req = res["bw_requirements"]
    assert req["bw_nrmse"]["value"] == q["identifier_nrmse"]
    assert req["bw_nrmse"]["met"] == (q["identifier_nrmse"] <= 0.10)
    bank = p["semi-active-bank"]
    rel = req["bw_peaks_vs_bank"]["relative_change"]
    assert len(rel) == 10 and rel["acceleration[1]"] == pytest.approx(q["acceleration"][0] / bank["acceleration"][0] - 1,
                                                                     rel=1e-4)
    assert req["bw_peaks_vs_bank"]["met"] == all(r <= 0.03 for r in rel.values())
    rows = res["robustness"]["rows"]
    assert [(r["variant"], r["case"]) for r in rows] == [
        (v, c) for v in ("El Centro (the cases above)", "El Centro ×0.5", "El Centro ×2", "Loma Prieta")
        for c in ("semi-active-bank", "semi-active-bw")]
    for r in rows:
        assert r["finite"] and 0.0 < r["identifier_nrmse"] < 1.0
        if r["reference"]:
            assert r["identifier_nrmse"] == p[r["case"]]["identifier_nrmse"]
    pga = {r["variant"]: r["pga_g"] for r in rows}
    assert pga["El Centro ×2"] == pytest.approx(4 * pga["El Centro ×0.5"], rel=1e-4)
    assert pga["Loma Prieta"] == pytest.approx(pga["El Centro (the cases above)"], rel=1e-4)
    assert req["bw_robustness"]["met"] == all(r["identifier_nrmse"] <= 0.15 for r in rows
                                              if r["case"] == "semi-active-bw" and not r["reference"])
    assert "semi-active-bw's targets" in md and "| Loma Prieta | semi-active-bw |" in md


def test_warm_start_study(building_run):
    """The warm-start / λ study: every variant has both cases, the θ̂(0) = 0 rows are the report's
    cases, the bank's (b)/(c) comparison is per variant, and the best-fixed-θ bound is consistent."""
    _, out, res = building_run
    ws = res["warm_start_study"]
    rows = ws["rows"]
    variants = list(dict.fromkeys(row["variant"] for row in rows))
    assert len(variants) == 5 and len(rows) == 10
    for v in variants:
        assert [row["case"] for row in rows if row["variant"] == v] == ["semi-active", "semi-active-bank"]
    p = res["cases"]
    for row in rows[:2]:
        assert row["identifier_nrmse"] == p[row["case"]]["identifier_nrmse"]
        assert row["rms_F_minus_F_desired_N"] == p[row["case"]]["rms_F_minus_F_desired_N"]
    for v in variants:
        sa, bank = (next(r for r in rows if r["variant"] == v and r["case"] == c) for c in ("semi-active", "semi-active-bank"))
        assert bank["bank_tracks_better"] == (bank["rms_F_minus_F_desired_N"] < sa["rms_F_minus_F_desired_N"])
        worse = [f"{k}[{i + 1}]" for k in ("displacement", "drift", "acceleration")
                 for i, (x, y) in enumerate(zip(bank[k], sa[k])) if x > y]
        assert bank["worse_peaks"] == worse
    # warm starts do start elsewhere: the first variant after the cases differs from them
    assert rows[2]["identifier_nrmse"] != rows[0]["identifier_nrmse"]
    bd = {(r["voltage"], r["window_s"]): r["nrmse"] for r in ws["bank_bound"]}
    for vname in ("command v", "plant's filtered voltage u"):
        assert 0.0 < bd[(vname, 0.5)] <= bd[(vname, None)] < 1.0
    info = ws["info"]
    assert info["prior_file"] == "RSN753_LOMAP_CLS000-hor1.AT2"
    assert info["broadband_rms_x_m"] < 1e-3  # sub-millimetre identification strokes
    md = (out / "building.md").read_text()
    assert "### Warm start" in md and "prior quake" in md and "best constant θ" in md


def _significant_digits(x: float) -> int:
    """Significant digits of the shortest repr of x (what json.dumps writes)."""
    from decimal import Decimal

    return len(Decimal(repr(x)).normalize().as_tuple().digits)


def test_stored_numbers_are_rounded(building_run):
    """building.json holds no more than 6 significant digits (byte-stable across runs and rebuilds)."""
    _, out, res = building_run

    def floats(o):
        if isinstance(o, dict):
            for v in o.values():
                yield from floats(v)
        elif isinstance(o, list):
            for v in o:
                yield from floats(v)
        elif isinstance(o, float):
            yield o

    vals = list(floats(res))
    assert len(vals) > 100
    assert max(_significant_digits(x) for x in vals if x != 0.0) <= 6
    assert json.loads((out / "building.json").read_text()) == res


def test_outputs_are_byte_stable(building_run, fmu_path, tmp_path):
    """A second run of the example (same arguments) writes identical bytes."""
    _, out, _ = building_run
    mod = load_script("examples/building.py")
    again = tmp_path / "again"
    mod.main(["--fmu", str(fmu_path), "--duration", str(DURATION), "--out-dir", str(again), "--quiet",
              "--no-checks", "--no-scan", "--no-robustness"])
    first = json.loads((out / "building.json").read_text())
    second = json.loads((again / "building.json").read_text())
    assert second["cases"] == first["cases"]
    for name in ("building_peaks.png", "building_histories.png", "building_identified.png", "building_damper.png"):
        assert (again / name).read_bytes() == (out / name).read_bytes(), name


def test_opensees_exit_message_is_silenced(tmp_path):
    """OpenSeesPy prints "Process 0 Terminating" from a C exit hook; after ``building.opensees()``
    nothing reaches stderr, while what Python writes to sys.stderr at exit still does."""
    code = ("import atexit, sys; atexit.register(lambda: print('late python message', file=sys.stderr)); "
            "from mrdamper_fmu import building as b; ops = b.opensees(); ops.wipe(); print('ok')")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path,
                       env={"PYTHONPATH": str(ROOT / "python"), "PATH": "/usr/bin:/bin"}, timeout=120)
    assert p.returncode == 0, p.stderr
    assert p.stdout == "ok\n"
    assert "Terminating" not in p.stderr and "Terminating" not in p.stdout
    assert p.stderr == "late python message\n"
    raw = subprocess.run([sys.executable, "-c", "import openseespy.opensees"], capture_output=True, text=True,
                         timeout=120)
    assert "Process 0 Terminating" in raw.stderr  # what is being silenced (if this fails, drop the hook)


def test_committed_building_results_are_a_full_run():
    """docs/building.json (committed, quoted in the README) is the whole record with passing checks."""
    res = json.loads((ROOT / "docs" / "building.json").read_text())
    assert res["duration_s"] == pytest.approx(res["ground_motion"]["record_duration_s"])
    assert all(v["passed"] for v in res["checks"].values())
    p = res["cases"]
    assert p["passive-on"]["drift"][0] < p["uncontrolled"]["drift"][0]
    # semi-active-bw over the whole record: the NRMSE target, and every robustness run finite
    assert p["semi-active-bw"]["identifier_nrmse"] <= 0.10 and res["bw_requirements"]["bw_nrmse"]["met"]
    assert all(r["finite"] for r in res["robustness"]["rows"])
    assert all(r["duration_s"] > 7.9 for r in res["robustness"]["rows"])  # whole records


def test_committed_bw_replay_agrees_with_the_specification():
    """docs/building.json's open-loop replays of recorded runs through the Bouc-Wen bank (and the
    observer bank's NRMSE on the same runs) against what docs/model.md §8 reports for an
    independent implementation of the same algorithm on the same runs: the same number as §8
    prints it (one decimal, in %), and within 0.5 points of its range for the observer bank."""
    res = json.loads((ROOT / "docs" / "building.json").read_text())
    spec = {"semi-active-bank": (8.5, (0.27, 0.29)), "passive-off": (1.7, (0.149, 0.149)),
            "passive-on": (2.2, (0.025, 0.025))}
    rows = {r["case"]: r for r in res["bw_replay"]}
    assert set(rows) == set(spec)
    for case, (bw, (bank_lo, bank_hi)) in spec.items():
        assert round(100 * rows[case]["bw_nrmse"], 1) == bw, (case, rows[case])
        assert bank_lo - 0.005 <= rows[case]["bank_nrmse"] <= bank_hi + 0.005, (case, rows[case])


def test_committed_bw_closed_loop_agrees_with_the_specification():
    """semi-active-bw in docs/building.json against docs/model.md §8's "Closed loop, measured" (an
    independent implementation in this building), each as §8 prints it: online NRMSE 6.5 % (after
    1 s 6.3 %), RMS(F − f_d) 76 N, a1 4.95 m/s², peak damper force 679 N; El Centro ×0.5, ×2 and
    Loma Prieta 7.2 / 7.7 / 13.2 %. And the dead-zone study: with the FMU's default dead zone (which
    the building switches off for model 3) none of those NRMSEs is §8's."""
    res = json.loads((ROOT / "docs" / "building.json").read_text())
    bw = res["cases"]["semi-active-bw"]
    assert res["cases"]["semi-active-bw"]["identifier_model"] == 3
    assert round(100 * bw["identifier_nrmse"], 1) == 6.5 and round(100 * bw["identifier_nrmse_after_1s"], 1) == 6.3
    assert round(bw["rms_F_minus_F_desired_N"]) == 76 and round(bw["acceleration"][0], 2) == 4.95
    assert round(bw["damper_force"]) == 679
    rob = {r["variant"]: r for r in res["robustness"]["rows"] if r["case"] == "semi-active-bw"}
    spec = {"El Centro ×0.5": 7.2, "El Centro ×2": 7.7, "Loma Prieta": 13.2}
    for variant, nrmse in spec.items():
        assert round(100 * rob[variant]["identifier_nrmse"], 1) == nrmse, (variant, rob[variant])
    agreement = res["bw_spec_agreement"]
    assert sum(a["agrees"] for a in agreement) >= 11 and len(agreement) == 12
    dz = res["bw_dead_zone"]
    assert dz["default_excitation_min"] > 0
    default = {r["variant"]: r for r in dz["rows"] if r["excitation_min"] == dz["default_excitation_min"]}
    own = {r["variant"]: r for r in dz["rows"] if r["excitation_min"] == 0}
    assert set(default) == set(own) == {"El Centro (the cases above)", *spec}
    for variant, nrmse in {"El Centro (the cases above)": 6.5, **spec}.items():
        assert default[variant]["dead_zone_samples"] > 0
        assert round(100 * default[variant]["identifier_nrmse"], 1) != nrmse, variant
        assert own[variant]["identifier_nrmse"] == (rob[variant] if variant in rob else bw)["identifier_nrmse"]
    assert round(100 * dz["replay"]["bw_nrmse"], 1) != 8.5 and dz["replay"]["dead_zone_samples"] > 0


def test_building_runs_the_bouc_wen_bank_without_its_dead_zone():
    """identifier_start_values: model 3 with excitation_min = 0 in every building run that selects
    it (the case, and what the caller adds wins), models 1 and 2 at the FMU's defaults."""
    frame = b.ShearFrame()
    assert b.identifier_start_values(1) == {"identifier_model": 1}
    assert b.identifier_start_values(2) == {"identifier_model": 2}
    assert b.identifier_start_values(3) == {"identifier_model": 3, "excitation_min": 0.0}
    assert b.identifier_start_values(3, {"excitation_min": 1.0})["excitation_min"] == 1.0
    assert b.case_kwargs("semi-active-bank", frame)["fmu_start_values"] == {"identifier_model": 2}
    assert b.case_kwargs("semi-active-bw", frame, fmu_start_values={"excitation_min": 2.0})["fmu_start_values"] == {
        "identifier_model": 3, "excitation_min": 2.0, "v_max": b.V_MAX}


def test_dead_zone_count_is_the_rule_of_the_specification(quake, fmu_path):
    """examples/building.py's dead_zone_samples (the samples the default dead zone skips, counted from a
    run's ẋ and û) against tests/bw_reference.py fed the same samples with the default dead zone: the
    same count, on the first 2 s of the semi-active-bank run replayed through model 3."""
    import bw_reference

    mod = _load_building()
    frame = b.ShearFrame()
    run = b.run_building(quake, dt=2.5e-4, duration=2.0, frame=frame, fmu=fmu_path, progress=False,
                         **b.case_kwargs("semi-active-bank", frame))
    rep = b.identify_damper(run["x"], run["xdot"], run["volts"], dt=2.5e-4, fmu=fmu_path,
                            fmu_start_values=b.identifier_start_values(3, {"excitation_min": 1.0}))
    defaults = mr.default_start_values(fmu_path)
    assert defaults["excitation_min"] == 1.0 and defaults["bw_P0"] == 100.0
    counted = mod.dead_zone_samples(rep, defaults)
    ci = np.nonzero(run["control_instant"])[0]
    ci = ci[ci + 1 < len(run["time"])]
    bank = bw_reference.BwBank()
    dead = sum(bank.sample(run["x"][k], run["xdot"][k], run["volts"][k], run["F"][k]).dead_zone for k in ci)
    assert counted == dead and counted > 10


def test_bw_replay_of_a_constant_voltage_run_is_that_run(quake, fmu_path):
    """examples/building.py takes the passive cases' replays from their constant-voltage runs with
    identifier_model = 3: at a constant voltage nothing in the loop depends on the identifier, so
    the Bouc-Wen bank stepped in the building and the same bank replayed on the recorded motion
    (identify_damper, a separate path of calls) see the same samples and give the same NRMSE."""
    mod = _load_building()
    frame = b.ShearFrame()
    kw = b.case_kwargs("passive-on", frame)
    kw["fmu_start_values"] = b.identifier_start_values(3, kw.get("fmu_start_values"))
    run = b.run_building(quake, dt=2.5e-4, duration=1.0, frame=frame, fmu=fmu_path, progress=False, **kw)
    const = [{"case": "passive-on", "identifier_model": 3, "identifier_nrmse": b.identifier_nrmse(run)}]
    paper = b.run_building(quake, dt=2.5e-4, duration=1.0, frame=frame, fmu=fmu_path, progress=False,
                           **b.case_kwargs("passive-on", frame))
    replayed = mod.bw_replay(2.5e-4, fmu_path, {"passive-on": paper}, None)
    assert replayed[0]["how"] == "replayed" and replayed[0]["bank_nrmse"] is None
    assert replayed[0]["bw_nrmse"] == pytest.approx(const[0]["identifier_nrmse"], rel=1e-12)
    assert 0.0 < replayed[0]["bw_nrmse"] < 0.2
    taken = mod.bw_replay(2.5e-4, fmu_path, {"passive-on": paper}, const)
    assert taken[0]["how"] == "the constant-voltage run" and taken[0]["bw_nrmse"] == const[0]["identifier_nrmse"]


# -- docs/ is written only by the documented regeneration ---------------------------------------

BUILDING_DOCS = ("building.json", "building.md", "building_peaks.png", "building_histories.png",
                 "building_identified.png", "building_damper.png")


def _load_building():
    return load_script("examples/building.py")


def _fake_repository(mod, tmp_path, monkeypatch) -> Path:
    """The example pointed at a copy of the repository's docs/ (its ROOT, and the paths made of
    it): whatever it writes, the committed docs/ stay as they are."""
    fake = tmp_path / "repo"
    (fake / "docs").mkdir(parents=True)
    for name in BUILDING_DOCS:
        (fake / "docs" / name).write_bytes((ROOT / "docs" / name).read_bytes())
    monkeypatch.setattr(mod, "ROOT", fake)
    monkeypatch.setattr(mod, "DOCS", fake / "docs", raising=False)
    monkeypatch.setattr(mod, "DEFAULT_OUT", fake / "target" / "building", raising=False)
    return fake


def _snapshot(d: Path) -> dict:
    """The building files of ``d`` (modification time and bytes); other engineers' docs may change."""
    return {name: ((d / name).stat().st_mtime_ns, (d / name).read_bytes()) for name in BUILDING_DOCS}


# a short run with the figures: one passive case, no extra studies (about 2 s)
SHORT = ["--duration", "0.3", "--cases", "passive-on", "--no-checks", "--no-scan", "--no-robustness", "--quiet"]


def test_a_non_default_run_does_not_overwrite_docs(fmu_path, tmp_path, monkeypatch, capsys):
    """`building.py --duration ... --no-checks` used to replace the committed docs/building.* and
    PNGs without a word: now it writes to target/building/ (saying so) or to --out-dir, and
    --out-dir inside docs/ is refused before anything runs."""
    mod = _load_building()
    fake = _fake_repository(mod, tmp_path, monkeypatch)
    docs_before = _snapshot(fake / "docs")
    real_before = _snapshot(ROOT / "docs")

    assert mod.main(["--fmu", str(fmu_path), *SHORT]) == 0
    said = capsys.readouterr().out
    assert "writing to" in said and "--duration" in said and "docs/" in said, said
    written = fake / "target" / "building"
    assert sorted(p.name for p in written.iterdir()) == sorted(BUILDING_DOCS)
    assert json.loads((written / "building.json").read_text())["duration_s"] == pytest.approx(0.3)

    out = tmp_path / "out"
    assert mod.main(["--fmu", str(fmu_path), *SHORT, "--out-dir", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == sorted(BUILDING_DOCS)

    for bad in (["--out-dir", str(fake / "docs")], ["--out-dir", str(fake / "docs" / "sub")],
                ["--json", str(fake / "docs" / "building.json")]):
        with pytest.raises(SystemExit) as e:
            mod.main(["--fmu", str(fmu_path), *SHORT, *bad])
        assert e.value.code == 2
        err = capsys.readouterr().err
        assert "inside docs/" in err and "--duration" in err, err
    assert not (fake / "docs" / "sub").exists()
    assert _snapshot(fake / "docs") == docs_before
    assert _snapshot(ROOT / "docs") == real_before


def test_only_the_default_options_mean_docs():
    """The documented regeneration (README, `building.py --quiet`) still writes docs/; each other
    option that changes the results does not."""
    mod = _load_building()
    ap = mod.parser()
    for args in ([], ["--quiet"], ["--fmu", "other/MRDamper.fmu", "--quiet"]):
        assert mod.output_dir(ap, ap.parse_args(args)) == mod.DOCS == ROOT / "docs", args
    for args in (["--duration", "1"], ["--no-checks"], ["--no-scan"], ["--no-robustness"], ["--no-figures"],
                 ["--cases", "passive-on"], ["--amplitude", "2"], ["--dt", "0.0005"], ["--v-max", "2"],
                 ["--component", "270"], ["--time-scale", "1"], ["--json", "/tmp/b.json"]):
        assert mod.output_dir(ap, ap.parse_args(args)) == ROOT / "target" / "building", args
    assert mod.output_dir(ap, ap.parse_args(["--duration", "1", "--out-dir", "/tmp/b"])) == Path("/tmp/b")
    assert mod.output_dir(ap, ap.parse_args(["--out-dir", str(ROOT / "docs")])) == ROOT / "docs"


def test_readme_building_numbers_are_the_committed_ones():
    """The README's building paragraph quotes docs/building.json: the identifiers' online NRMSEs, the
    robustness range, the replays, the dead-zone comparison and semi-active-bw's peaks."""
    text = " ".join((ROOT / "README.md").read_text().split())
    res = json.loads((ROOT / "docs" / "building.json").read_text())
    cases = res["cases"]
    bw, bank = cases["semi-active-bw"], cases["semi-active-bank"]
    pct = lambda x: f"{100 * x:.1f} %"  # noqa: E731
    rob = [r["identifier_nrmse"] for r in res["robustness"]["rows"] if r["case"] == "semi-active-bw" and not r["reference"]]
    replay = {r["case"]: r["bw_nrmse"] for r in res["bw_replay"]}
    default = {r["variant"]: r["identifier_nrmse"] for r in res["bw_dead_zone"]["rows"] if r["excitation_min"] > 0}
    expected = [
        f"the paper's identifier is {100 * cases['semi-active']['identifier_nrmse']:.0f} % off and the §7 bank "
        f"{pct(bank['identifier_nrmse'])}; the Bouc-Wen bank is {pct(bw['identifier_nrmse'])} off "
        f"({pct(bw['identifier_nrmse_after_1s'])} after the first second), and "
        f"{100 * min(rob):.1f}-{pct(max(rob))} on El Centro",
        f"it is {pct(replay['semi-active-bank'])} (semi-active-bank), {pct(replay['passive-off'])} (passive-off) and "
        f"{pct(replay['passive-on'])} (passive-on)",
        f"With the FMU's default (1) the El Centro NRMSE is {pct(default['El Centro (the cases above)'])} and the "
        f"×0.5 run's {pct(default['El Centro ×0.5'])} (Loma Prieta the other way: {pct(default['Loma Prieta'])} "
        f"against {pct(next(r['identifier_nrmse'] for r in res['robustness']['rows'] if r['variant'] == 'Loma Prieta' and r['case'] == 'semi-active-bw'))})",
        f"({bw['acceleration'][0]:.2f} against {bank['acceleration'][0]:.2f} m/s² for `semi-active-bank`) and the "
        f"peak damper force ({bw['damper_force']:.0f} against {bank['damper_force']:.0f} N)",
        f"the second-floor acceleration, {bw['acceleration'][1]:.2f} against {bank['acceleration'][1]:.2f} m/s², "
        f"{100 * (bw['acceleration'][1] / bank['acceleration'][1] - 1):+.1f} %)",
    ]
    for phrase in expected:
        assert phrase in text, phrase
    assert res["bw_requirements"]["bw_peaks_vs_bank"]["met"]  # "no peak is more than 3 % above"
