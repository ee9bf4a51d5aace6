"""The packaged FMU as an importer sees it: fmpy's validation, the interface contract (docs/interface.md) in the
model description, and fmpy.simulate_fmu with the default experiment."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
import zipfile

import fmpy
from fmpy.validation import validate_fmu
import numpy as np

from fmu_harness import BW_THETA, INPUTS, INTEGER_OUTPUTS, OUTPUTS, PRESETS, THETA

PLANT = list(PRESETS["alvarez2002"])
IDENTIFIER = {
    # name: (type, variability, start)
    "identification_enabled": ("Boolean", "tunable", "true"),
    "identifier_source": ("Integer", "fixed", 1.0),
    "lambda": ("Real", "tunable", 0.999),
    "sample_period": ("Real", "fixed", 0.001),
    "sigma2": ("Real", "fixed", 2060.0),
    "theta1_start": ("Real", "fixed", 0.0),
    "theta2_start": ("Real", "fixed", 0.0),
    "theta3_start": ("Real", "fixed", 0.0),
    "theta4_start": ("Real", "fixed", 0.0),
    "P0_1": ("Real", "fixed", 1e10),
    "P0_2": ("Real", "fixed", 1e14),
    "P0_3": ("Real", "fixed", 1e14),
    "P0_4": ("Real", "fixed", 1e10),
    "sigma1_min": ("Real", "fixed", 100.0),
    "kappa_min": ("Real", "fixed", 4000.0),
    "covariance_trace_max": ("Real", "fixed", 1e4),
    "tolerance": ("Real", "fixed", None),  # chosen by the implementation
    # beyond the paper: the excitation dead zone (docs/model.md §3; 0 switches it off)
    "excitation_min": ("Real", "fixed", 1.0),
    # the observer bank (docs/model.md §7)
    "identifier_model": ("Integer", "fixed", 1.0),
    "bank_rate_1": ("Real", "fixed", 3000.0),
    "bank_rate_2": ("Real", "fixed", 10000.0),
    "bank_rate_3": ("Real", "fixed", 30000.0),
    "bank_rate_4": ("Real", "fixed", 100000.0),
    "bank_P0": ("Real", "fixed", 100.0),
    "bank_covariance_trace_max": ("Real", "fixed", 1e6),
    # a bank identified before, frozen (docs/model.md §7; experiment 2 of the bank)
    **{f"bank_theta_start_{i}": ("Real", "fixed", 0.0) for i in range(1, 21)},
    # the Bouc-Wen bank and the general inverse (docs/model.md §8, the last section of docs/interface.md)
    **{f"bw_rate_{j}": ("Real", "fixed", r) for j, r in enumerate((2000.0, 5000.0, 10000.0, 20000.0, 50000.0, 100000.0), 1)},
    **{f"bw_rho_{m}": ("Real", "fixed", r) for m, r in enumerate((1.5e-5, 2e-5, 2.5e-5, 3e-5, 3.5e-5, 4e-5), 1)},
    "bw_eta": ("Real", "fixed", 200.0),
    "bw_selection_time": ("Real", "fixed", 0.5),
    "bw_P0": ("Real", "fixed", 100.0),
    "bw_covariance_trace_max": ("Real", "fixed", 1e6),
    **{f"bw_theta_start_{i}": ("Real", "fixed", 0.0) for i in range(1, 24)},
    "v_max": ("Real", "tunable", 2.25),
}
UNITS = {
    "x": "m",
    "xdot": "m/s",
    "v": "V",
    "F_measured": "N",
    "F": "N",
    "F_hat": "N",
    "F_error": "N",
    "z_hat": "m",
    "z": "m",
    "y": "m",
    "u": "V",
    "sample_period": "s",
    "sigma2": "N.s/m",
    "sigma1_min": "N.s/m",
    "kappa_min": "1/m",
    "bank_rate_1": "1/m",
    "yield_force": "N",
    "post_yield_damping": "N.s/m",
    "stiffness_hat": "N/m",
    "force_offset": "N",
    "F_hat_v0": "N",
    "dF_hat_dv": "N/V",
    # the SI unit of each term's coefficient (docs/model.md §7 order): observer 1, then x and 1
    "bank_theta_1": "N/m",
    "bank_theta_2": "N/(m.V)",
    "bank_theta_3": "N.s/m2",
    "bank_theta_4": "N.s/(m2.V)",
    "bank_theta_17": "N.s/m",
    "bank_theta_18": "N.s/(m.V)",
    "bank_theta_19": "N/m",
    "bank_theta_20": "N",
    # the Bouc-Wen bank (docs/model.md §8 order): w_j·Q (w dimensionless), ẋ·Q, x, 1
    "F_desired": "N",
    "bw_rate_1": "1/m",
    "bw_rho_1": "m/(N.s)",
    "bw_rho": "m/(N.s)",
    "bw_eta": "1/s",
    "bw_selection_time": "s",
    "v_max": "V",
    "u_hat": "V",
    "d2F_hat_dv2": "N/V2",
    "v_inverse": "V",
    **{f"bw_theta_{3 * j + 1}": "N" for j in range(6)},
    **{f"bw_theta_{3 * j + 2}": "N/V" for j in range(6)},
    **{f"bw_theta_{3 * j + 3}": "N/V2" for j in range(6)},
    "bw_theta_19": "N.s/m",
    "bw_theta_20": "N.s/(m.V)",
    "bw_theta_21": "N.s/(m.V2)",
    "bw_theta_22": "N/m",
    "bw_theta_23": "N",
    **{f"bw_theta_start_{i}": u for i, u in ((1, "N"), (2, "N/V"), (3, "N/V2"), (19, "N.s/m"), (22, "N/m"), (23, "N"))},
}


def test_validate_fmu_reports_no_problem(fmu_path):
    problems = validate_fmu(str(fmu_path))
    assert problems == [], "\n".join(problems)


def test_archive_layout(fmu_path):
    with zipfile.ZipFile(fmu_path) as z:
        names = set(z.namelist())
        assert z.testzip() is None
    assert {"modelDescription.xml", "binaries/linux64/MRDamper.so", "documentation/index.html"} <= names
    assert "linux64" in fmpy.supported_platforms(str(fmu_path))


def test_model_description_is_the_interface_contract(model_description):
    md = model_description
    assert md.fmiVersion == "2.0"
    assert md.modelName == "MRDamper"
    assert md.modelExchange is None and md.coSimulation is not None
    cs = md.coSimulation
    assert cs.modelIdentifier == "MRDamper"
    assert cs.canHandleVariableCommunicationStepSize
    assert cs.canInterpolateInputs
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate
    assert cs.canNotUseMemoryManagementFunctions
    assert not cs.canBeInstantiatedOnlyOncePerProcess
    de = md.defaultExperiment
    assert (float(de.startTime), float(de.stopTime), float(de.stepSize)) == (0.0, 36.0, 0.001)
    assert {"logStatusWarning", "logStatusError", "logAll"} <= {c.name for c in md.logCategories}

    v = {x.name: x for x in md.modelVariables}
    expected = set(INPUTS) | set(OUTPUTS) | set(INTEGER_OUTPUTS) | set(PLANT) | set(IDENTIFIER)
    assert set(v) == expected, f"extra: {set(v) - expected}, missing: {expected - set(v)}"
    for name in INPUTS:
        assert (v[name].causality, v[name].variability, v[name].type) == ("input", "continuous", "Real")
        assert float(v[name].start) == 0.0
    for name in OUTPUTS:
        assert (v[name].causality, v[name].type) == ("output", "Real"), name
    for name in INTEGER_OUTPUTS:  # bw_selected: the index of the reported model
        assert (v[name].causality, v[name].variability, v[name].type) == ("output", "discrete", "Integer"), name
    for name, value in PRESETS["alvarez2002"].items():
        var = v[name]
        assert (var.causality, var.variability, var.type) == ("parameter", "fixed", "Real"), name
        assert float(var.start) == value, f"{name} start {var.start} != alvarez2002 {value}"
    for name, (type_, variability, start) in IDENTIFIER.items():
        var = v[name]
        assert (var.causality, var.variability, var.type) == ("parameter", variability, type_), name
        if start is not None:
            got = str(var.start).lower() if type_ == "Boolean" else float(var.start)
            assert got == start, f"{name}: start {var.start!r}, docs/interface.md says {start!r}"
    units = {u.name for u in md.unitDefinitions}
    for var in md.modelVariables:
        if var.type == "Real":
            assert var.unit in units, f"{var.name}: unit {var.unit!r} not in UnitDefinitions"
        assert var.description, f"{var.name} has no description"
    for name, unit in UNITS.items():
        assert v[name].unit == unit, f"{name}: unit {v[name].unit}, expected {unit}"

    # ModelStructure: every output listed; F depends directly on x and xdot, F_hat and theta don't
    outputs = {u.variable.name: {d.name for d in (u.dependencies or [])} for u in md.outputs}
    assert set(outputs) == set(OUTPUTS) | set(INTEGER_OUTPUTS)
    assert {"x", "xdot"} <= outputs["F"]
    for name in ("F_hat", "F_error", *THETA, "yield_force", "bank_theta_1", *BW_THETA, "bw_rho", "bw_selected"):
        assert not (outputs[name] & set(INPUTS)), f"{name} must not depend on inputs directly"
    # the inverse model is evaluated at the current inputs (docs/interface.md)
    assert outputs["F_hat_v0"] == {"x", "xdot"} and outputs["dF_hat_dv"] == {"xdot"}
    assert outputs["d2F_hat_dv2"] <= {"x", "xdot"}
    # v_inverse depends on F_desired, x, xdot and (its fallback) F_measured; nothing else on F_desired
    assert outputs["v_inverse"] == {"x", "xdot", "F_measured", "F_desired"}
    for name, deps in outputs.items():
        if name != "v_inverse":
            assert "F_desired" not in deps, f"{name} must not depend on F_desired"
    assert {u.variable.name for u in md.initialUnknowns} == set(OUTPUTS) | set(INTEGER_OUTPUTS)


def test_inputs_carry_start_values_and_no_initial(fmu_path):
    """Checked on the XML itself (fmpy fills in the default 'initial' when reading)."""
    with zipfile.ZipFile(fmu_path) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    inputs = [sv for sv in root.iter("ScalarVariable") if sv.get("causality") == "input"]
    assert sorted(sv.get("name") for sv in inputs) == sorted(INPUTS)
    for sv in inputs:
        assert sv.get("initial") is None, sv.get("name")
        assert sv.find("Real").get("start") is not None, sv.get("name")


def test_version_and_types_platform(damper):
    d = damper("version")
    assert d.fmu.getVersion() == "2.0"
    assert d.fmu.getTypesPlatform() == "default"


def test_simulate_fmu_default_experiment(fmu_path):
    """fmpy's own master with the model description's DefaultExperiment and no inputs. fmpy
    samples at the stepSize doubled until at most 1000 intervals: 0.064 s, 564 rows."""
    result = fmpy.simulate_fmu(str(fmu_path))
    interval = 0.001
    while 36.0 / interval > 1000:
        interval *= 2
    assert len(result) == math.ceil(36.0 / interval) + 1, len(result)
    assert result["time"][0] == 0.0 and abs(result["time"][-1] - 36.0) < 1e-9
    for name in OUTPUTS:
        assert np.all(np.isfinite(result[name])), name
    # no motion, no voltage: no force, nothing to identify
    assert np.all(result["F"] == 0.0)


def test_simulate_fmu_experiment1_inputs(fmu_path, cli):
    """fmpy's master driving experiment 1's inputs (linear interpolation of the CLI's samples)
    over the default experiment's 36 s at 1 ms communication steps: it must end at the CLI's
    theta. fmpy sets the inputs of t_i and steps like the CLI; only its interpolation and time
    keeping may round, hence rtol 1e-9."""
    table = cli.exp1()
    signals = np.array(
        list(zip(table.col("time"), table.col("x"), table.col("xdot"), table.col("v"))),
        dtype=[("time", np.float64), ("x", np.float64), ("xdot", np.float64), ("v", np.float64)],
    )
    messages = []
    result = fmpy.simulate_fmu(
        str(fmu_path),
        input=signals,
        output=list(OUTPUTS),
        output_interval=0.001,
        logger=lambda *args: messages.append(args),
    )
    assert len(result) == 36001, len(result)
    for name in OUTPUTS:
        assert np.all(np.isfinite(result[name])), name
    theta = np.array([result[n][-1] for n in THETA])
    np.testing.assert_allclose(theta, table.cols(THETA)[-1], rtol=1e-9)
    assert not [m for m in messages if m[2] >= 3], messages
