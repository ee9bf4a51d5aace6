//! Error-controlled integration across one segment of a communication step (docs/model.md §4).
//!
//! The default plant integrator is the Rosenbrock method of [`super::rosenbrock`]; this module
//! holds the shared pieces and the explicit alternative, kept as an independent cross-check:
//! Dormand-Prince 5(4) (Dormand & Prince 1980; Hairer, Nørsett & Wanner, *Solving ODEs I*,
//! §II.5) with FSAL, the local-extrapolation error estimate and Hairer's PI step-size
//! controller (DOPRI5's `beta = 0.04`), which keeps the step near the stability boundary
//! without the accept/reject oscillation a plain controller shows on this stiff plant. The
//! adaptive loop itself is `step_control`'s (src/model/step_control.rs), shared with the Rosenbrock method.
//! Everything lives on the stack: `[f64; N]` states, no allocation, no dynamic dispatch.

use super::math;
use super::step_control::{ErrorNorm, StepControl, Stepper, Trial};
// The step-size loop's results live with the loop, below both integrators; their paths here
// are the ones the rest of the crate uses.
pub use super::step_control::{IntegrationError, IntegratorStats, MAX_STEPS_PER_CALL};
use serde::{Deserialize, Serialize};

/// A system of `N` ordinary differential equations ẏ = f(τ, y).
pub trait OdeSystem<const N: usize> {
    /// The right-hand side at local time τ (seconds since the segment's reference time).
    fn rhs(&self, tau: f64, y: &[f64; N]) -> [f64; N];
}

/// Tableau of Dormand-Prince 5(4): nodes `C`, stage weights `A`, 5th-order weights `B`
/// (= the last stage row, FSAL) and the error weights `E = B − B̂`.
mod tableau {
    pub const C2: f64 = 1.0 / 5.0;
    pub const C3: f64 = 3.0 / 10.0;
    pub const C4: f64 = 4.0 / 5.0;
    pub const C5: f64 = 8.0 / 9.0;
    pub const A21: f64 = 1.0 / 5.0;
    pub const A31: f64 = 3.0 / 40.0;
    pub const A32: f64 = 9.0 / 40.0;
    pub const A41: f64 = 44.0 / 45.0;
    pub const A42: f64 = -56.0 / 15.0;
    pub const A43: f64 = 32.0 / 9.0;
    pub const A51: f64 = 19372.0 / 6561.0;
    pub const A52: f64 = -25360.0 / 2187.0;
    pub const A53: f64 = 64448.0 / 6561.0;
    pub const A54: f64 = -212.0 / 729.0;
    pub const A61: f64 = 9017.0 / 3168.0;
    pub const A62: f64 = -355.0 / 33.0;
    pub const A63: f64 = 46732.0 / 5247.0;
    pub const A64: f64 = 49.0 / 176.0;
    pub const A65: f64 = -5103.0 / 18656.0;
    pub const B1: f64 = 35.0 / 384.0;
    pub const B3: f64 = 500.0 / 1113.0;
    pub const B4: f64 = 125.0 / 192.0;
    pub const B5: f64 = -2187.0 / 6784.0;
    pub const B6: f64 = 11.0 / 84.0;
    pub const E1: f64 = 71.0 / 57600.0;
    pub const E3: f64 = -71.0 / 16695.0;
    pub const E4: f64 = 71.0 / 1920.0;
    pub const E5: f64 = -17253.0 / 339200.0;
    pub const E6: f64 = 22.0 / 525.0;
    pub const E7: f64 = -1.0 / 40.0;
}

/// Controller constants: DOPRI5's safety factor and step-ratio bounds.
const SAFETY: f64 = 0.9;
const FAC_MIN: f64 = 0.2;
const FAC_MAX: f64 = 10.0;

/// The PI controller's factors err^(3/16) and err^(1/16) from a chain of square roots: the
/// exponents are close to Hairer's 0.17 and 0.04 (and between those and Gustafsson's 0.14 and
/// 0.08), and four `sqrt`s cost a fraction of two `powf`s, which were 19 % of a step.
#[inline]
fn controller_powers(error: f64) -> (f64, f64) {
    let e8 = error.sqrt().sqrt().sqrt();
    let e16 = e8.sqrt();
    (e8 * e16, e16)
}

/// Integrator settings and the step-size memory carried from one segment to the next.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Dopri5 {
    /// Relative tolerance.
    pub rtol: f64,
    /// The step the controller proposes next (0 = none yet).
    pub next_step: f64,
    /// err^(1/16) of the previous accepted step, the PI controller's memory.
    pub previous_error_power: f64,
}

/// `y + h·Σ a_j·k_j` for one stage, written out so that it unrolls for small N.
#[inline(always)]
fn combine<const N: usize, const M: usize>(
    y: &[f64; N],
    h: f64,
    a: [f64; M],
    k: [&[f64; N]; M],
) -> [f64; N] {
    let mut out = [0.0; N];
    for i in 0..N {
        let mut acc = 0.0;
        for j in 0..M {
            acc += a[j] * k[j][i];
        }
        out[i] = y[i] + h * acc;
    }
    out
}

impl Dopri5 {
    /// A fresh integrator with relative tolerance `rtol`.
    pub fn new(rtol: f64) -> Self {
        Dopri5 {
            rtol,
            next_step: 0.0,
            previous_error_power: controller_powers(1e-4).1,
        }
    }

    /// Integrates `system` from τ = 0 to τ = `duration`, updating `y` in place.
    ///
    /// `scale[i]` is the nominal size of component i: the error of component i is measured
    /// against `rtol·(scale[i] + max(|y_old|, |y_new|))`, an absolute floor of `rtol·scale`.
    pub fn integrate<S: OdeSystem<N>, const N: usize>(
        &mut self,
        system: &S,
        duration: f64,
        y: &mut [f64; N],
        scale: &[f64; N],
        stats: &mut IntegratorStats,
    ) -> Result<(), IntegrationError> {
        self.integrate_segment::<DopriStepper<N>, S, N>(system, duration, y, scale, stats)
    }
}

/// Hairer's PI controller of DOPRI5 (`beta = 0.04`) for the order-4 error estimate.
impl StepControl for Dopri5 {
    const FAC_MIN: f64 = FAC_MIN;

    #[inline]
    fn rtol(&self) -> f64 {
        self.rtol
    }

    #[inline]
    fn next_step(&mut self) -> &mut f64 {
        &mut self.next_step
    }

    #[inline]
    fn accepted(&mut self, error: f64, h: f64) -> f64 {
        let (error_alpha, error_beta) = controller_powers(error);
        let fac =
            (error_alpha / self.previous_error_power / SAFETY).clamp(1.0 / FAC_MAX, 1.0 / FAC_MIN);
        self.previous_error_power = error_beta.max(controller_powers(1e-4).1);
        h / fac
    }

    #[inline]
    fn rejected(&self, error: f64, h: f64) -> f64 {
        let (error_alpha, _) = controller_powers(error);
        h / (error_alpha / SAFETY).min(1.0 / FAC_MIN)
    }
}

/// The stages of Dormand-Prince 5(4), carrying f at the current point (FSAL).
struct DopriStepper<const N: usize> {
    /// f(τ, y) at the current point.
    k1: [f64; N],
    /// f at the end of the last trial, the next k1 once that is accepted.
    k7: [f64; N],
}

impl<S: OdeSystem<N>, const N: usize> Stepper<S, N> for DopriStepper<N> {
    #[inline]
    fn start(system: &S, y: &[f64; N], stats: &mut IntegratorStats) -> Self {
        let k1 = system.rhs(0.0, y);
        stats.rhs_evaluations += 1;
        DopriStepper { k1, k7: k1 }
    }

    /// Hairer's starting-step heuristic (HNW I, §II.4): an explicit Euler step sized so that
    /// its estimated error is at tolerance, checked with a second derivative estimate.
    fn first_step(
        &mut self,
        system: &S,
        duration: f64,
        y: &[f64; N],
        error_norm: &ErrorNorm<N>,
        stats: &mut IntegratorStats,
    ) -> f64 {
        let (rtol, scale, f0) = (error_norm.rtol, error_norm.scale, &self.k1);
        let norm = |v: &[f64; N]| -> f64 {
            let mut sum = 0.0;
            for i in 0..N {
                let sc = rtol * (scale[i] + y[i].abs());
                sum += (v[i] / sc) * (v[i] / sc);
            }
            (sum / N as f64).sqrt()
        };
        let d0 = norm(y);
        let d1 = norm(f0);
        let h0 = if d0 < 1e-5 || d1 < 1e-5 {
            1e-6
        } else {
            0.01 * d0 / d1
        }
        .min(duration);
        let mut y1 = *y;
        for i in 0..N {
            y1[i] += h0 * f0[i];
        }
        let f1 = system.rhs(h0, &y1);
        stats.rhs_evaluations += 1;
        let mut diff = [0.0; N];
        for i in 0..N {
            diff[i] = f1[i] - f0[i];
        }
        let d2 = norm(&diff) / h0;
        let h1 = if d1.max(d2) <= 1e-15 {
            (h0 * 1e-3).max(1e-6)
        } else {
            math::pow(0.01 / d1.max(d2), 0.2)
        };
        (100.0 * h0).min(h1).min(duration)
    }

    #[inline]
    fn trial(
        &mut self,
        system: &S,
        tau: f64,
        hs: f64,
        y: &[f64; N],
        norm: &ErrorNorm<N>,
        stats: &mut IntegratorStats,
    ) -> Option<Trial<N>> {
        use tableau::*;
        let k1 = &self.k1;
        let k2 = system.rhs(tau + C2 * hs, &combine(y, hs, [A21], [k1]));
        let k3 = system.rhs(tau + C3 * hs, &combine(y, hs, [A31, A32], [k1, &k2]));
        let k4 = system.rhs(
            tau + C4 * hs,
            &combine(y, hs, [A41, A42, A43], [k1, &k2, &k3]),
        );
        let k5 = system.rhs(
            tau + C5 * hs,
            &combine(y, hs, [A51, A52, A53, A54], [k1, &k2, &k3, &k4]),
        );
        let k6 = system.rhs(
            tau + hs,
            &combine(y, hs, [A61, A62, A63, A64, A65], [k1, &k2, &k3, &k4, &k5]),
        );
        let y_new = combine(y, hs, [B1, B3, B4, B5, B6], [k1, &k3, &k4, &k5, &k6]);
        let k7 = system.rhs(tau + hs, &y_new);
        stats.rhs_evaluations += 6;
        let error = norm.rms(y, &y_new, |i| {
            hs * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i])
        });
        self.k7 = k7;
        Some(Trial { y: y_new, error })
    }

    /// FSAL: f at the accepted trial's end is the next step's first stage.
    #[inline]
    fn advance(&mut self, _: &S, _: f64, _: &[f64; N], _: &mut IntegratorStats) {
        self.k1 = self.k7;
    }
}
