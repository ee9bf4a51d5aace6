//! Online identification of the LuGre model with voltage (docs/model.md §2-3, Eqs. 5-17):
//! the nonlinear observer for ẑ (Eq. 12), the regressor Û (Eq. 13), recursive least squares
//! with a forgetting factor (Eq. 14) and the recovery of the physical parameters (Eq. 17).

use super::{SlidingValues, SteadyMap};
use crate::model::math;
use crate::model::params::{check, ParameterError};
use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

/// θ and regressor vectors, Eqs. (7)-(9).
pub type Vector4 = SVector<f64, 4>;
/// The RLS covariance P.
pub type Matrix4 = SMatrix<f64, 4, 4>;

/// Which force the identifier fits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ForceSource {
    /// The plant model's force, Eq. (1c) (FMU `identifier_source = 1`).
    Plant,
    /// The `F_measured` input (FMU `identifier_source = 2`): lab data, hardware in the loop.
    Measured,
}

impl ForceSource {
    /// The FMU's integer code (1 = plant, 2 = measured).
    pub fn code(self) -> i32 {
        match self {
            ForceSource::Plant => 1,
            ForceSource::Measured => 2,
        }
    }

    /// The source for an FMU integer code.
    pub fn from_code(code: i32) -> Option<Self> {
        match code {
            1 => Some(ForceSource::Plant),
            2 => Some(ForceSource::Measured),
            _ => None,
        }
    }
}

/// Identifier settings, with the defaults of docs/model.md §3.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct IdentifierSettings {
    /// false freezes θ̂ and P; the observer and F̂ keep running.
    pub enabled: bool,
    /// The force the identifier fits.
    pub source: ForceSource,
    /// λ of Eq. (14), in (0, 1].
    pub forgetting_factor: f64,
    /// Ts, s: samples fall on `t_start + k·Ts`.
    pub sample_period: f64,
    /// The known σ2, N·s/m (Eq. 17a).
    pub sigma2: f64,
    /// θ̂(0).
    pub theta_start: [f64; 4],
    /// Diagonal of P(0), > 0.
    pub p0_diagonal: [f64; 4],
    /// Lower bound of σ̂1 = θ̂4 − σ2, N·s/m.
    pub sigma1_min: f64,
    /// Lower bound of the observer rate κ, 1/m (0 gives the paper's algorithm).
    pub kappa_min: f64,
    /// Bound on trace(P0^(-1/2)·P·P0^(-1/2)).
    pub covariance_trace_max: f64,
    /// Dead zone on excitation: a sample whose normalized excitation Ûᵀ·P0·Û is below this
    /// leaves θ̂ and P untouched (0 switches the dead zone off).
    pub excitation_min: f64,
}

impl Default for IdentifierSettings {
    fn default() -> Self {
        IdentifierSettings {
            enabled: true,
            source: ForceSource::Plant,
            forgetting_factor: 0.999,
            sample_period: 1e-3,
            sigma2: 2060.0,
            theta_start: [0.0; 4],
            p0_diagonal: [1e10, 1e14, 1e14, 1e10],
            sigma1_min: 100.0,
            kappa_min: 4000.0,
            covariance_trace_max: 1e4,
            excitation_min: EXCITATION_MIN_DEFAULT,
        }
    }
}

/// λ must be in (0, 1] (also checked when it is tuned during a run).
pub(crate) fn check_forgetting_factor(lambda: f64) -> Result<(), ParameterError> {
    check("lambda", lambda, "in (0, 1]", |v| v > 0.0 && v <= 1.0)
}

/// Default of [`IdentifierSettings::excitation_min`].
pub const EXCITATION_MIN_DEFAULT: f64 = 1.0;

impl IdentifierSettings {
    /// Rejects values outside the ranges of docs/interface.md, naming the parameter.
    pub fn validate(&self) -> Result<(), ParameterError> {
        check_forgetting_factor(self.forgetting_factor)?;
        check("sample_period", self.sample_period, "> 0", |v| v > 0.0)?;
        check("sigma2", self.sigma2, ">= 0", |v| v >= 0.0)?;
        const THETA: [&str; 4] = [
            "theta1_start",
            "theta2_start",
            "theta3_start",
            "theta4_start",
        ];
        const P0: [&str; 4] = ["P0_1", "P0_2", "P0_3", "P0_4"];
        for i in 0..4 {
            check(THETA[i], self.theta_start[i], "a finite number", |_| true)?;
            check(P0[i], self.p0_diagonal[i], "> 0", |v| v > 0.0)?;
        }
        check("sigma1_min", self.sigma1_min, "> 0", |v| v > 0.0)?;
        check("kappa_min", self.kappa_min, ">= 0", |v| v >= 0.0)?;
        check(
            "covariance_trace_max",
            self.covariance_trace_max,
            "> 0",
            |v| v > 0.0,
        )?;
        check("excitation_min", self.excitation_min, ">= 0", |v| v >= 0.0)?;
        Ok(())
    }
}

/// Recovered physical parameters, Eq. (17), with a flag for each ratio.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Recovered {
    /// σ0 = θ1, N/(m·V).
    pub sigma0: f64,
    /// σ1 = θ4 − σ2, N·s/m.
    pub sigma1: f64,
    /// a0 = θ2/(θ1·σ1), V/N (held at the last valid value when θ1·σ1 ≈ 0).
    pub a0: f64,
    /// a1 = θ3/θ2, 1/V (held at the last valid value when θ2 ≈ 0).
    pub a1: f64,
    /// Whether `a0` was computed from the current θ̂ (false: held).
    pub a0_valid: bool,
    /// Whether `a1` was computed from the current θ̂ (false: held).
    pub a1_valid: bool,
}

/// A denominator of Eq. (17) below this (SI units, where θ1·σ1 and θ2 are of order 1e8-1e10
/// for real dampers) is treated as zero.
pub const RECOVERY_DENOMINATOR_MIN: f64 = 1e-9;

impl Recovered {
    fn initial(theta: &Vector4, sigma2: f64) -> Self {
        let mut r = Recovered {
            sigma0: 0.0,
            sigma1: 0.0,
            a0: 0.0,
            a1: 0.0,
            a0_valid: false,
            a1_valid: false,
        };
        r.update(theta, sigma2);
        r
    }

    /// Eq. (17): σ0 = θ1, σ1 = θ4 − σ2, a0 = θ2/(θ1·σ1), a1 = θ3/θ2; a ratio whose denominator
    /// is ≈ 0 keeps its last valid value and is flagged.
    fn update(&mut self, theta: &Vector4, sigma2: f64) {
        self.sigma0 = theta[0];
        self.sigma1 = theta[3] - sigma2;
        let ratio = |num: f64, den: f64| -> Option<f64> {
            let q = num / den;
            (den.abs() >= RECOVERY_DENOMINATOR_MIN && q.is_finite()).then_some(q)
        };
        match ratio(theta[1], theta[0] * self.sigma1) {
            Some(a0) => (self.a0, self.a0_valid) = (a0, true),
            None => self.a0_valid = false,
        }
        match ratio(theta[2], theta[1]) {
            Some(a1) => (self.a1, self.a1_valid) = (a1, true),
            None => self.a1_valid = false,
        }
    }
}

/// Identifier state: observer, estimate, covariance and the latest sample's outputs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Identifier {
    /// ẑ, m: the observer state, Eq. (12).
    pub z_hat: f64,
    /// θ̂.
    pub theta: Vector4,
    /// P, symmetric positive definite.
    pub covariance: Matrix4,
    /// F̂ at the latest sample (a-priori prediction), N.
    pub f_hat: f64,
    /// Target minus F̂ at the latest sample, N.
    pub f_error: f64,
    /// Eq. (17) from the current θ̂.
    pub recovered: Recovered,
    /// Samples processed so far.
    pub samples: u64,
    /// Samples skipped: the target force was not finite (a dropout), or the update was not
    /// representable (θ̂ or P not finite, P's diagonal not positive).
    pub skipped_samples: u64,
    /// Samples that left θ̂ and P untouched because of the excitation dead zone.
    pub dead_zone_samples: u64,
}

/// Regressor Û of Eq. (13): [ẑ·v, −|ẋ|·ẑ, −|ẋ|·ẑ·v, ẋ]ᵀ (the minus signs live in Û, so that
/// θ2, θ3 > 0 for a physical damper, docs/model.md §2).
#[inline]
pub fn regressor(z_hat: f64, xdot: f64, v: f64) -> Vector4 {
    let abs_xdot_z = xdot.abs() * z_hat;
    Vector4::new(z_hat * v, -abs_xdot_z, -abs_xdot_z * v, xdot)
}

impl Identifier {
    /// The state at `t_start`: ẑ = 0, θ̂ = θ̂(0), P = diag(P0).
    pub fn new(settings: &IdentifierSettings) -> Self {
        let theta = Vector4::from(settings.theta_start);
        let covariance = Matrix4::from_diagonal(&Vector4::from(settings.p0_diagonal));
        Identifier {
            z_hat: 0.0,
            theta,
            covariance,
            f_hat: 0.0,
            f_error: 0.0,
            recovered: Recovered::initial(&theta, settings.sigma2),
            samples: 0,
            skipped_samples: 0,
            dead_zone_samples: 0,
        }
    }

    /// The observer rate κ = clamp((θ̂2 + θ̂3·v)/σ̂1, κ_min, ∞) with σ̂1 = max(θ̂4 − σ2, σ1_min)
    /// (docs/model.md §3; = σ̂0·â0·(1 + â1·v) by Eq. 7).
    #[inline]
    pub fn observer_rate(&self, settings: &IdentifierSettings, v: f64) -> f64 {
        let sigma1_hat = (self.theta[3] - settings.sigma2).max(settings.sigma1_min);
        let kappa = (self.theta[1] + self.theta[2] * v) / sigma1_hat;
        // `max` also maps a NaN quotient to κ_min.
        kappa.max(settings.kappa_min)
    }

    /// One identifier sample (docs/model.md §3, order within a sample): Û from ẑ(t_k) (Eq. 13), the
    /// a-priori prediction F̂ = Ûᵀθ̂(k−1), then the RLS update of Eq. (14) with the normalized
    /// trace cap. A non-finite target is skipped (counted), never fed into P.
    pub fn sample(&mut self, settings: &IdentifierSettings, xdot: f64, v: f64, target: f64) {
        let u = regressor(self.z_hat, xdot, v);
        self.f_hat = u.dot(&self.theta);
        self.samples += 1;
        if !target.is_finite() {
            self.skipped_samples += 1;
            self.f_error = 0.0;
            return;
        }
        let error = target - self.f_hat;
        self.f_error = error;
        if !settings.enabled {
            return;
        }
        // Dead zone: without excitation (Û ≈ 0: ẋ = 0 and ẑ·v = 0) the update would only
        // divide P by λ, winding it up towards the trace cap, and the first samples after the
        // excitation returns would then throw θ̂ far off. Ûᵀ·P0·Û is Û measured in the units
        // P0 normalizes (≈ 1e9 along the paper's experiments, and at least 5e2 on experiment
        // 1 wherever ẋ is not exactly 0), so a threshold of 1 catches only a regressor that is
        // zero for practical purposes.
        let p0 = &settings.p0_diagonal;
        let excitation: f64 = (0..4).map(|i| u[i] * u[i] * p0[i]).sum();
        if excitation < settings.excitation_min {
            self.dead_zone_samples += 1;
            return;
        }
        let lambda = settings.forgetting_factor;
        // Eq. (14b): L = P·Û / (λ + Ûᵀ·P·Û)
        let pu = self.covariance * u;
        let denominator = lambda + u.dot(&pu);
        let gain = pu / denominator;
        // Eq. (14a)
        let theta = self.theta + gain * error;
        // Eq. (14c): P = (P − L·(P·Û)ᵀ)/λ. P is symmetric, so only the upper triangle is
        // computed and mirrored: half the work, and P stays exactly symmetric (no drift).
        let inverse_lambda = 1.0 / lambda;
        let mut columns: [[f64; 4]; 4] = self.covariance.into();
        let (g, q) = (gain.as_slice(), pu.as_slice());
        for j in 0..4 {
            for i in 0..=j {
                let value = (columns[j][i] - g[i] * q[j]) * inverse_lambda;
                columns[j][i] = value;
                columns[i][j] = value;
            }
        }
        let mut p = Matrix4::from(columns);
        // Trace cap on the normalized covariance P0^(-1/2)·P·P0^(-1/2) (docs/model.md §3 table):
        // without excitation P grows as λ^(-k); scaling keeps it finite and well-conditioned.
        let normalized_trace: f64 = (0..4).map(|i| p[(i, i)] / p0[i]).sum();
        if normalized_trace > settings.covariance_trace_max {
            p *= settings.covariance_trace_max / normalized_trace;
        }
        // An update is kept only if it is representable: θ̂ and P finite, and P's diagonal
        // positive. Rounding or underflow can break the latter (a tiny
        // covariance_trace_max scales P to zeros); P stays the last positive definite one,
        // and a snapshot of the run always restores (Simulation::check_consistent).
        let representable = theta.iter().all(|v| v.is_finite())
            && p.iter().all(|v| v.is_finite())
            && (0..4).all(|i| p[(i, i)] > 0.0);
        if representable {
            self.theta = theta;
            self.covariance = p;
            self.recovered.update(&self.theta, settings.sigma2);
        } else {
            self.skipped_samples += 1;
        }
    }

    /// Advances ẑ over `h` seconds with ẋ and v held (docs/model.md §3): the exact solution
    /// ẑ⁺ = ẑ·e^(−c) + ẋ·h·(1 − e^(−c))/c, c = κ·|ẋ|·h, unconditionally stable.
    #[inline]
    pub fn advance_observer_held(
        &mut self,
        settings: &IdentifierSettings,
        xdot: f64,
        v: f64,
        h: f64,
    ) {
        let c = self.observer_rate(settings, v) * xdot.abs() * h;
        // One expm1 gives both factors: e^(−c) = 1 + expm1(−c) (absolute error ≤ 1.1e-16,
        // and ẑ·e^(−c) only matters where e^(−c) is not small), and (1 − e^(−c))/c, → 1 as
        // c → 0, keeps its small-c digits.
        let e_m1 = math::exp_m1(-c);
        let decay = 1.0 + e_m1;
        let phi = if c > 1e-12 { -e_m1 / c } else { 1.0 };
        let z = self.z_hat * decay + xdot * h * phi;
        if z.is_finite() {
            self.z_hat = z;
        }
    }

    /// κ (as [`Identifier::observer_rate`]) and dκ/dv (0 where the clamp at κ_min acts).
    #[inline]
    pub fn observer_rate_and_slope(&self, settings: &IdentifierSettings, v: f64) -> (f64, f64) {
        let sigma1_hat = (self.theta[3] - settings.sigma2).max(settings.sigma1_min);
        let kappa = (self.theta[1] + self.theta[2] * v) / sigma1_hat;
        if kappa > settings.kappa_min {
            (kappa, self.theta[2] / sigma1_hat)
        } else {
            (settings.kappa_min, 0.0)
        }
    }

    /// Right-hand side of the observer, Eq. (12): dẑ/dt = ẋ − κ·|ẋ|·ẑ.
    #[inline]
    pub fn observer_rhs(
        &self,
        settings: &IdentifierSettings,
        z_hat: f64,
        xdot: f64,
        v: f64,
    ) -> f64 {
        xdot - self.observer_rate(settings, v) * xdot.abs() * z_hat
    }

    /// The LuGre force of Eq. (8) for the current θ̂, ẑ and inputs (what F̂ would be now).
    pub fn model_force(&self, xdot: f64, v: f64) -> f64 {
        regressor(self.z_hat, xdot, v).dot(&self.theta)
    }

    /// The inverse model of Eq. (6) at ẋ and the current ẑ (docs/model.md §7): F̂ is affine in v,
    /// F̂_0 = −θ̂2·|ẋ|·ẑ + θ̂4·ẋ and ∂F̂/∂v = θ̂1·ẑ − θ̂3·|ẋ|·ẑ, read off the regressor (Eq. 13)
    /// at v = 0 and v = 1 so that F̂_0 + (∂F̂/∂v)·v is the sample's prediction to rounding.
    pub fn inverse_model(&self, xdot: f64) -> SteadyMap {
        let u0 = regressor(self.z_hat, xdot, 0.0);
        let u1 = regressor(self.z_hat, xdot, 1.0);
        SteadyMap {
            f_hat_v0: u0.dot(&self.theta),
            df_hat_dv: (u1 - u0).dot(&self.theta),
            d2f_hat_dv2: 0.0,
        }
    }

    /// The steady-sliding limits of Eq. (6) with the observer's rate κ(v) (docs/model.md §7): with
    /// ẑ at its fixed point sign(ẋ)/κ, F̂ = θ̂1·v/κ·sign(ẋ) + (θ̂4 − (θ̂2 + θ̂3·v)/κ)·ẋ. The
    /// yield force is θ̂1·v/κ(v); the slope is θ̂4 − σ̂1 while κ is above κ_min, and uses the
    /// clamped κ below. No stiffness or offset term: both 0. With κ_min = 0 the rate can be
    /// 0: ẑ then integrates ẋ without bound, there is no steady sliding, and the limits are
    /// those of κ → 0 that stay finite: no yield force, the slope θ̂4 of the ẋ term.
    pub fn sliding_limits(&self, settings: &IdentifierSettings, v: f64) -> SlidingValues {
        let kappa = self.observer_rate(settings, v);
        let theta = &self.theta;
        let yield_force = theta[0] * v / kappa;
        let slope = theta[3] - (theta[1] + theta[2] * v) / kappa;
        let (yield_force, post_yield_damping) =
            if kappa > 0.0 && yield_force.is_finite() && slope.is_finite() {
                (yield_force, slope)
            } else {
                (0.0, theta[3])
            };
        SlidingValues {
            yield_force,
            post_yield_damping,
            stiffness: 0.0,
            force_offset: 0.0,
        }
    }
}
