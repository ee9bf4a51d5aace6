"""Whole runs of the FMU: from arrays or a CSV, the paper's two experiments (docs/model.md §5) and the
broadband scenario, with any of the three identifier models (``identifier="paper"``, ``"bank"``
(docs/model.md §7) or ``"bw"``, the Bouc-Wen bank of docs/model.md §8).

Every run follows the row convention of the reference CLI (``mrdamper simulate``): for each
communication point t_i set the inputs for t_i, read all outputs (row i), then step to t_{i+1}.
Results are dicts of numpy arrays keyed by ``time``, the input names and the output names
(``CSV_HEADER``: the Real outputs, the Bouc-Wen bank's ``BW_OUTPUTS`` and the Integer
``bw_selected``, stored as float64 like every other column, as the CLI's CSV holds it).
"""

from __future__ import annotations

import csv
import math
import os
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from .fmu import (BANK_THETA, BW_REAL_OUTPUTS, BW_THETA, CSV_HEADER, INPUTS, INTEGER_OUTPUTS, OUTPUTS,
                  THETA, DamperFMU)
from .presets import preset as _preset
from .progress import Progress

Result = dict  # {name: np.ndarray}


# ---------------------------------------------------------------------------------------------
# CSV in the CLI's format


def read_csv(path: str | os.PathLike, columns: Sequence[str] | None = None) -> Result:
    """A numeric CSV with a header row → {column name: float64 array}; ``columns`` (optional):
    only these (faster on the CLI's wide CSVs; a missing one is a ValueError)."""
    with open(path, newline="") as f:
        text = f.read()
    data = header = None
    lines = text.splitlines()
    wanted = None
    if lines and '"' not in text:  # fast path: plain numbers, one row a line
        header = [h.strip() for h in lines[0].split(",")]
        body = [ln for ln in lines[1:] if ln.strip()]
        if columns is not None:
            missing = [c for c in columns if c not in header]
            if missing:
                raise ValueError(f"{path}: no column(s) {', '.join(missing)}")
            wanted = [header.index(c) for c in columns]
        if body:
            try:  # numpy's C parser: correctly rounded, as float() (about 1.5× faster)
                sub = np.loadtxt(body, delimiter=",", dtype=np.float64, ndmin=2, usecols=wanted)
                # every row must have every cell (usecols alone would not see a short row)
                if all(ln.count(",") == len(header) - 1 for ln in body):
                    data = sub
            except ValueError:
                data = None
            if data is not None and data.shape != (len(body), len(header) if wanted is None else len(wanted)):
                data = None
            if data is not None and wanted is not None:
                return {name: data[:, k].copy() for k, name in enumerate(columns)}
        else:
            data = np.empty((0, len(header)))
    if data is None:
        # the slow path, which also says where a file is malformed (as the CLI does)
        reader = csv.reader(text.splitlines())
        try:
            header = [h.strip() for h in next(reader)]
        except StopIteration:
            raise ValueError(f"{path}: the file is empty (expected a header line)") from None
        if len(header) == 1 and any(d in header[0] for d in ";\t"):
            raise ValueError(f"{path}: line 1: the header {header[0]!r} is not comma-separated "
                             "(the file must be comma-separated)")
        rows = []
        for row in reader:
            if not row:
                continue
            line = reader.line_num
            if len(row) != len(header):
                raise ValueError(f"{path}: line {line}: expected {len(header)} cells, found {len(row)}")
            values = []
            for name, cell in zip(header, row):
                try:
                    values.append(float(cell))
                except ValueError:
                    raise ValueError(f"{path}: line {line}: column {name!r}: {cell.strip()!r} "
                                     "is not a number") from None
            rows.append(values)
        data = np.array(rows, dtype=np.float64).reshape(-1, len(header))
    out = {name: data[:, k].copy() for k, name in enumerate(header)}
    if columns is not None:
        missing = [c for c in columns if c not in out]
        if missing:
            raise ValueError(f"{path}: no column(s) {', '.join(missing)}")
        return {c: out[c] for c in columns}
    return out


def write_csv(result: Mapping, path: str | os.PathLike, columns: Sequence[str] | None = None) -> Path:
    """Writes a result with the CLI's header (or ``columns``); floats as shortest round-trip text."""
    cols = [c for c in (columns or CSV_HEADER) if c in result]
    arrays = [np.asarray(result[c], dtype=np.float64) for c in cols]
    with open(path, "w") as f:
        f.write(",".join(cols) + "\n")
        for i in range(len(arrays[0])):
            f.write(",".join(repr(float(a[i])) for a in arrays) + "\n")
    return Path(path)


# ---------------------------------------------------------------------------------------------
# identifier models (docs/model.md §3, §7 and §8)

IDENTIFIERS = {"paper": 1, "bank": 2, "bw": 3}  # name → FMU parameter identifier_model
IDENTIFIER_NAMES = tuple(IDENTIFIERS)
BANK_RATES = (3000.0, 10000.0, 30000.0, 100000.0)  # κ_j, 1/m (FMU bank_rate_1..4 start values)
BANK_THETA_START = tuple(f"bank_theta_start_{i}" for i in range(1, 21))
# The Bouc-Wen bank (docs/model.md §8): observer rates r_j (FMU bw_rate_1..6), the ρ of its M
# models (bw_rho_1..6, m/(N·s)), the θ̂(0) parameters (the same for every model).
BW_RATES = (2000.0, 5000.0, 10000.0, 20000.0, 50000.0, 100000.0)
BW_RHOS = (1.5e-5, 2.0e-5, 2.5e-5, 3.0e-5, 3.5e-5, 4.0e-5)
BW_MODELS = len(BW_RHOS)
BW_THETA_START = tuple(f"bw_theta_start_{i}" for i in range(1, 24))
BW_RHO_PARAMETERS = tuple(f"bw_rho_{m}" for m in range(1, BW_MODELS + 1))
# θ lengths of the three models: 4 (Eq. 6), 20 (§7), 23 (§8)
THETA_LENGTHS = {"paper": 4, "bank": 20, "bw": 23}
THETA_START = tuple(f"theta{k}_start" for k in range(1, 5))
# The paper identifier's defaults (FMU start values of sigma2, sigma1_min, kappa_min).
SIGMA2 = 2060.0
SIGMA1_MIN = 100.0
KAPPA_MIN = 4000.0


def identifier_model(identifier: str | int) -> int:
    """"paper" → 1, "bank" → 2, "bw" → 3 (1, 2 and 3 pass through); anything else is a ValueError."""
    if isinstance(identifier, str):
        try:
            return IDENTIFIERS[identifier]
        except KeyError:
            raise ValueError(f"unknown identifier {identifier!r}; choose one of "
                             f"{', '.join(IDENTIFIERS)}") from None
    if isinstance(identifier, (int, np.integer, float)) and not isinstance(identifier, bool) \
            and identifier in (1, 2, 3):
        return int(identifier)
    raise ValueError(f"identifier must be one of {', '.join(IDENTIFIERS)} (or identifier_model 1, 2, 3), "
                     f"not {identifier!r}")


def identifier_name(start_values: Mapping | None) -> str:
    """The identifier a start-value dict selects ("paper" unless identifier_model = 2 or 3)."""
    m = (start_values or {}).get("identifier_model", 1)
    return IDENTIFIER_NAMES[identifier_model(m) - 1]


def with_identifier(start_values: Mapping | None, identifier: str | None) -> dict | None:
    """``start_values`` with ``identifier_model`` set for ``identifier`` (None: unchanged). An
    ``identifier_model`` already there must agree (ValueError otherwise)."""
    if identifier is None:
        return start_values
    model = identifier_model(identifier)
    sv = dict(start_values or {})
    if "identifier_model" in sv and identifier_model(sv["identifier_model"]) != model:
        raise ValueError(f"identifier={identifier!r} (identifier_model {model}) disagrees with "
                         f"identifier_model = {sv['identifier_model']!r} in start_values")
    sv["identifier_model"] = model
    return sv


# ---------------------------------------------------------------------------------------------
# runs from arrays


def time_grid(duration: float, step: float, start: float = 0.0) -> np.ndarray:
    """Communication points start + i·step, i = 0..round(duration/step) (as the CLI, not accumulated)."""
    n = int(round(duration / step))
    return start + np.arange(n + 1, dtype=np.float64) * step


def simulate(time, x, xdot, v=None, F_measured=None, F_desired=None, *,
             start_values: Mapping | None = None, fmu: str | os.PathLike | None = None,
             progress: bool | None = None, label: str = "simulate",
             identifier: str | None = None) -> Result:
    """Runs the FMU over the communication points ``time`` with the given input arrays.

    ``v`` defaults to 0 V, ``F_measured`` to 0 (only used with ``identifier_source = 2`` and by
    v_inverse's fallback), ``F_desired`` to 0 (the force a controller wants: only the output
    v_inverse depends on it, docs/model.md §8). ``identifier`` = "paper" (the paper's LuGre
    identifier), "bank" (the observer bank of docs/model.md §7) or "bw" (the Bouc-Wen bank of
    docs/model.md §8) sets the parameter ``identifier_model`` (1, 2 or 3); ``None`` leaves it to
    ``start_values`` (default: the FMU's start value, the paper's). An ``identifier_model`` in
    ``start_values`` that disagrees with ``identifier`` is a ValueError. Each input is a scalar
    (held) or has one value per point of ``time`` (otherwise a ValueError naming it). ``fmu`` may
    be the FMI 2.0 or the FMI 3.0 FMU (the same outputs).
    Returns {"time", "x", "xdot", "v", "F_measured", "F_desired", "F", "F_hat", ...,
    "bw_theta_1", ..., "bw_selected", "u_hat", "d2F_hat_dv2", "v_inverse"} (``CSV_HEADER``) as
    float64 arrays of len(time).
    """
    start_values = with_identifier(start_values, identifier)
    t = np.asarray(time, dtype=np.float64)
    if t.ndim != 1:
        raise ValueError(f"time must be a one-dimensional array of communication points (shape {t.shape})")
    n = len(t)
    if n < 1:
        raise ValueError("empty time grid")
    given = {"x": x, "xdot": xdot, "v": v, "F_measured": F_measured, "F_desired": F_desired}
    arrays = {name: np.asarray(a, dtype=np.float64) for name, a in given.items() if a is not None}
    # a scalar is held for the whole run; anything else must have one value per point of time
    # (numpy's broadcast error would name neither the argument nor the lengths)
    wrong = [f"{name} has {f'{a.shape[0]} values' if a.ndim == 1 else f'shape {a.shape}'}"
             for name, a in arrays.items() if a.ndim != 0 and a.shape != (n,)]
    if wrong:
        raise ValueError(f"simulate(): time has {n} points, but {', '.join(wrong)} "
                         "(each input is a scalar or one value per point of time)")
    arrays = {name: np.broadcast_to(a, (n,)) for name, a in arrays.items()}
    x, xdot = arrays["x"], arrays["xdot"]
    v = arrays.get("v", np.zeros(n))
    fm = arrays.get("F_measured", np.zeros(n))
    fd = arrays.get("F_desired")
    if n > 1 and not np.all(np.diff(t) > 0):
        raise ValueError("time must be strictly increasing")
    with DamperFMU(fmu, start_values, start_time=float(t[0]),
                   inputs0=(x[0], xdot[0], v[0], fm[0]) + (() if fd is None else (fd[0],))) as d, \
            Progress(n, label, enabled=progress) as bar:
        has_fd = "F_desired" in d.variables
        if fd is None and has_fd:
            fd = np.zeros(n)
        # the Real outputs (OUTPUTS, then the Bouc-Wen bank's, if the FMU has them) in one
        # fmi2GetReal per row, bw_selected with one fmi2GetInteger
        bw_real = tuple(name for name in BW_REAL_OUTPUTS if name in d.variables)
        ints = tuple(name for name in INTEGER_OUTPUTS if name in d.variables)
        real_names = OUTPUTS + bw_real
        out = np.empty((n, len(real_names)))
        iout = np.zeros((n, len(ints)))
        write_row, do_step, set_inputs = d.row_writer(out, real_names), d.do_step, d.set_inputs
        get_ints = d.integer_getter(*ints) if ints else None
        for i in range(n):
            if has_fd:
                set_inputs(x[i], xdot[i], v[i], fm[i], fd[i])
            else:
                set_inputs(x[i], xdot[i], v[i], fm[i])
            write_row(i)
            if get_ints is not None:
                iout[i] = get_ints()
            if i + 1 < n:
                do_step(t[i + 1] - t[i], t[i])
            if (i & 1023) == 0:
                bar.update(i)
    res: Result = {"time": t.copy(), "x": np.array(x), "xdot": np.array(xdot), "v": np.array(v),
                   "F_measured": np.array(fm)}
    if fd is not None:
        res["F_desired"] = np.array(fd)
    for k, name in enumerate(real_names):
        res[name] = out[:, k].copy()
    for k, name in enumerate(ints):
        res[name] = iout[:, k].copy()
    return {name: res[name] for name in (*CSV_HEADER, *res) if name in res}  # the CLI's column order


def simulate_csv(path: str | os.PathLike, **kw) -> Result:
    """Runs the inputs of a CSV with columns time,x,xdot,v[,F_measured][,F_desired] (the CLI's
    ``--inputs``)."""
    d = read_csv(path)
    missing = [c for c in ("time", "x", "xdot", "v") if c not in d]
    if missing:
        raise ValueError(f"{path}: missing column(s) {', '.join(missing)}")
    return simulate(d["time"], d["x"], d["xdot"], d["v"], d.get("F_measured"), d.get("F_desired"), **kw)


# ---------------------------------------------------------------------------------------------
# the paper's experiments (docs/model.md §5, src/model/scenario.rs)

EXP1_DURATION = 36.0
EXP1_AMPLITUDE = 0.0115  # m
EXP1_OMEGA = 8.6 * math.pi  # rad/s
EXP1_VOLTAGE_OMEGA = 1.2 * math.pi
EXP1_NRMSE_WINDOW = (6.0, 36.0)

EXP2_AMPLITUDE = 0.015  # m
EXP2_OMEGA = 5.0 * math.pi
EXP2_VOLTAGES = (0.75, 1.5, 2.25)
EXP2_SEGMENT = 4.0  # s per voltage
EXP2_DURATION = 3 * EXP2_SEGMENT
EXP2_SETTLE = 1.0  # s left out at the start of each segment


def paper_exp1_inputs(t):
    """x = 1.15 sin(8.6πt) cm, ẋ its derivative, v = |sin(1.2πt)| V."""
    t = np.asarray(t, dtype=np.float64)
    return (EXP1_AMPLITUDE * np.sin(EXP1_OMEGA * t),
            EXP1_AMPLITUDE * EXP1_OMEGA * np.cos(EXP1_OMEGA * t),
            np.abs(np.sin(EXP1_VOLTAGE_OMEGA * t)))


def exp2_segment(t):
    """Index 0, 1, 2 of the voltage segment at time t."""
    return np.minimum(np.floor(np.asarray(t, dtype=np.float64) / EXP2_SEGMENT + 1e-9), 2).astype(int)


def paper_exp2_inputs(t):
    """x = 1.5 sin(5πt) cm, ẋ its derivative, v = 0.75, 1.5, 2.25 V for 4 s each."""
    t = np.asarray(t, dtype=np.float64)
    return (EXP2_AMPLITUDE * np.sin(EXP2_OMEGA * t),
            EXP2_AMPLITUDE * EXP2_OMEGA * np.cos(EXP2_OMEGA * t),
            np.asarray(EXP2_VOLTAGES)[exp2_segment(t)])


def _start_values(preset, start_values):
    sv = {}
    if preset is not None:
        sv.update(_preset(preset) if isinstance(preset, str) else dict(preset))
    if start_values:
        sv.update(start_values)
    return sv


def run_paper_exp1(preset: str | Mapping | None = "alvarez2002", step: float = 1e-3, *,
                   duration: float = EXP1_DURATION, start_values: Mapping | None = None,
                   fmu=None, progress: bool | None = None, identifier: str | None = None) -> Result:
    """Experiment 1 (identification) through the FMU; ``preset`` is a name or a dict,
    ``identifier`` "paper", "bank" or "bw" (None: as ``start_values`` says, default the paper's)."""
    t = time_grid(duration, step)
    x, xdot, v = paper_exp1_inputs(t)
    return simulate(t, x, xdot, v, start_values=_start_values(preset, start_values), fmu=fmu,
                    progress=progress, label="exp1", identifier=identifier)


def final_theta(result: Mapping) -> list[float]:
    """θ̂ of the paper's model at the last row (the latest identifier sample)."""
    return [float(result[k][-1]) for k in THETA]


def final_bank_theta(result: Mapping) -> list[float]:
    """θ̂ of the observer bank (``bank_theta_1..20``, physical units) at the last row."""
    return [float(result[k][-1]) for k in BANK_THETA]


def final_bw_theta(result: Mapping) -> list[float]:
    """θ̂ of the Bouc-Wen bank's reported model m* (``bw_theta_1..23``, physical units) at the
    last row."""
    return [float(result[k][-1]) for k in BW_THETA]


def final_bw_rho(result: Mapping) -> float:
    """ρ of the Bouc-Wen bank's reported model (``bw_rho``, m/(N·s)) at the last row: the ρ its
    ``final_bw_theta`` was identified with (a frozen bank needs both)."""
    return float(result["bw_rho"][-1])


def frozen_start_values(theta: Sequence[float], identifier: str | None = None,
                        rho: float | None = None) -> dict:
    """Start values that freeze an identifier at ``theta``: 4 values → ``theta1..4_start`` (the
    paper's model), 20 → ``bank_theta_start_1..20`` (the bank), 23 → ``bw_theta_start_1..23``
    (the Bouc-Wen bank), with identification off and ``identifier_model`` set. ``identifier``
    (optional) must agree with the length.

    The Bouc-Wen bank's θ belongs to one model, of one ρ (``final_bw_rho``): ``rho`` is required
    with 23 values and sets every ``bw_rho_1..6`` to it, so that the model a frozen bank reports
    (model 1: frozen, the selection cost J stays 0 and m* = 1) is the one θ was identified with
    (what the reference CLI's frozen experiment 2 does). ``rho`` with 4 or 20 values is an error."""
    theta = [float(x) for x in theta]
    by_length = {n: name for name, n in THETA_LENGTHS.items()}.get(len(theta))
    if by_length is None:
        raise ValueError(f"theta has {len(theta)} values: 4 (the paper's model), 20 (the bank) "
                         "or 23 (the Bouc-Wen bank)")
    if identifier is not None and identifier_model(identifier) != IDENTIFIERS[by_length]:
        needed = THETA_LENGTHS[IDENTIFIER_NAMES[identifier_model(identifier) - 1]]
        raise ValueError(f"identifier={identifier!r} needs {needed} values of theta, got {len(theta)}")
    names = {"paper": THETA_START, "bank": BANK_THETA_START, "bw": BW_THETA_START}[by_length]
    sv: dict = dict(zip(names, theta))
    if by_length == "bw":
        if rho is None:
            raise ValueError("the Bouc-Wen bank's 23 values of theta need the rho they were identified "
                             "with: rho=final_bw_rho(result)")
        rho = float(rho)
        if not (math.isfinite(rho) and rho > 0):
            raise ValueError(f"rho must be a positive number (m/(N·s)), not {rho!r}")
        sv.update({name: rho for name in BW_RHO_PARAMETERS})
    elif rho is not None:
        raise ValueError(f"rho is the Bouc-Wen bank's (23 values of theta), not the {by_length} model's")
    sv["identification_enabled"] = False
    sv["identifier_model"] = IDENTIFIERS[by_length]
    return sv


def run_paper_exp2(preset: str | Mapping | None = "alvarez2002", theta: Sequence[float] | None = None,
                   step: float = 1e-3, *, duration: float = EXP2_DURATION,
                   start_values: Mapping | None = None, fmu=None,
                   progress: bool | None = None, identifier: str | None = None,
                   rho: float | None = None) -> Result:
    """Experiment 2 (validation): θ̂ frozen at ``theta``.

    ``theta``: 4 values (``final_theta(exp1)``) freeze the paper's model, 20
    (``final_bank_theta(exp1)``) the bank (``bank_theta_start_1..20``), 23
    (``final_bw_theta(exp1)``, with ``rho=final_bw_rho(exp1)``) the Bouc-Wen bank
    (``bw_theta_start_1..23``, every ``bw_rho_m`` = rho); the length selects the identifier,
    and ``identifier`` (optional) must agree with it. ``None`` = θ̂ = 0 of ``identifier``
    (default the paper's)."""
    if theta is None:
        name = IDENTIFIER_NAMES[identifier_model(identifier) - 1] if identifier is not None else "paper"
        theta = [0.0] * THETA_LENGTHS[name]
        if name == "bw" and rho is None:
            rho = BW_RHOS[0]  # θ̂ = 0: F̂ = 0 whatever ρ is
    frozen = frozen_start_values(theta, identifier, rho)
    sv = _start_values(preset, start_values)
    if "identifier_model" in sv and identifier_model(sv["identifier_model"]) != frozen["identifier_model"]:
        raise ValueError(f"identifier_model = {sv['identifier_model']!r} in start_values disagrees with "
                         f"theta of length {len(theta)}")
    sv.update(frozen)
    t = time_grid(duration, step)
    x, xdot, v = paper_exp2_inputs(t)
    return simulate(t, x, xdot, v, start_values=sv, fmu=fmu, progress=progress, label="exp2")


# ---------------------------------------------------------------------------------------------
# the broadband scenario (src/model/scenario.rs, `pub mod broadband`; docs/results.md)

BROADBAND_DURATION = 20.0
BROADBAND_NRMSE_WINDOW = (5.0, 20.0)
BROADBAND_AMPLITUDE = 0.004  # m, each sine
BROADBAND_FREQUENCIES = (0.7, 1.9, 3.1, 4.3, 6.1)  # Hz
BROADBAND_PHASES = (0.0, 1.3, 2.9, 4.1, 5.3)  # rad
BROADBAND_VOLTAGE_HOLD = 0.5  # s per voltage level
BROADBAND_VOLTAGE_MAX = 2.25  # V


def broadband_voltage(t):
    """v(t) = 2.25·frac(⌊t/0.5⌋·g) V, g = (√5 − 1)/2 (the golden-ratio sequence)."""
    t = np.asarray(t, dtype=np.float64)
    golden = (math.sqrt(5.0) - 1.0) / 2.0
    q = np.floor(t / BROADBAND_VOLTAGE_HOLD) * golden
    return BROADBAND_VOLTAGE_MAX * (q - np.floor(q))


def broadband_inputs(t):
    """x = Σ_k 4 mm·sin(2π f_k t + φ_k) (f = 0.7, 1.9, 3.1, 4.3, 6.1 Hz; φ = 0, 1.3, 2.9, 4.1,
    5.3 rad), ẋ its derivative, v = ``broadband_voltage(t)``: the core's scenario, term by term in
    the same order and arithmetic."""
    t = np.asarray(t, dtype=np.float64)
    x = np.zeros_like(t)
    xdot = np.zeros_like(t)
    for f, phase in zip(BROADBAND_FREQUENCIES, BROADBAND_PHASES):
        omega = 2.0 * math.pi * f
        x = x + BROADBAND_AMPLITUDE * np.sin(omega * t + phase)
        xdot = xdot + BROADBAND_AMPLITUDE * omega * np.cos(omega * t + phase)
    return x, xdot, broadband_voltage(t)


def run_broadband(preset: str | Mapping | None = "alvarez2002", step: float = 1e-3, *,
                  duration: float = BROADBAND_DURATION, start_values: Mapping | None = None,
                  fmu=None, progress: bool | None = None, identifier: str | None = None) -> Result:
    """The broadband scenario (identification on, 20 s) through the FMU, like run_paper_exp1."""
    t = time_grid(duration, step)
    x, xdot, v = broadband_inputs(t)
    return simulate(t, x, xdot, v, start_values=_start_values(preset, start_values), fmu=fmu,
                    progress=progress, label="broadband", identifier=identifier)


def sample_times(result: Mapping, sample_period: float = 1e-3) -> np.ndarray:
    """Time of the identifier sample each row reports: the latest grid point k·Ts before the row
    (row 0 reports no sample: NaN). Assumes a sample grid starting at the first row's time."""
    t = np.asarray(result["time"], dtype=np.float64)
    t0 = t[0]
    k = np.ceil((t - t0) / sample_period - 1e-9) - 1
    ts = t0 + k * sample_period
    ts[0] = np.nan
    return ts


def identifier_target(result: Mapping) -> np.ndarray:
    """The force the identifier fitted at each row's sample: F_hat + F_error."""
    return np.asarray(result["F_hat"]) + np.asarray(result["F_error"])


def nrmse(result: Mapping, mask: np.ndarray) -> float:
    """RMS(F_error)/RMS(F_hat + F_error) over the rows in ``mask``."""
    e = np.asarray(result["F_error"])[mask]
    tgt = identifier_target(result)[mask]
    return float(math.sqrt(np.sum(e * e) / np.sum(tgt * tgt)))


def nrmse_exp1(result: Mapping, window=EXP1_NRMSE_WINDOW, sample_period: float = 1e-3) -> float:
    """The force NRMSE of experiment 1 over the samples in ``window`` (inclusive), as the core."""
    ts = sample_times(result, sample_period)
    with np.errstate(invalid="ignore"):
        m = (ts >= window[0] - 1e-9 * sample_period) & (ts <= window[1] + 1e-9 * sample_period)
    return nrmse(result, m)


def nrmse_broadband(result: Mapping, window=BROADBAND_NRMSE_WINDOW, sample_period: float = 1e-3) -> float:
    """The force NRMSE of the broadband scenario over the samples in ``window`` (5-20 s)."""
    return nrmse_exp1(result, window, sample_period)


def nrmse_exp2(result: Mapping, sample_period: float = 1e-3) -> list[float]:
    """Per-voltage NRMSE of experiment 2, leaving out the first ``EXP2_SETTLE`` s of each segment."""
    ts = sample_times(result, sample_period)
    valid = np.isfinite(ts)
    seg = np.full(len(ts), -1)
    seg[valid] = exp2_segment(ts[valid])
    out = []
    for s in range(3):
        with np.errstate(invalid="ignore"):
            m = valid & (seg == s) & (ts - s * EXP2_SEGMENT >= EXP2_SETTLE)
        out.append(nrmse(result, m))
    return out


def sample_aligned(result: Mapping, sample_period: float = 1e-3) -> Result:
    """The identifier samples the rows report, each paired with the inputs of its own instant.

    Row i (i ≥ 1) carries F_hat and F_error of the sample at t_s = t_i − Ts (when the
    communication step equals Ts); the plant force the identifier fitted there is F_hat + F_error.
    Returns {"time": t_s, "x", "xdot", "v" (inputs at t_s, interpolated on the rows),
    "F_plant", "F_hat", "F_error", θ̂ and the recovered parameters after that sample, and for
    the Bouc-Wen bank bw_theta_*, bw_rho, bw_selected of that sample's reported model, and
    ``u_hat``, the voltage the sample's model used (û for the Bouc-Wen bank, max(v, 0) for the
    others: the ``u_hat`` read at t_s itself, before the step, as it is the next sample's)}.
    """
    t = np.asarray(result["time"], dtype=np.float64)
    ts = sample_times(result, sample_period)[1:]
    out: Result = {"time": ts}
    for name in ("x", "xdot", "v"):
        out[name] = np.interp(ts, t, np.asarray(result[name]))
    out["F_plant"] = identifier_target(result)[1:]
    for name in ("F_hat", "F_error", *THETA, "sigma0", "sigma1", "a0", "a1", "z_hat", *BANK_THETA,
                 "yield_force", "post_yield_damping", "stiffness_hat", "force_offset",
                 *BW_THETA, "bw_rho", "bw_selected"):
        if name in result:
            out[name] = np.asarray(result[name])[1:]
    if "u_hat" in result:
        out["u_hat"] = np.asarray(result["u_hat"])[:-1]
    return out


# ---------------------------------------------------------------------------------------------
# what the identified models say about the damper, and what the plant is (docs/model.md §7)


def bank_recovered(theta, v, rates: Sequence[float] = BANK_RATES) -> dict:
    """The recovered quantities of the observer bank (docs/model.md §7) from its 20 θ's (physical
    units, ``bank_theta_1..20``; or an array of shape (..., 20), e.g. θ̂ over time) at the
    voltage(s) ``v``: {"yield_force": F_y(v) = Σ_j (θ_zj + θ_zvj·v)/κ_j, "post_yield_damping":
    c(v) = θ_xd + θ_xdv·v − Σ_j (θ_azj + θ_azvj·v)/κ_j, "stiffness": k = θ_x, "force_offset":
    f0 = θ_1}. Arrays broadcast (θ's leading shape against v)."""
    th = np.asarray(theta, dtype=np.float64)
    if th.shape[-1] != 20:
        raise ValueError(f"the bank has 20 θ's, got {th.shape[-1]}")
    v = np.asarray(v, dtype=np.float64)
    fy = 0.0
    hyst = 0.0
    for j, rate in enumerate(rates):
        tz, tzv, taz, tazv = (th[..., 4 * j + i] for i in range(4))
        fy = fy + (tz + tzv * v) / rate
        hyst = hyst + (taz + tazv * v) / rate
    c = th[..., 16] + th[..., 17] * v - hyst
    k = th[..., 18] + 0.0 * v
    f0 = th[..., 19] + 0.0 * v
    return {"yield_force": fy, "post_yield_damping": c, "stiffness": k, "force_offset": f0}


def bw_recovered(theta, v) -> dict:
    """The recovered quantities of the Bouc-Wen bank (docs/model.md §8) from the 23 θ's of its
    reported model (physical units, ``bw_theta_1..23``; or an array of shape (..., 23), e.g. θ̂
    over time) at the voltage(s) ``v`` (the steady filtered voltage û = v; in sustained sliding
    every observer state w_j → ±1): {"yield_force": F_y(v) = Σ_j (θ_{j,1} + θ_{j,û}·v +
    θ_{j,û²}·v²), "post_yield_damping": c(v) = θ_ẋ + θ_ẋû·v + θ_ẋû²·v², "stiffness": k = θ_x,
    "force_offset": f0 = θ_1}. Arrays broadcast (θ's leading shape against v)."""
    th = np.asarray(theta, dtype=np.float64)
    if th.shape[-1] != 23:
        raise ValueError(f"the Bouc-Wen bank has 23 θ's, got {th.shape[-1]}")
    v = np.asarray(v, dtype=np.float64)
    fy = 0.0
    for j in range(6):
        fy = fy + th[..., 3 * j] + th[..., 3 * j + 1] * v + th[..., 3 * j + 2] * v * v
    c = th[..., 18] + th[..., 19] * v + th[..., 20] * v * v
    k = th[..., 21] + 0.0 * v
    f0 = th[..., 22] + 0.0 * v
    return {"yield_force": fy, "post_yield_damping": c, "stiffness": k, "force_offset": f0}


def paper_recovered(theta, v, sigma2: float = SIGMA2, sigma1_min: float = SIGMA1_MIN,
                    kappa_min: float = KAPPA_MIN) -> dict:
    """The steady-sliding limits of the paper's model (Eq. 6) from θ̂1..4 at the voltage(s) ``v``:
    with ẑ at its fixed point sign(ẋ)/κ(v), κ(v) = max((θ̂2 + θ̂3·v)/σ̂1, κ_min),
    σ̂1 = max(θ̂4 − σ2, σ1_min): yield force θ̂1·v/κ(v), slope θ̂4 − (θ̂2 + θ̂3·v)/κ(v); no
    stiffness or offset (0). ``theta`` may be (..., 4) (θ̂ over time)."""
    th = np.asarray(theta, dtype=np.float64)
    if th.shape[-1] != 4:
        raise ValueError(f"the paper's model has 4 θ's, got {th.shape[-1]}")
    v = np.asarray(v, dtype=np.float64)
    t1, t2, t3, t4 = (th[..., i] for i in range(4))
    s1 = np.maximum(t4 - sigma2, sigma1_min)
    kappa = np.maximum((t2 + t3 * v) / s1, kappa_min)
    zero = 0.0 * (t1 + v)
    return {"yield_force": t1 * v / kappa, "post_yield_damping": t4 - (t2 + t3 * v) / kappa,
            "stiffness": zero, "force_offset": zero}


def recovered(result: Mapping, v, identifier: str, start_values: Mapping | None = None) -> dict:
    """The recovered F_y(v), c(v), k, f0 of ``identifier`` from the last row of ``result``
    (``start_values``: the run's, for non-default bank rates, σ2, σ1_min, κ_min; the Bouc-Wen
    bank's formulas do not depend on its settings)."""
    sv = dict(start_values or {})
    if identifier_model(identifier) == 3:
        return bw_recovered(final_bw_theta(result), v)
    if identifier_model(identifier) == 2:
        rates = [float(sv.get(f"bank_rate_{j}", BANK_RATES[j - 1])) for j in range(1, 5)]
        return bank_recovered(final_bank_theta(result), v, rates)
    return paper_recovered(final_theta(result), v, float(sv.get("sigma2", SIGMA2)),
                           float(sv.get("sigma1_min", SIGMA1_MIN)), float(sv.get("kappa_min", KAPPA_MIN)))


def plant_sliding(preset: str | Mapping, v) -> dict:
    """The plant's (Spencer's Eqs. 1a-1c) high-velocity sliding values at the steady voltage u = v:
    with z saturated at ±z_b, z_b = (A/(γ+β))^(1/n), and x − y ≈ x, F = r·(α·z + c0·ẋ + k0·x) +
    k1·(x − x0), r = c1/(c0 + c1). Returns {"yield_force": r·α(v)·z_b, "post_yield_damping":
    c0(v)·c1(v)/(c0(v) + c1(v)), "stiffness": r·k0 + k1, "force_offset": −k1·x0}."""
    p = _preset(preset) if isinstance(preset, str) else dict(preset)
    v = np.asarray(v, dtype=np.float64)
    c0 = p["c0a"] + p["c0b"] * v
    c1 = p["c1a"] + p["c1b"] * v
    alpha = p["alpha_a"] + p["alpha_b"] * v
    r = c1 / (c0 + c1)
    zb = (p["A"] / (p["gamma"] + p["beta"])) ** (1.0 / p["n"])
    return {"yield_force": r * alpha * zb, "post_yield_damping": c0 * c1 / (c0 + c1),
            "stiffness": r * p["k0"] + p["k1"], "force_offset": -p["k1"] * p["x0"] + 0.0 * v}
