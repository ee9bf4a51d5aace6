"""examples/paper.py and examples/run_paper_exp1.py: the paper's experiments and the broadband
scenario through the packaged FMU, both presets and all three identifier models (the paper's LuGre
identifier, the observer bank of docs/model.md §7 and the Bouc-Wen bank of docs/model.md §8). Their
NRMSE and θ̂ must equal the Rust core's (the CLI's) for the same runs, the banks' numbers must be
those docs/model.md §7 and §8 quote for independent implementations, what they recover must be the
plant's sliding values, the figures must be written and the generated files must be the same bytes
run to run."""

from __future__ import annotations

import json
import math
import re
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

VOLTS = ("0.75", "1.5", "2.25")
RVOLTS = ("0", "1", "2.25")
IDENTIFIERS = ("paper", "bank", "bw")
THETA_KEY = {"paper": "theta", "bank": "bank_theta", "bw": "bw_theta"}
THETA_LENGTH = {"paper": 4, "bank": 20, "bw": 23}
PER_PRESET_FIGURES = ("fig2_force", "fig3_theta", "fig3_bank_recovered", "fig3_bw_recovered", "fig4_exp2_force",
                      "fig5_force_displacement", "fig6_force_velocity")
COMMON_FIGURES = ("paper_recovered.png", "paper_broadband.png", "paper_overview.png")


def _load_example(name: str):
    return load_script(f"examples/{name}.py")


@pytest.fixture(scope="module")
def paper_run(fmu_path, cli_path, tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    paper = _load_example("paper")
    rc = paper.main(["--fmu", str(fmu_path), "--cli", str(cli_path), "--out-dir", str(out), "--quiet"])
    assert rc == 0
    return out, json.loads((out / "results.json").read_text())


def _cli_summary(cli_path, scenario, preset, identifier="paper"):
    done = subprocess.run([str(cli_path), "simulate", "--scenario", scenario, "--preset", preset,
                           "--identifier", identifier], capture_output=True, text=True, check=True)
    return done.stdout


def _percent_after(text, marker):
    return float(text.split(marker)[1].split("%")[0])


def _nrmse_all(r):
    return [r["exp1"]["nrmse"], *(r["exp2"]["nrmse"][v] for v in VOLTS), r["broadband"]["nrmse"]]


# ---------------------------------------------------------------------------------------------
# the FMU against the core


@pytest.mark.parametrize("identifier", IDENTIFIERS)
@pytest.mark.parametrize("preset", mr.PRESET_NAMES)
def test_paper_nrmse_matches_core(paper_run, cli_path, preset, identifier):
    """The FMU's NRMSE (exp. 1, exp. 2 frozen, broadband) = the core's from its CSVs (same runs; the
    JSON holds 7 significant digits); = the CLI summary's own accumulation to its rounding (3
    decimals of a percent). θ̂ at the end of exp. 1 = the core's."""
    _, res = paper_run
    r = res["presets"][preset][identifier]
    core = r["core"]
    np.testing.assert_allclose(_nrmse_all(r), _nrmse_all(core), rtol=2e-7, atol=0)
    key = THETA_KEY[identifier]
    assert len(r["exp1"][key]) == THETA_LENGTH[identifier]
    np.testing.assert_allclose(r["exp1"][key], core["exp1"][key], rtol=2e-7,
                               atol=2e-7 * max(abs(x) for x in core["exp1"][key]))
    assert r["agreement"]["nrmse_abs"] <= 1e-9 and r["agreement"]["theta_rel"] <= 1e-9
    s1 = _cli_summary(cli_path, "paper-exp1", preset, identifier)
    assert 100 * r["exp1"]["nrmse"] == pytest.approx(_percent_after(s1, "force NRMSE over 6-36 s:"), abs=6e-4)
    s2 = _cli_summary(cli_path, "paper-exp2", preset, identifier)
    for v in VOLTS:
        assert 100 * r["exp2"]["nrmse"][v] == pytest.approx(_percent_after(s2, f"force NRMSE at {v} V:"), abs=6e-4)
    s3 = _cli_summary(cli_path, "broadband", preset, identifier)
    assert 100 * r["broadband"]["nrmse"] == pytest.approx(_percent_after(s3, "force NRMSE over 5-20 s:"), abs=6e-4)
    if identifier in ("bank", "bw"):
        # The core's own recovered quantities (Rust) against the Python formulas applied to the
        # FMU's final θ: "F_y = a / b / c N and c = d / e / f N s/m ..., k = g N/m, f0 = h N".
        for summary, scen in ((s1, "exp1"), (s3, "broadband")):
            m = re.search(r"F_y = (\S+) / (\S+) / (\S+) N and c = (\S+) / (\S+) / (\S+) N s/m at "
                          r"0 / 1 / 2.25 V, k = (\S+) N/m, f0 = (\S+) N", summary)
            assert m, summary
            got = [float(x) for x in m.groups()]
            rec = r[scen]["recovered"]
            mine = [*(rec["yield_force"][v] for v in RVOLTS), *(rec["post_yield_damping"][v] for v in RVOLTS),
                    rec["stiffness"], rec["force_offset"]]
            np.testing.assert_allclose(mine[:7], got[:7], atol=0.051, rtol=0)
            assert mine[7] == pytest.approx(got[7], abs=0.0051)


def test_recovered_formulas_match_the_fmu_outputs(fmu_path):
    """mr.bank_recovered / mr.bw_recovered / mr.paper_recovered (Python, docs/model.md §7, §8 and the
    sliding limits of Eq. 6) at the last sample's voltage (û for the Bouc-Wen bank) = the FMU's
    outputs yield_force and post_yield_damping (Rust); k and f0 = stiffness_hat and force_offset."""
    for identifier in IDENTIFIERS:
        res = mr.run_paper_exp1("spencer1997", duration=3.0, fmu=fmu_path, progress=False, identifier=identifier)
        # the row at t carries the sample at t − Ts, whose voltage is the u_hat read at t − Ts
        v_sample = float(res["u_hat"][-2])
        if identifier != "bw":
            assert v_sample == float(res["v"][-2])
        rec = mr.recovered(res, v_sample, identifier)
        scale = max(abs(float(res["yield_force"][-1])), 1.0)
        assert float(rec["yield_force"]) == pytest.approx(float(res["yield_force"][-1]), rel=1e-9, abs=1e-9 * scale)
        assert float(rec["post_yield_damping"]) == pytest.approx(float(res["post_yield_damping"][-1]), rel=1e-9)
        assert float(rec["stiffness"]) == pytest.approx(float(res["stiffness_hat"][-1]), rel=1e-12, abs=1e-12)
        assert float(rec["force_offset"]) == pytest.approx(float(res["force_offset"][-1]), rel=1e-12, abs=1e-12)
        if identifier in ("bank", "bw"):
            assert abs(float(rec["stiffness"])) > 100  # the bank did run: a real stiffness estimate
            assert all(res[t][-1] == 0.0 for t in mr.THETA)  # and the paper's identifier did not
        else:
            assert all(res[t][-1] == 0.0 for t in mr.BANK_THETA)
        other = mr.BANK_THETA if identifier == "bw" else mr.BW_THETA
        assert all(res[t][-1] == 0.0 for t in other)


# ---------------------------------------------------------------------------------------------
# the numbers


def test_paper_numbers_are_in_the_expected_basin(paper_run):
    """The paper's identifier is bimodal (docs/model.md §3): the good basin gives ~2.3 % (alvarez2002)
    and ~12 % (spencer1997); a bad basin gives ~20 %. Recovered parameters are finite and σ0 > 0."""
    _, res = paper_run
    a, s = res["presets"]["alvarez2002"]["paper"], res["presets"]["spencer1997"]["paper"]
    assert 0.015 < a["exp1"]["nrmse"] < 0.03
    assert 0.10 < s["exp1"]["nrmse"] < 0.14
    for r in (a, s):
        e = r["exp1"]
        assert all(np.isfinite([e["sigma0"], e["sigma1"], e["a0"], e["a1"]]))
        assert e["sigma0"] == pytest.approx(e["theta"][0], rel=1e-6)  # σ0 = θ1
        # σ1 = θ4 − σ2 (both rounded to 7 significant digits in the JSON)
        assert e["sigma1"] == pytest.approx(e["theta"][3] - 2060.0, abs=1e-6 * abs(e["theta"][3]))
        v = [r["exp2"]["nrmse"][k] for k in VOLTS]
        assert all(0 < x < 0.25 for x in v)


def test_bank_numbers_are_those_of_the_independent_implementation(paper_run):
    """docs/model.md §7 quotes, for an independent implementation of exactly this algorithm with the
    FMU's held-input semantics, 0.83 % (alvarez2002) and 1.42 % (spencer1997) on experiment 1, and
    12-16 % for spencer1997's experiment 2 with θ̂ frozen. The bank must also beat the paper's
    identifier on experiment 1 and on the broadband scenario (docs/model.md §7: a richer model)."""
    _, res = paper_run
    a, s = (res["presets"][p]["bank"] for p in ("alvarez2002", "spencer1997"))
    assert 0.005 < a["exp1"]["nrmse"] <= 0.009
    assert 0.010 < s["exp1"]["nrmse"] <= 0.016
    assert all(0 < s["exp2"]["nrmse"][v] <= 0.16 for v in VOLTS)
    for p in mr.PRESET_NAMES:
        bank, paper = res["presets"][p]["bank"], res["presets"][p]["paper"]
        assert bank["exp1"]["nrmse"] < paper["exp1"]["nrmse"], p
        assert bank["broadband"]["nrmse"] < paper["broadband"]["nrmse"], p
        assert 0 < bank["broadband"]["nrmse"] < 0.25 and 0 < paper["broadband"]["nrmse"] < 0.5


def test_bw_numbers_are_those_of_the_independent_implementation(paper_run):
    """docs/model.md §8 quotes, for an independent implementation fed with the FMU's plant force,
    0.29 % (alvarez2002) and 0.54 % (spencer1997) on experiment 1 and 0.86 % / 1.35 % on the
    broadband scenario; the Bouc-Wen bank must beat the §7 bank on every run, and select ρ =
    3.0-3.5e-5 for spencer1997 (1/c1(u) = 3.53-3.45e-5) and 1.5-2.0e-5 for alvarez2002."""
    _, res = paper_run
    a, s = (res["presets"][p]["bw"] for p in ("alvarez2002", "spencer1997"))
    assert 0.0020 < a["exp1"]["nrmse"] <= 0.0035 and 0.0045 < s["exp1"]["nrmse"] <= 0.0065
    assert 0 < a["broadband"]["nrmse"] <= 0.010 and 0 < s["broadband"]["nrmse"] <= 0.015
    assert 1.5e-5 <= a["exp1"]["bw_rho"] <= 2.0e-5 and 3.0e-5 <= s["exp1"]["bw_rho"] <= 3.5e-5
    for p in mr.PRESET_NAMES:
        bw, bank = res["presets"][p]["bw"], res["presets"][p]["bank"]
        assert all(x < y for x, y in zip(_nrmse_all(bw), _nrmse_all(bank))), p
        share = bw["exp1"]["bw_selected_share"]
        assert len(share) == 6 and abs(sum(share) - 1.0) < 1e-6 and max(share) > 0.9, share


def _sliding_reference(preset: str, v: float) -> dict:
    """The plant's high-velocity sliding values, written out here from Eqs. 1a-1c (not the
    package's plant_sliding): z saturated at z_b = (A/(γ+β))^(1/n), so ż = 0, and y slow:
    F = c1·ẏ + k1(x − x0), ẏ = (α z + c0 ẋ + k0 (x − y))/(c0 + c1)."""
    p = mr.PRESETS[preset]
    c0 = p["c0a"] + p["c0b"] * v
    c1 = p["c1a"] + p["c1b"] * v
    alpha = p["alpha_a"] + p["alpha_b"] * v
    z_b = (p["A"] / (p["gamma"] + p["beta"])) ** (1 / p["n"])
    share = c1 / (c0 + c1)
    return {"F_y": share * alpha * z_b, "c": share * c0, "k": share * p["k0"] + p["k1"],
            "f0": -p["k1"] * p["x0"]}


def test_sliding_reference_is_the_one_quoted_in_the_spec():
    """docs/model.md §7 quotes 84 / 495 / 998 N and 1955 / 2257 / 2626 N·s/m for spencer1997 at 0 / 1 /
    2.25 V, k ≈ 4870 N/m and f0 = −71.5 N: the reference above and the package's agree with it."""
    ref = [_sliding_reference("spencer1997", v) for v in (0.0, 1.0, 2.25)]
    np.testing.assert_allclose([r["F_y"] for r in ref], [84, 495, 998], atol=0.7)
    np.testing.assert_allclose([r["c"] for r in ref], [1955, 2257, 2626], atol=0.7)
    assert ref[0]["k"] == pytest.approx(4870, abs=5) and ref[0]["f0"] == pytest.approx(-71.5, abs=0.01)
    pkg = mr.plant_sliding("spencer1997", [0.0, 1.0, 2.25])
    np.testing.assert_allclose(pkg["yield_force"], [r["F_y"] for r in ref], rtol=1e-12)
    np.testing.assert_allclose(pkg["post_yield_damping"], [r["c"] for r in ref], rtol=1e-12)
    np.testing.assert_allclose(pkg["stiffness"], [r["k"] for r in ref], rtol=1e-12)


@pytest.mark.parametrize("identifier", ["bank", "bw"])
@pytest.mark.parametrize("preset", mr.PRESET_NAMES)
def test_bank_recovers_the_plant_sliding_values(paper_run, preset, identifier):
    """What the banks recover at the end of experiment 1 is the plant: F_y and c at 0, 1, 2.25 V
    within 10 % of the sliding values (or 5 N for the tiny 33 N yield force of alvarez2002 at 0 V,
    1 % of its 1 V value); k within 15 % of r·k0 + k1 (that reference neglects the motion of y:
    docs/model.md §7's independent implementation is 11 % off too); f0 within 5 N of −k1·x0. The JSON's
    plant values are this reference. (The Bouc-Wen bank: within 5 % and 1 N on spencer1997,
    tests/test_fmu_bw.py.)"""
    _, res = paper_run
    r = res["presets"][preset]
    rec = r[identifier]["exp1"]["recovered"]
    for v in RVOLTS:
        ref = _sliding_reference(preset, float(v))
        assert rec["yield_force"][v] == pytest.approx(ref["F_y"], abs=max(0.10 * ref["F_y"], 5.0)), v
        assert rec["post_yield_damping"][v] == pytest.approx(ref["c"], rel=0.10), v
        assert rec["stiffness"] == pytest.approx(ref["k"], rel=0.15), v
        assert r["plant_sliding"]["yield_force"][v] == pytest.approx(ref["F_y"], rel=1e-6)
        assert r["plant_sliding"]["post_yield_damping"][v] == pytest.approx(ref["c"], rel=1e-6)
        assert r["plant_sliding"]["stiffness"][v] == pytest.approx(ref["k"], rel=1e-6)
    assert rec["force_offset"] == pytest.approx(_sliding_reference(preset, 0.0)["f0"], abs=5.0)
    # The paper's model has no spring or offset term, and a yield force θ̂1·v/κ: 0 at 0 V.
    pr = r["paper"]["exp1"]["recovered"]
    assert "stiffness" not in pr and pr["yield_force"]["0"] == 0.0
    assert pr["yield_force"]["1"] == pytest.approx(_sliding_reference(preset, 1.0)["F_y"], rel=0.25)


# ---------------------------------------------------------------------------------------------
# the helpers


def test_identifier_keyword(fmu_path):
    t = mr.time_grid(0.05, 1e-3)
    x, xdot, v = mr.paper_exp1_inputs(t)
    with pytest.raises(ValueError, match="identifier_model"):
        mr.simulate(t, x, xdot, v, start_values={"identifier_model": 2}, identifier="paper", fmu=fmu_path)
    with pytest.raises(ValueError, match="identifier_model"):
        mr.run_paper_exp1("alvarez2002", duration=0.05, start_values={"identifier_model": 1},
                          identifier="bank", fmu=fmu_path, progress=False)
    with pytest.raises(ValueError, match="unknown identifier"):
        mr.simulate(t, x, xdot, v, identifier="lugre", fmu=fmu_path)
    # agreeing values are fine; identifier="bank" runs the bank (the paper's θ̂ stays 0)
    bank = mr.simulate(t, x, xdot, v, start_values={"identifier_model": 2}, identifier="bank", fmu=fmu_path)
    assert np.all(bank["theta1"] == 0) and np.any(bank["bank_theta_20"] != 0)
    paper = mr.simulate(t, x, xdot, v, identifier="paper", fmu=fmu_path)
    default = mr.simulate(t, x, xdot, v, fmu=fmu_path)
    assert np.array_equal(paper["F_hat"], default["F_hat"]) and np.all(paper["bank_theta_1"] == 0)
    with pytest.raises(ValueError, match="4 .*20 .*23"):
        mr.run_paper_exp2("alvarez2002", [1.0] * 5, fmu=fmu_path)
    # the Bouc-Wen bank: 23 θ's and the ρ they were identified with
    assert mr.identifier_model("bw") == 3 and mr.identifier_model(3) == 3 and mr.IDENTIFIERS["bw"] == 3
    with pytest.raises(ValueError, match="rho"):
        mr.frozen_start_values([1.0] * 23)
    with pytest.raises(ValueError, match="rho"):
        mr.frozen_start_values([1.0] * 20, rho=3e-5)
    with pytest.raises(ValueError):
        mr.run_paper_exp2("alvarez2002", [0.0] * 23, identifier="bank", rho=3e-5, fmu=fmu_path)
    sv = mr.frozen_start_values([float(i) for i in range(23)], identifier="bw", rho=2.5e-5)
    assert sv["identifier_model"] == 3 and sv["identification_enabled"] is False
    assert [sv[f"bw_theta_start_{i + 1}"] for i in range(23)] == [float(i) for i in range(23)]
    assert all(sv[f"bw_rho_{m}"] == 2.5e-5 for m in range(1, 7))
    bw = mr.simulate(t, x, xdot, v, identifier="bw", fmu=fmu_path)
    assert np.all(bw["theta1"] == 0) and np.all(bw["bank_theta_1"] == 0) and np.any(bw["bw_theta_23"] != 0)
    assert bw["bw_selected"][0] == 1 and set(np.unique(bw["bw_selected"])) <= set(range(1, 7))
    assert np.all(paper["bw_selected"] == 0) and np.all(paper["bw_theta_1"] == 0)
    with pytest.raises(ValueError):
        mr.run_paper_exp2("alvarez2002", [0.0] * 20, identifier="paper", fmu=fmu_path)
    with pytest.raises(ValueError):
        mr.run_paper_exp2("alvarez2002", [0.0] * 4, start_values={"identifier_model": 2}, fmu=fmu_path)


def test_exp2_freezes_the_bank(fmu_path):
    """run_paper_exp2 with 20 θ's sets bank_theta_start_* and freezes the bank: its θ̂ stays at
    them (to the rounding of the scaling), and F̂ is the bank's (not 0, not the paper's)."""
    exp1 = mr.run_paper_exp1("spencer1997", duration=2.0, fmu=fmu_path, progress=False, identifier="bank")
    theta = mr.final_bank_theta(exp1)
    assert len(theta) == 20 and any(x != 0 for x in theta)
    exp2 = mr.run_paper_exp2("spencer1997", theta, duration=1.0, fmu=fmu_path, progress=False)
    for i, name in enumerate(mr.BANK_THETA):
        np.testing.assert_allclose(exp2[name], theta[i], rtol=1e-12, atol=1e-12 * max(map(abs, theta)))
    s = mr.sample_aligned(exp2)
    tgt = s["F_plant"]
    assert np.sqrt(np.mean(s["F_error"] ** 2)) < 0.3 * np.sqrt(np.mean(tgt ** 2))
    assert np.all(exp2["theta1"] == 0)


def test_broadband_inputs_are_the_core_scenario(cli_path, tmp_path):
    """mr.broadband_inputs = the core's scenario bit for bit (CLI CSV), and the definition of
    docs/results.md: v = 2.25·frac(⌊t/0.5⌋·(√5 − 1)/2), held 0.5 s, in [0, 2.25); |x| ≤ 2 cm."""
    out = tmp_path / "bb.csv"
    subprocess.run([str(cli_path), "simulate", "--scenario", "broadband", "--quiet", "--out", str(out)],
                   check=True, capture_output=True)
    ref = mr.read_csv(out)
    x, xdot, v = mr.broadband_inputs(ref["time"])
    assert np.array_equal(ref["time"], mr.time_grid(20.0, 1e-3))
    for name, mine in (("x", x), ("xdot", xdot), ("v", v)):
        assert np.array_equal(mine, ref[name]), name
    g = (math.sqrt(5) - 1) / 2
    for k in range(40):
        level = 2.25 * ((k * g) % 1.0)
        seg = (ref["time"] >= 0.5 * k) & (ref["time"] < 0.5 * (k + 1))
        np.testing.assert_allclose(v[seg], level, rtol=0, atol=1e-12)
    assert np.all((v >= 0) & (v < 2.25)) and np.max(np.abs(x)) <= 0.02
    # ẋ is the derivative of x (central differences at 1 ms)
    np.testing.assert_allclose(np.gradient(x, 1e-3)[1:-1], xdot[1:-1], atol=0.002 * np.max(np.abs(xdot)))


# ---------------------------------------------------------------------------------------------
# the generated files


def test_paper_figures_and_tables_written(paper_run):
    out, res = paper_run
    names = [f"paper_{p}_{f}.png" for p in mr.PRESET_NAMES for f in PER_PRESET_FIGURES] + list(COMMON_FIGURES)
    for name in names:
        p = out / name
        assert p.is_file(), p
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 20_000, p
    md = (out / "results.md").read_text()
    for p in mr.PRESET_NAMES:
        for ident in IDENTIFIERS:
            r = res["presets"][p][ident]
            row = f"| {p} | {ident} | FMU | " + " | ".join(f"{100 * x:.3f} %" for x in _nrmse_all(r)) + " |"
            assert row in md, row
            assert f"| {p} | {ident} | core |" in md
            assert f"| {p} | {ident} (exp. 1) |" in md
        assert f"| {p} | plant (sliding) |" in md
    for name in names:
        assert f"]({name})" in md, name  # every figure is linked
    # the broadband scenario is defined in results.md
    for piece in ("0.7, 1.9, 3.1, 4.3, 6.1 Hz", "0, 1.3, 2.9, 4.1, 5.3 rad", "a = 4 mm", "(√5 − 1)/2",
                  "0.5 s", "5-20 s", "20 s"):
        assert piece in md, piece


def _png_chunks(data: bytes) -> list[tuple[bytes, bytes]]:
    """(type, data) of every chunk of a PNG."""
    chunks, i = [], 8
    while i < len(data):
        n = int.from_bytes(data[i:i + 4], "big")
        chunks.append((data[i + 4:i + 8], data[i + 8:i + 8 + n]))
        i += 12 + n
    return chunks


def test_generated_files_are_byte_stable(paper_run, fmu_path, cli_path, tmp_path):
    """The PNGs have no time or version chunk, results.md is a pure function of results.json (its
    rounded numbers), and a second run gives the same bytes for every figure it writes."""
    out, res = paper_run
    pngs = sorted(out.glob("paper_*.png"))
    assert len(pngs) == 2 * len(PER_PRESET_FIGURES) + len(COMMON_FIGURES)
    for png in pngs:
        chunks = _png_chunks(png.read_bytes())
        assert chunks[-1][0] == b"IEND", png
        assert b"tIME" not in [c for c, _ in chunks], png
        text = b" ".join(d for c, d in chunks if c in (b"tEXt", b"iTXt", b"zTXt"))
        assert b"Software" not in text and b"Creation" not in text and b"matplotlib" not in text, (png, text)
    paper = _load_example("paper")
    assert paper.markdown(res) == (out / "results.md").read_text()
    assert paper.rounded(res) == res  # already rounded: rounding again changes nothing
    again = tmp_path / "again"
    rc = paper.main(["--fmu", str(fmu_path), "--cli", str(cli_path), "--presets", "alvarez2002",
                     "--out-dir", str(again), "--quiet"])
    assert rc == 0
    for f in PER_PRESET_FIGURES:
        name = f"paper_alvarez2002_{f}.png"
        assert (again / name).read_bytes() == (out / name).read_bytes(), name
    j2 = json.loads((again / "results.json").read_text())
    for ident in IDENTIFIERS:
        a, b = j2["presets"]["alvarez2002"][ident], res["presets"]["alvarez2002"][ident]
        assert a == b, ident


def test_committed_docs_match_a_fresh_run(paper_run):
    """docs/results.json (committed, shown in the README) holds the numbers a fresh run gives (to
    1e-4 in NRMSE and 1e-3 in θ̂ and the recovered quantities: integrator-tolerance changes of the
    core pass, a stale table or a different identifier basin does not; regenerate with
    `python examples/paper.py`)."""
    committed = json.loads((ROOT / "docs" / "results.json").read_text())
    _, fresh = paper_run
    for preset in mr.PRESET_NAMES:
        for ident in IDENTIFIERS:
            c, f = committed["presets"][preset][ident], fresh["presets"][preset][ident]
            np.testing.assert_allclose(_nrmse_all(c), _nrmse_all(f), rtol=0, atol=1e-4, err_msg=f"{preset} {ident}")
            key = THETA_KEY[ident]
            np.testing.assert_allclose(c["exp1"][key], f["exp1"][key], rtol=1e-3,
                                       atol=1e-3 * max(abs(x) for x in f["exp1"][key]))
            for q in ("yield_force", "post_yield_damping"):
                for v in RVOLTS:
                    assert c["exp1"]["recovered"][q][v] == pytest.approx(f["exp1"]["recovered"][q][v], rel=1e-3, abs=0.1)
    assert (ROOT / "docs" / "results.md").read_text() == _load_example("paper").markdown(committed)


def test_run_paper_exp1_prints_every_identifier(fmu_path, paper_run, capsys):
    """examples/run_paper_exp1.py (scripts/paper) prints, per preset, the paper model's θ̂ lines and
    the banks' NRMSE and recovered F_y, c, k, f0 (and the Bouc-Wen bank's ρ): the same numbers as
    examples/paper.py."""
    _, res = paper_run
    example = _load_example("run_paper_exp1")
    assert example.main(["--fmu", str(fmu_path), "--preset", "spencer1997"]) == 0
    text = capsys.readouterr().out
    r = res["presets"]["spencer1997"]
    assert "theta_hat = [" in text and "sigma0 = " in text
    assert text.count("force NRMSE over 6-36 s:") == 3
    for ident in IDENTIFIERS:
        assert f"force NRMSE over 6-36 s: {100 * r[ident]['exp1']['nrmse']:.3f} %" in text, ident
    for ident in ("bank", "bw"):
        rec = r[ident]["exp1"]["recovered"]
        assert "F_y = " + " / ".join(f"{rec['yield_force'][v]:.1f}" for v in RVOLTS) + " N" in text
        assert "c   = " + " / ".join(f"{rec['post_yield_damping'][v]:.1f}" for v in RVOLTS) + " N s/m" in text
        assert f"k   = {rec['stiffness']:.1f} N/m" in text and f"f0 = {rec['force_offset']:.2f} N" in text
    assert f"reported model rho = {r['bw']['exp1']['bw_rho']:g} m/(N s)" in text


# -- scripts/paper checks its arguments before the set-up and the builds ------------------------


def _script_tree(tmp_path) -> Path:
    """A copy of scripts/paper with the two files it reads its choices from, and a scripts/setup
    that only records that it was reached: the script can run here without setting up or building
    anything, whatever it does (before the argument check, it went straight to the set-up)."""
    for rel in ("scripts/paper", "python/mrdamper_fmu/presets.py", "examples/run_paper_exp1.py"):
        dst = tmp_path / rel
        dst.parent.mkdir(parents=True, exist_ok=True)
        dst.write_bytes((ROOT / rel).read_bytes())
        dst.chmod(0o755)
    setup = tmp_path / "scripts" / "setup"
    setup.write_text('#!/usr/bin/env bash\necho "setup reached: $*" >> "$(dirname "$0")/setup.log"\nexit 42\n')
    setup.chmod(0o755)
    return tmp_path


def _run_script(tree: Path, *args) -> tuple[subprocess.CompletedProcess, str]:
    done = subprocess.run([str(tree / "scripts" / "paper"), *args], capture_output=True, text=True, timeout=60)
    log = tree / "scripts" / "setup.log"
    return done, log.read_text() if log.exists() else ""


@pytest.mark.parametrize("args, culprit", [
    (["--preset", "foo"], "argument --preset: invalid choice: 'foo'"),
    (["--identifier", "lugre"], "argument --identifier: invalid choice: 'lugre'"),
    (["--preset", "spencer1997", "--csv", "target/exp1.csv"], "--csv needs a single --preset and a single --identifier"),
    (["--no-such-option"], "unrecognized arguments: --no-such-option"),
])
def test_scripts_paper_refuses_bad_arguments_before_setting_up(tmp_path, args, culprit):
    tree = _script_tree(tmp_path)
    done, setup = _run_script(tree, *args)
    assert done.returncode == 2, (done.returncode, done.stdout, done.stderr)
    assert setup == "", "scripts/setup ran before the arguments were checked"
    assert done.stdout == ""
    lines = done.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("scripts/paper: error: ") and culprit in lines[0], done.stderr


def test_scripts_paper_accepts_run_paper_exp1s_arguments(tmp_path):
    """Valid arguments (every preset and identifier run_paper_exp1.py knows) pass the check and
    the script goes on to the set-up (here the stub, which stops it); --help stops before it."""
    tree = _script_tree(tmp_path)
    for args in ([], ["--preset", "alvarez2002", "--identifier", "bw"], ["--preset=spencer1997"],
                 ["--identifier", "bank", "--preset", "spencer1997", "--csv", "x.csv", "--fmu", "a.fmu"]):
        (tree / "scripts" / "setup.log").unlink(missing_ok=True)
        done, setup = _run_script(tree, *args)
        assert done.returncode == 42 and setup == "setup reached: \n", (args, done.returncode, done.stderr)
        assert "error" not in done.stderr, done.stderr
    (tree / "scripts" / "setup.log").unlink()
    done, setup = _run_script(tree, "--help")
    assert done.returncode == 0 and setup == "" and "--preset" in done.stdout, (done.returncode, done.stderr)


# -- docs/ is written only by the documented regeneration ---------------------------------------


def _paper_docs() -> list[str]:
    return ["results.json", "results.md", *_load_example("paper").figure_names(mr.PRESET_NAMES, IDENTIFIERS)]


def _snapshot(d: Path, names) -> dict:
    return {n: ((d / n).stat().st_mtime_ns, (d / n).read_bytes()) for n in names}


def test_a_non_default_paper_run_does_not_overwrite_docs(fmu_path, tmp_path, monkeypatch, capsys):
    """examples/paper.py with options of its own (one preset, one identifier, no core) wrote its
    partial results.md and figures into docs/: now into target/paper/ (saying so) or --out-dir,
    and --out-dir or --json inside docs/ is refused before anything runs. The example points at a
    copy of docs/ here (its ROOT and the paths made of it), so the committed files stay as they are."""
    paper = _load_example("paper")
    names = _paper_docs()
    fake = tmp_path / "repo"
    (fake / "docs").mkdir(parents=True)
    for n in names:
        (fake / "docs" / n).write_bytes((ROOT / "docs" / n).read_bytes())
    monkeypatch.setattr(paper, "ROOT", fake)
    monkeypatch.setattr(paper, "DOCS", fake / "docs", raising=False)
    monkeypatch.setattr(paper, "DEFAULT_OUT", fake / "target" / "paper", raising=False)
    docs_before, real_before = _snapshot(fake / "docs", names), _snapshot(ROOT / "docs", names)
    short = ["--fmu", str(fmu_path), "--presets", "spencer1997", "--identifiers", "paper", "--no-core", "--quiet"]

    assert paper.main(short) == 0
    said = capsys.readouterr().out
    assert "writing to" in said and "--presets" in said and "--no-core" in said, said
    written = fake / "target" / "paper"
    expected = ["results.json", "results.md", *paper.figure_names(["spencer1997"], ["paper"])]
    assert sorted(p.name for p in written.iterdir()) == sorted(expected)
    assert json.loads((written / "results.json").read_text())["identifiers"] == ["paper"]

    for bad in (["--out-dir", str(fake / "docs")], ["--json", str(fake / "docs" / "results.json")]):
        with pytest.raises(SystemExit) as e:
            paper.main([*short, *bad])
        assert e.value.code == 2
        err = capsys.readouterr().err
        assert "inside docs/" in err and "--presets" in err, err
    assert _snapshot(fake / "docs", names) == docs_before
    assert _snapshot(ROOT / "docs", names) == real_before


def test_only_the_default_paper_options_mean_docs():
    """The documented regeneration (scripts/paper: `paper.py --fmu target/fmu/MRDamper.fmu
    --quiet`) still writes docs/; every option that changes the results does not."""
    paper = _load_example("paper")
    ap = paper.parser()
    for args in ([], ["--fmu", "target/fmu/MRDamper.fmu", "--quiet"], ["--cli", "target/release/mrdamper"],
                 ["--presets", *mr.PRESET_NAMES], ["--step", "0.001"]):
        assert paper.output_dir(ap, ap.parse_args(args)) == paper.DOCS == ROOT / "docs", args
    for args in (["--presets", "spencer1997"], ["--identifiers", "bank"], ["--step", "0.002"], ["--no-core"],
                 ["--no-figures"], ["--json", "/tmp/r.json"]):
        assert paper.output_dir(ap, ap.parse_args(args)) == ROOT / "target" / "paper", args
    assert paper.output_dir(ap, ap.parse_args(["--no-core", "--out-dir", "/tmp/p"])) == Path("/tmp/p")


def test_noise_study_never_writes_docs_but_by_write_docs(cli_path, tmp_path, monkeypatch):
    """docs/noise.* hold the full default study: --out-dir inside docs/, or --write-docs with
    another seed or noise level, are refused before anything runs (docs/ is a stand-in here)."""
    ns = _load_example("noise_study")
    docs = tmp_path / "docs"
    docs.mkdir()
    monkeypatch.setattr(ns, "DOCS", docs)
    for args in (["--out-dir", str(docs)], ["--quick", "--out-dir", str(docs / "x")],
                 ["--write-docs", "--seed", "3"], ["--write-docs", "--noise", "0.05"]):
        with pytest.raises(SystemExit) as e:
            ns.main(["--cli", str(cli_path), "--quiet", *args])
        assert e.value.code == 2, args
    assert list(docs.iterdir()) == []


def test_overview_panel_titles_stand_apart(fmu_path):
    """paper_overview.png (the README's figure): each panel's title is clearly apart from its
    neighbours' (a gap of at least 40 % of a panel's width), not one line running into the next,
    as the one-line exp. 2 titles did (a gap of a third of a panel)."""
    from mrdamper_fmu import plots

    runs = {}
    for preset in mr.PRESET_NAMES:
        runs[preset] = {}
        for ident in IDENTIFIERS:
            e1 = mr.run_paper_exp1(preset, fmu=fmu_path, identifier=ident, progress=False)
            theta = {"paper": mr.final_theta, "bank": mr.final_bank_theta, "bw": mr.final_bw_theta}[ident](e1)
            rho = mr.final_bw_rho(e1) if ident == "bw" else None
            e2 = mr.run_paper_exp2(preset, theta, fmu=fmu_path, identifier=ident, rho=rho, progress=False)
            runs[preset][ident] = {"exp1": e1, "exp2": e2}
    fig = plots.fig_overview(runs)
    fig.set_dpi(100)  # that of plots.save
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    axes = [a for a in fig.axes if a.get_title()]
    assert len(axes) == 2 * (2 + len(IDENTIFIERS))
    rows: dict = {}
    for a in axes:
        rows.setdefault(round(a.get_position().y0, 3), []).append(a)
    for row in rows.values():
        row.sort(key=lambda a: a.get_position().x0)
        for left, right in zip(row, row[1:]):
            gap = right.title.get_window_extent(renderer).x0 - left.title.get_window_extent(renderer).x1
            width = right.get_window_extent(renderer).width
            assert gap >= 0.4 * width, (left.get_title(), right.get_title(), gap, width)
    import matplotlib.pyplot as plt

    plt.close(fig)
