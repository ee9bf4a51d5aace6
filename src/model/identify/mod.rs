//! The identifiers, behind one interface: the paper's LuGre identifier (docs/model.md §2-3,
//! [`paper`]), the observer bank (§7, [`bank`]) and the Bouc-Wen bank with online model
//! selection (§8, [`bw`]), with the scaled RLS that the two banks share (`rls`).
//!
//! The simulation holds one [`Running`] and calls only its methods: one sample, the latest
//! prediction and error, the steady-voltage map and its inverse ([`SteadyMap`]), the recovered
//! sliding quantities ([`SlidingValues`]). Dispatch is one `match` on the enum: no heap on the
//! step path and no trait objects. The paper identifier's state lives in the run itself
//! (`Identifier`, small, copied with the run for the step's rollback); the banks' states live
//! in the enum.

pub mod bank;
pub mod bw;
pub mod paper;
pub(crate) mod rls;

use bank::{BankIdentifier, BankSettings};
use bw::{BwIdentifier, BwSettings};
use paper::{Identifier, IdentifierSettings};
use serde::{Deserialize, Serialize};

/// Which identified model runs (FMU `identifier_model`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum IdentifierModel {
    /// The paper's LuGre identifier, docs/model.md §2-3 (code 1, the default).
    #[default]
    Paper,
    /// The observer bank, docs/model.md §7 (code 2).
    Bank,
    /// The Bouc-Wen bank with multiple models, docs/model.md §8 (code 3).
    BoucWen,
}

impl IdentifierModel {
    /// Every model, in the order of their codes.
    pub const ALL: [IdentifierModel; 3] = [
        IdentifierModel::Paper,
        IdentifierModel::Bank,
        IdentifierModel::BoucWen,
    ];

    /// The FMU's integer code (1 = paper, 2 = bank, 3 = Bouc-Wen bank).
    pub fn code(self) -> i32 {
        match self {
            IdentifierModel::Paper => 1,
            IdentifierModel::Bank => 2,
            IdentifierModel::BoucWen => 3,
        }
    }

    /// The model for an FMU integer code.
    pub fn from_code(code: i32) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.code() == code)
    }

    /// The name used by the CLI and the Python helpers (`paper`, `bank`, `bw`).
    pub fn name(self) -> &'static str {
        match self {
            IdentifierModel::Paper => "paper",
            IdentifierModel::Bank => "bank",
            IdentifierModel::BoucWen => "bw",
        }
    }

    /// The model with this name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.name() == name)
    }
}

/// The quantities of an identified model that carry physical meaning, at a voltage v
/// (docs/model.md §7 and §8; the paper model's steady-sliding limits of Eq. 6).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SlidingValues {
    /// F_y(v), N: the force of steady sliding at vanishing speed.
    pub yield_force: f64,
    /// c(v), N·s/m: the slope of steady sliding.
    pub post_yield_damping: f64,
    /// k, N/m (0 for the paper's model).
    pub stiffness: f64,
    /// f0, N (0 for the paper's model).
    pub force_offset: f64,
}

/// The earlier name of [`SlidingValues`].
pub type BankRecovered = SlidingValues;

/// The steady-voltage map of docs/model.md §8, one definition for all three models: the
/// identified force at the current motion, observer states and θ̂ with the model's voltage
/// (û for the Bouc-Wen bank, v itself for the others) replaced by v,
/// F̂_ss(v) = `f_hat_v0` + `df_hat_dv`·v + ½·`d2f_hat_dv2`·v² (`d2f_hat_dv2` = 0 for models 1
/// and 2, whose force is affine in v). A semi-active controller inverts it
/// ([`SteadyMap::v_inverse`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SteadyMap {
    /// F̂_ss(0), N.
    pub f_hat_v0: f64,
    /// dF̂_ss/dv at v = 0, N/V.
    pub df_hat_dv: f64,
    /// d²F̂_ss/dv², N/V².
    pub d2f_hat_dv2: f64,
}

/// The earlier name of [`SteadyMap`] (the affine inverse model of docs/model.md §7).
pub type InverseModel = SteadyMap;

/// Relative size of the range of F̂_ss over [0, v_max] below which the map has no voltage
/// sensitivity and [`SteadyMap::v_inverse`] falls back on clipped-optimal control (§8).
pub const FLAT_MAP_TOLERANCE: f64 = 1e-3;

impl SteadyMap {
    /// F̂_ss(v).
    #[inline]
    pub fn at(&self, v: f64) -> f64 {
        self.f_hat_v0 + v * (self.df_hat_dv + 0.5 * self.d2f_hat_dv2 * v)
    }

    /// The v in [0, v_max] that minimises |F̂_ss(v) − F_desired| (docs/model.md §8): the
    /// smallest root of F̂_ss(v) = F_desired in the range where there is one (where two exist,
    /// the smaller: the ties rule), otherwise the best of 0, v_max and the vertex inside the
    /// range (exact ties: the smaller v). Without voltage sensitivity (the range of F̂_ss over
    /// [0, v_max] at most 1e-3·(|F_desired| + |F̂_ss(0)| + 1 N)) the clipped-optimal rule of
    /// Dyke et al.: v_max if (F_desired − F_fit)·F_fit > 0, else 0, with F_fit the force the
    /// identifier fits at this point. Always finite, in [0, v_max].
    pub fn v_inverse(&self, f_desired: f64, v_max: f64, f_fit: f64) -> f64 {
        if !(v_max > 0.0 && v_max.is_finite() && f_desired.is_finite()) {
            return 0.0;
        }
        let (a, b, c) = (0.5 * self.d2f_hat_dv2, self.df_hat_dv, self.f_hat_v0);
        if !(a.is_finite() && b.is_finite() && c.is_finite()) {
            return 0.0;
        }
        // The vertex of the parabola, when it lies strictly inside the range.
        let vertex = (a != 0.0)
            .then(|| -b / (2.0 * a))
            .filter(|v| *v > 0.0 && *v < v_max);
        let (lo, hi) = [self.at(v_max)]
            .into_iter()
            .chain(vertex.map(|v| self.at(v)))
            .fold((c, c), |(lo, hi), f| (lo.min(f), hi.max(f)));
        if hi - lo <= FLAT_MAP_TOLERANCE * (f_desired.abs() + c.abs() + 1.0) {
            return if (f_desired - f_fit) * f_fit > 0.0 {
                v_max
            } else {
                0.0
            };
        }
        // Roots of a·v² + b·v + (c − F_desired) = 0 without cancellation: q = −(b + sign(b)·√D)/2,
        // v = q/a and (c − F_desired)/q (the second is the linear root when a = 0).
        let c0 = c - f_desired;
        let discriminant = b * b - 4.0 * a * c0;
        if discriminant >= 0.0 {
            let q = -0.5 * (b + b.signum() * discriminant.sqrt());
            let smallest = [q / a, c0 / q]
                .into_iter()
                .filter(|v| v.is_finite() && *v >= 0.0 && *v <= v_max)
                .fold(f64::INFINITY, f64::min);
            if smallest.is_finite() {
                return smallest;
            }
        }
        let mut best = (0.0, (c - f_desired).abs());
        for v in vertex.into_iter().chain([v_max]) {
            let distance = (self.at(v) - f_desired).abs();
            if distance < best.1 {
                best = (v, distance);
            }
        }
        best.0
    }
}

/// The settings of every identifier, borrowed from the run's configuration.
#[derive(Clone, Copy)]
pub struct Settings<'a> {
    /// What all three share (λ, Ts, source, freezing, dead zone) and the paper's own.
    pub shared: &'a IdentifierSettings,
    /// The observer bank's (§7).
    pub bank: &'a BankSettings,
    /// The Bouc-Wen bank's (§8).
    pub bw: &'a BwSettings,
}

/// The running identifier's state beyond the paper identifier's, which lives in the run: one
/// variant per model.
// The bank's 3.4 kB inline, as before this enum: no indirection on its step path; the
// Bouc-Wen bank's 25 kB boxed.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Running {
    /// The paper's identifier (its state is the run's `Identifier`).
    Paper,
    /// The observer bank.
    Bank(BankIdentifier),
    /// The Bouc-Wen bank (25 kB: boxed, allocated once when the run starts).
    BoucWen(Box<BwIdentifier>),
}

impl Running {
    /// The state at the start of a run of `model`.
    pub fn new(model: IdentifierModel, settings: Settings) -> Self {
        match model {
            IdentifierModel::Paper => Running::Paper,
            IdentifierModel::Bank => Running::Bank(BankIdentifier::new(settings.bank)),
            IdentifierModel::BoucWen => Running::BoucWen(Box::new(BwIdentifier::new(settings.bw))),
        }
    }

    /// The model this state belongs to.
    pub fn model(&self) -> IdentifierModel {
        match self {
            Running::Paper => IdentifierModel::Paper,
            Running::Bank(_) => IdentifierModel::Bank,
            Running::BoucWen(_) => IdentifierModel::BoucWen,
        }
    }

    /// One identifier sample (docs/model.md §3, §7, §8): `v` the sample's non-negative voltage,
    /// `target` the force it fits. Returns the a-priori error it reports and how many samples
    /// it skipped (0 or 1).
    #[inline(always)]
    pub fn sample(
        &mut self,
        paper: &mut Identifier,
        settings: Settings,
        x: f64,
        xdot: f64,
        v: f64,
        target: f64,
    ) -> (f64, u64) {
        match self {
            Running::Paper => {
                let before = paper.skipped_samples;
                paper.sample(settings.shared, xdot, v, target);
                (paper.f_error, paper.skipped_samples - before)
            }
            Running::Bank(bank) => {
                let before = bank.skipped_samples;
                bank.sample(settings.shared, settings.bank, x, xdot, v, target);
                (bank.f_error, bank.skipped_samples - before)
            }
            Running::BoucWen(bw) => {
                let before = bw.skipped_samples;
                bw.sample(settings.shared, settings.bw, x, xdot, v, target);
                (bw.f_error, bw.skipped_samples - before)
            }
        }
    }

    /// F̂ at the latest sample (a-priori prediction), N.
    #[inline]
    pub fn f_hat(&self, paper: &Identifier) -> f64 {
        match self {
            Running::Paper => paper.f_hat,
            Running::Bank(b) => b.f_hat,
            Running::BoucWen(b) => b.f_hat,
        }
    }

    /// Target minus F̂ at the latest sample, N.
    #[inline]
    pub fn f_error(&self, paper: &Identifier) -> f64 {
        match self {
            Running::Paper => paper.f_error,
            Running::Bank(b) => b.f_error,
            Running::BoucWen(b) => b.f_error,
        }
    }

    /// Samples (processed, skipped, in the dead zone).
    pub fn sample_counts(&self, paper: &Identifier) -> (u64, u64, u64) {
        match self {
            Running::Paper => (
                paper.samples,
                paper.skipped_samples,
                paper.dead_zone_samples,
            ),
            Running::Bank(b) => (b.samples, b.skipped_samples, b.dead_zone_samples),
            Running::BoucWen(b) => (b.samples, b.skipped_samples, b.dead_zone_samples),
        }
    }

    /// The steady-voltage map at x, ẋ and the current observer states and θ̂: at a sample
    /// instant, F̂_ss(`u_hat`) is the prediction that sample makes.
    #[inline]
    pub fn steady_map(
        &self,
        paper: &Identifier,
        settings: Settings,
        x: f64,
        xdot: f64,
    ) -> SteadyMap {
        match self {
            Running::Paper => paper.inverse_model(xdot),
            Running::Bank(b) => b.inverse_model(settings.bank, x, xdot),
            Running::BoucWen(b) => b.steady_map(x, xdot),
        }
    }

    /// The voltage the identified model uses at the next sample: û (Bouc-Wen bank) or the
    /// input `v` itself (non-negative).
    #[inline]
    pub fn u_hat(&self, v: f64) -> f64 {
        match self {
            Running::BoucWen(b) => b.u_hat,
            _ => v.max(0.0),
        }
    }

    /// The voltage of the latest sample as its model used it: û for the Bouc-Wen bank, the
    /// sample's `v` for the others.
    #[inline]
    pub fn model_voltage(&self, sample_voltage: f64) -> f64 {
        match self {
            Running::BoucWen(b) => b.sample_u_hat,
            _ => sample_voltage,
        }
    }

    /// The sliding quantities of the running model at the voltage v. Inlined: an FMU output
    /// reads one of them, and the rest is then not computed.
    #[inline(always)]
    pub fn sliding(&self, paper: &Identifier, settings: Settings, v: f64) -> SlidingValues {
        match self {
            Running::Paper => paper.sliding_limits(settings.shared, v),
            Running::Bank(b) => b.recovered(settings.bank, v),
            Running::BoucWen(b) => b.recovered(v),
        }
    }

    /// Whether the state is one a run can reach.
    pub fn is_consistent(&self) -> bool {
        match self {
            Running::Paper => true,
            Running::Bank(b) => b.is_consistent(),
            Running::BoucWen(b) => b.is_consistent(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// v_inverse against a dense grid: the argmin over [0, v_max] of |F̂_ss(v) − F_desired|, to
    /// the grid's resolution, for maps of every shape.
    #[test]
    fn v_inverse_is_the_argmin() {
        let mut seed = 12345u64;
        let mut uniform = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..2000 {
            let map = SteadyMap {
                f_hat_v0: 400.0 * (uniform() - 0.5),
                df_hat_dv: 600.0 * (uniform() - 0.5),
                d2f_hat_dv2: if uniform() < 0.2 {
                    0.0
                } else {
                    500.0 * (uniform() - 0.5)
                },
            };
            let f_desired = 800.0 * (uniform() - 0.5);
            let v_max = 2.25;
            let v = map.v_inverse(f_desired, v_max, 100.0);
            assert!((0.0..=v_max).contains(&v));
            let n = 20_000;
            let best = (0..=n)
                .map(|i| (map.at(v_max * i as f64 / n as f64) - f_desired).abs())
                .fold(f64::INFINITY, f64::min);
            let got = (map.at(v) - f_desired).abs();
            assert!(got <= best + 1e-9, "{map:?} {f_desired}: {got} > {best}");
        }
    }

    #[test]
    fn v_inverse_falls_back_on_clipped_optimal_without_sensitivity() {
        let flat = SteadyMap {
            f_hat_v0: 0.0,
            df_hat_dv: 0.0,
            d2f_hat_dv2: 0.0,
        };
        // (F_d − F)·F > 0: more force wanted in the direction of the damper's: full voltage
        assert_eq!(flat.v_inverse(500.0, 2.25, 100.0), 2.25);
        assert_eq!(flat.v_inverse(-500.0, 2.25, 100.0), 0.0);
        assert_eq!(flat.v_inverse(50.0, 2.25, 100.0), 0.0);
        // linear maps: today's clip((F_d − F̂_0)/F̂', 0, v_max)
        let linear = SteadyMap {
            f_hat_v0: 100.0,
            df_hat_dv: 200.0,
            d2f_hat_dv2: 0.0,
        };
        assert_eq!(linear.v_inverse(300.0, 2.25, 0.0), 1.0);
        assert_eq!(linear.v_inverse(-300.0, 2.25, 0.0), 0.0);
        assert_eq!(linear.v_inverse(3000.0, 2.25, 0.0), 2.25);
        // two roots: the smaller
        let parabola = SteadyMap {
            f_hat_v0: 0.0,
            df_hat_dv: 400.0,
            d2f_hat_dv2: -400.0,
        };
        let v = parabola.v_inverse(150.0, 2.25, 0.0);
        assert!((v - 0.5).abs() < 1e-15, "{v}");
        for bad in [f64::NAN, f64::INFINITY] {
            assert_eq!(parabola.v_inverse(bad, 2.25, 0.0), 0.0);
            assert_eq!(parabola.v_inverse(100.0, bad, 0.0), 0.0);
        }
    }
}
