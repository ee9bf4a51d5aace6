//! The Bouc-Wen observer bank with multiple models (docs/model.md §8, FMU `identifier_model = 3`,
//! beyond the paper): M models, each with J Bouc-Wen-shaped observers driven by the model's own
//! estimate of ẋ − ẏ, a 23-term regressor in the identifier's own filtered voltage û, and an
//! RLS of its own; the model with the smallest recent a-priori error is reported.
//!
//! Why (§8): inside a structure the plant's force follows the *filtered* voltage u (Eq. 3) and,
//! at small strokes, Spencer's internal coordinate y (the dashpot c1 in series with the
//! Bouc-Wen element, Eq. 1a). The §7 bank, driven by ẋ and regressing on the command v, can
//! represent neither. Here the voltage is filtered inside the identifier, and the observers are
//! driven by d = ẋ − ρ·(F̂ − f̂0) ≈ ẋ − ẏ (Spencer: F = c1·ẏ + k1·(x − x0), so ρ ≈ 1/c1), with
//! ρ fixed per model and chosen online among the M.
//!
//! A discrete-time identifier: everything happens at sample instants, nothing between them, so
//! its result depends on the samples only, not on the communication step. Everything is on the
//! stack or in the one allocation the simulation makes at its start: a sample allocates
//! nothing.

use super::paper::IdentifierSettings;
use super::rls;
use super::{SlidingValues, SteadyMap};
use crate::model::math;
use crate::model::params::{check, ParameterError};
use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

/// Observers per model, J.
pub const OBSERVERS: usize = 6;
/// Models with a fixed ρ each, M.
pub const MODELS: usize = 6;
/// Regressor terms: w_j·Q for each observer, then ẋ·Q, x, 1, with Q = [1, û, û²] (3J + 5).
pub const TERMS: usize = 3 * OBSERVERS + 5;

/// θ and regressor vectors of one model.
pub type BwVector = SVector<f64, TERMS>;
/// One model's RLS covariance (on the scaled θ).
pub type BwMatrix = SMatrix<f64, TERMS, TERMS>;

/// Position of ẋ in the regressor (after the observers' terms); ẋ·û and ẋ·û² follow.
pub const TERM_XDOT: usize = 3 * OBSERVERS;
/// Position of x.
pub const TERM_X: usize = TERM_XDOT + 3;
/// Position of the constant 1.
pub const TERM_ONE: usize = TERM_XDOT + 4;

/// Scaling references of docs/model.md §8: those of the §7 bank for x, ẋ and F, w_ref = 1 and
/// û_ref = 1 V (the §7 bank's v_ref); with them the algorithm is unit-free.
pub mod reference {
    pub use super::super::bank::reference::{F, X, XDOT};
    /// û_ref, V.
    pub const U: f64 = super::super::bank::reference::V;
}

/// The most one sample may shrink a model's covariance along its regressor (uᵀ·P·u/λ): a
/// sample beyond it is skipped (counted). Along the paper's experiments uᵀ·P·u stays below
/// about 3e4 (P(0) = 100·I, |u|² ≲ 300); a voltage spike of 1e6 V gives 1e24 through the û²
/// terms, and the update would leave P indefinite by rounding.
const INFORMATION_MAX: f64 = 1e8;

/// Observer states are kept within this distance of ±1 before `atanh` (docs/model.md §8).
const W_LIMIT: f64 = 1.0 - 1e-15;

/// Settings of the Bouc-Wen bank (docs/model.md §8 defaults). λ, Ts, the force source,
/// freezing and the dead zone are shared with the other identifiers ([`IdentifierSettings`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BwSettings {
    /// r_j, 1/m: the observers' fixed rates.
    pub rates: [f64; OBSERVERS],
    /// ρ_m, m/(N·s): each model's fixed estimate of 1/c1.
    pub rhos: [f64; MODELS],
    /// η̂, 1/s: the identifier's voltage filter.
    pub eta: f64,
    /// τ, s: the time constant of the selection's error average.
    pub selection_time: f64,
    /// P(0) = `p0`·I on every model's scaled θ.
    pub p0: f64,
    /// Bound on trace(P) of every model, on the scaled θ.
    pub covariance_trace_max: f64,
    /// θ̂(0) of every model in physical units, docs/model.md §8 order.
    pub theta_start: [f64; TERMS],
}

impl Default for BwSettings {
    fn default() -> Self {
        BwSettings {
            rates: [2000.0, 5000.0, 10000.0, 20000.0, 50000.0, 100000.0],
            rhos: [1.5e-5, 2.0e-5, 2.5e-5, 3.0e-5, 3.5e-5, 4.0e-5],
            eta: 200.0,
            selection_time: 0.5,
            p0: 100.0,
            covariance_trace_max: 1e6,
            theta_start: [0.0; TERMS],
        }
    }
}

/// FMU names of the rates.
pub const RATE_NAMES: [&str; OBSERVERS] = [
    "bw_rate_1",
    "bw_rate_2",
    "bw_rate_3",
    "bw_rate_4",
    "bw_rate_5",
    "bw_rate_6",
];

/// FMU names of ρ.
pub const RHO_NAMES: [&str; MODELS] = [
    "bw_rho_1", "bw_rho_2", "bw_rho_3", "bw_rho_4", "bw_rho_5", "bw_rho_6",
];

/// FMU names of θ̂(0).
pub const THETA_START_NAMES: [&str; TERMS] = [
    "bw_theta_start_1",
    "bw_theta_start_2",
    "bw_theta_start_3",
    "bw_theta_start_4",
    "bw_theta_start_5",
    "bw_theta_start_6",
    "bw_theta_start_7",
    "bw_theta_start_8",
    "bw_theta_start_9",
    "bw_theta_start_10",
    "bw_theta_start_11",
    "bw_theta_start_12",
    "bw_theta_start_13",
    "bw_theta_start_14",
    "bw_theta_start_15",
    "bw_theta_start_16",
    "bw_theta_start_17",
    "bw_theta_start_18",
    "bw_theta_start_19",
    "bw_theta_start_20",
    "bw_theta_start_21",
    "bw_theta_start_22",
    "bw_theta_start_23",
];

/// The valid range of every positive setting, as messages name it.
const POSITIVE: &str = "> 0 and finite";

impl BwSettings {
    /// Rejects values outside the ranges of docs/interface.md, naming the parameter.
    pub fn validate(&self) -> Result<(), ParameterError> {
        let positive = |v: f64| v > 0.0 && v <= f64::MAX;
        for (name, &rate) in RATE_NAMES.iter().zip(&self.rates) {
            check(name, rate, POSITIVE, positive)?;
        }
        for (name, &rho) in RHO_NAMES.iter().zip(&self.rhos) {
            check(name, rho, POSITIVE, positive)?;
        }
        check("bw_eta", self.eta, POSITIVE, positive)?;
        check("bw_selection_time", self.selection_time, POSITIVE, positive)?;
        check("bw_P0", self.p0, POSITIVE, positive)?;
        check(
            "bw_covariance_trace_max",
            self.covariance_trace_max,
            POSITIVE,
            positive,
        )?;
        for (name, &theta) in THETA_START_NAMES.iter().zip(&self.theta_start) {
            check(name, theta, "a finite number", |_| true)?;
        }
        Ok(())
    }

    /// s_i of docs/model.md §8: the product of the references of each term's factors
    /// (w_ref = 1, û_ref = 1 V). The physical θ_i = θs_i·F_ref/s_i.
    pub fn scales() -> [f64; TERMS] {
        std::array::from_fn(scale)
    }
}

/// s_i of one term (see [`BwSettings::scales`]).
#[inline]
pub fn scale(i: usize) -> f64 {
    SCALES[i]
}

/// s_i of every term as a table: a recovered value or a physical θ̂ is a product and a division
/// by a constant, not a branch per term (they are read at every step).
const SCALES: [f64; TERMS] = {
    use reference::{U, X, XDOT};
    let q = [1.0, U, U * U];
    let mut s = [1.0; TERMS];
    let mut i = 0;
    while i < TERMS {
        s[i] = if i < TERM_XDOT {
            q[i % 3]
        } else if i < TERM_X {
            XDOT * q[i - TERM_XDOT]
        } else if i == TERM_X {
            X
        } else {
            1.0
        };
        i += 1;
    }
    s
};

/// Rows of a stored covariance column: [`TERMS`] padded to a whole number of 4-wide vectors.
pub const COVARIANCE_ROWS: usize = 24;

/// One model's covariance P on the scaled θ, its columns padded to [`COVARIANCE_ROWS`] rows
/// (the padding is 0): see `rls::update_padded`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BwCovariance {
    columns: [[f64; COVARIANCE_ROWS]; TERMS],
}

impl BwCovariance {
    /// p0·I.
    pub fn diagonal(p0: f64) -> Self {
        let mut columns = [[0.0; COVARIANCE_ROWS]; TERMS];
        for (j, column) in columns.iter_mut().enumerate() {
            column[j] = p0;
        }
        BwCovariance { columns }
    }

    /// P as a matrix.
    pub fn matrix(&self) -> BwMatrix {
        BwMatrix::from_fn(|i, j| self.columns[j][i])
    }

    /// trace(P).
    pub fn trace(&self) -> f64 {
        (0..TERMS).map(|i| self.columns[i][i]).sum()
    }

    /// Finite, exactly symmetric, a positive diagonal, and the padding 0.
    pub fn is_consistent(&self) -> bool {
        let padding_zero = self
            .columns
            .iter()
            .all(|c| c[TERMS..].iter().all(|&x| x == 0.0));
        padding_zero && rls::is_consistent(&self.matrix())
    }
}

/// One model m of the bank: its observers, scaled estimate, covariance and selection cost.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BwModel {
    /// w_{m,j} ∈ [−1, 1]: the observers' states.
    pub w: [f64; OBSERVERS],
    /// θs = θ·s/F_ref, the estimate its RLS works on.
    pub theta_scaled: BwVector,
    /// P on θs: exactly symmetric with a positive diagonal.
    pub covariance: BwCovariance,
    /// J_m, N²: the exponentially weighted mean of its squared a-priori error.
    pub cost: f64,
    /// Its a-priori prediction F̂_{m,k} at the latest sample, N.
    pub f_hat: f64,
}

/// State of the Bouc-Wen bank: the M models, the voltage filter, the selection and the latest
/// sample's reported outputs.
// Copy: a rollback copy is one memcpy.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BwIdentifier {
    /// The M models, in the order of ρ.
    pub models: [BwModel; MODELS],
    /// û_k: the filtered voltage the next sample uses, V.
    pub u_hat: f64,
    /// û of the latest sample (the voltage its regressor used), V.
    pub sample_u_hat: f64,
    /// m* of the latest sample (0-based): the model whose outputs are reported.
    pub reported: usize,
    /// argmin_m J_m now (0-based, ties: the lowest): m* of the next sample, and the model of
    /// the steady-voltage map.
    pub selected: usize,
    /// F̂ of the latest sample (model `reported`), N.
    pub f_hat: f64,
    /// Target minus F̂ at the latest sample, N.
    pub f_error: f64,
    /// Samples processed so far.
    pub samples: u64,
    /// Samples skipped: a non-finite target (dropout), or a model's update not representable.
    pub skipped_samples: u64,
    /// Samples that left every θ̂ and P untouched because of the dead zone.
    pub dead_zone_samples: u64,
    /// exp(−Ts/τ) and exp(−η̂·Ts) of the latest sample (not state: see [`math::ExpMemo`]).
    #[serde(skip)]
    memo: [math::ExpMemo<1>; 2],
}

/// The exact step of ẇ = r·d·(1 − w²) if w·d > 0, ẇ = r·d otherwise (Bouc-Wen with n = 2,
/// γ = β, scaled to w ∈ (−1, 1)) over s = r·d·Ts (docs/model.md §8): towards saturation the
/// solution is tanh(atanh(w) + s), here by the addition theorem (w + t)/(1 + w·t), t = tanh(s):
/// the same number without the atanh (a quarter of the bank's cost in libm), and exactly ±1
/// where t is; away from saturation the linear step, until it crosses zero, where tanh of the
/// linear value takes over.
#[inline]
fn observer_step(w: f64, s: f64) -> f64 {
    let next = if w * s > 0.0 {
        let w = w.clamp(-W_LIMIT, W_LIMIT);
        let t = tanh(s);
        (w + t) / (1.0 + w * t)
    } else {
        let linear = w + s;
        if linear * w > 0.0 {
            linear
        } else {
            tanh(linear)
        }
    };
    if next.is_finite() {
        next
    } else {
        w
    }
}

/// tanh(s) = −expm1(−2|s|)/(2 + expm1(−2|s|))·sign(s): libm's own formula for tanh, with the
/// one expm1 called directly (libm's tanh around it cost as much again, 36 times a sample).
#[inline]
fn tanh(s: f64) -> f64 {
    // Beyond 19.1 the formula gives ±1 exactly (expm1(−38.2) rounds to −1: e^−38.2 is below
    // half an ulp of 1), so the call is skipped; the fastest observers of a moving damper are
    // there most of the time.
    if s.abs() > TANH_SATURATED {
        return 1.0_f64.copysign(s);
    }
    let e = math::exp_m1(-2.0 * s.abs());
    (-e / (2.0 + e)).copysign(s)
}

/// Where [`tanh`]'s formula reaches ±1 (see there).
const TANH_SATURATED: f64 = 19.1;

impl BwIdentifier {
    /// The state at `t_start`: w = 0, û = 0, J = 0, θ̂ = θ̂(0) and P = P0·I for every model.
    pub fn new(settings: &BwSettings) -> Self {
        let s = BwSettings::scales();
        let model = BwModel {
            w: [0.0; OBSERVERS],
            theta_scaled: BwVector::from_fn(|i, _| settings.theta_start[i] * s[i] / reference::F),
            covariance: BwCovariance::diagonal(settings.p0),
            cost: 0.0,
            f_hat: 0.0,
        };
        BwIdentifier {
            models: [model; MODELS],
            u_hat: 0.0,
            sample_u_hat: 0.0,
            reported: 0,
            selected: 0,
            f_hat: 0.0,
            f_error: 0.0,
            samples: 0,
            skipped_samples: 0,
            dead_zone_samples: 0,
            memo: Default::default(),
        }
    }

    /// The scaled regressor of model `m` with the filtered voltage `u_hat`:
    /// [w_1·Q, …, w_J·Q, ẋ·Q, x, 1] / s, Q = [1, û, û²] (docs/model.md §8).
    #[inline]
    fn regressor(model: &BwModel, x: f64, xdot: f64, u_hat: f64) -> BwVector {
        let us = u_hat / reference::U;
        let us2 = us * us;
        let mut u = BwVector::zeros();
        for (j, &w) in model.w.iter().enumerate() {
            u[3 * j] = w;
            u[3 * j + 1] = w * us;
            u[3 * j + 2] = w * us2;
        }
        let velocity = xdot / reference::XDOT;
        u[TERM_XDOT] = velocity;
        u[TERM_XDOT + 1] = velocity * us;
        u[TERM_XDOT + 2] = velocity * us2;
        u[TERM_X] = x / reference::X;
        u[TERM_ONE] = 1.0;
        u
    }

    /// One sample at t_k (docs/model.md §8, "per sample k"): `v` is the sample's voltage
    /// (non-negative), `target` the force it fits (non-finite: a dropout). For every model: the
    /// regressor from w and û_k, the a-priori F̂_m, the RLS update (unless frozen, a dropout or
    /// in the dead zone), the drive d_m = ẋ − ρ_m·(F̂_m − f̂0_m) and the observers' exact step;
    /// then the selection (the reported outputs are those of the argmin taken before this
    /// sample's cost update) and the voltage filter.
    pub fn sample(
        &mut self,
        shared: &IdentifierSettings,
        settings: &BwSettings,
        x: f64,
        xdot: f64,
        v: f64,
        target: f64,
    ) {
        let ts = shared.sample_period;
        let u_hat = self.u_hat;
        let finite = target.is_finite();
        // Dead zone over the three ẋ·Q terms, the ones that vanish without motion (§7's rule):
        // the same for every model.
        let velocity = xdot / reference::XDOT;
        let us = u_hat / reference::U;
        let motion = velocity * velocity * (1.0 + us * us * (1.0 + us * us));
        let excitation = reference::F * reference::F * settings.p0 * motion;
        let update = rls::updates(target, shared.enabled, excitation, shared.excitation_min);
        if finite && shared.enabled && !update {
            self.dead_zone_samples += 1;
        }
        let cost_weight = self.memo[0].exp(-ts / settings.selection_time);
        let track = finite && shared.enabled;
        let scaled_target = target / reference::F;
        let limits = rls::Limits {
            forgetting_factor: shared.forgetting_factor,
            trace_max: settings.covariance_trace_max,
        };
        let mut skipped = !finite;
        for (model, &rho) in self.models.iter_mut().zip(&settings.rhos) {
            let u = Self::regressor(model, x, xdot, u_hat);
            let mut prediction = u.dot(&model.theta_scaled);
            if !prediction.is_finite() {
                // Only a state far outside any damper's range gets here; no non-finite
                // number enters the drive, the cost or the outputs.
                prediction = 0.0;
                skipped = true;
            }
            let f_hat = reference::F * prediction;
            if update
                && !rls::update_padded(
                    &mut model.theta_scaled,
                    &mut model.covariance.columns,
                    &u,
                    scaled_target - prediction,
                    limits,
                    INFORMATION_MAX,
                )
            {
                skipped = true;
            }
            // f̂0 after the update, F̂ a priori (§8)
            let f0 = model.theta_scaled[TERM_ONE] * reference::F;
            let drive = xdot - rho * (f_hat - f0);
            let travel = drive * ts;
            for (w, &rate) in model.w.iter_mut().zip(&settings.rates) {
                *w = observer_step(*w, rate * travel);
            }
            if track {
                let e = f_hat - target;
                let cost = cost_weight * model.cost + (1.0 - cost_weight) * (e * e);
                if cost.is_finite() {
                    model.cost = cost;
                }
            }
            model.f_hat = f_hat;
        }
        // The outputs of this sample: the argmin before the cost update.
        self.reported = self.selected;
        if track {
            self.selected = self.argmin();
        }
        self.f_hat = self.models[self.reported].f_hat;
        self.f_error = if finite { target - self.f_hat } else { 0.0 };
        self.samples += 1;
        if skipped {
            self.skipped_samples += 1;
        }
        self.sample_u_hat = u_hat;
        // û_{k+1} = a·û_k + (1 − a)·v_k, a = exp(−η̂·Ts)
        let a = self.memo[1].exp(-settings.eta * ts);
        let next = a * u_hat + (1.0 - a) * v;
        if next.is_finite() {
            self.u_hat = next;
        }
    }

    /// argmin_m J_m, ties: the lowest m.
    fn argmin(&self) -> usize {
        let mut best = 0;
        for (m, model) in self.models.iter().enumerate().skip(1) {
            if model.cost < self.models[best].cost {
                best = m;
            }
        }
        best
    }

    /// θ̂ of model `m` in physical units, docs/model.md §8 order.
    pub fn theta(&self, m: usize) -> [f64; TERMS] {
        std::array::from_fn(|i| self.theta_term(m, i))
    }

    /// Term `i` of [`BwIdentifier::theta`] alone.
    #[inline]
    pub fn theta_term(&self, m: usize, i: usize) -> f64 {
        self.models[m].theta_scaled[i] * reference::F / scale(i)
    }

    /// The recovered quantities of docs/model.md §8 of the reported model at the voltage v:
    /// F_y(v) = Σ_j (θ_{j,1} + θ_{j,û}·v + θ_{j,û²}·v²), c(v) = θ_ẋ + θ_{ẋû}·v + θ_{ẋû²}·v²,
    /// k = θ_x, f0 = θ_1 (in sustained sliding every w_j → ±1).
    #[inline(always)]
    pub fn recovered(&self, v: f64) -> SlidingValues {
        let theta = |i: usize| self.theta_term(self.reported, i);
        let quadratic = |i: usize| theta(i) + v * (theta(i + 1) + v * theta(i + 2));
        // A plain loop, not `Iterator::sum`, which was called out of line at every output read;
        // the same additions in the same order from −0.0 (sum's start), so the same bits.
        let mut yield_force = -0.0;
        for j in 0..OBSERVERS {
            yield_force += quadratic(3 * j);
        }
        SlidingValues {
            yield_force,
            post_yield_damping: quadratic(TERM_XDOT),
            stiffness: theta(TERM_X),
            force_offset: theta(TERM_ONE),
        }
    }

    /// The steady-voltage map F̂_ss(v) = F̂_0 + F̂'·v + ½·F̂''·v² at x, ẋ and the current observer
    /// states and θ̂ of the model the next sample reports (docs/model.md §8): the prediction with
    /// û replaced by v. At a sample instant, F̂_ss(û) is what that sample predicts.
    pub fn steady_map(&self, x: f64, xdot: f64) -> SteadyMap {
        let model = &self.models[self.selected];
        let t = &model.theta_scaled;
        // The prediction uᵀθs collected by powers of û (û_ref = 1 V, so u's factors are û^p).
        let velocity = xdot / reference::XDOT;
        let mut c = [0.0; 3];
        for (j, &w) in model.w.iter().enumerate() {
            for (p, cp) in c.iter_mut().enumerate() {
                *cp += w * t[3 * j + p];
            }
        }
        for (p, cp) in c.iter_mut().enumerate() {
            *cp += velocity * t[TERM_XDOT + p];
        }
        c[0] += x / reference::X * t[TERM_X] + t[TERM_ONE];
        let f = reference::F;
        let u = reference::U;
        SteadyMap {
            f_hat_v0: f * c[0],
            df_hat_dv: f * c[1] / u,
            d2f_hat_dv2: 2.0 * f * c[2] / (u * u),
        }
    }

    /// Whether every number is finite, every w in [−1, 1], the indices in range and every P
    /// symmetric with a positive diagonal (a state a run can reach; for restored FMU states).
    pub fn is_consistent(&self) -> bool {
        let models_ok = self.models.iter().all(|m| {
            m.w.iter().all(|w| w.abs() <= 1.0)
                && m.theta_scaled.iter().all(|v| v.is_finite())
                && m.cost.is_finite()
                && m.cost >= 0.0
                && m.f_hat.is_finite()
                && m.covariance.is_consistent()
        });
        models_ok
            && self.reported < MODELS
            && self.selected < MODELS
            && [self.u_hat, self.sample_u_hat, self.f_hat, self.f_error]
                .iter()
                .all(|v| v.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scales_follow_the_references() {
        let s = BwSettings::scales();
        assert_eq!(s[..TERM_XDOT], [1.0; TERM_XDOT]);
        assert_eq!(s[TERM_XDOT..], [0.2, 0.2, 0.2, 0.01, 1.0]);
    }

    /// The observer step is the exact solution of its ODE: a fine explicit integration of
    /// dw/dτ = r·d·(1 − w²) (towards saturation) or r·d (away from it) agrees.
    #[test]
    fn the_observer_step_is_the_ode_solution() {
        for (w0, s) in [
            (0.3, 0.7),
            (-0.5, -2.0),
            (0.8, -0.5),
            (0.2, -0.6),
            (0.0, 0.4),
        ] {
            let n = 1_000_000;
            let mut w: f64 = w0;
            for _ in 0..n {
                let ds = s / n as f64;
                w += if w * ds > 0.0 { ds * (1.0 - w * w) } else { ds };
            }
            // crossing zero (the fourth case), the linear part reaches 0 with s' = w0 + s of
            // the step left, and from 0 the solution is tanh(s'): exact as well
            let exact = observer_step(w0, s);
            assert!((exact - w).abs() < 1e-5, "{w0} {s}: {exact} vs {w}");
        }
        assert_eq!(observer_step(1.0, 1e300), 1.0);
        // the shortcut beyond TANH_SATURATED is what the formula gives
        for s in [19.1_f64, 19.1000001, 20.0, 38.0, 700.0] {
            let e = math::exp_m1(-2.0 * s);
            assert_eq!(-e / (2.0 + e), 1.0, "{s}");
            assert_eq!(tanh(s), 1.0);
            assert_eq!(tanh(-s), -1.0);
        }
        assert!(observer_step(0.5, f64::MAX).is_finite());
    }
}
