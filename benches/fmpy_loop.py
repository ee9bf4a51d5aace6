"""Python-side cost of the FMU: fmpy's low-level FMU2Slave loop, one step = setReal(x, xdot, v)
+ doStep + getReal(F and four estimates), experiment 1 with the spencer1997 preset at 1 ms, for
the three identifier models (setInteger of identifier_model before initialisation): the paper's
identifier reads theta1..4, the observer bank and the Bouc-Wen bank their recovered yield_force,
post_yield_damping, stiffness_hat and force_offset (as benches/common/mod.rs and benches/harness.c).

    .venv/bin/python benches/fmpy_loop.py target/fmu/MRDamper.fmu [seconds]

Prints, per model, µs per step for the FMU, and for a loop with doStep skipped (fmpy's own call
overhead); their difference is the FMU's share, which a short run (the smoke test's 0.05 s) cannot
resolve from the timing noise: a difference below zero is printed as that.
"""

import math
import shutil
import sys
import time

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

# identifier_model: (name, the outputs read after F)
MODELS = {1: ("paper", ("theta1", "theta2", "theta3", "theta4")),
          2: ("bank", ("yield_force", "post_yield_damping", "stiffness_hat", "force_offset")),
          3: ("bw", ("yield_force", "post_yield_damping", "stiffness_hat", "force_offset"))}

SPENCER1997 = dict(c0a=2100, c0b=350, k0=4690, c1a=28300, c1b=295, k1=500, x0=0.143,
                   alpha_a=14000, alpha_b=69500, gamma=3.63e6, beta=3.63e6, A=301, n=2, eta=190)


def run(path, seconds, step, model=1, do_steps=True):
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipped = extract(path)
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bench")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.setReal([vr[k] for k in SPENCER1997], [float(v) for v in SPENCER1997.values()])
    fmu.setInteger([vr["identifier_model"]], [model])
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    inputs = [vr["x"], vr["xdot"], vr["v"]]
    outputs = [vr[k] for k in ("F",) + MODELS[model][1]]
    n = round(seconds / step)
    w = 8.6 * math.pi
    values = [[0.0115 * math.sin(w * k * step), 0.0115 * w * math.cos(w * k * step),
               abs(math.sin(1.2 * math.pi * k * step))] for k in range(n)]
    start = time.perf_counter()
    for k in range(n):
        fmu.setReal(inputs, values[k])
        if do_steps:
            fmu.doStep(k * step, step)
        fmu.getReal(outputs)
    elapsed = time.perf_counter() - start
    fmu.terminate()
    fmu.freeInstance()
    shutil.rmtree(unzipped, ignore_errors=True)
    return elapsed / n * 1e6


if __name__ == "__main__":
    path = sys.argv[1]
    seconds = float(sys.argv[2]) if len(sys.argv) > 2 else 10.0
    for model, (name, _) in MODELS.items():
        with_step = min(run(path, seconds, 1e-3, model) for _ in range(3))
        without = min(run(path, seconds, 1e-3, model, do_steps=False) for _ in range(3))
        share = with_step - without
        print(f"fmpy loop, {name} (identifier_model {model}): {with_step:.2f} us/step with doStep, "
              f"{without:.2f} us/step setReal+getReal only (fmpy's own overhead), "
              + (f"FMU share {share:.2f} us" if share >= 0 else "FMU share below this run's timing noise"))
