//! The observer-bank identifier (docs/model.md §7, beyond the paper): four LuGre-type observers
//! with fixed rates, a 20-term regressor that is linear in θ, and recursive least squares with a
//! forgetting factor on fixed-scaled quantities.
//!
//! The paper's identifier (§2-3) recovers its observer rate from θ̂, which makes it bimodal
//! and sensitive to the assumed σ2, and Eq. (5) has no yield force at 0 V and no spring or
//! offset. Here no estimate feeds back into an observer: each ẑ_j is a fixed filter of the
//! motion, so the regressor is known exactly and RLS solves a linear problem. The
//! physically meaningful quantities are the recovered yield force, post-yield damping,
//! stiffness and offset ([`SlidingValues`]), and the inverse model ([`SteadyMap`]).
//!
//! Everything is on the stack (static nalgebra matrices): a sample allocates nothing.

use super::paper::IdentifierSettings;
use super::rls;
use super::{SlidingValues, SteadyMap};
use crate::model::math;
use crate::model::params::{check, ParameterError};
use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

/// Number of observers J.
pub const OBSERVERS: usize = 4;
/// Regressor terms: four per observer, then ẋ, ẋ·v, x, 1.
pub const TERMS: usize = 4 * OBSERVERS + 4;

/// θ and regressor vectors of the bank.
pub type BankVector = SVector<f64, TERMS>;
/// The bank's RLS covariance (on the scaled θ).
pub type BankMatrix = SMatrix<f64, TERMS, TERMS>;

/// Position of ẋ in the regressor (after the observers' terms).
pub const TERM_XDOT: usize = 4 * OBSERVERS;
/// Position of ẋ·v.
pub const TERM_XDOT_V: usize = TERM_XDOT + 1;
/// Position of x.
pub const TERM_X: usize = TERM_XDOT + 2;
/// Position of the constant 1.
pub const TERM_ONE: usize = TERM_XDOT + 3;

/// Scaling references of docs/model.md §7: fixed a priori, the same for every experiment and
/// parameter set. Unscaled, the normal matrix UᵀU of experiment 1 has a condition number of
/// about 5e18, beyond what double precision resolves; scaled, about 6e8 (docs/model.md §7).
pub mod reference {
    /// x_ref, m.
    pub const X: f64 = 0.01;
    /// ẋ_ref, m/s.
    pub const XDOT: f64 = 0.2;
    /// v_ref, V.
    pub const V: f64 = 1.0;
    /// F_ref, N.
    pub const F: f64 = 1000.0;
}

/// Settings of the bank (docs/model.md §7 defaults). λ, Ts, the force source, freezing and the
/// dead zone are shared with the paper's identifier ([`IdentifierSettings`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BankSettings {
    /// κ_j, 1/m: the fixed rates of the observers.
    pub rates: [f64; OBSERVERS],
    /// P(0) = `p0`·I on the scaled θ.
    pub p0: f64,
    /// Bound on trace(P) on the scaled θ.
    pub covariance_trace_max: f64,
    /// θ̂(0) in physical units, docs/model.md §7 order (e.g. a model identified before, frozen).
    pub theta_start: [f64; TERMS],
}

impl Default for BankSettings {
    fn default() -> Self {
        BankSettings {
            rates: [3000.0, 10000.0, 30000.0, 100000.0],
            p0: 100.0,
            covariance_trace_max: 1e6,
            theta_start: [0.0; TERMS],
        }
    }
}

/// FMU names of θ̂(0).
pub const THETA_START_NAMES: [&str; TERMS] = [
    "bank_theta_start_1",
    "bank_theta_start_2",
    "bank_theta_start_3",
    "bank_theta_start_4",
    "bank_theta_start_5",
    "bank_theta_start_6",
    "bank_theta_start_7",
    "bank_theta_start_8",
    "bank_theta_start_9",
    "bank_theta_start_10",
    "bank_theta_start_11",
    "bank_theta_start_12",
    "bank_theta_start_13",
    "bank_theta_start_14",
    "bank_theta_start_15",
    "bank_theta_start_16",
    "bank_theta_start_17",
    "bank_theta_start_18",
    "bank_theta_start_19",
    "bank_theta_start_20",
];

/// FMU names of the rates.
pub const RATE_NAMES: [&str; OBSERVERS] =
    ["bank_rate_1", "bank_rate_2", "bank_rate_3", "bank_rate_4"];

impl BankSettings {
    /// Rejects values outside the ranges of docs/interface.md, naming the parameter.
    pub fn validate(&self) -> Result<(), ParameterError> {
        for (name, &rate) in RATE_NAMES.iter().zip(&self.rates) {
            check(name, rate, "> 0", |v| v > 0.0)?;
        }
        check("bank_P0", self.p0, "> 0", |v| v > 0.0)?;
        check(
            "bank_covariance_trace_max",
            self.covariance_trace_max,
            "> 0",
            |v| v > 0.0,
        )?;
        for (name, &theta) in THETA_START_NAMES.iter().zip(&self.theta_start) {
            check(name, theta, "a finite number", |_| true)?;
        }
        Ok(())
    }

    /// s_i of docs/model.md §7: the product of the references of each term's factors, with
    /// z_ref,j = 1/κ_j. The physical θ_i = θs_i·F_ref/s_i.
    pub fn scales(&self) -> [f64; TERMS] {
        std::array::from_fn(|i| self.scale(i))
    }

    /// s_i of one term (see [`BankSettings::scales`]).
    #[inline]
    pub fn scale(&self, i: usize) -> f64 {
        use reference::{V, X, XDOT};
        if i < TERM_XDOT {
            let z_ref = 1.0 / self.rates[i / 4];
            [z_ref, z_ref * V, XDOT * z_ref, XDOT * V * z_ref][i % 4]
        } else {
            [XDOT, XDOT * V, X, 1.0][i - TERM_XDOT]
        }
    }
}

/// State of the bank: observers, scaled estimate and covariance, the latest sample's outputs.
// Copy: the per-step rollback copy is then one memcpy, not a field-by-field clone.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BankIdentifier {
    /// ẑ_j, m.
    pub z_hat: [f64; OBSERVERS],
    /// θs = θ·s/F_ref, the estimate RLS works on.
    pub theta_scaled: BankVector,
    /// P on θs: symmetric (exactly) with a positive diagonal.
    pub covariance: BankMatrix,
    /// F̂ at the latest sample (a-priori prediction), N.
    pub f_hat: f64,
    /// Target minus F̂ at the latest sample, N.
    pub f_error: f64,
    /// Samples processed so far.
    pub samples: u64,
    /// Samples skipped: a non-finite target (dropout) or an update that was not representable.
    pub skipped_samples: u64,
    /// Samples that left θ̂ and P untouched because of the dead zone.
    pub dead_zone_samples: u64,
}

impl BankIdentifier {
    /// The state at `t_start`: ẑ_j = 0, θ̂ = θ̂(0), P = P0·I.
    pub fn new(settings: &BankSettings) -> Self {
        let s = settings.scales();
        BankIdentifier {
            z_hat: [0.0; OBSERVERS],
            theta_scaled: BankVector::from_fn(|i, _| settings.theta_start[i] * s[i] / reference::F),
            covariance: BankMatrix::from_diagonal_element(settings.p0),
            f_hat: 0.0,
            f_error: 0.0,
            samples: 0,
            skipped_samples: 0,
            dead_zone_samples: 0,
        }
    }

    /// The scaled regressor u = U/s of docs/model.md §7, U = [ẑ_j, ẑ_j·v, −|ẋ|·ẑ_j, −|ẋ|·ẑ_j·v
    /// (j = 1..4), ẋ, ẋ·v, x, 1] (the minus signs live in U, as in Eq. 13). ẑ_j/z_ref,j =
    /// κ_j·ẑ_j is in [−1, 1].
    #[inline]
    pub fn regressor(&self, settings: &BankSettings, x: f64, xdot: f64, v: f64) -> BankVector {
        let vs = v / reference::V;
        let speed = xdot.abs() / reference::XDOT;
        let mut u = BankVector::zeros();
        for j in 0..OBSERVERS {
            let w = self.z_hat[j] * settings.rates[j];
            let aw = -speed * w;
            u[4 * j] = w;
            u[4 * j + 1] = w * vs;
            u[4 * j + 2] = aw;
            u[4 * j + 3] = aw * vs;
        }
        let velocity = xdot / reference::XDOT;
        u[TERM_XDOT] = velocity;
        u[TERM_XDOT_V] = velocity * vs;
        u[TERM_X] = x / reference::X;
        u[TERM_ONE] = 1.0;
        u
    }

    /// One sample (the order of docs/model.md §3, on the scaled quantities of §7): u from ẑ_j(t_k)
    /// and the inputs at t_k, the a-priori F̂ = F_ref·uᵀθs(k−1), then the RLS update with
    /// forgetting and the trace cap. A non-finite target is skipped (counted), never fed
    /// into P. `v` is the voltage as the regressor uses it (non-negative).
    pub fn sample(
        &mut self,
        shared: &IdentifierSettings,
        settings: &BankSettings,
        x: f64,
        xdot: f64,
        v: f64,
        target: f64,
    ) {
        let u = self.regressor(settings, x, xdot, v);
        let prediction = u.dot(&self.theta_scaled);
        self.f_hat = reference::F * prediction;
        self.samples += 1;
        if !target.is_finite() {
            self.skipped_samples += 1;
            self.f_error = 0.0;
            return;
        }
        self.f_error = target - self.f_hat;
        if !shared.enabled {
            return;
        }
        // Dead zone (§3's, carried over). There Ûᵀ·P0·Û is the prior variance, in N², of the
        // force the regressor can explain, and a sample below `excitation_min` (1 N²) carries
        // no information. Here the constant and x terms never vanish, so the measure is taken
        // over the terms that do without motion (those with a factor ẋ): at rest the force
        // is static, its split between offset, spring and stored hysteretic force is not
        // identifiable, and updating would only wind P up in the other directions. With the
        // defaults this skips |ẋ| below ~2e-5 m/s only.
        let motion: f64 = (0..OBSERVERS)
            .map(|j| u[4 * j + 2] * u[4 * j + 2] + u[4 * j + 3] * u[4 * j + 3])
            .sum::<f64>()
            + u[TERM_XDOT] * u[TERM_XDOT]
            + u[TERM_XDOT_V] * u[TERM_XDOT_V];
        let excitation = reference::F * reference::F * settings.p0 * motion;
        if excitation < shared.excitation_min {
            self.dead_zone_samples += 1;
            return;
        }
        let error = target / reference::F - prediction;
        let applied = rls::update(
            &mut self.theta_scaled,
            &mut self.covariance,
            &u,
            error,
            rls::Limits {
                forgetting_factor: shared.forgetting_factor,
                trace_max: settings.covariance_trace_max,
            },
        );
        if !applied {
            self.skipped_samples += 1;
        }
    }

    /// Advances every ẑ_j over `h` seconds with ẋ held: the exact step of docs/model.md §3 with the
    /// fixed rate κ_j, ẑ⁺ = ẑ·e^(−c) + ẋ·h·(1 − e^(−c))/c, c = κ_j·|ẋ|·h.
    #[inline]
    pub fn advance_held(&mut self, settings: &BankSettings, xdot: f64, h: f64) {
        let speed_h = xdot.abs() * h;
        let travel = xdot * h;
        for (z, &rate) in self.z_hat.iter_mut().zip(&settings.rates) {
            *z = exact_step(*z, rate * speed_h, travel);
        }
    }

    /// Advances every ẑ_j over `h` seconds with ẋ(τ) = ẋ0 + ẍ·τ (input derivatives set).
    /// With a fixed rate the observer is rate-independent: where ẋ keeps its sign,
    /// dẑ/dx = 1 − κ·sign(ẋ)·ẑ, so the exact solution depends only on the travel
    /// Δx = ∫ẋ dτ: ẑ⁺ = ẑ·e^(−c) + Δx·(1 − e^(−c))/c, c = κ·|Δx| (the held step is the case
    /// Δx = ẋ·h). Where ẋ changes sign inside the step the two pieces are taken in turn.
    pub fn advance_ramp(&mut self, settings: &BankSettings, xdot0: f64, xddot: f64, h: f64) {
        let mut advance = |xdot_start: f64, duration: f64| {
            // ∫ẋ over the piece, exact for linear ẋ: the mean of its ends times its length.
            let travel = (xdot_start + 0.5 * xddot * duration) * duration;
            for (z, &rate) in self.z_hat.iter_mut().zip(&settings.rates) {
                *z = exact_step(*z, rate * travel.abs(), travel);
            }
        };
        let reversal = -xdot0 / xddot;
        if xddot != 0.0 && reversal > 0.0 && reversal < h {
            advance(xdot0, reversal);
            advance(0.0, h - reversal);
        } else {
            advance(xdot0, h);
        }
    }

    /// θ̂ in physical units, θ_i = θs_i·F_ref/s_i, in the order of docs/model.md §7
    /// (FMU `bank_theta_1..20`).
    pub fn theta(&self, settings: &BankSettings) -> [f64; TERMS] {
        std::array::from_fn(|i| self.theta_term(settings, i))
    }

    /// Term `i` of [`BankIdentifier::theta`] alone (an FMU output read on its own).
    #[inline]
    pub fn theta_term(&self, settings: &BankSettings, i: usize) -> f64 {
        self.theta_scaled[i] * reference::F / settings.scale(i)
    }

    /// The recovered quantities of docs/model.md §7 at the voltage v, straight from θs: an
    /// observer term's θ_i/κ_j is θs_i·F_ref/r_i, r_i the references of its other factors
    /// (s_i = r_i/κ_j), so no rate enters (this is read on the per-step path).
    #[inline(always)]
    pub fn recovered(&self, _settings: &BankSettings, v: f64) -> SlidingValues {
        use reference::{F, V, X, XDOT};
        let t = &self.theta_scaled;
        let (mut z, mut zv, mut az, mut azv) = (0.0, 0.0, 0.0, 0.0);
        for j in 0..OBSERVERS {
            z += t[4 * j];
            zv += t[4 * j + 1];
            az += t[4 * j + 2];
            azv += t[4 * j + 3];
        }
        let yield_force = F * z + F / V * zv * v;
        let hysteretic_damping = F / XDOT * az + F / (XDOT * V) * azv * v;
        SlidingValues {
            yield_force,
            post_yield_damping: F / XDOT * t[TERM_XDOT] + F / (XDOT * V) * t[TERM_XDOT_V] * v
                - hysteretic_damping,
            // as [`BankIdentifier::theta`] computes them: k and f0 are θ_x and θ_1 exactly
            stiffness: t[TERM_X] * F / X,
            force_offset: t[TERM_ONE] * F,
        }
    }

    /// The inverse model at x, ẋ and the current observer states: the terms of F̂ = Uᵀθ
    /// without v, and the coefficient of v.
    pub fn inverse_model(&self, settings: &BankSettings, x: f64, xdot: f64) -> SteadyMap {
        let u0 = self.regressor(settings, x, xdot, 0.0);
        let u1 = self.regressor(settings, x, xdot, reference::V);
        // u(v) = u0 + (u1 − u0)·v/v_ref; the terms with v are zero in u0.
        let without_v = u0.dot(&self.theta_scaled);
        let slope = (u1 - u0).dot(&self.theta_scaled) / reference::V;
        SteadyMap {
            f_hat_v0: reference::F * without_v,
            df_hat_dv: reference::F * slope,
            d2f_hat_dv2: 0.0,
        }
    }

    /// Whether every number is finite and P symmetric with a positive diagonal (a state a run
    /// can reach; for restored FMU states).
    pub fn is_consistent(&self) -> bool {
        let finite = self
            .z_hat
            .iter()
            .chain(self.theta_scaled.iter())
            .chain(self.covariance.iter())
            .chain([&self.f_hat, &self.f_error])
            .all(|v| v.is_finite());
        let p = &self.covariance;
        finite && (0..TERMS).all(|i| p[(i, i)] > 0.0) && *p == p.transpose()
    }
}

/// ẑ⁺ = ẑ·e^(−c) + travel·(1 − e^(−c))/c: the exact observer step over a travel with
/// c = κ·|travel| (docs/model.md §3). One expm1 gives both factors, keeping the small-c digits of
/// (1 − e^(−c))/c → 1.
#[inline]
fn exact_step(z: f64, c: f64, travel: f64) -> f64 {
    let e_m1 = math::exp_m1(-c);
    let phi = if c > 1e-12 { -e_m1 / c } else { 1.0 };
    let next = z * (1.0 + e_m1) + travel * phi;
    if next.is_finite() {
        next
    } else {
        z
    }
}

#[cfg(test)]
// Index loops over several parallel arrays (observer states, rates, references) read best.
#[allow(clippy::needless_range_loop)]
mod tests {
    use super::*;

    #[test]
    fn scales_follow_the_references() {
        let s = BankSettings::default().scales();
        assert_eq!(s[0], 1.0 / 3000.0);
        assert_eq!(s[3], 0.2 / 3000.0);
        assert_eq!(s[TERM_XDOT], 0.2);
        assert_eq!(s[TERM_X], 0.01);
        assert_eq!(s[TERM_ONE], 1.0);
    }

    /// The held step is the exact solution: a fine explicit integration of dẑ/dt = ẋ − κ|ẋ|ẑ
    /// agrees, and ẑ tends to sign(ẋ)/κ.
    #[test]
    fn the_held_step_is_the_ode_solution() {
        let settings = BankSettings::default();
        let mut bank = BankIdentifier::new(&settings);
        bank.z_hat = [1e-4, -2e-4, 0.0, 5e-6];
        let (xdot, h): (f64, f64) = (-0.3, 2e-3);
        let mut fine = bank.z_hat;
        let n = 200_000;
        for _ in 0..n {
            for (z, &k) in fine.iter_mut().zip(&settings.rates) {
                *z += h / n as f64 * (xdot - k * xdot.abs() * *z);
            }
        }
        bank.advance_held(&settings, xdot, h);
        for j in 0..OBSERVERS {
            let scale = 1.0 / settings.rates[j];
            assert!((bank.z_hat[j] - fine[j]).abs() < 1e-5 * scale, "{j}");
        }
        bank.advance_held(&settings, xdot, 10.0);
        for j in 0..OBSERVERS {
            assert!((bank.z_hat[j] + 1.0 / settings.rates[j]).abs() < 1e-15);
        }
    }

    /// With a velocity ramp through zero the piecewise step matches a fine integration.
    #[test]
    fn the_ramp_step_handles_a_reversal() {
        let settings = BankSettings::default();
        let mut bank = BankIdentifier::new(&settings);
        bank.z_hat = [2e-4, 5e-5, -1e-5, 0.0];
        let (xdot0, xddot, h): (f64, f64, f64) = (0.2, -300.0, 1e-3);
        let mut fine = bank.z_hat;
        let n = 400_000;
        let dt = h / n as f64;
        for i in 0..n {
            let xdot = xdot0 + xddot * (i as f64 + 0.5) * dt;
            for (z, &k) in fine.iter_mut().zip(&settings.rates) {
                *z += dt * (xdot - k * xdot.abs() * *z);
            }
        }
        bank.advance_ramp(&settings, xdot0, xddot, h);
        for j in 0..OBSERVERS {
            let scale = 1.0 / settings.rates[j];
            assert!(
                (bank.z_hat[j] - fine[j]).abs() < 1e-4 * scale,
                "{j}: {} vs {}",
                bank.z_hat[j],
                fine[j]
            );
        }
        // without a reversal it is the held step's formula with the travel
        let mut a = BankIdentifier::new(&settings);
        let mut b = a;
        a.advance_ramp(&settings, 0.1, 0.0, 1e-3);
        b.advance_held(&settings, 0.1, 1e-3);
        for j in 0..OBSERVERS {
            assert!((a.z_hat[j] - b.z_hat[j]).abs() <= 1e-16 / settings.rates[j]);
        }
    }

    #[test]
    fn the_covariance_stays_exactly_symmetric_and_is_capped() {
        let settings = BankSettings {
            covariance_trace_max: 3000.0,
            ..BankSettings::default()
        };
        let shared = IdentifierSettings::default();
        let mut bank = BankIdentifier::new(&settings);
        for k in 0..5000 {
            let t = k as f64 * 1e-3;
            let xdot = 0.3 * (27.0 * t).cos();
            let x = 0.011 * (27.0 * t).sin();
            let v = (3.7 * t).sin().abs();
            bank.sample(
                &shared,
                &settings,
                x,
                xdot,
                v,
                500.0 * (27.0 * t).cos().signum(),
            );
            bank.advance_held(&settings, xdot, 1e-3);
            let p = &bank.covariance;
            assert_eq!(*p, p.transpose());
            assert!(p.trace() <= 3000.0 * (1.0 + 1e-12));
        }
        assert!(bank.is_consistent());
    }
}
