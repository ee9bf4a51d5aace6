"""Figures of the building co-simulation (examples/building.py). Each function returns a
matplotlib Figure; ``plots.save(fig, path)`` writes a PNG."""

from __future__ import annotations

from typing import Mapping

import numpy as np

from .plots import _plt



CASE_COLORS = {"uncontrolled": "0.55", "passive-off": "tab:blue", "passive-on": "tab:orange",
               "semi-active": "tab:green", "semi-active-bank": "tab:red", "semi-active-bw": "tab:brown",
               "clipped-optimal": "tab:purple"}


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


VOLTAGE_ZOOM = (0.45, 0.85)  # s: the strongest shaking of the 1/5-scale record


def fig_building_histories(runs: Mapping[str, Mapping], zoom=VOLTAGE_ZOOM):
    """Time histories: first-story drift, top-floor absolute acceleration, damper force over the
    whole record; the command voltage and the damper force of the controlled cases (with the
    desired force of the model-inverse cases) on a zoom of the strong motion."""
    plt = _plt()
    fig = plt.figure(figsize=(10, 11), constrained_layout=True)
    gs = fig.add_gridspec(5, 1)
    axes = [fig.add_subplot(gs[0])]
    axes += [fig.add_subplot(gs[i], sharex=axes[0]) for i in (1, 2)]
    zf = fig.add_subplot(gs[3])
    zv = fig.add_subplot(gs[4], sharex=zf)
    for case, r in runs.items():
        c = CASE_COLORS.get(case)
        lw = 0.9 if case != "uncontrolled" else 0.7
        t = r["time"]
        axes[0].plot(t, r["drift"][:, 0] * 1e3, color=c, lw=lw, label=case)
        axes[1].plot(t, r["a_abs"][:, 2], color=c, lw=lw, label=case)
        if "F" not in r:
            continue
        axes[2].plot(t, r["F"], color=c, lw=lw, label=case)
        m = (t >= zoom[0]) & (t <= zoom[1])
        if case not in ("passive-off", "passive-on"):
            zf.plot(t[m], r["F"][m], color=c, lw=1.0, label=f"{case}: F")
            fd = r.get("f_desired")
            if fd is not None and case.startswith("semi-active") and np.all(np.isfinite(fd[m])):
                zf.plot(t[m], fd[m], color=c, lw=0.8, ls=":", label=f"{case}: f_d")
            zv.plot(t[m], r["volts"][m], color=c, lw=0.9, drawstyle="steps-post", label=case)
    axes[0].set_ylabel("story-1 drift [mm]")
    axes[1].set_ylabel("floor-3 abs. accel. [m/s²]")
    axes[2].set_ylabel("damper force [N]")
    axes[2].set_xlabel("time [s]")
    axes[0].legend(loc="upper right", ncols=len(runs), fontsize=7)
    zf.set_ylabel("damper force [N]")
    zf.set_title(f"zoom {zoom[0]:g}-{zoom[1]:g} s: damper force F and desired force f_d (controlled cases)", fontsize=9)
    if zf.get_legend_handles_labels()[0]:  # empty without controlled cases (a partial run)
        zf.legend(loc="upper right", ncols=3, fontsize=7)
    zv.set_ylabel("command v [V]")
    zv.set_xlabel("time [s]")
    zv.set_title("command voltage (held over each 1 ms control period)", fontsize=9)
    if zv.get_legend_handles_labels()[0]:
        zv.legend(loc="upper right", ncols=3, fontsize=7)
    fig.suptitle("Time histories (El Centro N-S, 1/5 time scale)", fontsize=10)
    return fig


def fig_building_identified(runs: Mapping[str, Mapping], v_max: float, plant: Mapping | None = None):
    """What the FMU's online identifiers recovered during the earthquake, one column per run (the
    model-inverse cases: the paper's identifier, the observer bank and the Bouc-Wen bank). Top: the identified model's
    steady-sliding yield force F_y and post-yield damping c over time (the quantities of the outputs
    yield_force and post_yield_damping, evaluated from the current θ̂ at 0 V and at v_max, since the
    outputs themselves follow the command voltage; the output itself is the faint trace), with the
    plant's high-velocity sliding values at 0 V and v_max (``plant``: ``run.plant_sliding`` at
    [0, v_max]) as dotted lines. Bottom: the force the identifier fitted (the load cell) and its
    a-priori prediction F_hat, with the online NRMSE."""
    from .building import identified_sliding, identifier_nrmse

    plt = _plt()
    names = list(runs)
    fig, axes = plt.subplots(3, len(names), figsize=(5.6 * len(names), 8.4), squeeze=False, constrained_layout=True)
    quantities = (("yield_force", "yield force F_y [N]"), ("post_yield_damping", "post-yield damping c [N·s/m]"))
    for col, case in enumerate(names):
        r = runs[case]
        t = r["time"]
        ident = {2: "observer bank (docs/model.md §7)", 3: "Bouc-Wen bank (docs/model.md §8)"}.get(
            r.get("identifier_model", 1), "paper's LuGre identifier (Eq. 6)")
        s0, s1 = identified_sliding(r, 0.0), identified_sliding(r, v_max)
        for row, (key, label) in enumerate(quantities):
            a = axes[row, col]
            a.plot(t, r[key], color="0.6", lw=0.4, alpha=0.5,
                   label="output (at the latest sample's " + ("û)" if r.get("identifier_model", 1) == 3 else "v)"))
            a.plot(t, s0[key], color="tab:blue", lw=1.1, label="identified, 0 V")
            a.plot(t, s1[key], color="tab:red", lw=1.1, label=f"identified, {v_max:g} V")
            if plant is not None:
                for j, (c, lab) in enumerate((("tab:blue", "0 V"), ("tab:red", f"{v_max:g} V"))):
                    a.axhline(float(np.asarray(plant[key])[j]), color=c, ls=":", lw=1.2, label=f"plant, {lab}")
            ref = [float(np.max(np.abs(np.asarray(plant[key])))) if plant is not None else 0.0,
                   float(np.max(np.abs(s1[key][len(t) // 4:]))), float(np.max(np.abs(s0[key][len(t) // 4:])))]
            lim = 1.45 * max(ref)
            a.set_ylim(-0.15 * lim, lim)
            a.set_ylabel(label)
            if row == 0:
                a.set_title(f"{case}: {ident}", fontsize=9)
            a.legend(loc="upper right", ncols=3, fontsize=6.5)
        a = axes[2, col]
        tgt = r["F_hat"] + r["F_error"]
        a.plot(t, tgt, color="black", lw=0.8, label="plant force (load cell, fitted)")
        a.plot(t, r["F_hat"], color="tab:red", lw=0.7, ls="--", label="identified F_hat (a-priori)")
        a.set_title(f"identified vs plant force, online NRMSE over the run {100 * identifier_nrmse(r):.1f} %", fontsize=9)
        a.set_xlabel("time [s]")
        a.set_ylabel("damper force [N]")
        a.legend(loc="upper right", ncols=2, fontsize=7)
    fig.suptitle("Online identification during the earthquake (semi-active control with the inverse model): "
                 "recovered yield force and post-yield damping, and the identified vs plant force", fontsize=10)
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
