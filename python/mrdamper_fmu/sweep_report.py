"""The report of a sweep directory (``mrdamper-sweep --report DIR``): IDA curves, fragility curves
and the median peak reductions against the uncontrolled frame, as PNGs and ``DIR/report.md``.

The report depends only on the result rows (not on wall times or worker names): the same rows give
the same bytes.

Drift limits. The frame's published data (Dyke, Spencer, Sain & Carlson 1996, as quoted in
mrdamper_fmu.building) are its mass, stiffness and damping matrices, not its geometry. The story
height used for drift ratios is ``STORY_HEIGHT`` = 0.5 m, an assumption of this report: it is of
the order of the Notre Dame three-story laboratory model (an overall height of about 1.5-1.6 m is
quoted for it; not checked against the paper here) and is an option (``--story-height``). The
limits ``DRIFT_LIMITS_PCT`` are drift ratios of that height, 0.2 %, 0.5 % and 1.0 % (1, 2.5 and
5 mm): the model is linear elastic, so they are not damage states of the steel frame but performance
levels of the kind used for drift-sensitive non-structural components and serviceability (0.2-0.5 %)
and an upper one of the order of the uncontrolled frame's drift under the unscaled El Centro record
(5.0 mm at 0.28 g), so that every controller reaches some of them inside the PGA range.

Fragility: for each case and limit, P(max story drift > limit | PGA) = Φ(ln(PGA/θ)/β) fitted by
maximum likelihood to the number of records exceeding the limit at each PGA (binomial likelihood,
Baker 2015, "Efficient analytical fragility function fitting using dynamic structural analysis",
Earthquake Spectra 31(1)); θ is the median capacity in g, β the log standard deviation. A limit that
no record (or every record) exceeds within the PGA range has no fit, and the table says so.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Sequence

import numpy as np

from .sweep_common import SETTINGS, case_order, read_results, record_order

STORY_HEIGHT = 0.5  # m, assumed (see the module docstring)
DRIFT_LIMITS_PCT = (0.2, 0.5, 1.0)  # % of the story height
CASE_COLORS = {"uncontrolled": "0.45", "passive-off": "tab:blue", "passive-on": "tab:orange",
               "semi-active": "tab:green", "semi-active-bank": "tab:red", "semi-active-bw": "tab:brown",
               "clipped-optimal": "tab:purple"}
BETA_BOUNDS = (0.02, 3.0)


def _norm_cdf(x):
    from scipy.special import ndtr

    return ndtr(x)


def fit_fragility(pga: Sequence[float], n: Sequence[int], k: Sequence[int]) -> dict:
    """Maximum-likelihood lognormal fragility from k of n exceeding at each PGA: {"theta", "beta",
    "status"} with status "fit", "none exceed" or "all exceed" (then theta, beta are NaN)."""
    from scipy.optimize import minimize

    x = np.asarray(pga, dtype=float)
    n = np.asarray(n, dtype=float)
    k = np.asarray(k, dtype=float)
    if k.sum() == 0:
        return {"theta": math.nan, "beta": math.nan, "status": "none exceed"}
    if np.all(k == n):
        return {"theta": math.nan, "beta": math.nan, "status": "all exceed"}
    lx = np.log(x)

    def nll(p):
        lt, lb = p
        q = np.clip(_norm_cdf((lx - lt) / math.exp(lb)), 1e-300, 1 - 1e-16)
        return -float(np.sum(k * np.log(q) + (n - k) * np.log1p(-q)))

    frac = k / n
    above = np.nonzero(frac >= 0.5)[0]
    lt0 = lx[above[0]] if len(above) else lx[-1] + 0.5
    best = None
    for lb0 in (math.log(0.2), math.log(0.5), math.log(1.0)):
        r = minimize(nll, [lt0, lb0], method="L-BFGS-B",
                     bounds=[(lx[0] - 3.0, lx[-1] + 3.0), (math.log(BETA_BOUNDS[0]), math.log(BETA_BOUNDS[1]))])
        if best is None or r.fun < best.fun - 1e-12:
            best = r
    theta, beta = math.exp(best.x[0]), math.exp(best.x[1])
    status = "fit"
    if beta <= BETA_BOUNDS[0] * 1.001:
        status = "fit (β at its lower bound: the data do not resolve the spread)"
    return {"theta": theta, "beta": beta, "status": status}


def _cases(df) -> list[str]:
    return case_order(df["case"])


def _records(df) -> list[str]:
    return record_order(df["record"])


def _fmt(x: float, digits: int = 3) -> str:
    return "–" if x is None or not np.isfinite(x) else f"{x:.{digits}f}"


def _pct(x: float) -> str:
    return "–" if x is None or not np.isfinite(x) else f"{100 * x:.0f} %"


def _pct1(x: float) -> str:
    return "–" if x is None or not np.isfinite(x) else f"{100 * x:.1f} %"


def ida_figure(ok, story_height: float, limits_pct: Sequence[float]):
    """Max story drift ratio (%) against PGA for each record (thin) and the median (thick), one panel
    per case, with the drift limits."""
    from .plots import _plt

    plt = _plt()
    cases = _cases(ok)
    records = _records(ok)
    ncol = 3 if len(cases) > 2 else len(cases)
    nrow = int(math.ceil(len(cases) / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.0 * ncol, 3.3 * nrow + 0.6), sharex=True, sharey=True,
                             constrained_layout=True, squeeze=False)
    xmax = 100 * ok["max_drift_m"].max() / story_height * 1.05
    many = len(records) > 10
    for a, case in zip(axes.flat, cases):
        d = ok[ok["case"] == case]
        for j, rec in enumerate(records):
            r = d[d["record"] == rec].sort_values("pga_g")
            if len(r):
                kw = dict(color="0.6", lw=0.7) if many else dict(color=f"C{j % 10}", lw=0.9, marker="o", ms=2.5)
                a.plot(100 * r["max_drift_m"] / story_height, r["pga_g"], label=None if many else rec, **kw)
        med = d.groupby("pga_g")["max_drift_m"].median()
        a.plot(100 * med.values / story_height, med.index, color="k", lw=2.2, label="median")
        for lim in limits_pct:
            a.axvline(lim, color="0.3", ls=":", lw=0.9)
        a.set_title(case)
        a.set_xlim(0, max(xmax, 1.1 * max(limits_pct)))
        a.set_ylim(0, None)
    for a in axes.flat[len(cases):]:
        a.set_visible(False)
    for a in axes[-1]:
        a.set_xlabel(f"max story drift ratio [%] (story height {story_height:g} m)")
    for a in axes[:, 0]:
        a.set_ylabel("PGA [g]")
    h, lab = axes.flat[0].get_legend_handles_labels()
    fig.legend(h, lab, loc="outside lower center", ncols=min(len(lab), 5), fontsize=7)
    fig.suptitle("IDA: peak inter-story drift (largest story) against PGA; dotted: the fragility limits", fontsize=10)
    return fig


def ida_medians_figure(ok, story_height: float):
    """The median IDA curves of every case in one panel (drift and absolute acceleration), with the
    intensity measure (PGA) on the y axis as in ``ida_figure``."""
    from .plots import _plt

    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8), sharey=True, constrained_layout=True)
    for case in _cases(ok):
        d = ok[ok["case"] == case]
        for a, key, scale in ((axes[0], "max_drift_m", 100 / story_height), (axes[1], "max_accel_mps2", 1.0)):
            med = d.groupby("pga_g")[key].median()
            a.plot(scale * med.values, med.index, marker="o", ms=3, color=CASE_COLORS.get(case), label=case)
    axes[0].set_xlabel(f"median max story drift ratio [%] (h = {story_height:g} m)")
    axes[1].set_xlabel("median max absolute floor acceleration [m/s²]")
    axes[0].set_ylabel("PGA [g]")
    for a in axes:
        a.set_xlim(0, None)
        a.set_ylim(0, None)
    axes[1].legend(loc="lower right")
    fig.suptitle("Median over the records at each PGA", fontsize=10)
    return fig


def fragility_table(ok, story_height: float, limits_pct: Sequence[float]) -> list[dict]:
    rows = []
    for lim in limits_pct:
        for case in _cases(ok):
            d = ok[ok["case"] == case]
            g = d.groupby("pga_g")["max_drift_m"]
            pga = np.asarray(list(g.groups), dtype=float)
            n = g.size().to_numpy()
            k = g.apply(lambda s: int(np.sum(s > lim / 100 * story_height))).to_numpy()
            fit = fit_fragility(pga, n, k)
            rows.append({"limit_pct": lim, "case": case, "pga": pga, "n": n, "k": k, **fit})
    return rows


def fragility_figure(frag: list[dict], limits_pct: Sequence[float], story_height: float):
    from .plots import _plt

    plt = _plt()
    fig, axes = plt.subplots(1, len(limits_pct), figsize=(4.2 * len(limits_pct), 3.6), sharey=True,
                             constrained_layout=True, squeeze=False)
    pmax = max(float(np.max(r["pga"])) for r in frag)
    xs = np.linspace(1e-3, 1.1 * pmax, 300)
    for a, lim in zip(axes[0], limits_pct):
        for r in (r for r in frag if r["limit_pct"] == lim):
            c = CASE_COLORS.get(r["case"])
            a.plot(r["pga"], r["k"] / r["n"], "o", ms=3.5, color=c)
            if np.isfinite(r["theta"]):
                a.plot(xs, _norm_cdf(np.log(xs / r["theta"]) / r["beta"]), color=c, lw=1.3, label=r["case"])
        a.set_title(f"drift > {lim:g} % ({1e3 * lim / 100 * story_height:.2f} mm)")
        a.set_xlabel("PGA [g]")
        a.set_xlim(0, 1.1 * pmax)
        a.set_ylim(-0.03, 1.03)
    axes[0][0].set_ylabel("P(max story drift > limit | PGA)")
    from matplotlib.lines import Line2D

    cases = list(dict.fromkeys(r["case"] for r in frag))
    fig.legend([Line2D([], [], color=CASE_COLORS.get(c), marker="o", ms=3.5, lw=1.3) for c in cases], cases,
               loc="outside lower center", ncols=len(cases), fontsize=7.5)
    fig.suptitle("Fragility: lognormal maximum-likelihood fits (lines) and the fraction of records exceeding (dots)",
                 fontsize=10)
    return fig


THETA_DIGITS = 3  # θ's decimals in the report's table


def fragility_notes(r: dict) -> list[str]:
    """The caveats of one fitted row of ``fragility_table``. θ counts as above the largest PGA only
    if it is so as printed (``THETA_DIGITS``): a θ of 0.30004 is shown as 0.300 and is no
    extrapolation beyond a largest PGA of 0.3."""
    notes = []
    if not np.isfinite(r["theta"]):
        return notes
    if r["status"] != "fit":
        notes.append("β at its lower bound")
    if round(float(r["theta"]), THETA_DIGITS) > float(np.max(r["pga"])):
        notes.append("θ above the largest PGA: extrapolated")
    if int(np.sum((np.asarray(r["k"]) > 0) & (np.asarray(r["k"]) < np.asarray(r["n"])))) < 2:
        notes.append("fewer than 2 PGAs with 0 < k < n: β poorly resolved")
    return notes


REDUCTION_KEYS = (("max_drift_m", "max drift"), ("peak_drift_1_m", "d1"), ("peak_drift_2_m", "d2"),
                  ("peak_drift_3_m", "d3"), ("max_accel_mps2", "max abs. accel."), ("peak_accel_1_mps2", "a1"),
                  ("peak_accel_2_mps2", "a2"), ("peak_accel_3_mps2", "a3"))


def reductions(ok):
    """Per case, the reduction 1 − peak/peak(uncontrolled) of each (record, PGA) pair (a DataFrame
    with the columns of ``REDUCTION_KEYS``, case, record, pga_g)."""
    import pandas as pd

    unc = ok[ok["case"] == "uncontrolled"].set_index(["record", "pga_g"])
    out = []
    for case in _cases(ok):
        if case == "uncontrolled":
            continue
        d = ok[ok["case"] == case].set_index(["record", "pga_g"])
        common = d.index.intersection(unc.index)
        if not len(common):
            continue
        r = pd.DataFrame({key: 1.0 - d.loc[common, key] / unc.loc[common, key] for key, _ in REDUCTION_KEYS})
        r["case"] = case
        out.append(r.reset_index())
    return pd.concat(out, ignore_index=True) if out else None


def markdown(df, ok, frag, red, settings: dict, story_height: float, limits_pct, figures: dict) -> str:
    cases = _cases(df)
    records = _records(df)
    pgas = sorted(set(df["pga_g"]))
    nfail = int((df["status"] != "ok").sum())
    L = ["# IDA sweep: the three-story frame with MRDamper.fmu", "",
         "Generated by `mrdamper-sweep --report DIR` from the result rows of DIR (do not edit).", "",
         f"* Grid: {len(records)} records × {len(pgas)} PGAs × {len(cases)} cases = {len(df)} runs "
         f"({len(df) - nfail} ok, {nfail} failed).",
         "* PGA [g]: " + ", ".join(f"{p:g}" for p in pgas) + " (each record scaled so that the PGA of the part "
         "simulated is this).",
         f"* Cases: {', '.join(cases)} (as in examples/building.py).",
         f"* Settings: time scale {settings.get('time_scale', '?')}, "
         + (f"first {settings['duration']:g} s of each record (after time scaling), " if settings.get("duration")
            else "whole records, ")
         + f"step {settings.get('dt', '?')} s, control period {settings.get('control_period', '?')} s, "
         f"v_max {settings.get('v_max', '?')} V, damper `{settings.get('damper_preset', '?')}`.",
         f"* Drift ratios use a story height of {story_height:g} m (an assumption: see `mrdamper_fmu.sweep_report`); "
         "limits " + ", ".join(f"{x:g} % = {1e3 * x / 100 * story_height:.2f} mm" for x in limits_pct) + ".", "",
         "## Records", "", "| record | title | recorded PGA [g] | simulated [s] |", "|---|---|---|---|"]
    for rec in records:
        d = df[df["record"] == rec]
        g = d[d["status"] == "ok"]
        title = (d["record_title"].iloc[0] or "–").replace("|", "/")
        L.append(f"| {rec} | {title} | {_fmt(d['record_pga_g'].iloc[0])} | "
                 f"{_fmt(g['duration_s'].iloc[0], 2) if len(g) else '–'} |")
    if nfail:
        L += ["", "## Failed runs", "", "| run | error |", "|---|---|"]
        for _, r in df[df["status"] != "ok"].iterrows():
            L.append(f"| {r['run']} | {str(r['error']).replace('|', '/')[:300]} |")
    L += ["", "## Median peaks", "",
          f"Median over the records of the largest story drift ratio [%] (h = {story_height:g} m) / the largest "
          "absolute floor acceleration [m/s²]:", "",
          "| case | " + " | ".join(f"{p:g} g" for p in pgas) + " |", "|---" * (len(pgas) + 1) + "|"]
    for case in cases:
        d = ok[ok["case"] == case]
        cells = []
        for p in pgas:
            s = d[d["pga_g"] == p]
            cells.append(f"{100 * s['max_drift_m'].median() / story_height:.3f} / {s['max_accel_mps2'].median():.2f}"
                         if len(s) else "–")
        L.append(f"| {case} | " + " | ".join(cells) + " |")
    L += ["", f"![IDA curves]({figures['ida']})", "", f"![median IDA curves]({figures['medians']})", ""]
    if red is not None:
        L += ["## Peak reductions against the uncontrolled frame", "",
              "Median over all (record, PGA) pairs of 1 − peak/peak(uncontrolled), the same record and PGA "
              "(d: inter-story drift of story i, a: absolute acceleration of floor i; negative: larger than "
              "uncontrolled):", "",
              "| case | " + " | ".join(lab for _, lab in REDUCTION_KEYS) + " |", "|---" * (len(REDUCTION_KEYS) + 1) + "|"]
        for case in dict.fromkeys(red["case"]):
            r = red[red["case"] == case]
            L.append(f"| {case} | " + " | ".join(_pct(r[key].median()) for key, _ in REDUCTION_KEYS) + " |")
        L += ["", "Median reduction of the largest story drift at each PGA:", "",
              "| case | " + " | ".join(f"{p:g} g" for p in pgas) + " |", "|---" * (len(pgas) + 1) + "|"]
        for case in dict.fromkeys(red["case"]):
            r = red[red["case"] == case]
            L.append(f"| {case} | " + " | ".join(_pct(r[r["pga_g"] == p]["max_drift_m"].median())
                                                 if (r["pga_g"] == p).any() else "–" for p in pgas) + " |")
        L.append("")
    ident = [c for c in cases if c in set(ok["case"]) and ok[ok["case"] == c]["identifier_nrmse"].notna().any()]
    if ident:
        L += ["## Online identification", "",
              "Median over the records of the FMU identifier's online NRMSE (RMS of the a-priori error over RMS of the "
              "force it fitted, the whole run; identifier_model in brackets: 1 the paper's, 2 the observer bank, 3 the "
              "Bouc-Wen bank) / for the controllers with a desired force the median RMS(F − f_d) [N]:", "",
              "| case | " + " | ".join(f"{p:g} g" for p in pgas) + " |", "|---" * (len(pgas) + 1) + "|"]
        for case in ident:
            d = ok[ok["case"] == case]
            ims = sorted(set(int(x) for x in d["identifier_model"] if x))
            cells = []
            for p in pgas:
                s = d[d["pga_g"] == p]
                if not len(s):
                    cells.append("–")
                    continue
                cell = _pct1(s["identifier_nrmse"].median())
                if s["rms_force_tracking_error_N"].notna().any():
                    cell += f" / {s['rms_force_tracking_error_N'].median():.1f}"
                cells.append(cell)
            L.append(f"| {case} ({', '.join(map(str, ims))}) | " + " | ".join(cells) + " |")
        L.append("")
    L += ["## Fragility", "",
          "P(max story drift > limit | PGA) = Φ(ln(PGA/θ)/β), maximum likelihood on the number of records exceeding "
          "the limit at each PGA (Baker 2015); θ: median capacity [g], β: log standard deviation; k/n: records "
          "exceeding at each PGA.", "",
          "| limit | case | θ [g] | β | k/n per PGA | note |", "|---|---|---|---|---|---|"]
    for r in frag:
        kn = " ".join(f"{int(k)}/{int(n)}" for k, n in zip(r["k"], r["n"]))
        fit = (f"{_fmt(r['theta'], THETA_DIGITS)} | {_fmt(r['beta'], 2)}" if np.isfinite(r["theta"])
               else f"{r['status']} | –")
        notes = fragility_notes(r)
        L.append(f"| {r['limit_pct']:g} % | {r['case']} | {fit} | {kn} | {'; '.join(notes) or '–'} |")
    L += ["", f"![fragility curves]({figures['fragility']})", ""]
    return "\n".join(L)


def write_report(out_dir, drift_limits_pct: Sequence[float] = DRIFT_LIMITS_PCT,
                 story_height: float = STORY_HEIGHT) -> list[Path]:
    """Writes DIR/report.md, DIR/ida.png, DIR/ida_medians.png and DIR/fragility.png."""
    from .plots import save

    out_dir = Path(out_dir)
    df = read_results(out_dir)
    if not len(df):
        raise ValueError(f"{out_dir} holds no results")
    ok = df[df["status"] == "ok"]
    settings = {}
    if (out_dir / SETTINGS).is_file():
        settings = json.loads((out_dir / SETTINGS).read_text()).get("settings", {})
    figures = {"ida": "ida.png", "medians": "ida_medians.png", "fragility": "fragility.png"}
    paths = []
    frag = []
    red = None
    if len(ok):
        frag = fragility_table(ok, story_height, drift_limits_pct)
        red = reductions(ok)
        paths.append(save(ida_figure(ok, story_height, drift_limits_pct), out_dir / figures["ida"]))
        paths.append(save(ida_medians_figure(ok, story_height), out_dir / figures["medians"]))
        paths.append(save(fragility_figure(frag, drift_limits_pct, story_height), out_dir / figures["fragility"]))
    md = out_dir / "report.md"
    md.write_text(markdown(df, ok, frag, red, settings, story_height, drift_limits_pct, figures) + "\n")
    return [md, *paths]
