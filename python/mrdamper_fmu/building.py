"""The three-story shear-frame benchmark of Dyke, Spencer, Sain & Carlson (1996) in OpenSeesPy,
coupled step by step with MRDamper.fmu (one MR damper between the ground and the first floor).

Structure (the laboratory model, as quoted in the literature):
    M = 98.3·I kg,  K = 1e5·[[12.0, −6.84, 0], [−6.84, 13.7, −6.84], [0, −6.84, 6.84]] N/m,
    C = [[175, −50, 0], [−50, 100, −50], [0, −50, 50]] N·s/m,
    M ü + C u̇ + K u = Γ f − M·1·a_g,   Γ = [−1, 0, 0]ᵀ,   u = floor displacements relative to the
    ground, f = the damper force (positive in extension of the damper, i.e. resisting u1 > 0).

K is not the matrix of a pure shear chain (K22 − |K23| − |K12| = 2000 N/m ≠ 0), so the OpenSees
model is a spring-dashpot network that reproduces K and C exactly: between floors i and j a
spring −K_ij and a dashpot −C_ij, and from floor i to the ground a spring Σ_j K_ij and a dashpot
Σ_j C_ij (zeroLength elements with Elastic(E = k, eta = c) materials, 1-D model, one DOF per floor).

Coupling (explicit, one communication step h per OpenSees step, both on the same time grid):
    at t_k: read u1, u̇1 from OpenSees and the FMU's F (still with the inputs of t_(k−1): the
            force acting on the structure at t_k) → FMU inputs x = u1, xdot = u̇1 (v still the
            previous command) → read F again (F depends directly on x, xdot: the load cell at t_k,
            with the motion of t_k) → at a control instant v_k = controller(t_k, floor states,
            measured force, FMU outputs such as the inverse model F_hat_v0, dF_hat_dv, which are
            also direct functions of x, xdot), else v_k = v_(k−1) → set x, xdot, v_k,
            F_measured = F(t_k) − F_rest → fmi2DoStep(t_k, h) → read F at t_{k+1} (the FMU's
            force after the step, i.e. with x extended by xdot·h and xdot held) → nodal load
            −(F − F_rest) on floor 1 at t_{k+1} → OpenSees Newmark step to t_{k+1}.
The force at t_{k+1} is thus computed with the damper velocity of t_k: a lag of one step h in the
velocity (first order in h). The controllers' measured force (Dyke's rule, and the inverse-model
controller's fallback) is the force acting on the structure at t_k, i.e. F at t_k before the
inputs of t_k are set (as before the inverse model existed); the identifier's F_measured and the
run's F are the force with the inputs of t_k. The two differ by that one-step velocity lag.

The controller of semi-active-bw (``VInverseController``) asks the FMU for its voltage: it writes
its desired force into the input F_desired and reads the output v_inverse, which depends directly
on F_desired, x, xdot and (for its clipped-optimal fallback) F_measured. For it the sequence at t_k
is: x, xdot set → F read → F_measured = F(t_k) − F_rest set → at a control instant F_desired set,
v_inverse read, v_k = v_inverse set → fmi2DoStep: its fallback uses the identifier's F_measured
of t_k, and F_desired reaches nothing but v_inverse.

The command has no extra delay: v_k is decided from the measurements of t_k and is the v the FMU
holds over [t_k, t_k + h) (the controller holds it over its control period). Control instants
are identifier sample instants (control period = Ts = 1 ms, a multiple of h, both from t = 0), so
the sample at t_k sees exactly the inputs (x_k, ẋ_k, v_k) the controller used, and its a-priori
prediction (the output F_hat after the step) equals F_hat_v0 + dF_hat_dv·v_k as read before the
step. The plant's force at t_k does not depend on v_k: the voltage reaches the force through the
plant's filter u̇ = −η·(u − v) (1/η = 5.3 ms for spencer1997), a lag no controller here
compensates.

``F_rest = k1·(0 − x0)`` is the force of the damper at rest (the accumulator preload of the Spencer
model, −71.5 N for spencer1997); it is taken as balanced at installation and not applied to the
structure (``keep_preload=True`` applies it).
"""

from __future__ import annotations

import atexit
import math
import os
import sys
from dataclasses import dataclass, field
from typing import Callable, Mapping, Sequence

import numpy as np

from .fmu import OUTPUTS, THETA, DamperFMU
from .groundmotion import GroundMotion, el_centro
from .presets import preset as _preset
from .progress import Progress

FLOOR_MASS = 98.3  # kg
K_DYKE = 1e5 * np.array([[12.0, -6.84, 0.0], [-6.84, 13.7, -6.84], [0.0, -6.84, 6.84]])  # N/m
C_DYKE = np.array([[175.0, -50.0, 0.0], [-50.0, 100.0, -50.0], [0.0, -50.0, 50.0]])  # N·s/m
V_MAX = 2.25  # V, the maximum command voltage of Dyke et al. (1996)
# The Bouc-Wen bank (identifier_model = 3, docs/model.md §8): its θ̂ outputs (physical, the selected
# model's), start values, default ρ of the models, and the outputs run_building records for it
BW_THETA = tuple(f"bw_theta_{i}" for i in range(1, 24))
BW_THETA_START = tuple(f"bw_theta_start_{i}" for i in range(1, 24))
BW_RHO = (1.5e-5, 2.0e-5, 2.5e-5, 3.0e-5, 3.5e-5, 4.0e-5)  # m/(N·s), FMU bw_rho_1..6 start values
BW_RECORDED = ("u_hat", "d2F_hat_dv2", "v_inverse", "bw_rho", *BW_THETA)
TIME_SCALE = 0.2  # the record is played five times faster (1:5 model)


@dataclass
class ShearFrame:
    """Lumped-mass structure: M = diag(masses), stiffness K and damping C (SI)."""

    masses: np.ndarray = field(default_factory=lambda: np.full(3, FLOOR_MASS))
    K: np.ndarray = field(default_factory=lambda: K_DYKE.copy())
    C: np.ndarray = field(default_factory=lambda: C_DYKE.copy())

    def __post_init__(self):
        self.masses = np.asarray(self.masses, dtype=float)
        self.K = np.asarray(self.K, dtype=float)
        self.C = np.asarray(self.C, dtype=float)

    @property
    def n(self) -> int:
        return len(self.masses)

    @property
    def M(self) -> np.ndarray:
        return np.diag(self.masses)

    def links(self) -> list[tuple[int, int, float, float]]:
        """(node i, node j, k, c) of the spring-dashpot network that reproduces K and C exactly
        (node 0 = ground, node i = floor i). Raises if K or C is not such a network."""
        out = []
        n = self.n
        for name, A in (("K", self.K), ("C", self.C)):
            if not np.allclose(A, A.T):
                raise ValueError(f"{name} is not symmetric")
        for i in range(n):
            for j in range(i + 1, n):
                k, c = -self.K[i, j], -self.C[i, j]
                if k < 0 or c < 0:
                    raise ValueError(f"positive off-diagonal term at ({i}, {j})")
                if k or c:
                    out.append((i + 1, j + 1, k, c))
            k, c = self.K[i].sum(), self.C[i].sum()
            if k < -1e-9 * abs(self.K[i, i]) or c < -1e-9 * abs(self.C[i, i]):
                raise ValueError(f"negative ground link at floor {i + 1}")
            if abs(k) > 1e-12 * abs(self.K[i, i]) or abs(c) > 1e-12 * abs(self.C[i, i]):
                out.append((0, i + 1, max(k, 0.0), max(c, 0.0)))
        return out

    def assembled(self) -> tuple[np.ndarray, np.ndarray]:
        """K and C re-assembled from ``links()`` (a check of the network)."""
        n = self.n
        K = np.zeros((n, n))
        C = np.zeros((n, n))
        for i, j, k, c in self.links():
            for A, val in ((K, k), (C, c)):
                if i == 0:
                    A[j - 1, j - 1] += val
                else:
                    A[i - 1, i - 1] += val
                    A[j - 1, j - 1] += val
                    A[i - 1, j - 1] -= val
                    A[j - 1, i - 1] -= val
        return K, C

    def modes(self) -> tuple[np.ndarray, np.ndarray]:
        """Undamped natural frequencies (Hz) and damping ratios (classical-damping estimate)."""
        w2, phi = np.linalg.eig(np.linalg.solve(self.M, self.K))
        order = np.argsort(w2.real)
        w = np.sqrt(w2.real[order])
        phi = phi[:, order].real
        zeta = np.array([(p @ self.C @ p) / (2 * wi * (p @ self.M @ p)) for p, wi in zip(phi.T, w)])
        return w / (2 * math.pi), zeta


_OPENSEES_EXIT_SILENCED = False


def _silence_fd2_at_exit():
    """Python atexit handler (registered when OpenSeesPy is first imported): OpenSeesPy's own exit
    function (a ``Py_AtExit`` hook, the PythonModule/OpenSeesCommands destructor) runs after the
    whole Python finalization and writes "Process 0 Terminating" to file descriptor 2. Here fd 2 is
    pointed at /dev/null, while ``sys.stderr`` is moved to a duplicate of the original fd 2, so what
    Python still writes during finalization (later atexit handlers, "Exception ignored ..."
    messages) still reaches the terminal; only C-level writes to fd 2 after this point are lost."""
    try:
        for stream in (sys.stdout, sys.stderr):
            if stream is not None:
                stream.flush()
        saved = os.dup(2)
        enc = getattr(sys.stderr, "encoding", None) or "utf-8"
        sys.stderr = os.fdopen(saved, "w", buffering=1, encoding=enc, errors="backslashreplace")
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, 2)
        os.close(devnull)
    except Exception:  # never fail the interpreter's exit over a cosmetic message
        pass


def opensees():
    """``openseespy.opensees``, imported on first use; also arranges that its exit message
    ("Process 0 Terminating") is not printed (see ``_silence_fd2_at_exit``)."""
    global _OPENSEES_EXIT_SILENCED
    import openseespy.opensees as ops

    if not _OPENSEES_EXIT_SILENCED:
        atexit.register(_silence_fd2_at_exit)
        _OPENSEES_EXIT_SILENCED = True
    return ops


class OpenSeesFrame:
    """The frame in OpenSeesPy: a 1-D model (ndm = ndf = 1), node 0 fixed (ground), nodes 1..n the
    floors; uniform base excitation from ``ground_motion`` (relative coordinates), Newmark average
    acceleration (γ = 1/2, β = 1/4), linear algorithm, and a Plain load pattern (Constant time
    series, factor 1) with one nodal load on floor 1, the damper force, whose value is replaced
    before each step through an OpenSees parameter (``updateParameter``): the pattern stays in the
    domain, so no step changes the domain (a removed and re-created pattern would)."""

    DAMPER_PATTERN = 2
    DAMPER_SERIES = 2
    DAMPER_PARAMETER = 1

    def __init__(self, frame: ShearFrame, ground_motion: GroundMotion, dt: float):
        ops = opensees()
        self.ops = ops
        self.frame = frame
        self.gm = ground_motion
        self.dt = float(dt)
        ops.wipe()
        ops.model("basic", "-ndm", 1, "-ndf", 1)
        ops.node(0, 0.0)
        ops.fix(0, 1)
        for i in range(1, frame.n + 1):
            ops.node(i, 0.0)
            ops.mass(i, float(frame.masses[i - 1]))
        for tag, (i, j, k, c) in enumerate(frame.links(), start=1):
            ops.uniaxialMaterial("Elastic", tag, float(k), float(c))
            ops.element("zeroLength", tag, i, j, "-mat", tag, "-dir", 1)
        ops.timeSeries("Path", 1, "-dt", float(ground_motion.dt), "-values", *ground_motion.accel.tolist())
        ops.pattern("UniformExcitation", 1, 1, "-accel", 1)
        ops.timeSeries("Constant", self.DAMPER_SERIES)
        ops.pattern("Plain", self.DAMPER_PATTERN, self.DAMPER_SERIES)
        ops.load(1, 0.0)
        # (OpenSees creates a parameter even when it finds no such load, with a message on stderr
        # only; tests/test_examples_building.py checks that this one moves the load)
        ops.parameter(self.DAMPER_PARAMETER, "loadPattern", self.DAMPER_PATTERN, "loadAtNode", 1, 1)
        ops.constraints("Plain")
        ops.numberer("Plain")
        ops.system("FullGeneral")
        ops.test("NormDispIncr", 1e-12, 10)
        ops.algorithm("Linear")
        ops.integrator("Newmark", 0.5, 0.25)
        ops.analysis("Transient")
        self.nodes = list(range(1, frame.n + 1))
        # bound once: the per-step methods below make no attribute lookups on ``ops``
        self._nd, self._nv, self._na = ops.nodeDisp, ops.nodeVel, ops.nodeAccel
        self._node_tags, self._dofs = tuple(self.nodes), (1,) * frame.n
        self._update, self._analyze = ops.updateParameter, ops.analyze

    def read_state(self) -> list[float]:
        """u_1..u_n, u̇_1..u̇_n, ü_1..ü_n of the floors (relative) in one list: 3n OpenSees calls,
        made by ``map`` (no Python loop, no arrays)."""
        t, d = self._node_tags, self._dofs
        return [*map(self._nd, t, d), *map(self._nv, t, d), *map(self._na, t, d)]

    def set_floor1_force(self, force: float):
        """The external force on floor 1 for the next step (replaces the previous one)."""
        self._update(self.DAMPER_PARAMETER, float(force))

    def step(self):
        if self._analyze(1, self.dt) != 0:
            raise RuntimeError(f"OpenSees analysis failed at t = {self.time}")

    @property
    def time(self) -> float:
        return self.ops.getTime()

    def state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Relative displacement, velocity and acceleration of the floors."""
        s = self.read_state()
        n = self.frame.n
        return np.array(s[:n]), np.array(s[n:2 * n]), np.array(s[2 * n:])

    def close(self):
        self.ops.wipe()


# ---------------------------------------------------------------------------------------------
# controllers: each returns the command voltage at t_k from the measured state and the FMU


def lqr_gain(frame: ShearFrame, q_drift: float = 1.0, q_vel: float = 0.0, r: float = 1e-10) -> np.ndarray:
    """State-feedback gain G (f_desired = −G·[u; u̇]) of the LQR for the damper force f acting
    as −f on floor 1: J = ∫ (q_drift·Σ drift_i² + q_vel·Σ u̇_i² + r·f²) dt."""
    from scipy.linalg import solve_continuous_are

    n = frame.n
    Minv = np.linalg.inv(frame.M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ frame.K, -Minv @ frame.C]])
    gamma = np.zeros(n)
    gamma[0] = -1.0
    B = np.concatenate([np.zeros(n), Minv @ gamma])[:, None]
    T = np.eye(n) - np.eye(n, k=-1)  # drifts = T u
    Q = np.zeros((2 * n, 2 * n))
    Q[:n, :n] = q_drift * T.T @ T
    Q[n:, n:] = q_vel * np.eye(n)
    P = solve_continuous_are(A, B, Q, np.array([[r]]))
    return (B.T @ P / r).ravel()


@dataclass
class ConstantVoltage:
    volts: float
    name: str = "constant"

    def __call__(self, k, t, u, v, damper, f_now) -> float:
        return self.volts


def inverse_voltage(f_d: float, f_hat_v0: float, df_hat_dv: float, v_max: float = V_MAX,
                    min_sensitivity: float = 1e-3) -> float | None:
    """The voltage that makes the identified model F̂(v) = F_hat_v0 + dF_hat_dv·v produce the
    desired force f_d: clip((f_d − F_hat_v0)/dF_hat_dv, 0, v_max), or None when the model has no
    usable voltage sensitivity, |dF_hat_dv|·v_max ≤ min_sensitivity·(|f_d| + |F_hat_v0| + 1 N)
    (the whole voltage range moves F̂ by less than 0.1 % of the forces involved; at the start θ̂ = 0
    gives dF_hat_dv = 0 exactly).

    Sign: dF_hat_dv is used with its sign, no physical sign is assumed or forced. It is negative
    whenever the identified hysteretic force is (ẑ < 0: more voltage makes the force more negative),
    so the plain quotient is right for both signs; and because F̂ is affine in v, the clipped
    quotient is the voltage in [0, v_max] that minimizes |F̂(v) − f_d| for either sign (an f_d the
    model cannot reach gives the nearer end of the range)."""
    if not (abs(df_hat_dv) * v_max > min_sensitivity * (abs(f_d) + abs(f_hat_v0) + 1.0)):
        return None
    return min(max((f_d - f_hat_v0) / df_hat_dv, 0.0), v_max)


@dataclass
class ModelInverseController:
    """Semi-active control with the FMU's inverse model (docs/model.md §7, both identifier models): the
    desired force f_d = −G·[u; u̇] comes from an LQR on the structure (full state feedback), and the
    voltage is the one that makes the FMU's online-identified model produce it,
        v = clip((f_d − F_hat_v0)/dF_hat_dv, 0, v_max)           (``inverse_voltage``),
    with F_hat_v0, dF_hat_dv read from the FMU at this communication point, after x, xdot of this
    point have been set (both depend directly on them; they do not depend on v). This is exactly
    the a-priori prediction of the identifier sample at this point for the v set here (control
    instants are sample instants), so the controller inverts the model the identifier is fitting,
    whichever ``identifier_model`` the FMU runs. When the model has no voltage sensitivity
    (``inverse_voltage`` returns None: θ̂ still 0 at the start, or ẑ ≈ 0 at a velocity reversal) it
    falls back on Dyke's rule v = v_max·H((f_d − F)·F) with the measured force F.

    ``smoothing`` (time constant, s; default 0 = off) low-pass filters the command at the
    controller's rate; with 0 the voltage set is exactly the clipped inverse above. The attributes
    ``f_d``, ``used_model``, ``f_hat_v0``, ``df_hat_dv`` hold the latest decision's values."""

    gain: np.ndarray
    v_max: float = V_MAX
    smoothing: float = 0.0
    control_period: float = 1e-3
    min_sensitivity: float = 1e-3
    name: str = "semi-active"
    f_d: float = float("nan")  # the latest desired force, N
    used_model: bool = False  # whether the latest voltage came from the identified model
    f_hat_v0: float = float("nan")
    df_hat_dv: float = float("nan")
    _v: float = 0.0

    def __call__(self, k, t, u, v, damper: DamperFMU, f_now) -> float:
        f_d = -float(self.gain @ np.concatenate([u, v]))
        self.f_d = f_d
        self.f_hat_v0 = damper.output("F_hat_v0")
        self.df_hat_dv = damper.output("dF_hat_dv")
        volts = inverse_voltage(f_d, self.f_hat_v0, self.df_hat_dv, self.v_max, self.min_sensitivity)
        self.used_model = volts is not None
        if volts is None:
            volts = self.v_max if (f_d - f_now) * f_now > 0 else 0.0
        if self.smoothing > 0:
            w = math.exp(-self.control_period / self.smoothing)
            volts = w * self._v + (1 - w) * volts
        self._v = volts
        return volts


@dataclass
class VInverseController:
    """Semi-active control with the FMU's own inverse (docs/model.md §8, output ``v_inverse``): the
    LQR desired force f_d = −G·[u; u̇] is written into the FMU's input ``F_desired`` and the voltage
    is the FMU's ``v_inverse``, read back at once; nothing else (no inverse, no clipping, no
    fallback of its own: the FMU's v_inverse is the voltage in [0, v_max] whose steady-voltage map
    F̂_ss(v) is nearest f_d, or the clipped-optimal rule when the map has no voltage sensitivity,
    with v_max the FMU's parameter).

    v_inverse depends directly on F_desired, x, xdot and (for its fallback) F_measured, so it is read
    after all of them are set for this point: ``run_building`` sets x, xdot and the identifier's
    F_measured before it calls a controller with ``needs_F_measured`` (the order of the calls per
    point is in its docstring). ``v_max`` is only recorded here (``case_kwargs`` sets the FMU's).
    ``f_d`` holds the latest desired force; ``used_model`` is None: whether the FMU used its map or
    the fallback is not an output (``run_building`` derives it afterwards, ``map_has_sensitivity``)."""

    gain: np.ndarray
    v_max: float = V_MAX
    name: str = "semi-active-bw"
    f_d: float = float("nan")
    used_model: object = None
    needs_F_measured: bool = True
    _damper: object = None
    _set_fd: object = None
    _get_v: object = None

    def __call__(self, k, t, u, v, damper: DamperFMU, f_now) -> float:
        if damper is not self._damper:  # bind the two calls once per FMU instance
            self._damper, self._set_fd, self._get_v = damper, damper.setter("F_desired"), damper.getter("v_inverse")
        f_d = -float(self.gain @ np.concatenate([u, v]))
        self.f_d = f_d
        self._set_fd(f_d)
        return self._get_v()


def steady_map_range(f_hat_v0, df_hat_dv, d2f_hat_dv2, v_max: float = V_MAX):
    """max − min over v ∈ [0, v_max] of F̂_ss(v) = F_hat_v0 + dF_hat_dv·v + ½·d2F_hat_dv2·v²
    (elementwise on arrays)."""
    a, b, c = (np.asarray(q, dtype=float) for q in (f_hat_v0, df_hat_dv, d2f_hat_dv2))
    f0, f1 = a, a + b * v_max + 0.5 * c * v_max * v_max
    with np.errstate(divide="ignore", invalid="ignore"):
        vv = np.where(c != 0, -b / np.where(c != 0, c, 1.0), np.nan)
    inside = np.isfinite(vv) & (vv > 0) & (vv < v_max)
    fv = np.where(inside, a + b * vv + 0.5 * c * vv * vv, f0)
    return np.maximum(np.maximum(f0, f1), fv) - np.minimum(np.minimum(f0, f1), fv)


def map_has_sensitivity(f_d, f_hat_v0, df_hat_dv, d2f_hat_dv2, v_max: float = V_MAX, rel: float = 1e-3):
    """Whether the steady-voltage map moves by more than ``rel``·(|f_d| + |F_hat_v0| + 1 N) over
    [0, v_max] (docs/model.md §8: else v_inverse is the clipped-optimal fallback)."""
    return steady_map_range(f_hat_v0, df_hat_dv, d2f_hat_dv2, v_max) > rel * (
        np.abs(np.asarray(f_d, dtype=float)) + np.abs(np.asarray(f_hat_v0, dtype=float)) + 1.0)


def steady_map_inverse(f_d: float, f_hat_v0: float, df_hat_dv: float, d2f_hat_dv2: float, f_fit: float,
                       v_max: float = V_MAX) -> float:
    """A reference of the FMU's ``v_inverse`` (docs/model.md §8), for checks only (the
    semi-active-bw controller reads the FMU's): the v in [0, v_max] minimising |F̂_ss(v) − f_d|
    (ties: the smaller v; where f_d is reached, the smallest root), or, without voltage
    sensitivity, v_max if (f_d − f_fit)·f_fit > 0 else 0."""
    a, b, c = float(f_hat_v0), float(df_hat_dv), float(d2f_hat_dv2)
    if not map_has_sensitivity(f_d, a, b, c, v_max):
        return v_max if (f_d - f_fit) * f_fit > 0 else 0.0
    roots = []
    cand = [0.0, v_max]
    if c != 0.0:
        vv = -b / c
        if 0.0 < vv < v_max:
            cand.append(vv)
        disc = b * b - 2.0 * c * (a - f_d)
        if disc >= 0.0:
            q = math.sqrt(disc)
            roots = [r for r in ((-b - q) / c, (-b + q) / c) if 0.0 <= r <= v_max]
    elif b != 0.0:
        roots = [r for r in ((f_d - a) / b,) if 0.0 <= r <= v_max]
    if roots:  # f_d is reached: the smallest voltage that reaches it
        return min(roots)
    err = lambda v: abs(a + b * v + 0.5 * c * v * v - f_d)  # noqa: E731
    return min(sorted(cand), key=err)


@dataclass
class ClippedOptimalController:
    """Dyke et al. (1996): v = v_max·H((f_d − F)·F), with the measured damper force F."""

    gain: np.ndarray
    v_max: float = V_MAX
    name: str = "clipped-optimal"
    f_d: float = float("nan")

    def __call__(self, k, t, u, v, damper, f_now) -> float:
        f_d = -float(self.gain @ np.concatenate([u, v]))
        self.f_d = f_d
        return self.v_max if (f_d - f_now) * f_now > 0 else 0.0


# ---------------------------------------------------------------------------------------------
# the control cases (the one definition: examples/building.py and mrdamper-sweep use these)

CASES = ("uncontrolled", "passive-off", "passive-on", "semi-active", "semi-active-bank", "semi-active-bw",
         "clipped-optimal")
# The FMU's identifier model per model-inverse case (parameter identifier_model): the controller-side
# inverse v = clip((f_d − F_hat_v0)/dF_hat_dv, 0, v_max) (ModelInverseController).
INVERSE_CASES = {"semi-active": 1, "semi-active-bank": 2}
# The cases whose voltage is the FMU's own inverse, the output v_inverse (VInverseController), and
# their identifier model: the Bouc-Wen bank of docs/model.md §8.
V_INVERSE_CASES = {"semi-active-bw": 3}
# FMU settings of every identifier model in this building (``identifier_start_values``): the Bouc-Wen
# bank runs without its dead zone (excitation_min = 0; the FMU's default is 1). §8's dead zone skips
# every model's update while its three ẋ·Q terms are small, whatever the observer terms carry; here
# the damper never rests, and the samples it skips are velocity reversals, where the hysteretic force
# turns (111 of the 10 743 of semi-active-bw's El Centro run). Without it this building gives what
# docs/model.md §8 measured for its independent implementation here, number for number (closed loop,
# robustness runs, open-loop replays: examples/building.py's bw_spec_agreement), and it fits three of
# the four records better (El Centro 6.5 % instead of 8.0 %, ×0.5 7.2 % instead of 14.0 %; Loma
# Prieta 13.2 % instead of 9.5 %: docs/building.md). The observer bank keeps the default: its §7
# numbers here are the dead zone's (without it 28.9 % instead of 28.7 %).
IDENTIFIER_SETTINGS = {1: {}, 2: {}, 3: {"excitation_min": 0.0}}


def identifier_start_values(identifier_model: int, extra: Mapping | None = None) -> dict:
    """The FMU start values that select ``identifier_model`` in this building: the model and its
    ``IDENTIFIER_SETTINGS``; ``extra`` is added and wins."""
    return {"identifier_model": identifier_model, **IDENTIFIER_SETTINGS[identifier_model], **(extra or {})}

# LQR weights, J = ∫ (q_drift·Σ drift² + q_vel·Σ u̇² + r·f²) dt in SI, tuned per controller (a scan of
# r over 1e-9..1e-14): the model-based semi-active controller tracks f_d continuously, Dyke's
# bang-bang rule only switches, so each has its own best r. The three model-inverse cases use the same
# desired force.
LQR = {"semi-active": {"q_drift": 1.0, "q_vel": 0.0, "r": 1e-12},
       "semi-active-bank": {"q_drift": 1.0, "q_vel": 0.0, "r": 1e-12},
       "semi-active-bw": {"q_drift": 1.0, "q_vel": 0.0, "r": 1e-12},
       "clipped-optimal": {"q_drift": 1.0, "q_vel": 0.0, "r": 1e-11}}
# The command low-pass filter of the model-inverse cases (time constant, s): none, the voltage set
# is the clipped inverse itself.
SMOOTHING = 0.0


def case_kwargs(case: str, frame: ShearFrame, v_max: float = V_MAX, smoothing: float = SMOOTHING,
                fmu_start_values: Mapping | None = None) -> dict:
    """The keyword arguments of ``run_building`` for one of ``CASES``: the controller (a new
    instance: controllers keep state), and for the model-inverse cases the identifier model
    (``fmu_start_values`` are added to it and win; for the v_inverse cases also the FMU's v_max).
    ``smoothing`` is the command filter of the controller-side inverse cases
    (``ModelInverseController.smoothing``; the v_inverse cases have none)."""
    if case == "uncontrolled":
        return {"damper": False}
    if case == "passive-off":
        return {"controller": ConstantVoltage(0.0)}
    if case == "passive-on":
        return {"controller": ConstantVoltage(v_max)}
    if case in INVERSE_CASES:
        return {"controller": ModelInverseController(lqr_gain(frame, **LQR[case]), v_max, smoothing=smoothing,
                                                     name=case),
                "fmu_start_values": identifier_start_values(INVERSE_CASES[case], fmu_start_values)}
    if case in V_INVERSE_CASES:
        # the FMU's v_inverse ranges over [0, v_max] of its own parameter v_max: set to the case's
        return {"controller": VInverseController(lqr_gain(frame, **LQR[case]), v_max, name=case),
                "fmu_start_values": identifier_start_values(V_INVERSE_CASES[case],
                                                            {"v_max": v_max, **(fmu_start_values or {})})}
    if case == "clipped-optimal":
        return {"controller": ClippedOptimalController(lqr_gain(frame, **LQR[case]), v_max)}
    raise ValueError(f"unknown case {case!r}: one of {', '.join(CASES)}")


# ---------------------------------------------------------------------------------------------
# the coupled run


def run_building(ground_motion: GroundMotion | None = None, *, dt: float = 2.5e-4,
                 duration: float | None = None, controller: Callable | None = None,
                 damper: bool = True, damper_preset: str | Mapping = "spencer1997",
                 fmu_start_values: Mapping | None = None, fmu=None, force_factor: float = 1.0,
                 keep_preload: bool = False, tared_identifier: bool = True,
                 frame: ShearFrame | None = None, control_period: float = 1e-3,
                 progress: bool | None = None, label: str = "building") -> dict:
    """One time history of the frame; ``damper=False`` is the bare structure (no FMU).

    ``force_factor`` scales the force applied to the structure (0: the FMU runs, with the
    structure's motion as input, but the structure does not feel it — the coupling check).
    Returns arrays: time, u, v, a_rel, a_abs, drift (n_steps+1 × floors), ag, and with a damper
    F (FMU output at each t_k with the inputs of t_k, relative to rest: the load cell), F_applied
    (the force the structure felt at t_k), volts (the v set at t_k), x, xdot, f_desired (the
    controller's latest desired force, NaN for controllers without one), model_used,
    control_instant, and every FMU output of ``OUTPUTS`` read at t_k after the inputs of t_k were
    set (``u`` renamed u_filter, the plant's filtered voltage); start_values, identifier_model. With
    the Bouc-Wen bank (identifier_model = 3) also the outputs ``BW_RECORDED`` read with the row
    (u_hat, d2F_hat_dv2, v_inverse, bw_rho, bw_theta_1..23), bw_selected (the selected model's
    index, from bw_rho) and bw_selected_final (the Integer output at the end). With a controller
    that has ``needs_F_measured`` (VInverseController) the identifier's F_measured of t_k is set
    before the controller is called, and model_used is whether the steady-voltage map had a voltage
    sensitivity at each control instant (``map_has_sensitivity``: v_inverse from the map, not its
    fallback).
    """
    gm = ground_motion if ground_motion is not None else el_centro().time_scaled(TIME_SCALE)
    frame = frame or ShearFrame()
    total = gm.duration if duration is None else min(duration, gm.duration)
    nsteps = int(round(total / dt))
    osf = OpenSeesFrame(frame, gm, dt)
    n = frame.n
    # the floors' state per point: u_1..u_n, u̇_1..u̇_n, ü_1..ü_n (OpenSeesFrame.read_state)
    S = np.zeros((nsteps + 1, 3 * n))
    T = np.arange(nsteps + 1) * dt  # = k·dt, as the loop's k * dt
    out = {"time": T}
    fmu_inst = None
    extra, fm_first = [], False
    if damper:
        sv = _preset(damper_preset) if isinstance(damper_preset, str) else dict(damper_preset)
        sv.update(fmu_start_values or {})
        f_rest = 0.0 if keep_preload else sv.get("k1", 0.0) * (0.0 - sv.get("x0", 0.0))
        if tared_identifier:
            sv["identifier_source"] = 2
        fmu_inst = DamperFMU(fmu, sv, name=label, start_time=0.0, inputs0=(0.0, 0.0, 0.0, 0.0))
        rows = np.zeros((nsteps + 1, len(OUTPUTS)))
        f_applied = np.zeros(nsteps + 1)
        ctrl = controller or ConstantVoltage(0.0)
        ctrl_every = max(1, int(round(control_period / dt)))
        if abs(ctrl_every * dt - control_period) > 1e-9 * control_period and control_period > dt:
            raise ValueError(f"control_period {control_period} is not a multiple of dt {dt}")
        # per control instant (k = 0, ctrl_every, 2·ctrl_every, …): the voltage and the controller's
        # f_d, used_model right after its decision; held in between (expanded after the loop)
        n_inst = nsteps // ctrl_every + 1
        volts_inst = np.zeros(n_inst)
        fd_inst = np.full(n_inst, np.nan)
        used_inst = np.zeros(n_inst, dtype=bool)
        # the FMU calls of a step, bound once (each a direct fmi2SetReal/GetReal/DoStep, status checked)
        set_motion = fmu_inst.setter("x", "xdot")
        set_command = fmu_inst.setter("v", "F_measured") if tared_identifier else fmu_inst.setter("v")
        get_F = fmu_inst.getter("F")
        write_row = fmu_inst.row_writer(rows)
        do_step = fmu_inst.do_step
        # a controller that reads outputs depending on F_measured (VInverseController: v_inverse's
        # fallback) gets the identifier's F_measured of this point set before it is called
        fm_first = tared_identifier and bool(getattr(ctrl, "needs_F_measured", False))
        if fm_first:
            set_fm, set_v = fmu_inst.setter("F_measured"), fmu_inst.setter("v")
        # the Bouc-Wen bank's outputs that OUTPUTS does not hold, read with the row (identifier_model 3;
        # with another identifier and a v_inverse controller, the steady-voltage map's)
        im = int(sv.get("identifier_model", 1))
        needs_map = bool(getattr(ctrl, "needs_F_measured", False))
        recorded = BW_RECORDED if im == 3 else BW_RECORDED[:3] if needs_map else ()
        extra = [name for name in recorded if name not in OUTPUTS]
        if extra:
            get_extra = fmu_inst.getter(*extra)
            extra_rows = np.zeros((nsteps + 1, len(extra)))
    read_state, set_force, step = osf.read_state, osf.set_floor1_force, osf.step
    # The calls per point t_k are the sequence of the module docstring, with each input sent only
    # when it changes (fmi2SetReal only stores inputs, so the FMU holds the same inputs at every read
    # and step as when all of them were sent twice per point): first x, xdot (v is still the previous
    # command, set at t_(k-1) or, for k = 0, by inputs0; F_measured the previous one), then v and
    # F_measured (x, xdot unchanged; without the tared identifier only v, at control instants). The
    # force at t_k before its inputs are set is the F read right after the step to t_k: nothing
    # reaches the FMU in between. With a controller that needs F_measured (``fm_first``): x, xdot;
    # F read; F_measured set; at control instants the controller (F_desired set, v_inverse read),
    # then v.
    try:
        with Progress(nsteps, label, enabled=progress) as bar:
            f_next = 0.0
            F_after = 0.0  # the FMU's F after the latest step (with the inputs of t_(k-1))
            volt = 0.0
            for k in range(nsteps + 1):
                st = read_state()
                S[k] = st
                if damper:
                    # the force acting on the structure at t_k: the measured force of the controllers
                    f_now = F_after - f_rest if k > 0 else 0.0
                    # this point's motion (the command still the previous one): F, F_hat_v0 and
                    # dF_hat_dv depend directly on x, xdot, not on v
                    set_motion(st[0], st[n])
                    # the identifier's load cell at t_k: the force with the motion of t_k, from rest
                    f_meas = get_F() - f_rest
                    if fm_first:
                        set_fm(f_meas)
                    # a digital controller: evaluated every control_period, held in between
                    if k % ctrl_every == 0:
                        i = k // ctrl_every
                        volts_inst[i] = ctrl(k, T[k], np.array(st[:n]), np.array(st[n:2 * n]), fmu_inst, f_now)
                        volt = volts_inst[i]
                        fd_inst[i] = getattr(ctrl, "f_d", np.nan)
                        used_inst[i] = bool(getattr(ctrl, "used_model", False))
                        if fm_first:
                            set_v(volt)
                        elif tared_identifier:
                            set_command(volt, f_meas)
                        else:
                            set_command(volt)
                    elif tared_identifier and not fm_first:
                        set_command(volt, f_meas)
                    write_row(k)
                    if extra:
                        extra_rows[k] = get_extra()
                    f_applied[k] = f_next
                if k == nsteps:
                    break
                if damper:
                    do_step(dt, k * dt)
                    F_after = get_F()
                    f_next = force_factor * (F_after - f_rest)
                    set_force(-f_next)
                step()
                if (k & 511) == 0:
                    bar.update(k)
        if damper and im == 3:
            bw_selected_final = int(fmu_inst.get("bw_selected"))
    finally:
        osf.close()
        if fmu_inst is not None:
            fmu_inst.close()
    U, V, A = (np.ascontiguousarray(S[:, j * n:(j + 1) * n]) for j in range(3))
    ag = gm.at(T)
    out.update(u=U, v=V, a_rel=A, ag=ag, a_abs=A + ag[:, None],
               drift=np.diff(np.concatenate([np.zeros((nsteps + 1, 1)), U], axis=1), axis=1))
    if damper:
        held = np.arange(nsteps + 1) // ctrl_every  # the latest control instant of each point
        control_instant = np.zeros(nsteps + 1, dtype=bool)
        control_instant[::ctrl_every] = True
        for j, name in enumerate(OUTPUTS):
            out[name if name != "u" else "u_filter"] = rows[:, j]
        out["F"] = rows[:, 0] - f_rest
        out["F_rest"] = f_rest
        out["F_applied"] = f_applied
        out["volts"] = volts_inst[held]
        out["x"] = U[:, 0]
        out["xdot"] = V[:, 0]
        out["f_desired"] = fd_inst[held]
        out["model_used"] = used_inst[held]
        out["control_instant"] = control_instant
        out["start_values"] = dict(sv)
        out["identifier_model"] = im
        for j, name in enumerate(extra):
            out[name] = extra_rows[:, j]
        if im == 3:
            # the selected model's index from its ρ (bw_selected is an Integer output; the final
            # value read from the FMU checks this)
            rho = np.array([float(sv.get(f"bw_rho_{m}", BW_RHO[m - 1])) for m in range(1, len(BW_RHO) + 1)])
            sel = np.argmin(np.abs(out["bw_rho"][:, None] - rho[None, :]), axis=1) + 1
            exact = out["bw_rho"] == rho[sel - 1]
            out["bw_selected"] = np.where(exact, sel, 0)
            out["bw_selected_final"] = bw_selected_final
        if needs_map:
            # whether v_inverse came from the steady-voltage map or the fallback (docs/model.md §8),
            # from the map's coefficients read at each control instant
            ci = np.arange(0, nsteps + 1, ctrl_every)
            used_inst = map_has_sensitivity(fd_inst, out["F_hat_v0"][ci], out["dF_hat_dv"][ci],
                                            out["d2F_hat_dv2"][ci], float(sv.get("v_max", V_MAX)))
            out["model_used"] = used_inst[held]
    return out


def identifier_nrmse(run: Mapping, t_from: float = 0.0) -> float:
    """The identifier's online NRMSE: RMS(F_error)/RMS(F_hat + F_error) over the communication
    points after t = ``t_from`` (default 0: the whole run; each sample's a-priori error, held until
    the next sample; F_hat + F_error is the force the identifier fitted, here the load cell's
    F − F_rest). NaN when no point lies after ``t_from`` or the fitted force is zero there."""
    m = np.asarray(run["time"]) > t_from
    e = np.asarray(run["F_error"])[m]
    tgt = (np.asarray(run["F_hat"]) + np.asarray(run["F_error"]))[m]
    norm = np.sum(tgt * tgt)
    return float(np.sqrt(np.sum(e * e) / norm)) if norm > 0 else math.nan


def warm_start_values(run: Mapping) -> dict:
    """Start values that start an identifier from the θ̂ a previous run ended with (physical
    units): ``theta1..4_start`` for the paper's model, ``bank_theta_start_1..20`` for the bank,
    ``bw_theta_start_1..23`` (the selected model's θ̂, for every model) for the Bouc-Wen bank,
    with ``identifier_model`` of that run; identification stays on (online adaptation from there)."""
    from .run import BANK_THETA_START, THETA_START

    im = int(run.get("identifier_model", run.get("start_values", {}).get("identifier_model", 1)))
    names, src = {2: (BANK_THETA_START, [f"bank_theta_{i}" for i in range(1, 21)]),
                  3: (BW_THETA_START, BW_THETA)}.get(im, (THETA_START, THETA))
    sv = {n: float(np.asarray(run[k])[-1]) for n, k in zip(names, src)}
    sv["identifier_model"] = im
    return sv


def identify_damper(x, xdot, v, *, dt: float = 2.5e-4, damper_preset: str | Mapping = "spencer1997",
                    fmu_start_values: Mapping | None = None, fmu=None, keep_preload: bool = False,
                    label: str = "identification") -> dict:
    """The damper alone on a prescribed motion (an identification run before the structure is
    excited), with the load cell of ``run_building``: at each communication point i the inputs x_i,
    xdot_i, v_i are set, the identifier is fed F_measured = F(t_i) − F_rest (identifier_source = 2,
    the force with the inputs of t_i, from rest), then fmi2DoStep(t_i, dt). Returns the FMU outputs
    per point (``u`` renamed u_filter; for the Bouc-Wen bank also ``BW_RECORDED``), time, x, xdot,
    volts, F (relative to rest), start_values, identifier_model; ``warm_start_values`` of it starts a
    later run from its final θ̂."""
    x, xdot, v = (np.asarray(a, dtype=float) for a in (x, xdot, v))
    if not x.ndim == xdot.ndim == v.ndim == 1 or not len(x) == len(xdot) == len(v):
        raise ValueError(f"x, xdot and v must be 1-D of one length (got {x.shape}, {xdot.shape}, {v.shape})")
    sv = _preset(damper_preset) if isinstance(damper_preset, str) else dict(damper_preset)
    sv.update(fmu_start_values or {})
    f_rest = 0.0 if keep_preload else sv.get("k1", 0.0) * (0.0 - sv.get("x0", 0.0))
    sv["identifier_source"] = 2
    n = len(x)
    rows = np.zeros((n, len(OUTPUTS)))
    im = int(sv.get("identifier_model", 1))
    extra = [name for name in BW_RECORDED if name not in OUTPUTS] if im == 3 else []
    extra_rows = np.zeros((n, len(extra)))
    d = DamperFMU(fmu, sv, name=label, start_time=0.0, inputs0=(0.0, 0.0, 0.0, 0.0))
    try:
        # per point: x, xdot, v set, F read, then F_measured set (x, xdot, v unchanged: not sent again)
        set_motion, set_fm = d.setter("x", "xdot", "v"), d.setter("F_measured")
        get_F, write_row, do_step = d.getter("F"), d.row_writer(rows), d.do_step
        get_extra = d.getter(*extra) if extra else None
        for i, (xi, xdi, vi) in enumerate(zip(x.tolist(), xdot.tolist(), v.tolist())):
            set_motion(xi, xdi, vi)
            set_fm(get_F() - f_rest)
            write_row(i)
            if extra:
                extra_rows[i] = get_extra()
            if i + 1 < n:
                do_step(dt, i * dt)
    finally:
        d.close()
    out = {name if name != "u" else "u_filter": rows[:, j] for j, name in enumerate(OUTPUTS)}
    out.update({name: extra_rows[:, j] for j, name in enumerate(extra)})
    out.update(time=np.arange(n) * dt, x=x, xdot=xdot, volts=v, F=rows[:, 0] - f_rest, F_rest=f_rest,
               start_values=dict(sv), identifier_model=im)
    return out


def broadband_motion(duration: float, dt: float, amplitude_factor: float = 1.0):
    """The broadband scenario's inputs (``run.broadband_inputs``: five sines of 4 mm, 0.7-6.1 Hz,
    golden-ratio voltage levels held 0.5 s) on the grid i·dt, the motion scaled by
    ``amplitude_factor`` (the voltage unchanged)."""
    from .run import broadband_inputs

    t = np.arange(int(round(duration / dt)) + 1) * dt
    x, xd, v = broadband_inputs(t)
    return amplitude_factor * x, amplitude_factor * xd, v


def bank_regressors(x, xdot, v, dt: float, rates: Sequence[float] | None = None) -> np.ndarray:
    """The observer bank's regressor U (docs/model.md §7, 20 terms in the interface order) at each
    communication point, with the observers ẑ_j stepped exactly over each communication step with
    the inputs held (as the FMU steps them; U·θ̂ reproduces the FMU's a-priori F_hat). ``v`` is the
    voltage signal the v-terms use (the command, or e.g. the plant's filtered voltage)."""
    from .run import BANK_RATES

    rates = np.asarray(rates if rates is not None else BANK_RATES, dtype=float)
    x, xdot, v = (np.asarray(a, dtype=float) for a in (x, xdot, v))
    n = len(x)
    Z = np.zeros((n, len(rates)))
    z = np.zeros(len(rates))
    for i in range(n - 1):
        Z[i] = z
        a = abs(xdot[i])
        if a > 0:
            s = math.copysign(1.0, xdot[i])
            z = s / rates + (z - s / rates) * np.exp(-rates * a * dt)
    Z[n - 1] = z
    ax = np.abs(xdot)
    cols = []
    for j in range(len(rates)):
        zj = Z[:, j]
        cols += [zj, zj * v, -ax * zj, -ax * zj * v]
    cols += [xdot, xdot * v, x, np.ones(n)]
    return np.column_stack(cols)


def best_fixed_fit_nrmse(U: np.ndarray, F: np.ndarray, rows: np.ndarray, time: np.ndarray | None = None,
                         window: float | None = None) -> float:
    """The NRMSE of the best constant θ (least squares over ``rows`` of U·θ ≈ F, a posteriori and on
    the evaluation data itself): a lower bound of what any θ̂ of that model class achieves there.
    With ``window`` (s), a separate best θ per window of that length (the bound for an estimate that
    may change from window to window); NRMSE = sqrt(Σe²/ΣF²) over all rows."""
    rows = np.asarray(rows)
    groups = [rows] if window is None else [
        g for g in np.split(rows, np.nonzero(np.diff(np.floor(np.asarray(time)[rows] / window)))[0] + 1) if len(g)]
    num = den = 0.0
    for g in groups:
        A, y = U[g], np.asarray(F)[g]
        s = np.max(np.abs(A), axis=0)
        s[s == 0] = 1.0
        th = np.linalg.lstsq(A / s, y, rcond=None)[0]
        e = y - (A / s) @ th
        num += float(e @ e)
        den += float(y @ y)
    return math.sqrt(num / den)


def tracking_error(run: Mapping) -> dict:
    """How well the damper delivered the controller's desired force: over the communication points
    after t = 0, RMS(F − f_d) with F the plant force the FMU reports (the run's F, relative to
    rest) and f_d the desired force of the latest control instant (held over the control period),
    and RMS(f_d) for scale. Empty for controllers without a desired force."""
    fd = np.asarray(run.get("f_desired", []), dtype=float)[1:]
    if fd.size == 0 or not np.all(np.isfinite(fd)):
        return {}
    e = np.asarray(run["F"])[1:] - fd
    return {"rms_F_minus_F_desired_N": float(np.sqrt(np.mean(e * e))),
            "rms_F_desired_N": float(np.sqrt(np.mean(fd * fd))),
            "rms_F_N": float(np.sqrt(np.mean(np.asarray(run["F"])[1:] ** 2)))}


def identified_sliding(run: Mapping, v) -> dict:
    """The steady-sliding values (yield force F_y, post-yield damping c) of the model the FMU's
    identifier holds at each point of the run, evaluated at the fixed voltage ``v`` (the FMU's
    outputs yield_force, post_yield_damping are the same at the latest sample's voltage): for the
    bank (identifier_model 2) docs/model.md §7 from bank_theta_1..20, for the Bouc-Wen bank
    (identifier_model 3) §8 from bw_theta_1..23, for the paper's model the Eq. 6 limits from
    theta1..4 (``run.bank_recovered``, ``run.bw_recovered``, ``run.paper_recovered``)."""
    from .run import (BANK_RATES, KAPPA_MIN, SIGMA1_MIN, SIGMA2, bank_recovered, bw_recovered,
                      paper_recovered)

    sv = run.get("start_values", {})
    if run.get("identifier_model", 1) == 3:
        return bw_recovered(np.column_stack([run[n] for n in BW_THETA]), v)
    if run.get("identifier_model", 1) == 2:
        th = np.column_stack([run[f"bank_theta_{i}"] for i in range(1, 21)])
        rates = [float(sv.get(f"bank_rate_{j}", BANK_RATES[j - 1])) for j in range(1, 5)]
        return bank_recovered(th, v, rates)
    th = np.column_stack([run[n] for n in THETA])
    return paper_recovered(th, v, float(sv.get("sigma2", SIGMA2)), float(sv.get("sigma1_min", SIGMA1_MIN)),
                           float(sv.get("kappa_min", KAPPA_MIN)))


def peaks(run: Mapping) -> dict:
    """Peak |·| per floor of displacement (m), inter-story drift (m), absolute acceleration (m/s²),
    and the peak damper force (N, the force applied to the structure)."""
    p = {
        "displacement": np.max(np.abs(run["u"]), axis=0).tolist(),
        "drift": np.max(np.abs(run["drift"]), axis=0).tolist(),
        "acceleration": np.max(np.abs(run["a_abs"]), axis=0).tolist(),
    }
    p["damper_force"] = float(np.max(np.abs(run["F"]))) if "F" in run else 0.0
    return p


def newmark_reference(frame: ShearFrame, ground_motion: GroundMotion, dt: float, nsteps: int) -> dict:
    """The bare frame integrated with NumPy (Newmark average acceleration on M, C, K directly, zero
    initial acceleration as OpenSees): an independent check of the OpenSees model."""
    M, C, K = frame.M, frame.C, frame.K
    n = frame.n
    beta, gam = 0.25, 0.5
    keff = K + gam / (beta * dt) * C + M / (beta * dt * dt)
    U = np.zeros((nsteps + 1, n))
    V = np.zeros((nsteps + 1, n))
    A = np.zeros((nsteps + 1, n))
    T = np.arange(nsteps + 1) * dt
    ag = ground_motion.at(T)
    ones = np.ones(n)
    u = np.zeros(n)
    v = np.zeros(n)
    a = np.zeros(n)
    for k in range(nsteps):
        p = -M @ ones * ag[k + 1]
        peff = (p + M @ (u / (beta * dt * dt) + v / (beta * dt) + (0.5 / beta - 1) * a)
                + C @ (gam / (beta * dt) * u + (gam / beta - 1) * v + dt * (0.5 * gam / beta - 1) * a))
        un = np.linalg.solve(keff, peff)
        an = (un - u) / (beta * dt * dt) - v / (beta * dt) - (0.5 / beta - 1) * a
        vn = v + dt * ((1 - gam) * a + gam * an)
        u, v, a = un, vn, an
        U[k + 1], V[k + 1], A[k + 1] = u, v, a
    return {"time": T, "u": U, "v": V, "a_rel": A, "ag": ag, "a_abs": A + ag[:, None]}


def max_relative_difference(a: Mapping, b: Mapping, keys=("u", "v", "a_abs")) -> float:
    """max over keys of max|a − b| / max|b|."""
    out = 0.0
    for k in keys:
        x, y = np.asarray(a[k]), np.asarray(b[k])
        n = min(len(x), len(y))
        out = max(out, float(np.max(np.abs(x[:n] - y[:n])) / max(np.max(np.abs(y[:n])), 1e-300)))
    return out
