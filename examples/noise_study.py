#!/usr/bin/env python3
"""Sensor-noise study of the three identifiers (docs/model.md §8, its "2 % white
noise" row): how much does white noise on the measured force and velocity cost each identifier?

For experiment 1 (NRMSE over 6-36 s) and the broadband scenario (5-20 s), both presets:

1. ``mrdamper simulate`` gives the clean plant force F on the 1 ms sample grid (and, per
   identifier, the noise-free NRMSE the CLI prints: the reference).
2. White Gaussian noise is added to the F and the ẋ the identifier is fed: standard deviation
   ``--noise`` (default 2 %) of that signal's RMS over the whole run, each signal its own stream,
   seeded (``--seed``; one stream pair per case, the same for the three identifiers and in
   ``--quick`` mode). x and v stay clean.
3. ``mrdamper identify --identifier paper|bank|bw`` fits that data (columns time,x,xdot,v,F).
4. The NRMSE of its a-priori prediction F̂ is computed against the CLEAN force, against the noisy
   force it was fed, and (the same pipeline without noise) against the clean force again, which
   must reproduce the CLI's own noise-free number.

Sample alignment (docs/model.md §4): each CSV row at t_i carries the inputs set at t_i and the
outputs read right after, before the step to t_{i+1}; the identifier's sample at t_i is processed
during that step, so F_hat at row i + 1 is the a-priori prediction of the sample at t_i and its
target (F_hat + F_error at row i + 1) is the force of row i. The window selects samples t_i in
[from, to] (the last row, t = T, is never sampled), as the CLI's error window does.

    .venv/bin/python examples/noise_study.py [--cli target/release/mrdamper] [--seed 18]
        [--noise 0.02] [--out-dir target/noise_study | --write-docs] [--quick] [--quiet]
        [--scenario paper-exp1|broadband] [--preset NAME] [--identifier paper|bank|bw]

Writes noise.json and noise.md to ``--out-dir`` (default target/noise_study/, never inside docs/);
with ``--write-docs`` (the full study with the default seed and noise only), docs/noise.json and
docs/noise.md. The full study (about 25 s) also runs each noise record alone (F only, ẋ only).
``--quick``: experiment 1 of spencer1997 only (the study's target case), all three identifiers,
full length, no F-only/ẋ-only runs (about 5 s).
"""

from __future__ import annotations

import argparse
import json
import math
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_CLI = ROOT / "target" / "release" / "mrdamper"
DEFAULT_OUT = ROOT / "target" / "noise_study"
DOCS = ROOT / "docs"

TS = 0.001  # s, the identifier's sample period and the scenarios' communication step (defaults)
SCENARIOS = {  # CLI scenario -> (label, NRMSE window of its samples, s)
    "paper-exp1": ("experiment 1", (6.0, 36.0)),
    "broadband": ("broadband", (5.0, 20.0)),
}
PRESETS = ("alvarez2002", "spencer1997")
IDENTIFIERS = ("paper", "bank", "bw")
IDENTIFIER_LABELS = {
    "paper": "paper (LuGre RLS, §3)",
    "bank": "bank (observer bank, §7)",
    "bw": "bw (Bouc-Wen bank, model 3, §8)",
}
DEFAULT_SEED = 18
DEFAULT_NOISE = 0.02
# docs/model.md §8, "2 % white noise on the F and ẋ it is fed, exp. 1 (against the clean F)",
# measured on an independent implementation (model 3 only).
SPEC_NOISY_BW_EXP1 = {"alvarez2002": 0.014, "spencer1997": 0.020}
TARGET = ("bw", "spencer1997", "paper-exp1", 0.025)  # the target: model 3 ≤ 2.5 %


# --------------------------------------------------------------------------------------------
# CSV and CLI


def read_columns(path: Path, names: tuple[str, ...]) -> dict[str, np.ndarray]:
    """The named columns of a CLI CSV (header line, comma-separated) as float arrays."""
    with open(path) as f:
        header = f.readline().strip().split(",")
    missing = [n for n in names if n not in header]
    if missing:
        raise ValueError(f"{path}: no column {missing}")
    idx = [header.index(n) for n in names]
    data = np.loadtxt(path, delimiter=",", skiprows=1, usecols=idx, ndmin=2)
    return {n: data[:, k] for k, n in enumerate(names)}


def write_lab_csv(path: Path, time_s, x, xdot, v, force) -> None:
    """A file of samples for ``mrdamper identify`` (17 significant digits: exact round trip)."""
    np.savetxt(path, np.column_stack([time_s, x, xdot, v, force]), delimiter=",",
               header="time,x,xdot,v,F", comments="", fmt="%.17g")


_NRMSE_LINE = re.compile(r"force NRMSE over ([0-9.]+)-([0-9.]+) s: ([0-9.]+) %")


def run_cli(cli: Path, args: list[str]) -> str:
    cmd = [str(cli), *args]
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({done.returncode}):\n{done.stderr}")
    return done.stdout


def printed_nrmse(summary: str) -> float | None:
    """The NRMSE (fraction) the CLI's summary prints, None if it prints none."""
    m = _NRMSE_LINE.search(summary)
    return float(m.group(3)) / 100.0 if m else None


# --------------------------------------------------------------------------------------------
# The pipeline's pieces


def add_noise(signal: np.ndarray, level: float, rng: np.random.Generator) -> tuple[np.ndarray, float]:
    """``signal`` + white Gaussian noise of standard deviation ``level``·RMS(signal) (RMS over the
    whole array); returns the noisy signal and the standard deviation used."""
    sigma = level * float(np.sqrt(np.mean(np.square(signal))))
    if sigma == 0.0:
        return signal.copy(), 0.0
    return signal + rng.normal(0.0, sigma, size=signal.shape), sigma


def case_streams(seed: int, case_index: int) -> tuple[np.random.Generator, np.random.Generator]:
    """Two independent generators (F, ẋ) for one case, from the seed and the case's index."""
    f_seq, xdot_seq = np.random.SeedSequence(seed, spawn_key=(case_index,)).spawn(2)
    return np.random.default_rng(f_seq), np.random.default_rng(xdot_seq)


def sample_window(time_s: np.ndarray, window: tuple[float, float]) -> np.ndarray:
    """Mask over the samples t_0 .. t_{n-2} (every row but the last, which is never sampled) of
    those in [from, to] (a tolerance of 1e-9·Ts, as the CLI's sample times are i·Ts)."""
    t = time_s[:-1]
    tol = 1e-9 * TS
    return (t >= window[0] - tol) & (t <= window[1] + tol)


def a_priori(run: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """(F̂, the target the identifier fitted) of the samples t_0 .. t_{n-2} from a CLI CSV: row
    i + 1 carries the a-priori prediction of the sample at t_i (docs/model.md §4)."""
    f_hat = run["F_hat"][1:]
    return f_hat, f_hat + run["F_error"][1:]


def nrmse(pred: np.ndarray, ref: np.ndarray, mask: np.ndarray) -> float:
    e = pred[mask] - ref[mask]
    return float(np.sqrt(np.sum(e * e) / np.sum(ref[mask] ** 2)))


# --------------------------------------------------------------------------------------------
# The study


def all_cases() -> list[tuple[str, str]]:
    """(scenario, preset) in a fixed order: the index seeds the case's noise."""
    return [(s, p) for s in SCENARIOS for p in PRESETS]


def run_case(cli: Path, work: Path, scenario: str, preset: str, identifiers, seed: int,
             noise: float, split: bool, log) -> dict:
    case_index = all_cases().index((scenario, preset))
    _, window = SCENARIOS[scenario]
    tag = f"{scenario}-{preset}"
    cols = ("time", "x", "xdot", "v", "F", "F_hat", "F_error")
    result: dict = {"window_s": list(window), "identifiers": {}}

    # 1. the CLI's own runs: the clean force and each identifier's noise-free NRMSE
    clean = None
    reference = {}
    for ident in identifiers:
        out = work / f"sim-{tag}-{ident}.csv"
        summary = run_cli(cli, ["simulate", "--scenario", scenario, "--preset", preset,
                                "--identifier", ident, "--out", str(out)])
        sim = read_columns(out, cols)
        out.unlink()
        if clean is None:
            clean = sim
        else:  # the plant does not depend on the identifier: the same inputs and force
            for c in ("time", "x", "xdot", "v", "F"):
                if not np.array_equal(sim[c], clean[c]):
                    raise RuntimeError(f"{tag}: column {c} differs between identifiers")
        mask = sample_window(sim["time"], window)
        f_hat, target = a_priori(sim)
        # the CLI's target is its plant force at the sample: the CSV's F of that row
        if not np.allclose(target, sim["F"][:-1], rtol=0, atol=1e-9 * np.max(np.abs(sim["F"]))):
            raise RuntimeError(f"{tag} {ident}: F_hat + F_error is not the previous row's F")
        reference[ident] = {
            "printed": printed_nrmse(summary),
            "from_csv": nrmse(f_hat, target, mask),
        }

    t, x, v = clean["time"], clean["x"], clean["v"]
    f_clean, xdot_clean = clean["F"], clean["xdot"]
    mask = sample_window(t, window)

    # 2. the noisy data: independent streams for F and ẋ, x and v clean
    rng_f, rng_xdot = case_streams(seed, case_index)
    f_noisy, sigma_f = add_noise(f_clean, noise, rng_f)
    xdot_noisy, sigma_xdot = add_noise(xdot_clean, noise, rng_xdot)
    result.update({
        "case_index": case_index,
        "samples": int(np.count_nonzero(mask)),
        "rms_F": float(np.sqrt(np.mean(f_clean ** 2))),
        "rms_xdot": float(np.sqrt(np.mean(xdot_clean ** 2))),
        "sigma_F": sigma_f,
        "sigma_xdot": sigma_xdot,
    })
    f_samples = f_clean[:-1]
    noise_f = (f_noisy - f_clean)[:-1]
    # the noisy target's RMS over the window relative to the clean one's, and the share of the
    # F noise in it: for an a-priori F̂ (independent of the sample's own noise)
    # NRMSE_noisy² ≈ (NRMSE_clean² + rms(n)²/rms(F)²)·rms(F)²/rms(F + n)² over the window
    rms_clean_w = math.sqrt(np.mean(f_samples[mask] ** 2))
    rms_noisy_w = math.sqrt(np.mean(f_noisy[:-1][mask] ** 2))
    rel_noise_w = math.sqrt(np.mean(noise_f[mask] ** 2)) / rms_clean_w
    row_count = int(np.count_nonzero(mask))

    lab_clean = work / f"lab-{tag}-clean.csv"
    lab_noisy = work / f"lab-{tag}-noisy.csv"
    write_lab_csv(lab_clean, t, x, xdot_clean, v, f_clean)
    write_lab_csv(lab_noisy, t, x, xdot_noisy, v, f_noisy)
    runs = [("zero_noise", lab_clean, f_clean), ("noisy", lab_noisy, f_noisy)]
    if split:  # the same two noise records, one at a time
        lab_f, lab_xdot = work / f"lab-{tag}-F.csv", work / f"lab-{tag}-xdot.csv"
        write_lab_csv(lab_f, t, x, xdot_clean, v, f_noisy)
        write_lab_csv(lab_xdot, t, x, xdot_noisy, v, f_clean)
        runs += [("F_noise_only", lab_f, f_noisy), ("xdot_noise_only", lab_xdot, f_clean)]

    # 3. identify on the clean and on the noisy data
    for ident in identifiers:
        row = {"noise_free_cli": reference[ident]["printed"],
               "noise_free_cli_csv": reference[ident]["from_csv"]}
        for which, lab, fed in runs:
            out = work / f"id-{tag}-{ident}-{which}.csv"
            run_cli(cli, ["identify", "--data", str(lab), "--preset", preset, "--identifier", ident,
                          "--quiet", "--out", str(out)])
            ide = read_columns(out, ("time", "F_hat", "F_error"))
            out.unlink()
            if not np.array_equal(ide["time"], t):
                raise RuntimeError(f"{tag} {ident}: identify's time grid is not the data's")
            f_hat, target = a_priori(ide)
            # the target identify fitted must be the force it was fed, sample by sample
            if not np.allclose(target, fed[:-1], rtol=0, atol=1e-9 * np.max(np.abs(fed))):
                raise RuntimeError(f"{tag} {ident} {which}: identify fitted another force than fed")
            row[f"{which}_vs_clean"] = nrmse(f_hat, f_samples, mask)
            row[f"{which}_vs_fed"] = nrmse(f_hat, target, mask)
        c = row["noisy_vs_clean"]
        row["noisy_vs_fed_expected"] = math.sqrt(c * c + rel_noise_w ** 2) * rms_clean_w / rms_noisy_w
        # its statistical spread: the dropped cross term 2·Σ e·n / Σ (F + n)², e = F̂ − F, has the
        # standard deviation 2·σ_F·sqrt(Σ e²) / Σ (F + n)² for white n independent of e
        sum_e2 = (c * rms_clean_w) ** 2 * row_count
        spread_sq = 2.0 * sigma_f * math.sqrt(sum_e2) / (rms_noisy_w ** 2 * row_count)
        row["noisy_vs_fed_spread"] = spread_sq / (2.0 * row["noisy_vs_fed"]) if sigma_f else 0.0
        result["identifiers"][ident] = row
        log(f"  {tag:24s} {ident:5s} noise-free {100 * row['noise_free_cli_csv']:7.3f} %"
            f" (printed {100 * (row['noise_free_cli'] or float('nan')):.3f} %),"
            f" identify clean {100 * row['zero_noise_vs_clean']:7.3f} %,"
            f" {100 * noise:g} % noise: vs clean {100 * c:7.3f} %,"
            f" vs fed {100 * row['noisy_vs_fed']:7.3f} %")
    for _, lab, _ in runs:
        lab.unlink()
    return result


def run_study(cli: Path, seed: int = DEFAULT_SEED, noise: float = DEFAULT_NOISE, quick: bool = False,
              scenarios=None, presets=None, identifiers=None, split: bool | None = None,
              log=print) -> tuple[dict, float]:
    """Runs the study; returns its results (the content of noise.json) and its run time in s.
    ``split`` (default: not ``quick``) also runs each noise record alone (F only, ẋ only)."""
    split = (not quick) if split is None else split
    scenarios = scenarios or (("paper-exp1",) if quick else tuple(SCENARIOS))
    presets = presets or (("spencer1997",) if quick else PRESETS)
    identifiers = identifiers or IDENTIFIERS
    t0 = time.perf_counter()
    cases: dict = {}
    with tempfile.TemporaryDirectory(prefix="noise_study-") as tmp:
        for scenario in scenarios:
            for preset in presets:
                cases.setdefault(scenario, {})[preset] = run_case(
                    cli, Path(tmp), scenario, preset, identifiers, seed, noise, split, log)
    ident, preset, scenario, bound = TARGET
    target = None
    if ident in identifiers and preset in cases.get(scenario, {}):
        value = cases[scenario][preset]["identifiers"][ident]["noisy_vs_clean"]
        target = {"identifier": ident, "preset": preset, "scenario": scenario, "bound": bound,
                  "value": value, "met": value <= bound}
    return {
        "generated_by": "examples/noise_study.py" + (" --quick" if quick else ""),
        "seed": seed,
        "noise_level": noise,
        "sample_period_s": TS,
        "noise": "white Gaussian, standard deviation noise_level·RMS(signal) over the whole run, "
                 "on the F and the xdot the identifier is fed (independent streams, "
                 "numpy SeedSequence(seed, spawn_key=(case_index,)).spawn(2)); x and v clean",
        "nrmse": "RMS(F_hat - F_ref)/RMS(F_ref) of the a-priori F_hat over the samples in the window",
        "spec_noisy_bw_exp1": SPEC_NOISY_BW_EXP1,
        "target": target,
        "cases": cases,
    }, time.perf_counter() - t0


# --------------------------------------------------------------------------------------------
# Output


def _round(obj, digits: int = 7):
    if isinstance(obj, float):
        return float(f"{obj:.{digits}g}") if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _round(v, digits) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_round(v, digits) for v in obj]
    return obj


def _pct(v) -> str:
    return "–" if v is None else f"{100 * v:.3f} %"


def _rows(res: dict):
    for scenario, per_preset in res["cases"].items():
        for preset, case in per_preset.items():
            for ident, row in case["identifiers"].items():
                yield scenario, preset, ident, row


def markdown(res: dict) -> str:
    seed, level = res["seed"], res["noise_level"]
    split = any("xdot_noise_only_vs_clean" in r for *_, r in _rows(res))
    lvl = f"{100 * level:g} %"
    lines = [
        "# Sensor noise: what white noise on F and ẋ costs the three identifiers",
        "",
        f"Generated by `.venv/bin/python {res['generated_by']}` (do not edit).",
        "",
        "**What was done.** For experiment 1 (NRMSE over 6-36 s) and the broadband scenario "
        "(5-20 s) of [model.md](model.md) §5, both presets: `mrdamper simulate` gives the clean "
        "plant force F on the 1 ms sample grid; white Gaussian noise of standard deviation "
        f"{lvl} of the signal's RMS over the run is added to the F and the ẋ the identifier is "
        "fed (each signal its own stream: numpy `SeedSequence(seed, spawn_key=(case,)).spawn(2)`, "
        f"seed **{seed}**; the same noisy file for the three identifiers; x and v clean), and "
        "`mrdamper identify --identifier paper|bank|bw` fits that file. NRMSE = "
        "RMS(F̂ − F_ref)/RMS(F_ref) of the a-priori prediction F̂ over the window's samples (the "
        "CSV row at t carries the sample at t − Ts; its target is F_hat + F_error).",
        "",
        "Columns: **noise-free** = the CLI's own run (`mrdamper simulate`, the NRMSE it prints); "
        "**identify, 0 %** = this pipeline without noise (`identify` on the clean samples); "
        f"**{lvl} noise, vs clean F** = the result: against the clean force, i.e. how well the "
        f"identifier knows the damper; **vs fed F** = against the noisy force it was fed (what its "
        f"online error shows; it contains the {lvl} force noise that no prediction can follow)"
        + ("; **F only / ẋ only** = the same noise records one at a time, against the clean F."
           if split else "."),
        "",
    ]
    head = ["experiment", "preset", "identifier", "noise-free", "identify, 0 %",
            f"{lvl} noise, vs clean F", f"{lvl} noise, vs fed F"]
    if split:
        head += ["F noise only, vs clean F", "ẋ noise only, vs clean F"]
    lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for scenario, preset, ident, row in _rows(res):
        label, window = SCENARIOS[scenario]
        cells = [f"{label} ({window[0]:g}-{window[1]:g} s)", preset, ident,
                 _pct(row["noise_free_cli"]), _pct(row["zero_noise_vs_clean"]),
                 f"**{_pct(row['noisy_vs_clean'])}**", _pct(row["noisy_vs_fed"])]
        if split:
            cells += [_pct(row.get("F_noise_only_vs_clean")), _pct(row.get("xdot_noise_only_vs_clean"))]
        lines.append("| " + " | ".join(cells) + " |")
    lines.append("")
    worst = max(abs(r["zero_noise_vs_clean"] - r["noise_free_cli_csv"]) for *_, r in _rows(res))
    gap, gap_sigmas = _largest_relation_gap(res)
    lines += [
        "**Alignment check.** Without noise the pipeline gives the CLI's own numbers: largest "
        f"|NRMSE(identify, 0 %) − NRMSE(simulate)| = {worst:.1e} (absolute, all cases: `identify` "
        "is fed the simulate CSV's samples at full precision, and in both modes the sample at t "
        "uses the inputs set at t, so the identifier sees the same numbers). With noise, an "
        "a-priori F̂ does not depend on its sample's own force noise n, so "
        "NRMSE(vs fed)² ≈ (NRMSE(vs clean)² + rms(n)²/rms(F)²)·rms(F)²/rms(F + n)² over the "
        f"window; the largest deviation from that is {gap:.1e} (absolute; at most {gap_sigmas:.1f} "
        "times its statistical spread 2·σ_n·sqrt(Σ(F̂ − F)²)/Σ(F + n)², converted to NRMSE): "
        "F̂ is compared with the right sample and is a-priori.",
        "",
    ]
    target = res.get("target")
    spec = res["spec_noisy_bw_exp1"]
    exp1 = res["cases"].get("paper-exp1", {})
    bw_exp1 = {p: c["identifiers"]["bw"]["noisy_vs_clean"] for p, c in exp1.items()
               if "bw" in c["identifiers"]}
    if bw_exp1:
        lines.append(
            f"**Against model.md §8** (an independent implementation, model 3, {lvl} noise, "
            "exp. 1, against the clean F): "
            + ", ".join(f"{p} {_pct(bw_exp1[p])} here, {100 * spec[p]:.1f} % there" for p in bw_exp1)
            + "." + (f" Target: model 3 on {target['preset']} exp. 1 ≤ "
                     f"{100 * target['bound']:.1f} %: **{_pct(target['value'])}, "
                     f"{'met' if target['met'] else 'NOT met'}**." if target else ""))
        lines.append("")
    lines += ["**What it shows.** " + _summary_sentence(res, split), "",
              "Note: the study computes every NRMSE from the CSVs over the windows above; "
              "`mrdamper identify` itself prints its NRMSE over the last 30 s of the file, which "
              "for the 20 s broadband file is 0-20 s, not 5-20 s.", ""]
    return "\n".join(lines)


def _largest_relation_gap(res: dict) -> tuple[float, float]:
    """The largest |NRMSE(vs fed) − its a-priori expectation|, absolute and in units of its
    statistical spread."""
    gaps = [(abs(r["noisy_vs_fed"] - r["noisy_vs_fed_expected"]), r["noisy_vs_fed_spread"])
            for *_, r in _rows(res)]
    return (max(g for g, _ in gaps),
            max((g / s if s > 0 else 0.0) for g, s in gaps))


def _summary_sentence(res: dict, split: bool) -> str:
    rows = list(_rows(res))
    bw = [r for (_, _, i, r) in rows if i == "bw"]
    lvl = f"{100 * res['noise_level']:g} %"
    if not bw:
        return "(no model-3 case in this run)"
    cost = [r["noisy_vs_clean"] - r["noise_free_cli_csv"] for r in bw]
    best = all(r["noisy_vs_clean"] <= min(o["noisy_vs_clean"] for (s2, p2, _, o) in rows
                                          if (s2, p2) == (s, p))
               for (s, p, i, r) in rows if i == "bw")
    text = (f"{lvl} noise on F and ẋ costs model 3 {100 * min(cost):.2f}-{100 * max(cost):.2f} "
            "points against the clean force, "
            + ("and it stays the most accurate of the three identifiers in every case"
               if best else "and it is not the most accurate identifier in every case"))
    others = []
    for ident in ("paper", "bank"):
        c = [r["noisy_vs_clean"] - r["noise_free_cli_csv"] for (_, _, i, r) in rows if i == ident]
        if c:
            others.append(f"{ident} {100 * min(c):.2f}-{100 * max(c):.2f}")
    if others:
        text += f" (the others lose {', '.join(others)} points)"
    text += "."
    if split:
        f_only = max(r["F_noise_only_vs_clean"] - r["noise_free_cli_csv"] for r in bw)
        x_only = min(r["xdot_noise_only_vs_clean"] - r["noise_free_cli_csv"] for r in bw)
        if x_only > 3 * f_only:
            text += (f" Nearly all of the cost comes from the ẋ noise (alone: ≥ {100 * x_only:.2f} "
                     f"points for model 3), not from the F noise (alone: ≤ {100 * f_only:.2f} "
                     "points), as model.md §8 says: ẋ enters the regressor and the observers' "
                     "drive directly, while white noise on the fitted force mostly averages out "
                     "in the RLS.")
        else:
            text += (f" The F noise alone costs model 3 up to {100 * f_only:.2f} points, the ẋ "
                     f"noise alone at least {100 * x_only:.2f} points.")
    text += (" The error against the noisy force the identifier is fed (its online NRMSE) "
             f"includes the {lvl} force noise itself, so it overstates the model error.")
    return text


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cli", type=Path, default=DEFAULT_CLI, help="the mrdamper binary")
    ap.add_argument("--seed", type=int, default=DEFAULT_SEED, help=f"noise seed (default {DEFAULT_SEED})")
    ap.add_argument("--noise", type=float, default=DEFAULT_NOISE,
                    help="noise standard deviation as a fraction of the signal's RMS (default 0.02)")
    ap.add_argument("--out-dir", type=Path, default=None,
                    help=f"where noise.json and noise.md go (default {DEFAULT_OUT.relative_to(ROOT)})")
    ap.add_argument("--write-docs", action="store_true", help="write docs/noise.json and docs/noise.md")
    ap.add_argument("--quick", action="store_true", help="experiment 1 of spencer1997 only")
    ap.add_argument("--scenario", choices=tuple(SCENARIOS), action="append", help="repeatable")
    ap.add_argument("--preset", choices=PRESETS, action="append", help="repeatable")
    ap.add_argument("--identifier", choices=IDENTIFIERS, action="append", help="repeatable")
    ap.add_argument("--quiet", action="store_true")
    args = ap.parse_args(argv)
    if args.write_docs and args.out_dir is not None:
        ap.error("--write-docs writes to docs/: drop --out-dir")
    if args.write_docs and (args.quick or args.scenario or args.preset or args.identifier):
        ap.error("--write-docs is for the full study: drop --quick/--scenario/--preset/--identifier")
    if args.write_docs and (args.seed != DEFAULT_SEED or args.noise != DEFAULT_NOISE):
        # docs/noise.md states the default seed and noise level (the README quotes its numbers)
        ap.error("--write-docs is for the default seed and noise: drop --seed/--noise (or use --out-dir)")
    if args.out_dir is not None and args.out_dir.resolve().is_relative_to(DOCS.resolve()):
        ap.error("docs/ is written only by --write-docs (the full default study): choose an --out-dir outside docs/")
    if not (0.0 <= args.noise < 1.0):
        ap.error("--noise must be in [0, 1)")
    if not args.cli.is_file():
        ap.error(f"{args.cli} is not a file (build it with cargo build --release --bin mrdamper)")
    log = (lambda *_: None) if args.quiet else (lambda s: print(s, flush=True))
    res, seconds = run_study(args.cli, seed=args.seed, noise=args.noise, quick=args.quick,
                    scenarios=args.scenario, presets=args.preset, identifiers=args.identifier, log=log)
    if args.write_docs:
        res["generated_by"] = "examples/noise_study.py --write-docs"
    out_dir = DOCS if args.write_docs else (args.out_dir or DEFAULT_OUT)
    out_dir.mkdir(parents=True, exist_ok=True)
    rounded = _round(res)
    (out_dir / "noise.json").write_text(json.dumps(rounded, indent=2, ensure_ascii=False) + "\n")
    (out_dir / "noise.md").write_text(markdown(res))
    t = res["target"]
    log(f"wrote {out_dir / 'noise.json'} and {out_dir / 'noise.md'} ({seconds:.1f} s)")
    if t:
        log(f"target: {t['identifier']} {t['preset']} {t['scenario']} {_pct(t['value'])} "
            f"<= {_pct(t['bound'])}: {'met' if t['met'] else 'NOT met'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
