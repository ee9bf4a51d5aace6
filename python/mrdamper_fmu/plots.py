"""Figures of the paper reproduction (Alvarez & Jiménez 2002, Figs. 2-6), with the paper's LuGre
identifier, the observer bank of docs/model.md §7 and the Bouc-Wen bank of docs/model.md §8 side by
side; those of the building co-simulation are in ``building_plots``. Each function returns a matplotlib Figure; ``save(fig, path)`` writes a
PNG (without a timestamp or version: the same data give the same bytes).

Plant force = the force the identifier fitted (F_hat + F_error of each sample); identified force =
the a-priori prediction F_hat of the same sample (see ``run.sample_aligned``).

The functions that compare identifiers take either one run (a result dict: the paper's
identifier, as before) or a mapping {"paper": result, "bank": result, "bw": result} (any key
optional).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from .run import (BROADBAND_NRMSE_WINDOW, BW_RHOS, EXP1_NRMSE_WINDOW, EXP1_OMEGA, EXP2_SEGMENT,
                  EXP2_VOLTAGES, bank_recovered, bw_recovered, final_bank_theta, final_bw_theta,
                  final_theta, nrmse_broadband, nrmse_exp1, nrmse_exp2, paper_recovered,
                  plant_sliding, sample_aligned)
from .presets import preset as _preset

PLANT = dict(color="black", lw=1.1, label="plant (Bouc-Wen)")
IDENT = dict(color="tab:red", lw=1.0, ls="--", label="identified (LuGre)")
THETA_UNITS = ("N/(m·V)", "N·s/m²", "N·s/(m²·V)", "N·s/m")
VOLT_COLORS = ("tab:blue", "tab:orange", "tab:green")
# One style per identifier model (the same in every figure).
MODEL = {
    "paper": dict(color="tab:red", ls="--", label="paper identifier (LuGre, Eq. 6)"),
    "bank": dict(color="tab:blue", ls="-.", label="observer bank (docs/model.md §7)"),
    "bw": dict(color="tab:green", ls=(0, (1, 1)), label="Bouc-Wen bank (docs/model.md §8)"),
}
SHORT = {"paper": "paper", "bank": "bank", "bw": "bw"}
NAME = {"paper": "paper identifier", "bank": "observer bank", "bw": "Bouc-Wen bank"}
RECOVERED_VOLTAGES = (0.0, 1.0, 2.25)


def _plt():
    import matplotlib

    if os.environ.get("MPLBACKEND") is None:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.rcParams.update({"figure.dpi": 110, "axes.grid": True, "grid.alpha": 0.3,
                         "axes.titlesize": 10, "axes.labelsize": 9, "legend.fontsize": 8,
                         "xtick.labelsize": 8, "ytick.labelsize": 8})
    return plt


def save(fig, path: str | os.PathLike, dpi: int = 100) -> Path:
    """Writes ``fig`` as a PNG without metadata that changes run to run (no Software/version)."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(p, dpi=dpi, bbox_inches="tight", metadata={"Software": None})
    import matplotlib.pyplot as plt

    plt.close(fig)
    return p


def _window(s, t0, t1):
    m = (s["time"] >= t0) & (s["time"] <= t1)
    return m


def _models(runs) -> dict:
    """{identifier: result} from one result (the paper's identifier) or a mapping."""
    if isinstance(runs, Mapping) and "time" in runs:
        return {"paper": runs}
    return {k: v for k, v in runs.items() if v is not None}


def _style(ident: str, **kw) -> dict:
    return {**MODEL.get(ident, dict(color="gray", ls=":", label=ident)), **kw}


def _legend_top(fig, axes, ncols=None, loc="outside lower center"):
    """One legend for the figure, outside the axes (never over the data): below them by default
    (above would collide with a suptitle)."""
    handles, labels = [], []
    for a in np.ravel(axes):
        for h, lab in zip(*a.get_legend_handles_labels()):
            if lab not in labels and not lab.startswith("_"):
                handles.append(h)
                labels.append(lab)
    if handles:
        fig.legend(handles, labels, loc=loc, ncols=ncols or len(handles), frameon=False)


def _per_cycle(t, period, *arrays, t0=0.0):
    """Per full cycle of ``period`` from ``t0``: the cycle centres and, per array, (min, max, rms)."""
    t = np.asarray(t, dtype=np.float64)
    k = np.floor((t - t0) / period + 1e-9)
    n = int(np.max(k)) if len(k) else 0
    edges = np.searchsorted(k, np.arange(n + 1))  # k is non-decreasing
    full = [(edges[i], edges[i + 1]) for i in range(n) if edges[i + 1] > edges[i]]
    centres = np.array([t0 + (i + 0.5) * period for i in range(n) if edges[i + 1] > edges[i]])
    out = []
    for a in arrays:
        a = np.asarray(a, dtype=np.float64)
        lo = np.array([np.min(a[i:j]) for i, j in full])
        hi = np.array([np.max(a[i:j]) for i, j in full])
        rms = np.array([np.sqrt(np.mean(a[i:j] ** 2)) for i, j in full])
        out.append((lo, hi, rms))
    return centres, out


def _pct(x: float, digits: int = 2) -> str:
    return f"{100 * x:.{digits}f} %"


# ---------------------------------------------------------------------------------------------
# experiment 1


def fig_exp1_force(exp1, preset: str, start=(0.0, 1.5), end=None):
    """Fig. 2: plant and identified force of experiment 1 for each identifier in ``exp1``.

    The 36 s would be a solid band of 155 cycles, so the full run shows the per-cycle peak
    envelope of the force (max and min over each 1/4.3 s cycle of the motion) and the per-cycle
    RMS of the a-priori error F − F̂ (log scale, next to the RMS of F itself: their ratio is the
    NRMSE), then v(t) and zooms on the start and the end."""
    plt = _plt()
    models = _models(exp1)
    aligned = {k: sample_aligned(r) for k, r in models.items()}
    s = next(iter(aligned.values()))
    T = float(s["time"][-1])
    end = end or (T - 1.5, T)
    period = 2 * np.pi / EXP1_OMEGA
    fig = plt.figure(figsize=(11, 8.6), layout="constrained")
    gs = fig.add_gridspec(4, 2, height_ratios=[1.9, 1.6, 0.7, 2.0])
    ax = fig.add_subplot(gs[0, :])
    tc, ((plo, phi, prms),) = _per_cycle(s["time"], period, s["F_plant"])
    ax.plot(tc, phi, color="black", lw=1.2, label="plant (Bouc-Wen)")
    ax.plot(tc, plo, color="black", lw=1.2)
    for ident, a in aligned.items():
        _, ((lo, hi, _),) = _per_cycle(a["time"], period, a["F_hat"])
        st = _style(ident, lw=1.0)
        ax.plot(tc, hi, **st)
        ax.plot(tc, lo, **{**st, "label": "_"})
    ax.axhline(0, color="gray", lw=0.5)
    for w in (start, end):
        ax.axvspan(*w, color="tab:gray", alpha=0.1)
    ax.set_xlim(0, T)
    ax.set_ylabel("per-cycle max / min [N]")
    nr = ", ".join(f"{SHORT.get(k, k)} {_pct(nrmse_exp1(r))}" for k, r in models.items())
    ax.set_title(f"Experiment 1 (identification), preset {preset}: x = 1.15 sin(8.6πt) cm, "
                 f"v = |sin(1.2πt)| V — force NRMSE (6-36 s): {nr}\n"
                 "peak envelope of the force (max and min of each motion cycle)")
    ae = fig.add_subplot(gs[1, :], sharex=ax)
    ae.semilogy(tc, prms, color="gray", lw=1.0, label="RMS of the plant force F (scale)")
    for ident, a in aligned.items():
        _, ((_, _, erms),) = _per_cycle(a["time"], period, a["F_error"])
        ae.semilogy(tc, np.maximum(erms, 1e-3), **_style(ident, lw=1.0, ls="-", label="_"))
    ae.axvspan(*EXP1_NRMSE_WINDOW, color="tab:green", alpha=0.05)
    ae.set_ylabel("per-cycle RMS [N]")
    ae.set_title("a-priori error F − F̂ per cycle (coloured; the NRMSE window 6-36 s shaded green) "
                 "and the RMS of F (gray)")
    axv = fig.add_subplot(gs[2, :], sharex=ax)
    axv.plot(s["time"], s["v"], color="tab:purple", lw=0.8)
    axv.set_ylabel("v [V]")
    axv.set_xlabel("time [s]")
    zooms = []
    for k, (t0, t1, what) in enumerate(((*start, "start: identification transient"),
                                        (*end, "end: converged estimate"))):
        a = fig.add_subplot(gs[3, k])
        m = _window(s, t0, t1)
        a.plot(s["time"][m], s["F_plant"][m], **PLANT)
        for ident, d in aligned.items():
            mm = _window(d, t0, t1)
            a.plot(d["time"][mm], d["F_hat"][mm], **_style(ident, lw=1.0))
        lim = 1.2 * float(np.max(np.abs(s["F_plant"][m])))
        a.set_ylim(-lim, lim)  # the first samples of F̂ may be far off: keep the plant in view
        a.set_xlim(t0, t1)
        a.set_title(f"{what} ({t0:.1f}-{t1:.1f} s)")
        a.set_xlabel("time [s]")
        if k == 0:
            a.set_ylabel("force [N]")
        zooms.append(a)
    _legend_top(fig, [ax, ae, *zooms], loc="outside upper center")
    return fig


def fig_exp1_theta(exp1: Mapping, preset: str, reference: Sequence[float] | None = None):
    """Fig. 3: θ̂1..θ̂4 of the paper's identifier over time, final values and recovered LuGre
    parameters."""
    plt = _plt()
    t = np.asarray(exp1["time"])
    fig, axes = plt.subplots(2, 2, figsize=(10, 5.6), sharex=True, constrained_layout=True)
    for k, a in enumerate(axes.ravel()):
        th = np.asarray(exp1[f"theta{k + 1}"])
        a.plot(t, th, color=f"C{k}", lw=1.0, label="FMU (online RLS)")
        if reference is not None:
            a.axhline(reference[k], color="gray", ls=":", lw=1.0, label=f"core (CLI) final {reference[k]:.4g}")
        a.set_title(f"θ̂{k + 1} — final {th[-1]:.4g} {THETA_UNITS[k]}")
        a.set_ylabel(f"θ̂{k + 1} [{THETA_UNITS[k]}]")
        late = th[t >= min(2.0, t[-1] / 2)]
        lo, hi = float(np.min(late)), float(np.max(late))
        pad = 0.08 * max(hi - lo, 0.05 * max(abs(lo), abs(hi)), 1e-12)
        a.set_ylim(lo - pad, hi + pad)
        a.ticklabel_format(axis="y", style="sci", scilimits=(-3, 4))
        if k >= 2:
            a.set_xlabel("time [s]")
        if k == 0:
            a.legend(loc="upper right")
    s0, s1, a0, a1 = (float(exp1[n][-1]) for n in ("sigma0", "sigma1", "a0", "a1"))
    fig.suptitle(f"Experiment 1, preset {preset}: parameter estimates θ̂ (Eq. 7) of the paper's identifier; y-axes fit t ≥ 2 s (the first-second transient is clipped)\n"
                 f"recovered (Eq. 17): σ0 = {s0:.4g} N/(m·V), σ1 = {s1:.4g} N·s/m, a0 = {a0:.4g} V/N, "
                 f"a1 = {a1:.4g} 1/V", fontsize=10)
    return fig


def _fit_late(a, t, ys, t_from=2.0, pads=(0.1, 0.1)):
    """y-limits that fit the curves ``ys`` (and reference lines) for t ≥ t_from."""
    m = t >= min(t_from, t[-1] / 2)
    vals = np.concatenate([np.ravel(np.asarray(y)[m]) if np.ndim(y) else [float(y)] for y in ys])
    lo, hi = float(np.min(vals)), float(np.max(vals))
    pad = max(hi - lo, 0.05 * max(abs(lo), abs(hi)), 1e-9)
    a.set_ylim(lo - pads[0] * pad, hi + pads[1] * pad)


def fig_exp1_bank_recovered(exp1_bank: Mapping, preset: str, rates=None):
    """Fig. 3 for the observer bank: its 20 θ's carry no physical meaning one by one, so this shows
    what they say about the damper over time (docs/model.md §7): the yield force F_y(v) and the
    post-yield damping c(v) at 0, 1 and 2.25 V, the stiffness k and the force offset f0, each
    against the plant's high-velocity sliding values (dotted)."""
    return fig_exp1_recovered(exp1_bank, preset, "bank", rates)


def fig_exp1_bw_recovered(exp1_bw: Mapping, preset: str):
    """Fig. 3 for the Bouc-Wen bank (docs/model.md §8): F_y(v), c(v) at 0, 1, 2.25 V, k and f0 of the
    reported model over time against the plant's sliding values, and the reported model's ρ
    against the plant's 1/c1(v)."""
    return fig_exp1_recovered(exp1_bw, preset, "bw")


def fig_exp1_recovered(exp1: Mapping, preset: str, identifier: str = "bank", rates=None):
    """Fig. 3 for the banks (``identifier`` "bank" or "bw"): what their θ̂ say about the damper over
    time. For "bw" a third row shows ρ of the reported model (bw_rho) over time."""
    plt = _plt()
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    t = np.asarray(exp1["time"])
    if identifier == "bw":
        th = np.stack([np.asarray(exp1[f"bw_theta_{i}"]) for i in range(1, 24)], axis=-1)

        def rec(v):
            return bw_recovered(th, v)
        name = "Bouc-Wen bank"
    else:
        th = np.stack([np.asarray(exp1[f"bank_theta_{i}"]) for i in range(1, 21)], axis=-1)
        kw = {} if rates is None else {"rates": rates}

        def rec(v):
            return bank_recovered(th, v, **kw)
        name = "observer bank"
    ref = plant_sliding(preset, np.asarray(RECOVERED_VOLTAGES))
    rows = 3 if identifier == "bw" else 2
    fig = plt.figure(figsize=(10, 6.2 if rows == 2 else 8.4), layout="constrained")
    gs = fig.add_gridspec(rows, 2, height_ratios=[1.0, 1.0] + ([0.8] if rows == 3 else []))
    axes = np.empty((2, 2), dtype=object)
    axes[0, 0] = fig.add_subplot(gs[0, 0])
    for i, j in ((0, 1), (1, 0), (1, 1)):
        axes[i, j] = fig.add_subplot(gs[i, j], sharex=axes[0, 0])
    for a in (axes[0, 0], axes[0, 1], *((axes[1, 0], axes[1, 1]) if rows == 3 else ())):
        a.tick_params(labelbottom=False)
    for a, key, unit, title in ((axes[0, 0], "yield_force", "N", "yield force F_y(v)"),
                                (axes[0, 1], "post_yield_damping", "N·s/m", "post-yield damping c(v)")):
        curves, finals = [], []
        for v, c, r in zip(RECOVERED_VOLTAGES, VOLT_COLORS, ref[key]):
            y = rec(v)[key]
            a.plot(t, y, color=c, lw=1.1)
            a.axhline(r, color=c, ls=":", lw=1.3)
            curves += [y, r]
            finals.append(float(y[-1]))
        _fit_late(a, t, curves)
        a.set_title(f"{title}: final " + " / ".join(f"{x:.0f}" for x in finals) +
                    f" {unit}\n(plant " + " / ".join(f"{x:.0f}" for x in ref[key]) +
                    f") at 0 / 1 / 2.25 V", fontsize=9)
        a.set_ylabel(f"{'F_y' if key == 'yield_force' else 'c'} [{unit}]")
    for a, key, unit, title, refs in (
            (axes[1, 0], "stiffness", "N/m", "stiffness k = θ_x", ref["stiffness"]),
            (axes[1, 1], "force_offset", "N", "force offset f0 = θ_1", ref["force_offset"][:1])):
        y = rec(0.0)[key]
        a.plot(t, y, color="tab:purple", lw=1.0)
        if len(refs) > 1:
            a.axhspan(float(np.min(refs)), float(np.max(refs)), color="black", alpha=0.12)
            what = f"plant r(v)·k0 + k1 = {np.min(refs):.0f}-{np.max(refs):.0f} {unit} over 0-2.25 V (band)"
        else:
            a.axhline(float(refs[0]), color="black", ls=":", lw=1.3)
            what = f"plant −k1·x0 = {refs[0]:.4g} {unit}"
        _fit_late(a, t, [y, *refs])
        a.set_title(f"{title}: final {y[-1]:.4g} {unit}\n({what})", fontsize=9)
        a.set_ylabel(f"{key.replace('_', ' ')} [{unit}]")
        a.set_xlabel("time [s]")
    axes[0, 0].set_xlim(0, float(t[-1]))
    if rows == 3:
        for a in axes[1]:
            a.set_xlabel("")
        a = fig.add_subplot(gs[2, :], sharex=axes[0, 0])
        p = _preset(preset)
        c1 = p["c1a"] + p["c1b"] * np.asarray(RECOVERED_VOLTAGES)
        rho = np.asarray(exp1["bw_rho"], dtype=float)
        a.step(t[1:], 1e5 * rho[1:], where="post", color="tab:green", lw=1.2)
        a.axhspan(1e5 / float(np.max(c1)), 1e5 / float(np.min(c1)), color="black", alpha=0.12)
        for r in BW_RHOS:
            a.axhline(1e5 * r, color="gray", lw=0.5, ls=":")
        a.set_ylim(1e5 * min(BW_RHOS) - 0.3, 1e5 * max(BW_RHOS) + 0.3)
        a.set_ylabel("ρ [1e-5 m/(N·s)]")
        a.set_xlabel("time [s]")
        a.set_title(f"ρ of the reported model (the models' ρ dotted; final {1e5 * rho[-1]:.2g}e-5) against the "
                    f"plant's 1/c1(v) = {1e5 / float(np.max(c1)):.3g}-{1e5 / float(np.min(c1)):.3g}e-5 over 0-2.25 V "
                    "(band)", fontsize=9)
    handles = [Line2D([], [], color=c, lw=1.5, label=f"{v:g} V") for v, c in zip(RECOVERED_VOLTAGES, VOLT_COLORS)]
    handles += [Line2D([], [], color="gray", lw=1.1, label=f"{name} (solid)"),
                Line2D([], [], color="gray", lw=1.3, ls=":", label="plant sliding value (dotted)"),
                Patch(color="black", alpha=0.12, label="plant over 0-2.25 V (band)")]
    fig.legend(handles=handles, loc="outside lower center", ncols=len(handles), frameon=False)
    fig.suptitle(f"Experiment 1, preset {preset}: the {name}'s recovered quantities over time "
                 "(y-axes fit t ≥ 2 s); exp. 1 only reaches 1 V: the 2.25 V values are an extrapolation",
                 fontsize=10)
    return fig


# ---------------------------------------------------------------------------------------------
# experiment 2


def _segments(exp2, cycles: float = 1.0, period: float = 0.4):
    """Per voltage: the samples of the last ``cycles`` cycles of its segment."""
    s = sample_aligned(exp2)
    out = []
    for k, volts in enumerate(EXP2_VOLTAGES):
        t1 = (k + 1) * EXP2_SEGMENT - 1e-3
        m = _window(s, t1 - cycles * period, t1)
        out.append((volts, {n: np.asarray(a)[m] for n, a in s.items()}))
    return out


def _exp2_errors(models) -> dict:
    return {k: nrmse_exp2(r) for k, r in models.items()}


def _nrmse_label(errs: Mapping, i: int, digits: int = 2) -> str:
    return ", ".join(f"{SHORT.get(k, k)} {_pct(e[i], digits)}" for k, e in errs.items())


def fig_exp2_force(exp2, preset: str, show: float = 1.0):
    """Fig. 4: force over time at 0.75, 1.5, 2.25 V (the last ``show`` s of each 4 s segment),
    plant and each identified model (θ̂ frozen at the end of experiment 1)."""
    plt = _plt()
    models = _models(exp2)
    errs = _exp2_errors(models)
    segs = {k: _segments(r, cycles=show / 0.4) for k, r in models.items()}
    first = next(iter(segs.values()))
    fig, axes = plt.subplots(3, 1, figsize=(10, 7.0), sharey=True, layout="constrained")
    for i, a in enumerate(axes):
        volts, d = first[i]
        a.plot(d["time"], d["F_plant"], **PLANT)
        for ident, sg in segs.items():
            a.plot(sg[i][1]["time"], sg[i][1]["F_hat"], **_style(ident, lw=1.0))
        a.set_title(f"v = {volts:g} V — NRMSE {_nrmse_label(errs, i)}")
        a.set_ylabel("force [N]")
    axes[-1].set_xlabel("time [s]")
    _legend_top(fig, axes)
    fig.suptitle(f"Experiment 2 (validation, θ̂ frozen at the end of experiment 1), preset {preset}: "
                 "x = 1.5 sin(5πt) cm", fontsize=10)
    return fig


def _loops(exp2, preset, xkey, xlabel, scale, title):
    plt = _plt()
    models = _models(exp2)
    errs = _exp2_errors(models)
    segs = {k: _segments(r, cycles=1.0) for k, r in models.items()}
    first = next(iter(segs.values()))
    fig, axes = plt.subplots(1, 3, figsize=(11, 4.3), sharey=True, layout="constrained")
    for i, a in enumerate(axes):
        volts, d = first[i]
        a.plot(d[xkey] * scale, d["F_plant"], color="black", lw=1.4, label="plant (Bouc-Wen)")
        for ident, sg in segs.items():
            dd = sg[i][1]
            a.plot(dd[xkey] * scale, dd["F_hat"], **_style(ident, lw=1.3))
        a.set_title(f"v = {volts:g} V (NRMSE {_nrmse_label(errs, i, 1)})")
        a.set_xlabel(xlabel)
        a.axhline(0, color="gray", lw=0.5)
        a.axvline(0, color="gray", lw=0.5)
    axes[0].set_ylabel("force [N]")
    _legend_top(fig, axes)
    fig.suptitle(f"{title}, preset {preset} (last cycle of each voltage, θ̂ frozen)", fontsize=10)
    return fig


def fig_exp2_force_displacement(exp2, preset: str):
    """Fig. 5: force vs displacement at the three voltages."""
    return _loops(exp2, preset, "x", "displacement x [cm]", 100.0, "Experiment 2: force vs displacement")


def fig_exp2_force_velocity(exp2, preset: str):
    """Fig. 6: force vs velocity at the three voltages."""
    return _loops(exp2, preset, "xdot", "velocity ẋ [cm/s]", 100.0, "Experiment 2: force vs velocity")


# ---------------------------------------------------------------------------------------------
# what the identified models say: F_y(v) and c(v)


def fig_recovered(runs: Mapping[str, Mapping], voltages=None):
    """The recovered yield force F_y(v) and post-yield damping c(v), v in [0, 2.25] V, of each
    identifier at the end of experiment 1 (and of the bank identified on the broadband scenario,
    when given), against the plant's high-velocity sliding values (Eqs. 1a-1c with z saturated).

    ``runs`` = {preset: {identifier: {"exp1": result, "broadband": result (optional)}}}."""
    plt = _plt()
    v = np.linspace(0.0, 2.25, 91) if voltages is None else np.asarray(voltages)
    n = len(runs)
    fig, axes = plt.subplots(n, 2, figsize=(11, 3.9 * n), layout="constrained", squeeze=False)
    for row, (preset, per) in enumerate(runs.items()):
        ref = plant_sliding(preset, v)
        refm = plant_sliding(preset, np.asarray(RECOVERED_VOLTAGES))
        curves = {}
        for ident, r in per.items():
            if "exp1" in r:
                curves[(ident, "exp1")] = (_recovered_curve(ident, r["exp1"], v),
                                           _style(ident, lw=1.5))
        for ident, what in (("bank", "observer bank"), ("bw", "Bouc-Wen bank")):
            if ident in per and "broadband" in per[ident]:
                curves[(ident, "broadband")] = (
                    _recovered_curve(ident, per[ident]["broadband"], v),
                    _style(ident, lw=1.0, ls=(0, (6, 2)) if ident == "bw" else ":",
                           label=f"{what}, identified on the broadband scenario"))
        for col, (key, unit, title) in enumerate((("yield_force", "N", "yield force F_y(v)"),
                                                  ("post_yield_damping", "N·s/m", "post-yield damping c(v)"))):
            a = axes[row, col]
            a.axvspan(0, 1, color="tab:gray", alpha=0.1, label="voltages seen in experiment 1")
            a.plot(v, ref[key], color="black", lw=1.6, label="plant: sliding value (Eqs. 1a-1c)")
            a.plot(RECOVERED_VOLTAGES, refm[key], "o", color="black", ms=4, label="_")
            for (ident, scen), (rec, st) in curves.items():
                a.plot(v, rec[key], **st)
            a.set_xlim(0, 2.25)
            a.set_xlabel("voltage v [V]")
            a.set_ylabel(f"{key.replace('_', ' ')} [{unit}]")
            vals = ", ".join(f"{x:.0f}" for x in refm[key])
            a.set_title(f"{preset}: {title} — plant {vals} {unit} at 0/1/2.25 V")
            if key == "post_yield_damping":
                allv = np.concatenate([ref[key]] + [rec[key] for rec, _ in curves.values()])
                lo, hi = float(np.min(allv)), float(np.max(allv))
                a.set_ylim(lo - 0.1 * (hi - lo), hi + 0.1 * (hi - lo))
    _legend_top(fig, axes, ncols=3)
    fig.suptitle("What the identified models say about the damper: recovered F_y(v) and c(v) "
                 "(θ̂ at the end of experiment 1 unless noted)", fontsize=10)
    return fig


def _recovered_curve(ident: str, result: Mapping, v):
    if ident == "bw":
        return bw_recovered(final_bw_theta(result), v)
    if ident == "bank":
        return bank_recovered(final_bank_theta(result), v)
    return paper_recovered(final_theta(result), v)


# ---------------------------------------------------------------------------------------------
# the broadband scenario


def fig_broadband(runs: Mapping[str, Mapping], zoom=(18.5, 20.0), block: float = 0.5):
    """The broadband scenario (docs/results.md): the inputs, and per preset the force over
    ``zoom`` (plant and each identifier, identification on) and the RMS of the a-priori error per
    ``block`` s. ``runs`` = {preset: {identifier: broadband result}}."""
    plt = _plt()
    n = len(runs)
    fig = plt.figure(figsize=(11, 2.4 + 3.2 * n), layout="constrained")
    gs = fig.add_gridspec(1 + n, 2, height_ratios=[0.75] + [1.0] * n)
    first = next(iter(next(iter(runs.values())).values()))
    t = np.asarray(first["time"])
    ax = fig.add_subplot(gs[0, :])
    ax.plot(t, 100 * np.asarray(first["x"]), color="tab:brown", lw=0.8)
    ax.set_ylabel("x [cm]", color="tab:brown")
    ax.set_xlim(0, float(t[-1]))
    ax.set_xlabel("time [s]")
    axv = ax.twinx()
    axv.plot(t, first["v"], color="tab:purple", lw=0.9, drawstyle="steps-post")
    axv.set_ylabel("v [V]", color="tab:purple")
    axv.grid(False)
    ax.set_title("Broadband scenario: x = Σ 4 mm·sin(2π f_k t + φ_k), f = 0.7, 1.9, 3.1, 4.3, 6.1 Hz "
                 "(brown); v = 2.25·frac(⌊t/0.5⌋·(√5 − 1)/2) V (purple)")
    zoom_axes = []
    for row, (preset, models) in enumerate(runs.items(), start=1):
        aligned = {k: sample_aligned(r) for k, r in models.items()}
        s = next(iter(aligned.values()))
        a = fig.add_subplot(gs[row, 0])
        m = _window(s, *zoom)
        a.plot(s["time"][m], s["F_plant"][m], **PLANT)
        for ident, d in aligned.items():
            mm = _window(d, *zoom)
            a.plot(d["time"][mm], d["F_hat"][mm], **_style(ident, lw=1.0))
        a.set_xlim(*zoom)
        a.set_xlabel("time [s]")
        a.set_ylabel("force [N]")
        nr = ", ".join(f"{SHORT.get(k, k)} {_pct(nrmse_broadband(r))}" for k, r in models.items())
        a.set_title(f"{preset}: force, {zoom[0]:g}-{zoom[1]:g} s — NRMSE (5-20 s) {nr}")
        zoom_axes.append(a)
        ae = fig.add_subplot(gs[row, 1])
        tc, ((_, _, frms),) = _per_cycle(s["time"], block, s["F_plant"])
        ae.semilogy(tc, frms, color="gray", lw=1.0, drawstyle="steps-mid", label="RMS of the plant force F (scale)")
        for ident, d in aligned.items():
            _, ((_, _, erms),) = _per_cycle(d["time"], block, d["F_error"])
            ae.semilogy(tc, np.maximum(erms, 1e-3), **_style(ident, lw=1.1, ls="-", label="_"),
                        drawstyle="steps-mid")
        ae.axvspan(*BROADBAND_NRMSE_WINDOW, color="tab:green", alpha=0.05)
        ae.set_xlim(0, float(t[-1]))
        ae.set_xlabel("time [s]")
        ae.set_ylabel(f"RMS per {block:g} s [N]")
        ae.set_title(f"{preset}: a-priori error F − F̂ (window 5-20 s shaded)")
        zoom_axes.append(ae)
    _legend_top(fig, zoom_axes)
    return fig


# ---------------------------------------------------------------------------------------------
# the README's overview


def fig_overview(runs: Mapping[str, object]):
    """One compact figure for the README, per preset: the end of experiment 1, the F–ẋ loops of
    experiment 2 for each identifier, and the NRMSE of every experiment for each.

    ``runs`` = {preset: {identifier: {"exp1": result, "exp2": result, "broadband": result}}};
    the older {preset: (exp1, exp2)} (the paper's identifier only) is accepted too."""
    plt = _plt()
    from matplotlib.lines import Line2D

    norm = {}
    for preset, r in runs.items():
        if isinstance(r, tuple):
            r = {"paper": {"exp1": r[0], "exp2": r[1]}}
        norm[preset] = r
    idents = list(next(iter(norm.values())))
    n = len(norm)
    ncols = 2 + len(idents)
    fig, axes = plt.subplots(n, ncols, figsize=(4.0 * ncols, 3.6 * n), layout="constrained",
                             squeeze=False)
    for row, (preset, per) in enumerate(norm.items()):
        a = axes[row, 0]
        for k, (ident, r) in enumerate(per.items()):
            s = sample_aligned(r["exp1"])
            T = float(s["time"][-1])
            m = _window(s, T - 0.5, T)
            if k == 0:
                a.plot(s["time"][m], s["F_plant"][m], **PLANT)
            a.plot(s["time"][m], s["F_hat"][m], **_style(ident, lw=1.1))
        a.set_title(f"{preset}: exp. 1, last 0.5 s")
        a.set_xlabel("time [s]")
        a.set_ylabel("force [N]")
        for col, (ident, r) in enumerate(per.items(), start=1):
            a = axes[row, col]
            errs = nrmse_exp2(r["exp2"])
            for (volts, d), c in zip(_segments(r["exp2"]), VOLT_COLORS):
                a.plot(d["xdot"] * 100, d["F_plant"], color=c, lw=1.4)
                a.plot(d["xdot"] * 100, d["F_hat"], color=c, lw=1.1, ls=MODEL.get(ident, {}).get("ls", "--"))
            handles = [Line2D([], [], color="black", lw=1.3, label="plant (solid)"),
                       Line2D([], [], color="black", lw=1.1, ls=MODEL.get(ident, {}).get("ls", "--"),
                              label=f"{ident} (broken)")]
            handles += [Line2D([], [], color=c, lw=3, label=f"{v:g} V, NRMSE {100 * e:.1f} %")
                        for v, c, e in zip(EXP2_VOLTAGES, VOLT_COLORS, errs)]
            a.legend(handles=handles, loc="lower right", fontsize=7)
            a.set_xlabel("velocity ẋ [cm/s]")
            # two lines: on one, the titles of neighbouring panels ran into each other
            a.set_title(f"{preset}: exp. 2, F vs ẋ\n{NAME.get(ident, ident)}", fontsize=9)
        a = axes[row, ncols - 1]
        cats = ["exp. 1", *(f"exp. 2\n{v:g} V" for v in EXP2_VOLTAGES), "broad-\nband"]
        width = 0.8 / max(len(per), 1)
        for k, (ident, r) in enumerate(per.items()):
            vals = [nrmse_exp1(r["exp1"]), *nrmse_exp2(r["exp2"])]
            vals.append(nrmse_broadband(r["broadband"]) if "broadband" in r else np.nan)
            x = np.arange(len(cats)) + (k - (len(per) - 1) / 2) * width
            st = MODEL.get(ident, {})
            a.bar(x, 100 * np.asarray(vals), width, color=st.get("color", "gray"), alpha=0.8,
                  label=st.get("label", ident))
            for xi, yi in zip(x, vals):
                if np.isfinite(yi):
                    a.text(xi, 100 * yi, f"{100 * yi:.1f}", ha="center", va="bottom", fontsize=7)
        a.set_xticks(np.arange(len(cats)), cats)
        a.set_ylabel("force NRMSE [%]")
        a.set_title(f"{preset}: NRMSE of {'both' if len(per) == 2 else 'the'} identifiers")
        a.grid(axis="x", visible=False)
    handles = [Line2D([], [], **PLANT)] + [Line2D([], [], lw=1.2, **MODEL[k]) for k in idents if k in MODEL]
    fig.legend(handles=handles, loc="outside upper center", ncols=len(handles), frameon=False)
    return fig
