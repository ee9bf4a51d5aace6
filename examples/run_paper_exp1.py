#!/usr/bin/env python3
"""Experiment 1 of Alvarez & Jimenez (IFAC 2002) through MRDamper.fmu with fmpy.

Drives the FMU (FMI 2.0 Co-Simulation) with x = 1.15 sin(8.6 pi t) cm, v = |sin(1.2 pi t)| V for
36 s at 1 ms communication steps, the identifier fitting the plant's force online, and prints for
each preset and identifier model (FMU parameter identifier_model):
  paper (1, the paper's LuGre identifier): the final theta_hat, the recovered LuGre parameters
    (Eq. 17) and the force NRMSE over 6-36 s;
  bank (2, the observer bank of docs/model.md §7): the force NRMSE and what its 20 thetas say
    about the damper: yield force F_y and post-yield damping c at 0 / 1 / 2.25 V, stiffness k and
    force offset f0, next to the plant's high-velocity sliding values;
  bw (3, the Bouc-Wen bank of docs/model.md §8): the same from the 23 thetas of its reported
    model, and that model's rho (about 1/c1).

    python examples/run_paper_exp1.py [--fmu target/fmu/MRDamper.fmu] [--preset alvarez2002|spencer1997|all]
                                      [--identifier paper|bank|bw|all] [--csv OUT.csv]

The master loop is the one every test and the reference CLI use: at each communication point t_i
set the inputs, read the outputs, then fmi2DoStep(t_i, t_{i+1} - t_i). With the identifier's sample
period equal to the step, the outputs read at t_i (F_hat, F_error) belong to the sample at t_{i-1}.
"""

from __future__ import annotations

import argparse
import math
import shutil
import sys
from pathlib import Path

import fmpy
from fmpy.fmi2 import FMU2Slave

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_FMU = ROOT / "target" / "fmu" / "MRDamper.fmu"

# Plant parameter sets of the model (SI units), by FMU parameter name (the FMU's start values
# are alvarez2002), from the helpers package in python/ (installed by scripts/setup).
try:
    from mrdamper_fmu.presets import PRESETS
except ModuleNotFoundError:  # not pip-installed: use it from the repository
    sys.path.insert(0, str(ROOT / "python"))
    from mrdamper_fmu.presets import PRESETS
from mrdamper_fmu.run import bank_recovered, bw_recovered, plant_sliding  # noqa: E402  (§7, §8 formulas)

AMPLITUDE = 0.0115  # m (1.15 cm)
OMEGA = 8.6 * math.pi  # rad/s
VOLTAGE_OMEGA = 1.2 * math.pi  # rad/s
DURATION = 36.0  # s
STEP = 0.001  # s, = the identifier's default sample period
WINDOW = (6.0, 36.0)  # s, NRMSE window

BANK_THETA = [f"bank_theta_{i}" for i in range(1, 21)]
BW_THETA = [f"bw_theta_{i}" for i in range(1, 24)]
OUTPUTS = ["F", "F_hat", "F_error", "theta1", "theta2", "theta3", "theta4", "sigma0", "sigma1", "a0", "a1",
           *BANK_THETA, *BW_THETA, "bw_rho"]
IDENTIFIERS = {"paper": 1, "bank": 2, "bw": 3}  # FMU parameter identifier_model
VOLTAGES = (0.0, 1.0, 2.25)  # V, where the recovered quantities are reported


def exp1_inputs(t: float) -> tuple[float, float, float]:
    """x (m), xdot (m/s), v (V) at time t."""
    return (
        AMPLITUDE * math.sin(OMEGA * t),
        AMPLITUDE * OMEGA * math.cos(OMEGA * t),
        abs(math.sin(VOLTAGE_OMEGA * t)),
    )


def run_exp1(fmu_path: str, preset: str = "alvarez2002", csv_path: str | None = None,
             identifier: str = "paper") -> dict:
    """Runs experiment 1 through the FMU with the identifier model ``identifier`` ("paper", "bank"
    or "bw"); returns the times, inputs, final theta (and bank_theta, bw_theta), NRMSE, ..."""
    md = fmpy.read_model_description(fmu_path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipdir = fmpy.extract(fmu_path)
    fmu = FMU2Slave(
        guid=md.guid,
        unzipDirectory=unzipdir,
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName=f"exp1-{preset}-{identifier}",
    )
    in_vr = [vr["x"], vr["xdot"], vr["v"]]
    out_vr = [vr[n] for n in OUTPUTS]
    steps = int(round(DURATION / STEP))
    times = [i * STEP for i in range(steps + 1)]
    inputs = [exp1_inputs(t) for t in times]
    rows = []
    try:
        fmu.instantiate()
        fmu.setupExperiment(startTime=times[0])
        params = PRESETS[preset]
        fmu.setReal([vr[n] for n in params], list(params.values()))
        fmu.setInteger([vr["identifier_model"]], [IDENTIFIERS[identifier]])
        fmu.enterInitializationMode()
        fmu.setReal(in_vr, inputs[0])
        fmu.exitInitializationMode()
        for i, t in enumerate(times):
            fmu.setReal(in_vr, inputs[i])
            rows.append(fmu.getReal(out_vr))
            if i < steps:
                fmu.doStep(currentCommunicationPoint=t, communicationStepSize=times[i + 1] - t)
        fmu.terminate()
    finally:
        if fmu.component is not None:
            fmu.freeInstance()
        shutil.rmtree(unzipdir, ignore_errors=True)

    # Row i (i >= 1) carries the identifier sample at t_{i-1} = (i-1)*Ts: its a-priori error
    # F_error and its target F_hat + F_error.
    col = {n: k for k, n in enumerate(OUTPUTS)}
    sum_err = sum_tgt = 0.0
    for i in range(1, len(rows)):
        t_sample = (i - 1) * STEP
        if WINDOW[0] <= t_sample <= WINDOW[1]:
            e = rows[i][col["F_error"]]
            target = rows[i][col["F_hat"]] + e
            sum_err += e * e
            sum_tgt += target * target
    last = rows[-1]
    if csv_path:
        with open(csv_path, "w") as f:
            f.write(",".join(["time", "x", "xdot", "v", *OUTPUTS]) + "\n")
            for t, u, r in zip(times, inputs, rows):
                f.write(",".join(repr(v) for v in (t, *u, *r)) + "\n")
    bank_theta = [last[col[n]] for n in BANK_THETA]
    bw_theta = [last[col[n]] for n in BW_THETA]
    return {
        "preset": preset,
        "identifier": identifier,
        "time": times,
        "inputs": inputs,
        "theta": [last[col[f"theta{k}"]] for k in range(1, 5)],
        "recovered": {n: last[col[n]] for n in ("sigma0", "sigma1", "a0", "a1")},
        "bank_theta": bank_theta,
        "bank_recovered": {k: [float(x) for x in v] for k, v in bank_recovered(bank_theta, list(VOLTAGES)).items()},
        "bw_theta": bw_theta,
        "bw_rho": last[col["bw_rho"]],
        "bw_recovered": {k: [float(x) for x in v] for k, v in bw_recovered(bw_theta, list(VOLTAGES)).items()},
        "nrmse": math.sqrt(sum_err / sum_tgt),
    }


def _slash(values, fmt="{:.1f}") -> str:
    return " / ".join(fmt.format(v) for v in values)


def print_result(r: dict) -> None:
    """The lines of one preset x identifier."""
    if r["identifier"] == "paper":
        th, rec = r["theta"], r["recovered"]
        print("  identifier paper (the paper's LuGre model, Eq. 6):")
        print(f"    theta_hat = [{th[0]:.6e}, {th[1]:.6e}, {th[2]:.6e}, {th[3]:.6e}]")
        print(
            f"    sigma0 = {rec['sigma0']:.6e} N/(m V), sigma1 = {rec['sigma1']:.6e} N s/m, "
            f"a0 = {rec['a0']:.6e} V/N, a1 = {rec['a1']:.6e} 1/V"
        )
    else:
        bw = r["identifier"] == "bw"
        b = r["bw_recovered" if bw else "bank_recovered"]
        p = plant_sliding(r["preset"], list(VOLTAGES))
        volts = " / ".join(f"{v:g}" for v in VOLTAGES)
        if bw:
            c1 = [PRESETS[r["preset"]]["c1a"] + PRESETS[r["preset"]]["c1b"] * v for v in (0.0, 2.25)]
            print(f"  identifier bw (Bouc-Wen bank, docs/model.md §8; reported model rho = {r['bw_rho']:g} m/(N s), "
                  f"plant 1/c1 = {1 / c1[0]:.3g}-{1 / c1[1]:.3g}):")
        else:
            print("  identifier bank (observer bank, docs/model.md §7; plant = its high-velocity sliding values):")
        print(f"    F_y = {_slash(b['yield_force'])} N at {volts} V (plant {_slash(p['yield_force'])})")
        print(f"    c   = {_slash(b['post_yield_damping'])} N s/m at {volts} V (plant {_slash(p['post_yield_damping'])})")
        print(f"    k   = {b['stiffness'][0]:.1f} N/m (plant r*k0 + k1 = {_slash(p['stiffness'])} at {volts} V), "
              f"f0 = {b['force_offset'][0]:.2f} N (plant -k1*x0 = {p['force_offset'][0]:.2f})")
    print(f"    force NRMSE over {WINDOW[0]:g}-{WINDOW[1]:g} s: {100 * r['nrmse']:.3f} %")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--fmu", default=str(DEFAULT_FMU), help="path of MRDamper.fmu (default: %(default)s)")
    parser.add_argument("--preset", default="all", choices=[*PRESETS, "all"], help="plant parameter set (default: all)")
    parser.add_argument("--identifier", default="all", choices=[*IDENTIFIERS, "all"],
                        help="identifier model: paper, bank, bw or all (default: all)")
    parser.add_argument("--csv", help="write the run (time, inputs, outputs) to this CSV (one preset and identifier only)")
    args = parser.parse_args(argv)
    if not Path(args.fmu).is_file():
        print(f"error: {args.fmu} not found (build it with: python3 packaging/build_fmu.py)", file=sys.stderr)
        return 1
    presets = list(PRESETS) if args.preset == "all" else [args.preset]
    identifiers = list(IDENTIFIERS) if args.identifier == "all" else [args.identifier]
    if args.csv and (len(presets) > 1 or len(identifiers) > 1):
        parser.error("--csv needs a single --preset and a single --identifier")
    for preset in presets:
        results = [run_exp1(args.fmu, preset, args.csv, identifier) for identifier in identifiers]
        print(f"paper experiment 1 through {Path(args.fmu).name}, preset {preset}: t = {results[0]['time'][-1]:g} s")
        for r in results:
            print_result(r)
    return 0


if __name__ == "__main__":
    sys.exit(main())
