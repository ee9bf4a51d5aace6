"""Figures of the paper reproduction (Alvarez & Jiménez 2002, Figs. 2-6); those of the building
co-simulation are in ``building_plots``. Each function returns a matplotlib Figure;
``save(fig, path)`` writes a PNG.

Plant force = the force the identifier fitted (F_hat + F_error of each sample); identified force =
the a-priori LuGre prediction F_hat of the same sample (see ``run.sample_aligned``).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from .run import EXP2_SEGMENT, EXP2_VOLTAGES, nrmse_exp1, nrmse_exp2, sample_aligned

PLANT = dict(color="black", lw=1.1, label="plant (Bouc-Wen)")
IDENT = dict(color="tab:red", lw=1.0, ls="--", label="identified (LuGre)")
THETA_UNITS = ("N/(m·V)", "N·s/m²", "N·s/(m²·V)", "N·s/m")
VOLT_COLORS = ("tab:blue", "tab:orange", "tab:green")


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
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(p, dpi=dpi, bbox_inches="tight", metadata={"Software": None})
    import matplotlib.pyplot as plt

    plt.close(fig)
    return p


def _window(s, t0, t1):
    m = (s["time"] >= t0) & (s["time"] <= t1)
    return m


# ---------------------------------------------------------------------------------------------
# experiment 1


def fig_exp1_force(exp1: Mapping, preset: str, start=(0.0, 1.5), end=None):
    """Fig. 2: plant and identified force over the whole run, with zooms on the start and the end."""
    plt = _plt()
    s = sample_aligned(exp1)
    T = float(s["time"][-1])
    end = end or (T - 1.5, T)
    fig = plt.figure(figsize=(10, 6.2), constrained_layout=True)
    gs = fig.add_gridspec(3, 2, height_ratios=[2.2, 0.8, 2.2])
    ax = fig.add_subplot(gs[0, :])
    ax.plot(s["time"], s["F_plant"], **PLANT)
    ax.plot(s["time"], s["F_hat"], **{**IDENT, "lw": 0.6})
    ax.axvspan(*start, color="tab:blue", alpha=0.08)
    ax.axvspan(*end, color="tab:blue", alpha=0.08)
    ax.set_ylabel("force [N]")
    ax.set_xlim(0, T)
    ax.set_title(f"Experiment 1 (identification), preset {preset}: x = 1.15 sin(8.6πt) cm, "
                 f"v = |sin(1.2πt)| V — NRMSE (6-36 s) = {100 * nrmse_exp1(exp1):.2f} %")
    ax.legend(loc="upper right", ncols=2)
    axv = fig.add_subplot(gs[1, :], sharex=ax)
    axv.plot(s["time"], s["v"], color="tab:purple", lw=0.8)
    axv.set_ylabel("v [V]")
    axv.set_xlabel("time [s]")
    for k, (t0, t1, what) in enumerate(((*start, "start: identification transient"),
                                        (*end, "end: converged estimate"))):
        a = fig.add_subplot(gs[2, k])
        m = _window(s, t0, t1)
        a.plot(s["time"][m], s["F_plant"][m], **PLANT)
        a.plot(s["time"][m], s["F_hat"][m], **IDENT)
        a.set_xlim(t0, t1)
        a.set_title(f"{what} ({t0:.1f}-{t1:.1f} s)")
        a.set_xlabel("time [s]")
        if k == 0:
            a.set_ylabel("force [N]")
            a.legend(loc="lower right")
    return fig


def fig_exp1_theta(exp1: Mapping, preset: str, reference: Sequence[float] | None = None):
    """Fig. 3: θ̂1..θ̂4 over time, final values and recovered LuGre parameters."""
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
    fig.suptitle(f"Experiment 1, preset {preset}: parameter estimates θ̂ (Eq. 7); y-axes fit t ≥ 2 s (the first-second transient is clipped)\n"
                 f"recovered (Eq. 17): σ0 = {s0:.4g} N/(m·V), σ1 = {s1:.4g} N·s/m, a0 = {a0:.4g} V/N, "
                 f"a1 = {a1:.4g} 1/V", fontsize=10)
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


def fig_exp2_force(exp2: Mapping, preset: str, show: float = 1.0):
    """Fig. 4: force over time at 0.75, 1.5, 2.25 V (the last ``show`` s of each 4 s segment)."""
    plt = _plt()
    errs = nrmse_exp2(exp2)
    fig, axes = plt.subplots(3, 1, figsize=(10, 6.5), sharey=True, constrained_layout=True)
    for (volts, d), a, e in zip(_segments(exp2, cycles=show / 0.4), axes, errs):
        a.plot(d["time"], d["F_plant"], **PLANT)
        a.plot(d["time"], d["F_hat"], **IDENT)
        a.set_title(f"v = {volts:g} V — NRMSE {100 * e:.2f} %")
        a.set_ylabel("force [N]")
    axes[0].legend(loc="upper right", ncols=2)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(f"Experiment 2 (validation, θ̂ frozen at the end of experiment 1), preset {preset}: "
                 "x = 1.5 sin(5πt) cm", fontsize=10)
    return fig


def _loops(exp2, preset, xkey, xlabel, scale, title):
    plt = _plt()
    errs = nrmse_exp2(exp2)
    fig, axes = plt.subplots(1, 3, figsize=(11, 3.9), sharey=True, constrained_layout=True)
    for (volts, d), a, e, c in zip(_segments(exp2, cycles=1.0), axes, errs, VOLT_COLORS):
        a.plot(d[xkey] * scale, d["F_plant"], color="black", lw=1.3, label="plant (Bouc-Wen)")
        a.plot(d[xkey] * scale, d["F_hat"], color=c, lw=1.3, ls="--", label="identified (LuGre)")
        a.set_title(f"v = {volts:g} V (NRMSE {100 * e:.1f} %)")
        a.set_xlabel(xlabel)
        a.axhline(0, color="gray", lw=0.5)
        a.axvline(0, color="gray", lw=0.5)
        a.legend(loc="upper left")
    axes[0].set_ylabel("force [N]")
    fig.suptitle(f"{title}, preset {preset} (last cycle of each voltage)", fontsize=10)
    return fig


def fig_exp2_force_displacement(exp2: Mapping, preset: str):
    """Fig. 5: force vs displacement at the three voltages."""
    return _loops(exp2, preset, "x", "displacement x [cm]", 100.0, "Experiment 2: force vs displacement")


def fig_exp2_force_velocity(exp2: Mapping, preset: str):
    """Fig. 6: force vs velocity at the three voltages."""
    return _loops(exp2, preset, "xdot", "velocity ẋ [cm/s]", 100.0, "Experiment 2: force vs velocity")


def fig_overview(runs: Mapping[str, tuple[Mapping, Mapping]]):
    """One compact figure for the README: per preset, the end of experiment 1 and the F–x and F–ẋ
    loops of experiment 2. ``runs`` = {preset: (exp1, exp2)}."""
    plt = _plt()
    n = len(runs)
    fig, axes = plt.subplots(n, 3, figsize=(12, 3.4 * n), constrained_layout=True, squeeze=False)
    for row, (preset, (exp1, exp2)) in enumerate(runs.items()):
        s = sample_aligned(exp1)
        T = float(s["time"][-1])
        m = _window(s, T - 0.5, T)
        a = axes[row, 0]
        a.plot(s["time"][m], s["F_plant"][m], **PLANT)
        a.plot(s["time"][m], s["F_hat"][m], **IDENT)
        a.set_title(f"{preset}: exp. 1, last 0.5 s (NRMSE {100 * nrmse_exp1(exp1):.1f} %)")
        a.set_xlabel("time [s]")
        a.set_ylabel("force [N]")
        a.legend(loc="lower right")
        errs = nrmse_exp2(exp2)
        from matplotlib.lines import Line2D

        handles = [Line2D([], [], color="black", lw=1.3, label="plant (solid)"),
                   Line2D([], [], color="black", lw=1.1, ls="--", label="LuGre (dashed)")]
        handles += [Line2D([], [], color=c, lw=3, label=f"{v:g} V, NRMSE {100 * e:.1f} %")
                    for v, c, e in zip(EXP2_VOLTAGES, VOLT_COLORS, errs)]
        for col, (key, label) in enumerate((("x", "displacement x [cm]"), ("xdot", "velocity ẋ [cm/s]")), start=1):
            a = axes[row, col]
            for (volts, d), c in zip(_segments(exp2), VOLT_COLORS):
                a.plot(d[key] * 100, d["F_plant"], color=c, lw=1.3)
                a.plot(d[key] * 100, d["F_hat"], color=c, lw=1.1, ls="--")
            a.set_xlabel(label)
            a.set_title(f"{preset}: exp. 2, force vs {'displacement' if key == 'x' else 'velocity'}")
            a.legend(handles=handles, loc="center" if key == "x" else "lower right", fontsize=7)
    return fig
