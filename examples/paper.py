#!/usr/bin/env python3
"""Reproduces Alvarez & Jiménez (2002), Section 4, through the packaged MRDamper.fmu (fmpy), with
the paper's LuGre identifier, the observer bank of docs/model.md §7 and the Bouc-Wen bank of
docs/model.md §8 side by side.

For each plant preset (alvarez2002, spencer1997) and identifier (paper, bank, bw):
  experiment 1 (identification): x = 1.15 sin(8.6πt) cm, v = |sin(1.2πt)| V, 36 s, online RLS;
  experiment 2 (validation): θ̂ frozen at the end of experiment 1 (theta*_start for the paper's
  model, bank_theta_start_* for the bank, bw_theta_start_* with every bw_rho_m = the reported ρ
  for the Bouc-Wen bank; identification off), x = 1.5 sin(5πt) cm at 0.75, 1.5, 2.25 V (4 s
  each, one continuous run);
  the broadband scenario (five sines, voltage steps, 20 s, identification on; docs/results.md).
Writes to --out-dir: the figures equivalent to the paper's Figs. 2-6 per preset
(paper_<preset>_fig2_force.png ... fig6_force_velocity.png, all identifiers in each; Fig. 3 as
paper_<preset>_fig3_theta.png for the paper's θ̂, paper_<preset>_fig3_bank_recovered.png for
the bank and paper_<preset>_fig3_bw_recovered.png for the Bouc-Wen bank), paper_recovered.png
(F_y(v), c(v) of each against the plant), paper_broadband.png, paper_overview.png, and the
numbers in results.json and results.md (rounded to 7 significant digits: the files are the same
bytes run to run). When the reference CLI (target/release/mrdamper) is there, the same runs go
through it and its numbers are recorded next to the FMU's (they must agree).

docs/ is written only by the documented regeneration: the default options (--fmu, --cli and
--quiet change nothing in the files). Any other option writes to target/paper/ unless --out-dir
names a directory; --out-dir inside docs/ with such an option is refused.

    python examples/paper.py --fmu target/fmu/MRDamper.fmu --quiet   # the regeneration, into docs/
    python examples/paper.py --presets spencer1997 --identifiers bank bw --no-figures   # target/paper/
"""

from __future__ import annotations

import argparse
import json
import math
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
try:
    import mrdamper_fmu as mr
except ModuleNotFoundError:  # not pip-installed: use the package from the repository
    sys.path.insert(0, str(ROOT / "python"))
    import mrdamper_fmu as mr
from mrdamper_fmu import docs_output

VOLTS = [f"{v:g}" for v in mr.EXP2_VOLTAGES]
RECOVERED_VOLTAGES = (0.0, 1.0, 2.25)
RVOLTS = [f"{v:g}" for v in RECOVERED_VOLTAGES]
SCENARIOS = (("exp1", "paper-exp1"), ("exp2", "paper-exp2"), ("broadband", "broadband"))
SIGNIFICANT = 7
# Term names of the bank's θ (docs/model.md §7 order).
BANK_TERMS = [t for j in range(1, 5) for t in (f"ẑ{j}", f"ẑ{j}·v", f"−|ẋ|·ẑ{j}", f"−|ẋ|·ẑ{j}·v")] + \
    ["ẋ", "ẋ·v", "x", "1"]
BANK_UNITS = [u for _ in range(4) for u in ("N/m", "N/(m·V)", "N·s/m²", "N·s/(m²·V)")] + \
    ["N·s/m", "N·s/(m·V)", "N/m", "N"]
# Term names of the Bouc-Wen bank's θ (docs/model.md §8 order) and their units.
BW_TERMS = [t for j in range(1, 7) for t in (f"w{j}", f"w{j}·û", f"w{j}·û²")] + ["ẋ", "ẋ·û", "ẋ·û²", "x", "1"]
BW_UNITS = [u for _ in range(6) for u in ("N", "N/V", "N/V²")] + ["N·s/m", "N·s/(m·V)", "N·s/(m·V²)", "N/m", "N"]
# results.json's key of each identifier's final θ̂
THETA_KEY = {"paper": "theta", "bank": "bank_theta", "bw": "bw_theta"}


def rounded(obj, sig: int = SIGNIFICANT):
    """Floats rounded to ``sig`` significant digits, recursively (stable JSON text)."""
    if isinstance(obj, float):
        if not math.isfinite(obj):
            return obj
        return float(f"{obj:.{sig}g}") if obj != 0 else 0.0
    if isinstance(obj, dict):
        return {k: rounded(v, sig) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [rounded(v, sig) for v in obj]
    return obj


def recovered_numbers(theta, identifier: str) -> dict:
    """F_y and c at 0, 1, 2.25 V (and k, f0 for the banks) from a final θ̂."""
    if identifier == "bw":
        r = mr.bw_recovered(theta, list(RECOVERED_VOLTAGES))
    elif identifier == "bank":
        r = mr.bank_recovered(theta, list(RECOVERED_VOLTAGES))
    else:
        r = mr.paper_recovered(theta, list(RECOVERED_VOLTAGES))
    out = {"yield_force": dict(zip(RVOLTS, map(float, r["yield_force"]))),
           "post_yield_damping": dict(zip(RVOLTS, map(float, r["post_yield_damping"])))}
    if identifier in ("bank", "bw"):
        out["stiffness"] = float(r["stiffness"][0])
        out["force_offset"] = float(r["force_offset"][0])
    return out


def plant_numbers(preset: str) -> dict:
    p = mr.plant_sliding(preset, list(RECOVERED_VOLTAGES))
    return {"yield_force": dict(zip(RVOLTS, map(float, p["yield_force"]))),
            "post_yield_damping": dict(zip(RVOLTS, map(float, p["post_yield_damping"]))),
            "stiffness": dict(zip(RVOLTS, map(float, p["stiffness"]))),
            "force_offset": float(p["force_offset"][0])}


def final_theta(result, identifier: str) -> list[float]:
    if identifier == "bw":
        return mr.final_bw_theta(result)
    return mr.final_bank_theta(result) if identifier == "bank" else mr.final_theta(result)


def summarize(identifier: str, exp1, exp2, broadband) -> dict:
    """The numbers of one preset × identifier from its three runs (FMU or core CSVs)."""
    theta = final_theta(exp1, identifier)
    e1 = {"nrmse": mr.nrmse_exp1(exp1), THETA_KEY[identifier]: theta}
    if identifier == "paper":
        e1.update({k: float(exp1[k][-1]) for k in ("sigma0", "sigma1", "a0", "a1")})
    if identifier == "bw":
        # ρ of the reported model at the end, and on how many samples of 6-36 s each model was reported
        e1["bw_rho"] = mr.final_bw_rho(exp1)
        ts = mr.sample_times(exp1)
        with np.errstate(invalid="ignore"):
            window = (ts >= mr.run.EXP1_NRMSE_WINDOW[0] - 1e-12) & (ts <= mr.run.EXP1_NRMSE_WINDOW[1] + 1e-12)
        sel = np.asarray(exp1["bw_selected"])[window].astype(int)
        e1["bw_selected_share"] = [float(np.mean(sel == m)) for m in range(1, len(mr.BW_RHOS) + 1)]
    e1["recovered"] = recovered_numbers(theta, identifier)
    bb = {"nrmse": mr.nrmse_broadband(broadband),
          "recovered": recovered_numbers(final_theta(broadband, identifier), identifier)}
    if identifier == "bw":
        bb["bw_rho"] = mr.final_bw_rho(broadband)
    return {"exp1": e1, "exp2": {"nrmse": dict(zip(VOLTS, mr.nrmse_exp2(exp2)))}, "broadband": bb}


def run_fmu(preset: str, identifier: str, step: float, fmu, progress) -> tuple[dict, dict]:
    exp1 = mr.run_paper_exp1(preset, step, fmu=fmu, progress=progress, identifier=identifier)
    rho = mr.final_bw_rho(exp1) if identifier == "bw" else None
    exp2 = mr.run_paper_exp2(preset, final_theta(exp1, identifier), step, fmu=fmu, progress=progress,
                             identifier=identifier, rho=rho)
    bb = mr.run_broadband(preset, step, fmu=fmu, progress=progress, identifier=identifier)
    runs = {"exp1": exp1, "exp2": exp2, "broadband": bb}
    return runs, summarize(identifier, exp1, exp2, bb)


# The columns of the CLI's CSVs that ``summarize`` reads (the CSVs have 75)
CORE_COLUMNS = {
    "paper": ["time", "F_hat", "F_error", *mr.THETA, "sigma0", "sigma1", "a0", "a1"],
    "bank": ["time", "F_hat", "F_error", *mr.BANK_THETA],
    "bw": ["time", "F_hat", "F_error", *mr.BW_THETA, "bw_rho", "bw_selected"],
}


class CoreRuns:
    """The same runs through the Rust reference CLI, in a background thread (the CLI is another
    process: it runs while the FMU runs here); ``summary(preset, identifier)`` waits for them."""

    def __init__(self, cli: Path, jobs, step: float, workdir: Path):
        self.cli, self.step, self.workdir = cli, step, workdir
        self.csv: dict = {}
        self.error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, args=(list(jobs),), daemon=True)
        self._thread.start()

    def _run(self, jobs):
        try:
            for preset, ident in jobs:
                for exp, scenario in SCENARIOS:
                    csv = self.workdir / f"{preset}_{ident}_{exp}.csv"
                    cmd = [str(self.cli), "simulate", "--scenario", scenario, "--preset", preset,
                           "--identifier", ident, "--step", repr(self.step), "--quiet", "--out", str(csv)]
                    subprocess.run(cmd, check=True, capture_output=True, text=True)
                    self.csv[(preset, ident, exp)] = csv
        except BaseException as e:  # reported by summary()
            self.error = e

    def summary(self, preset: str, ident: str) -> dict:
        self._thread.join()
        if self.error is not None:
            raise RuntimeError(f"the reference CLI failed: {self.error}") from self.error
        runs = {exp: mr.read_csv(self.csv[(preset, ident, exp)], columns=CORE_COLUMNS[ident]) for exp, _ in SCENARIOS}
        return summarize(ident, runs["exp1"], runs["exp2"], runs["broadband"])


def _all_nrmse(r: dict) -> list[float]:
    return [r["exp1"]["nrmse"], *(r["exp2"]["nrmse"][v] for v in VOLTS), r["broadband"]["nrmse"]]


def agreement(fmu: dict, core: dict) -> dict:
    """Largest differences FMU − core: NRMSE (absolute) and θ̂ (relative to the largest |θ̂|)."""
    d_nrmse = max(abs(a - b) for a, b in zip(_all_nrmse(fmu), _all_nrmse(core)))
    key = next(k for k in THETA_KEY.values() if k in fmu["exp1"])
    th_f, th_c = fmu["exp1"][key], core["exp1"][key]
    scale = max(abs(x) for x in th_c) or 1.0
    d_theta = max(abs(a - b) for a, b in zip(th_f, th_c)) / scale
    return {"nrmse_abs": float(f"{d_nrmse:.2e}"), "theta_rel": float(f"{d_theta:.2e}")}


def write_figures(out: Path, preset: str, runs: dict, core: dict | None) -> list[Path]:
    from mrdamper_fmu import plots

    def per(exp):
        return {ident: r[exp] for ident, r in runs.items()}

    paths = [plots.save(plots.fig_exp1_force(per("exp1"), preset), out / f"paper_{preset}_fig2_force.png")]
    if "paper" in runs:
        ref = core["paper"]["exp1"]["theta"] if core and core.get("paper") else None
        paths.append(plots.save(plots.fig_exp1_theta(runs["paper"]["exp1"], preset, ref),
                                out / f"paper_{preset}_fig3_theta.png"))
    if "bank" in runs:
        paths.append(plots.save(plots.fig_exp1_bank_recovered(runs["bank"]["exp1"], preset),
                                out / f"paper_{preset}_fig3_bank_recovered.png"))
    if "bw" in runs:
        paths.append(plots.save(plots.fig_exp1_bw_recovered(runs["bw"]["exp1"], preset),
                                out / f"paper_{preset}_fig3_bw_recovered.png"))
    paths += [
        plots.save(plots.fig_exp2_force(per("exp2"), preset), out / f"paper_{preset}_fig4_exp2_force.png"),
        plots.save(plots.fig_exp2_force_displacement(per("exp2"), preset), out / f"paper_{preset}_fig5_force_displacement.png"),
        plots.save(plots.fig_exp2_force_velocity(per("exp2"), preset), out / f"paper_{preset}_fig6_force_velocity.png"),
    ]
    return paths


def figure_names(presets, identifiers) -> list[str]:
    names = []
    for p in presets:
        names.append(f"paper_{p}_fig2_force.png")
        if "paper" in identifiers:
            names.append(f"paper_{p}_fig3_theta.png")
        if "bank" in identifiers:
            names.append(f"paper_{p}_fig3_bank_recovered.png")
        if "bw" in identifiers:
            names.append(f"paper_{p}_fig3_bw_recovered.png")
        names += [f"paper_{p}_fig4_exp2_force.png", f"paper_{p}_fig5_force_displacement.png",
                  f"paper_{p}_fig6_force_velocity.png"]
    return names + ["paper_recovered.png", "paper_broadband.png", "paper_overview.png"]


# ---------------------------------------------------------------------------------------------
# results.md

BROADBAND_TEXT = (
    "**The broadband scenario** (beyond the paper; `mrdamper simulate --scenario broadband`, "
    "`mr.run_broadband`, defined once in `src/model/scenario.rs` and mirrored term by term in "
    "`python/mrdamper_fmu/run.py`): experiment 1 drives the damper along one periodic orbit "
    "(one stroke, one frequency, the voltage locked to it); this scenario makes an identified model "
    "fit a range of strokes, speeds and voltages at once, with identification on from θ̂ = 0:\n\n"
    "- displacement x(t) = Σ_k a·sin(2π·f_k·t + φ_k), a = 4 mm, f = 0.7, 1.9, 3.1, 4.3, 6.1 Hz, "
    "φ = 0, 1.3, 2.9, 4.1, 5.3 rad (|x| ≤ 2 cm, |ẋ| ≤ 0.4 m/s), ẋ its exact derivative;\n"
    "- voltage v(t) = 2.25·frac(⌊t/0.5⌋·g) V with g = (√5 − 1)/2: a new level in [0, 2.25) V every "
    "0.5 s that does not follow the motion, equidistributed (the golden-ratio sequence), the same "
    "in any language;\n"
    "- 20 s at the 1 ms communication step; NRMSE of the a-priori prediction over the samples in "
    "5-20 s.\n")


def _fmt(x: float, digits: int = 4) -> str:
    return f"{x:.{digits}g}"


def _with_dev(x: float, ref: float, digits: int = 4) -> str:
    if abs(ref) < 1e-9:
        return f"{x:.{digits}g}"
    return f"{x:.{digits}g} ({100 * (x - ref) / ref:+.1f} %)"


def markdown(results: dict) -> str:
    presets = results["presets"]
    idents = results["identifiers"]
    step = results["step"]
    lines = [
        "# Paper reproduction through MRDamper.fmu: numbers", "",
        "Generated by `python examples/paper.py` (do not edit; numbers rounded to "
        f"{SIGNIFICANT} significant digits in results.json). Alvarez & Jiménez (2002), Section 4, with "
        "three identifier models (FMU parameter `identifier_model`): **paper** = the paper's LuGre "
        "identifier (Eqs. 6-17, docs/model.md §3), **bank** = the observer bank of docs/model.md §7 (four "
        "fixed-rate observers, 20-term regressor), **bw** = the Bouc-Wen bank of docs/model.md §8 (six "
        "models, each with six Bouc-Wen observers driven by ẋ − ρ_m·(F̂ − f̂0) and a 23-term regressor "
        "in the identifier's own filtered voltage û; the model with the smallest recent a-priori error "
        "is reported). Experiment 1: 36 s identification, NRMSE = "
        "RMS(F̂ − F)/RMS(F) of the a-priori prediction over 6-36 s; experiment 2: θ̂ frozen at the end "
        "of experiment 1 (`theta1..4_start`, `bank_theta_start_1..20` for the bank, "
        "`bw_theta_start_1..23` with every `bw_rho_m` = the reported ρ for the Bouc-Wen bank; "
        "identification off), NRMSE per voltage over each 4 s segment without its first "
        f"{mr.run.EXP2_SETTLE:g} s; broadband: see below. Communication step {step:g} s. `core` = the "
        "same run through the Rust reference CLI (`mrdamper simulate --identifier paper|bank|bw`).", "",
        "## Force NRMSE", "",
        "| preset | identifier | run | exp. 1 (6-36 s) | exp. 2 @ 0.75 V | exp. 2 @ 1.5 V | exp. 2 @ 2.25 V | broadband (5-20 s) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for p, per in presets.items():
        for ident in idents:
            r = per[ident]
            for who, rr in (("FMU", r), ("core", r.get("core"))):
                if rr is None:
                    continue
                cells = [f"{100 * x:.3f} %" for x in _all_nrmse(rr)]
                lines.append(f"| {p} | {ident} | {who} | " + " | ".join(cells) + " |")
    agree = [r["agreement"] for per in presets.values() for r in (per[i] for i in idents) if "agreement" in r]
    if agree:
        lines += ["", "The FMU and the core give the same numbers: largest |NRMSE(FMU) − NRMSE(core)| = "
                  f"{max(a['nrmse_abs'] for a in agree):.2e} (absolute), largest θ̂ difference "
                  f"{max(a['theta_rel'] for a in agree):.2e} (relative to the largest |θ̂|), over all "
                  "presets, identifiers and runs."]
    else:
        lines += ["", "(The reference CLI was not run: no `core` rows.)"]

    lines += ["", "## What the identified models say about the damper", "",
              "Recovered from θ̂ at the end of experiment 1 (and, for comparison, at the end of the "
              "broadband run): yield force F_y(v) and post-yield damping c(v), and for the banks the "
              "stiffness k and the force offset f0 (docs/model.md §7: F_y(v) = Σ_j (θ_zj + θ_zvj·v)/κ_j, "
              "c(v) = θ_xd + θ_xdv·v − Σ_j (θ_azj + θ_azvj·v)/κ_j, k = θ_x, f0 = θ_1; for the Bouc-Wen "
              "bank, docs/model.md §8, of the reported model, its observers saturated (w_j → ±1) and "
              "û = v: F_y(v) = Σ_j (θ_{j,1} + θ_{j,û}·v + θ_{j,û²}·v²), c(v) = θ_ẋ + θ_ẋû·v + θ_ẋû²·v², "
              "k = θ_x, f0 = θ_1). For the paper's "
              "model, the steady-sliding limits of Eq. 6: F_y = θ̂1·v/κ(v), c = θ̂4 − (θ̂2 + θ̂3·v)/κ(v), "
              "κ(v) = max((θ̂2 + θ̂3·v)/σ̂1, κ_min), σ̂1 = max(θ̂4 − σ2, σ1_min) with σ2 = 2060 N·s/m, "
              "σ1_min = 100 N·s/m, κ_min = 4000 1/m (no stiffness or offset term). **plant** = the Spencer "
              "model's high-velocity sliding values (Eqs. 1a-1c with z saturated at z_b = (A/(γ+β))^(1/n), "
              "x − y ≈ x): F_y = r·α(v)·z_b, c = c0(v)·c1(v)/(c0(v) + c1(v)), k = r·k0 + k1, f0 = −k1·x0, "
              "r = c1/(c0 + c1). In brackets: the deviation from the plant. Experiment 1 only reaches "
              "1 V: its 2.25 V values are an extrapolation. The plant's k is a rough reference: it takes y "
              "as still, but y moves with the hysteretic force (ẏ ≈ (α·z + c0·ẋ)/(c0 + c1) while sliding), "
              "the more so the slower the motion, so a k fitted over the whole motion comes out lower "
              "(by about 11 % on experiment 1, more on the broadband scenario's 0.7 Hz content).", "",
              "| preset | model | F_y @ 0 V [N] | F_y @ 1 V [N] | F_y @ 2.25 V [N] | c @ 0 V [N·s/m] | c @ 1 V [N·s/m] | c @ 2.25 V [N·s/m] | k [N/m] | f0 [N] |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for p, per in presets.items():
        pl = per["plant_sliding"]
        k_ref = pl["stiffness"]
        lines.append(f"| {p} | plant (sliding) | " + " | ".join(_fmt(pl["yield_force"][v]) for v in RVOLTS) + " | " +
                     " | ".join(_fmt(pl["post_yield_damping"][v]) for v in RVOLTS) +
                     f" | {_fmt(k_ref['0'])} / {_fmt(k_ref['1'])} / {_fmt(k_ref['2.25'])} (0/1/2.25 V) | "
                     f"{_fmt(pl['force_offset'])} |")
        for ident in idents:
            for scen, label in (("exp1", "exp. 1"), ("broadband", "broadband")):
                rec = per[ident][scen]["recovered"]
                cells = [_with_dev(rec["yield_force"][v], pl["yield_force"][v]) for v in RVOLTS]
                cells += [_with_dev(rec["post_yield_damping"][v], pl["post_yield_damping"][v]) for v in RVOLTS]
                if "stiffness" in rec:
                    cells += [_with_dev(rec["stiffness"], k_ref["0"]), _fmt(rec["force_offset"])]
                else:
                    cells += ["–", "–"]
                lines.append(f"| {p} | {ident} ({label}) | " + " | ".join(cells) + " |")

    if "paper" in idents:
        lines += ["", "## θ̂ of the paper's identifier at the end of experiment 1", "",
                  "| preset | θ̂1 [N/(m·V)] | θ̂2 [N·s/m²] | θ̂3 [N·s/(m²·V)] | θ̂4 [N·s/m] | σ0 [N/(m·V)] | σ1 [N·s/m] | a0 [V/N] | a1 [1/V] |",
                  "|---|---|---|---|---|---|---|---|---|"]
        for p, per in presets.items():
            e = per["paper"]["exp1"]
            lines.append(f"| {p} | " + " | ".join(f"{x:.6g}" for x in e["theta"]) +
                         f" | {e['sigma0']:.6g} | {e['sigma1']:.6g} | {e['a0']:.6g} | {e['a1']:.6g} |")
    if "bank" in idents:
        lines += ["", "## θ̂ of the observer bank at the end of experiment 1", "",
                  "Physical units (FMU outputs `bank_theta_1..20`; freeze them with "
                  "`bank_theta_start_1..20`). κ = 3000, 10000, 30000, 100000 1/m. One by one they carry "
                  "no physical meaning (the table above does).", "",
                  "| i | term | unit | " + " | ".join(presets) + " |",
                  "|---|---|---|" + "---|" * len(presets)]
        for i, (term, unit) in enumerate(zip(BANK_TERMS, BANK_UNITS)):
            cell = term.replace("|", "\\|")  # a | inside a table cell
            lines.append(f"| {i + 1} | {cell} | {unit} | " +
                         " | ".join(f"{per['bank']['exp1']['bank_theta'][i]:.6g}" for per in presets.values()) + " |")

    if "bw" in idents:
        rhos = ", ".join(f"{r:g}" for r in mr.BW_RHOS)
        lines += ["", "## The Bouc-Wen bank at the end of experiment 1", "",
                  f"The reported model and its ρ (the six models' ρ = {rhos} m/(N·s); the plant's "
                  "1/c1(v) over 0-2.25 V in brackets), the share of the samples of 6-36 s on which each "
                  "model was the reported one, and the reported model's θ̂ (physical units, FMU outputs "
                  "`bw_theta_1..23`; freeze them with `bw_theta_start_1..23` and every `bw_rho_m` = ρ). "
                  "Observer rates r = 2000, 5000, 10000, 20000, 50000, 100000 1/m, η̂ = 200 1/s, "
                  "τ = 0.5 s.", "",
                  "| preset | ρ at 36 s [m/(N·s)] | ρ at the end of the broadband run | samples per model (ρ ascending), 6-36 s |",
                  "|---|---|---|---|"]
        for p, per in presets.items():
            e = per["bw"]["exp1"]
            pp = mr.preset(p)
            c1 = [pp["c1a"] + pp["c1b"] * v for v in (0.0, 2.25)]
            share = " / ".join(f"{100 * x:.1f} %" for x in e["bw_selected_share"])
            lines.append(f"| {p} | {e['bw_rho']:g} (plant {1 / c1[0]:.3g}-{1 / c1[1]:.3g}) | "
                         f"{per['bw']['broadband']['bw_rho']:g} | {share} |")
        lines += ["", "| i | term | unit | " + " | ".join(presets) + " |",
                  "|---|---|---|" + "---|" * len(presets)]
        for i, (term, unit) in enumerate(zip(BW_TERMS, BW_UNITS)):
            lines.append(f"| {i + 1} | {term} | {unit} | " +
                         " | ".join(f"{per['bw']['exp1']['bw_theta'][i]:.6g}" for per in presets.values()) + " |")

    lines += ["", "## The broadband scenario", "", BROADBAND_TEXT]
    figs = figure_names(list(presets), idents)
    lines += ["## Figures", "",
              "Per preset: Fig. 2 (`fig2_force`: exp. 1 per-cycle force envelope, per-cycle a-priori "
              "error, zooms), Fig. 3 (`fig3_theta`: the paper's θ̂; `fig3_bank_recovered`: the bank's "
              "F_y, c, k, f0 over time; `fig3_bw_recovered`: the Bouc-Wen bank's, and the ρ of its "
              "reported model), Figs. 4-6 (exp. 2 force over time, force-displacement and "
              "force-velocity loops), each with every identifier next to the plant; "
              "`paper_recovered.png`: F_y(v) and c(v) of each against the plant; "
              "`paper_broadband.png`; `paper_overview.png` (the README's).", "",
              ", ".join(f"[{f}]({f})" for f in figs), ""]
    return "\n".join(lines)


DOCS = ROOT / "docs"
DEFAULT_OUT = ROOT / "target" / "paper"
# Options that do not change what is written: which build runs (its numbers are checked against
# the committed ones by the tests) and progress bars; and the output location itself.
NEUTRAL_OPTIONS = {"fmu", "cli", "quiet", "out_dir"}
REGENERATION = "`.venv/bin/python examples/paper.py --fmu target/fmu/MRDamper.fmu --quiet` (scripts/paper)"


def output_dir(ap: argparse.ArgumentParser, args) -> Path:
    """docs/ for the documented regeneration (the default options), else --out-dir or target/paper/
    (mrdamper_fmu.docs_output.output_dir)."""
    return docs_output.output_dir(ap, args, docs=DOCS, default_out=DEFAULT_OUT,
                                  neutral=NEUTRAL_OPTIONS, regeneration=REGENERATION)


def find_cli() -> Path | None:
    p = ROOT / "target" / "release" / "mrdamper"
    return p if p.is_file() else None


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--fmu", type=Path, default=None, help="MRDamper.fmu (default: target/fmu/MRDamper.fmu or $MRDAMPER_FMU)")
    ap.add_argument("--out-dir", type=Path, default=None,
                    help="where figures and tables go (default: docs/ with the default options, else target/paper/)")
    ap.add_argument("--presets", nargs="+", default=list(mr.PRESET_NAMES), choices=list(mr.PRESET_NAMES))
    ap.add_argument("--identifiers", nargs="+", default=list(mr.IDENTIFIER_NAMES), choices=list(mr.IDENTIFIER_NAMES),
                    help="identifier models (default: paper bank bw)")
    ap.add_argument("--step", type=float, default=1e-3, help="communication step, s (default 0.001 = Ts)")
    ap.add_argument("--cli", type=Path, default=None, help="reference CLI (default target/release/mrdamper if built)")
    ap.add_argument("--no-core", action="store_true", help="do not run the reference CLI")
    ap.add_argument("--no-figures", action="store_true", help="numbers only")
    ap.add_argument("--json", type=Path, default=None, help="results JSON (default OUT_DIR/results.json)")
    ap.add_argument("--quiet", action="store_true", help="no progress bars")
    return ap


def main(argv=None) -> int:
    ap = parser()
    args = ap.parse_args(argv)
    out = output_dir(ap, args)

    fmu = mr.require_fmu(args.fmu)
    cli = None if args.no_core else (args.cli or find_cli())
    out.mkdir(parents=True, exist_ok=True)
    progress = False if args.quiet else None
    idents = [i for i in mr.IDENTIFIER_NAMES if i in args.identifiers]
    results = {"generated_by": "examples/paper.py", "step": args.step, "identifiers": idents,
               "windows_s": {"exp1": list(mr.run.EXP1_NRMSE_WINDOW), "exp2_settle": mr.run.EXP2_SETTLE,
                             "broadband": list(mr.run.BROADBAND_NRMSE_WINDOW)},
               "presets": {}}
    runs: dict = {}
    workdir = Path(tempfile.mkdtemp(prefix="paper_core_"))
    try:
        core = CoreRuns(cli, [(p, i) for p in args.presets for i in idents], args.step, workdir) \
            if cli is not None else None
        for preset in args.presets:
            t0 = time.monotonic()
            numbers = {"plant_sliding": plant_numbers(preset)}
            runs[preset] = {}
            for ident in idents:
                runs[preset][ident], numbers[ident] = run_fmu(preset, ident, args.step, fmu, progress)
            results["presets"][preset] = numbers
            print(f"{preset} ({time.monotonic() - t0:.1f} s):")
            for ident in idents:
                r = numbers[ident]
                print(f"  {ident:5s} NRMSE exp1 {100 * r['exp1']['nrmse']:.3f} %, exp2 " +
                      " / ".join(f"{100 * r['exp2']['nrmse'][v]:.3f}" for v in VOLTS) +
                      f" % at {' / '.join(VOLTS)} V, broadband {100 * r['broadband']['nrmse']:.3f} %")
                rec = r["exp1"]["recovered"]
                line = ("        F_y = " + " / ".join(f"{rec['yield_force'][v]:.1f}" for v in RVOLTS) +
                        " N, c = " + " / ".join(f"{rec['post_yield_damping'][v]:.1f}" for v in RVOLTS) +
                        " N·s/m at 0 / 1 / 2.25 V")
                if "stiffness" in rec:
                    line += f", k = {rec['stiffness']:.1f} N/m, f0 = {rec['force_offset']:.2f} N"
                print(line)
        for preset in args.presets:
            if core is None:
                break
            for ident in idents:
                c = core.summary(preset, ident)
                numbers = results["presets"][preset][ident]
                numbers["core"] = c
                numbers["agreement"] = agreement(numbers, c)
                a = numbers["agreement"]
                print(f"{preset} {ident}: core (CLI) agrees: |ΔNRMSE| ≤ {a['nrmse_abs']:.1e}, "
                      f"|Δθ̂|/max|θ̂| ≤ {a['theta_rel']:.1e}")
    finally:
        shutil.rmtree(workdir, ignore_errors=True)
    if not args.no_figures and runs:
        from mrdamper_fmu import plots

        written = []
        for preset in args.presets:
            cores = {i: results["presets"][preset][i].get("core") for i in idents}
            written += write_figures(out, preset, runs[preset], cores)
        written.append(plots.save(plots.fig_recovered(runs), out / "paper_recovered.png"))
        written.append(plots.save(plots.fig_broadband({p: {i: r["broadband"] for i, r in per.items()}
                                                       for p, per in runs.items()}),
                                  out / "paper_broadband.png"))
        written.append(plots.save(plots.fig_overview(runs), out / "paper_overview.png"))
        print("wrote " + ", ".join(p.name for p in written))
    jpath = args.json or out / "results.json"
    results = rounded(results)
    jpath.write_text(json.dumps(results, indent=2, ensure_ascii=False) + "\n")
    (out / "results.md").write_text(markdown(results))
    print(f"wrote {jpath} and {out / 'results.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
