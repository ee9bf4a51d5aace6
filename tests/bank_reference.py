"""An independent numpy implementation of the observer-bank identifier of docs/model.md §7.

Written from the project's model specification, now docs/model.md (§3 for the shared parts: sample
grid, order within a sample, a-priori prediction, exact held-input observer step, RLS with
forgetting; §7 for the bank) and the project's excitation dead zone (README ``excitation_min``), not
from the Rust code. It is the reference that tests/test_fmu_bank.py compares the FMU with.

One sample at t_k (docs/model.md §3, "one sample, in order"):

1. U from the observer states ẑ_j(t_k) and the inputs x_k, ẋ_k, v_k (v clamped to max(v, 0));
2. a-priori prediction F̂ = Uᵀθ̂(k−1) (computed on the scaled quantities: F̂ = F_ref·uᵀθs);
3. RLS update of θs and P (unless frozen, the target is not finite, or the dead zone holds);
4. the observers advance to t_{k+1} with ẋ_k held: the exact step
   ẑ⁺ = ẑ·e^(−c) + ẋ·h·(1 − e^(−c))/c, c = κ_j·|ẋ|·h (→ ẋ·h as c → 0).

Regressor, 20 terms (this order is the interface, ``bank_theta_1..20``)::

    for j = 1..4: [ ẑ_j, ẑ_j·v, −|ẋ|·ẑ_j, −|ẋ|·ẑ_j·v ],  then  [ ẋ, ẋ·v, x, 1 ]

Scaling: u_i = U_i/s_i, y = F/F_ref, θs_i = θ_i·s_i/F_ref, with x_ref = 0.01 m, ẋ_ref = 0.2 m/s,
v_ref = 1 V, F_ref = 1000 N, z_ref,j = 1/κ_j and each product term scaled by the product of its
references (s(1) = 1).

Dead zone (the rule of §3, carried over to the bank): the sample leaves θs and P untouched when
its motion excitation F_ref²·P0·Σ u_i², summed over the 8 terms that contain ẋ
(−|ẋ|ẑ_j, −|ẋ|ẑ_j·v, ẋ, ẋ·v), is below ``excitation_min`` (1 N²). F_ref²·P0·u_i² is U_i² times
the physical a-priori variance (F_ref/s_i)²·P0 of θ_i, i.e. the §3 rule Ûᵀ·P0·Û in physical
units.
The prediction is still made and the observers still advance.

Speed: ``run_held`` precomputes the observer trajectories (they do not depend on θ̂) and the whole
regressor matrix vectorised, so the Python loop only holds the 20×20 RLS update: 36 000 samples
take about a second.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

KAPPA = (3000.0, 10000.0, 30000.0, 100000.0)  # 1/m, docs/model.md §7
X_REF, XDOT_REF, V_REF, F_REF = 0.01, 0.2, 1.0, 1000.0  # m, m/s, V, N

N_OBSERVERS = 4
N_TERMS = 4 * N_OBSERVERS + 4  # 20

# Term indices (0-based) into the 20-vector.
Z_TERMS = [4 * j for j in range(N_OBSERVERS)]  # ẑ_j
ZV_TERMS = [4 * j + 1 for j in range(N_OBSERVERS)]  # ẑ_j·v
AZ_TERMS = [4 * j + 2 for j in range(N_OBSERVERS)]  # −|ẋ|·ẑ_j
AZV_TERMS = [4 * j + 3 for j in range(N_OBSERVERS)]  # −|ẋ|·ẑ_j·v
XD, XDV, X, ONE = 16, 17, 18, 19
# The terms that carry v (the inverse model's ∂F̂/∂v) and the 8 that contain ẋ (the dead zone).
V_TERMS = sorted(ZV_TERMS + AZV_TERMS + [XDV])
XDOT_TERMS = sorted(AZ_TERMS + AZV_TERMS + [XD, XDV])

TERM_NAMES = [
    name
    for j in range(1, N_OBSERVERS + 1)
    for name in (f"z{j}", f"z{j}*v", f"-|xdot|*z{j}", f"-|xdot|*z{j}*v")
] + ["xdot", "xdot*v", "x", "1"]


def term_scales(kappa=KAPPA) -> np.ndarray:
    """s_i: the product of the references of each term's factors (docs/model.md §7 scaling)."""
    s = np.empty(N_TERMS)
    for j, k in enumerate(kappa):
        z_ref = 1.0 / k
        s[4 * j] = z_ref
        s[4 * j + 1] = z_ref * V_REF
        s[4 * j + 2] = XDOT_REF * z_ref
        s[4 * j + 3] = XDOT_REF * z_ref * V_REF
    s[XD] = XDOT_REF
    s[XDV] = XDOT_REF * V_REF
    s[X] = X_REF
    s[ONE] = 1.0
    return s


def regressor(z, x: float, xdot: float, v: float) -> np.ndarray:
    """The physical 20-term U (v is used as given: clamp it before)."""
    z = np.asarray(z, dtype=float)
    a = abs(xdot)
    u = np.empty(N_TERMS)
    u[0:16:4] = z
    u[1:16:4] = z * v
    u[2:16:4] = -a * z
    u[3:16:4] = -a * z * v
    u[XD] = xdot
    u[XDV] = xdot * v
    u[X] = x
    u[ONE] = 1.0
    return u


def observer_step(z: float, kappa: float, xdot: float, h: float) -> float:
    """The exact held-input step of docs/model.md §3 for one observer dẑ/dt = ẋ − κ·|ẋ|·ẑ."""
    c = kappa * abs(xdot) * h
    e_m1 = math.expm1(-c)  # e^(−c) − 1, accurate for small c
    phi = -e_m1 / c if c > 1e-12 else 1.0  # (1 − e^(−c))/c → 1 as c → 0
    return z * (1.0 + e_m1) + xdot * h * phi


def observer_step_factors(kappa, xdot, h):
    """Vectorised: decay e^(−c) and drive ẋ·h·(1 − e^(−c))/c for arrays xdot (N,) and kappa (J,).

    Returns two (N, J) arrays such that ẑ(k+1) = decay[k]·ẑ(k) + drive[k]."""
    kappa = np.asarray(kappa, dtype=float)[None, :]
    xdot = np.asarray(xdot, dtype=float)[:, None]
    c = kappa * np.abs(xdot) * h
    e_m1 = np.expm1(-c)
    with np.errstate(divide="ignore", invalid="ignore"):
        phi = np.where(c > 1e-12, -e_m1 / np.where(c > 0, c, 1.0), 1.0)
    return 1.0 + e_m1, xdot * h * phi


@dataclass
class BankSettings:
    kappa: tuple = KAPPA
    forgetting_factor: float = 0.999
    p0: float = 100.0  # P(0) = p0·I on θs
    trace_max: float = 1e6  # tr(P) ≤ trace_max on θs
    excitation_min: float = 1.0  # N², dead zone; 0 switches it off
    sample_period: float = 1e-3
    enabled: bool = True  # false freezes θ̂ (predictions and observers keep running)


@dataclass
class Recovered:
    yield_force: float
    post_yield_damping: float
    stiffness: float
    force_offset: float


class ObserverBank:
    """The §7 identifier, one sample at a time (``sample`` then ``advance``)."""

    def __init__(self, settings: BankSettings | None = None):
        self.settings = settings or BankSettings()
        st = self.settings
        self.kappa = np.asarray(st.kappa, dtype=float)
        self.scales = term_scales(st.kappa)
        self.z = np.zeros(N_OBSERVERS)
        self.theta_s = np.zeros(N_TERMS)
        self.P = st.p0 * np.eye(N_TERMS)
        self.f_hat = 0.0
        self.f_error = 0.0
        self.v_last = 0.0  # the (clamped) v of the latest sample
        self.samples = 0
        self.dead_zone_samples = 0
        self.skipped_samples = 0
        self.capped_samples = 0  # samples whose update hit the trace cap

    # -- the physical view

    @property
    def theta(self) -> np.ndarray:
        """Physical θ_i = θs_i·F_ref/s_i (the FMU's bank_theta_1..20)."""
        return self.theta_s * F_REF / self.scales

    def recovered(self, v: float | None = None) -> Recovered:
        return recovered(self.theta, self.kappa, self.v_last if v is None else max(v, 0.0))

    def inverse_model(self, x: float, xdot: float) -> tuple[float, float]:
        """(F̂_0, ∂F̂/∂v) at the current observer states, x, ẋ and θ̂."""
        return inverse_model(self.theta, self.z, x, xdot)

    # -- one sample

    def sample(self, x: float, xdot: float, v: float, target: float) -> float:
        """The identifier sample at t_k: a-priori prediction, then the RLS update. Returns F̂."""
        v = max(v, 0.0)
        self.v_last = v
        u = regressor(self.z, x, xdot, v) / self.scales
        self._rls(u, target)
        return self.f_hat

    def advance(self, xdot: float, h: float | None = None):
        """ẑ_j from t_k to t_k + h with ẋ held (the exact step, each with its own κ_j)."""
        h = self.settings.sample_period if h is None else h
        for j in range(N_OBSERVERS):
            self.z[j] = observer_step(self.z[j], self.kappa[j], xdot, h)

    def _rls(self, u: np.ndarray, target: float, excitation: float | None = None):
        st = self.settings
        self.samples += 1
        y_hat = float(u @ self.theta_s)
        self.f_hat = F_REF * y_hat
        if not math.isfinite(target):
            self.skipped_samples += 1
            self.f_error = 0.0
            return
        self.f_error = target - self.f_hat
        if not st.enabled:
            return
        if excitation is None:
            ux = u[XDOT_TERMS]
            excitation = F_REF * F_REF * st.p0 * float(ux @ ux)
        if excitation < st.excitation_min:
            self.dead_zone_samples += 1
            return
        e = target / F_REF - y_hat
        lam = st.forgetting_factor
        P = self.P
        pu = P @ u
        denominator = lam + float(u @ pu)
        self.theta_s = self.theta_s + pu * (e / denominator)
        # P − L·(P·u)ᵀ with L = P·u/denominator: outer(pu, pu) is exactly symmetric, so P stays so.
        P = (P - np.outer(pu, pu) / denominator) / lam
        trace = float(np.trace(P))
        if trace > st.trace_max:
            P *= st.trace_max / trace
            self.capped_samples += 1
        self.P = P


def recovered(theta, kappa, v: float) -> Recovered:
    """The §7 recovered quantities from the physical θ at voltage v."""
    theta = np.asarray(theta, dtype=float)
    kappa = np.asarray(kappa, dtype=float)
    fy = float(np.sum((theta[Z_TERMS] + theta[ZV_TERMS] * v) / kappa))
    c = theta[XD] + theta[XDV] * v - float(np.sum((theta[AZ_TERMS] + theta[AZV_TERMS] * v) / kappa))
    return Recovered(fy, float(c), float(theta[X]), float(theta[ONE]))


def inverse_model(theta, z, x: float, xdot: float) -> tuple[float, float]:
    """F̂(v) = F̂_0 + (∂F̂/∂v)·v at fixed x, ẋ and observer states: (F̂_0, ∂F̂/∂v)."""
    theta = np.asarray(theta, dtype=float)
    z = np.asarray(z, dtype=float)
    a = abs(xdot)
    f0 = float(np.sum(theta[Z_TERMS] * z - theta[AZ_TERMS] * a * z)) + theta[XD] * xdot + theta[X] * x + theta[ONE]
    dfdv = float(np.sum(theta[ZV_TERMS] * z - theta[AZV_TERMS] * a * z)) + theta[XDV] * xdot
    return float(f0), dfdv


@dataclass
class BankRun:
    """``run_held``'s result: one row per sample k (t_k = t_start + k·Ts)."""

    f_hat: np.ndarray  # a-priori prediction of sample k
    f_error: np.ndarray  # target − F̂
    z: np.ndarray  # (N, 4): ẑ_j(t_k), the states the sample used
    regressor: np.ndarray  # (N, 20): physical U of sample k
    dead_zone: np.ndarray  # bool (N,): the dead zone held θ̂ and P at sample k
    capped: np.ndarray  # bool (N,): the trace cap scaled P at sample k
    trace: np.ndarray  # tr(P) on θs after sample k
    theta: np.ndarray  # (N, 20): physical θ̂ after sample k
    f_hat_v0: np.ndarray  # inverse model at t_k (θ̂(k−1), ẑ(t_k), x_k, ẋ_k): the v-free part of F̂(k)
    df_hat_dv: np.ndarray  # its v coefficient
    term_magnitude: np.ndarray  # Σ_i |U_i·θ_i(k−1)|: the rounding scale of F̂(k)
    v: np.ndarray  # clamped voltage of each sample
    bank: ObserverBank  # the final state (θ̂, P, ẑ(t_N))

    def recovered(self, v: float | None = None) -> Recovered:
        return self.bank.recovered(v)


def run_held(x, xdot, v, target, settings: BankSettings | None = None, keep_theta: bool = True) -> BankRun:
    """Runs the bank on samples k = 0..N−1 with the inputs held between samples.

    ``x, xdot, v, target`` are the inputs and the identifier's target at t_k (for an FMU run with
    communication step = Ts: the values set at t_k and the output F read right after setting
    them). After the last sample the observers are advanced once more, to t_N, like the FMU's
    last doStep.
    """
    st = settings or BankSettings()
    bank = ObserverBank(st)
    x = np.asarray(x, dtype=float)
    xdot = np.asarray(xdot, dtype=float)
    v = np.maximum(np.asarray(v, dtype=float), 0.0)
    target = np.asarray(target, dtype=float)
    n = len(x)
    assert xdot.shape == v.shape == target.shape == (n,)

    # Observer trajectories: ẑ(k+1) = decay[k]·ẑ(k) + drive[k] (independent of θ̂).
    decay, drive = observer_step_factors(bank.kappa, xdot, st.sample_period)
    z = np.empty((n + 1, N_OBSERVERS))
    zk = np.zeros(N_OBSERVERS)
    z[0] = zk
    for k in range(n):
        zk = zk * decay[k] + drive[k]
        z[k + 1] = zk
    zs = z[:n]

    # The physical regressor of every sample, and its scaled version.
    a = np.abs(xdot)[:, None]
    vv = v[:, None]
    U = np.empty((n, N_TERMS))
    U[:, 0:16:4] = zs
    U[:, 1:16:4] = zs * vv
    U[:, 2:16:4] = -a * zs
    U[:, 3:16:4] = -a * zs * vv
    U[:, XD] = xdot
    U[:, XDV] = xdot * v
    U[:, X] = x
    U[:, ONE] = 1.0
    u_all = U / bank.scales
    ux = u_all[:, XDOT_TERMS]
    excitation = F_REF * F_REF * st.p0 * np.einsum("ij,ij->i", ux, ux)

    f_hat = np.empty(n)
    f_error = np.empty(n)
    dead = np.zeros(n, dtype=bool)
    capped = np.zeros(n, dtype=bool)
    trace = np.empty(n)
    theta_hist = np.empty((n, N_TERMS)) if keep_theta else None
    theta_prev = np.empty((n, N_TERMS))  # scaled θ̂(k−1), used by sample k
    for k in range(n):
        theta_prev[k] = bank.theta_s
        before, capped_before = bank.dead_zone_samples, bank.capped_samples
        bank._rls(u_all[k], float(target[k]), float(excitation[k]))
        f_hat[k] = bank.f_hat
        f_error[k] = bank.f_error
        dead[k] = bank.dead_zone_samples != before
        capped[k] = bank.capped_samples != capped_before
        trace[k] = bank.P.trace()
        if keep_theta:
            theta_hist[k] = bank.theta_s
    bank.z = z[n].copy()
    bank.v_last = float(v[-1]) if n else 0.0

    scales = bank.scales
    theta_prev_phys = theta_prev * F_REF / scales
    # Inverse model at each sample instant: the non-v and the v parts of Uᵀθ̂(k−1).
    is_v = np.zeros(N_TERMS, dtype=bool)
    is_v[V_TERMS] = True
    terms = U * theta_prev_phys
    f_hat_v0 = terms[:, ~is_v].sum(axis=1)
    df_hat_dv = (
        np.sum(theta_prev_phys[:, ZV_TERMS] * zs, axis=1)
        - np.sum(theta_prev_phys[:, AZV_TERMS] * (a * zs), axis=1)
        + theta_prev_phys[:, XDV] * xdot
    )
    return BankRun(
        f_hat=f_hat,
        f_error=f_error,
        z=zs,
        regressor=U,
        dead_zone=dead,
        capped=capped,
        trace=trace,
        theta=theta_hist * F_REF / scales if keep_theta else bank.theta[None, :],
        f_hat_v0=f_hat_v0,
        df_hat_dv=df_hat_dv,
        term_magnitude=np.abs(terms).sum(axis=1),
        v=v,
        bank=bank,
    )


def nrmse(f_hat, target, mask=None) -> float:
    """RMS(F̂ − F)/RMS(F) over the masked samples."""
    f_hat = np.asarray(f_hat)
    target = np.asarray(target)
    if mask is not None:
        f_hat, target = f_hat[mask], target[mask]
    return float(np.sqrt(np.sum((f_hat - target) ** 2) / np.sum(target**2)))
