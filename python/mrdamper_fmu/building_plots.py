"""Figures of the building co-simulation (examples/building.py). Each function returns a
matplotlib Figure; ``plots.save(fig, path)`` writes a PNG."""

from __future__ import annotations

from typing import Mapping

import numpy as np

from .plots import THETA_UNITS, _plt



CASE_COLORS = {"uncontrolled": "0.55", "passive-off": "tab:blue", "passive-on": "tab:orange",
               "semi-active": "tab:green", "clipped-optimal": "tab:purple"}


def fig_building_peaks(peaks: Mapping[str, Mapping]):
    """Peak floor displacement, inter-story drift and absolute acceleration per floor and case."""
    plt = _plt()
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.8), constrained_layout=True)
    cases = list(peaks)
    width = 0.8 / len(cases)
    for a, (key, label, scale) in zip(axes, (("displacement", "peak displacement [mm]", 1e3),
                                             ("drift", "peak inter-story drift [mm]", 1e3),
                                             ("acceleration", "peak absolute acceleration [m/s²]", 1.0))):
        for j, case in enumerate(cases):
            vals = np.asarray(peaks[case][key]) * scale
            a.bar(np.arange(len(vals)) + (j - (len(cases) - 1) / 2) * width, vals, width,
                  color=CASE_COLORS.get(case, f"C{j}"), label=case)
        a.set_xticks(range(3), ["floor 1", "floor 2", "floor 3"] if key != "drift" else ["story 1", "story 2", "story 3"])
        a.set_ylabel(label)
    axes[0].legend(loc="upper left")
    fig.suptitle("Three-story frame (Dyke et al. 1996), El Centro 1940 N-S at 1/5 time scale: peak responses", fontsize=10)
    return fig


def fig_building_histories(runs: Mapping[str, Mapping]):
    """Time histories: first-story drift, top-floor absolute acceleration, damper force, voltage."""
    plt = _plt()
    fig, axes = plt.subplots(4, 1, figsize=(10, 9), sharex=True, constrained_layout=True)
    for case, r in runs.items():
        c = CASE_COLORS.get(case)
        lw = 0.9 if case != "uncontrolled" else 0.7
        axes[0].plot(r["time"], r["drift"][:, 0] * 1e3, color=c, lw=lw, label=case)
        axes[1].plot(r["time"], r["a_abs"][:, 2], color=c, lw=lw, label=case)
        if "F" in r:
            axes[2].plot(r["time"], r["F"], color=c, lw=lw, label=case)
            switching = case == "clipped-optimal"
            axes[3].plot(r["time"], r["volts"], color=c, lw=0.4 if switching else lw,
                         alpha=0.35 if switching else 1.0, label=case, zorder=1 if switching else 2)
    axes[0].set_ylabel("story-1 drift [mm]")
    axes[1].set_ylabel("floor-3 abs. accel. [m/s²]")
    axes[2].set_ylabel("damper force [N]")
    axes[3].set_ylabel("command v [V]")
    axes[3].set_xlabel("time [s]")
    axes[0].legend(loc="upper right", ncols=len(runs), fontsize=7)
    fig.suptitle("Time histories (El Centro N-S, 1/5 time scale)", fontsize=10)
    return fig


def fig_building_theta(run: Mapping, case: str):
    """Online θ̂ of the FMU's identifier during the earthquake, with plant and identified force."""
    plt = _plt()
    t = run["time"]
    fig, axes = plt.subplots(3, 2, figsize=(11, 7.2), constrained_layout=True)
    for k in range(4):
        a = axes.ravel()[k]
        a.plot(t, run[f"theta{k + 1}"], color=f"C{k}", lw=1.0)
        a.set_ylabel(f"θ̂{k + 1} [{THETA_UNITS[k]}]")
        a.ticklabel_format(axis="y", style="sci", scilimits=(-3, 4))
        a.set_title(f"θ̂{k + 1} (final {run[f'theta{k + 1}'][-1]:.3g})")
    a = fig.add_subplot(axes[2, 0].get_gridspec()[2, :])
    axes[2, 0].remove()
    axes[2, 1].remove()
    tgt = run["F_hat"] + run["F_error"]
    a.plot(t, tgt, color="black", lw=0.9, label="identifier target (tared plant force)")
    a.plot(t, run["F_hat"], color="tab:red", lw=0.8, ls="--", label="identified F̂ (a-priori)")
    e = np.sqrt(np.sum(run["F_error"][1:] ** 2) / np.sum(tgt[1:] ** 2))
    a.set_title(f"identifier target and a-priori prediction (NRMSE over the run {100 * e:.1f} %)")
    a.set_xlabel("time [s]")
    a.set_ylabel("force [N]")
    a.legend(loc="upper right", ncols=2)
    for ax in axes.ravel()[:4]:
        ax.set_xlabel("time [s]")
    fig.suptitle(f"Online LuGre identification during the earthquake ({case} case)", fontsize=10)
    return fig


def fig_building_loops(runs: Mapping[str, Mapping]):
    """Damper force vs damper displacement and velocity per case."""
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), constrained_layout=True)
    for case, r in runs.items():
        if "F" not in r:
            continue
        c = CASE_COLORS.get(case)
        axes[0].plot(r["x"] * 1e3, r["F"], color=c, lw=0.6, label=case)
        axes[1].plot(r["xdot"] * 1e2, r["F"], color=c, lw=0.6, label=case)
    axes[0].set_xlabel("damper displacement = floor-1 displacement [mm]")
    axes[1].set_xlabel("damper velocity [cm/s]")
    for a in axes:
        a.set_ylabel("damper force [N]")
        a.legend(loc="upper left")
    fig.suptitle("MR damper force during the earthquake (spencer1997 plant)", fontsize=10)
    return fig
