//! The adaptive step-size loop shared by both plant integrators (docs/model.md §4).
//!
//! An embedded method splits into the part that is its own and the part every such method
//! shares, as in diffsol, where one step-size-control core drives every Runge-Kutta tableau:
//!
//! - the method's own part, a [`Stepper`]: one trial step of size h from its tableau (the new
//!   state and the norm of its local error estimate), how the integration starts and how it
//!   continues from an accepted step (FSAL, a new Jacobian);
//! - the step-size law, [`StepControl`]'s required methods, implemented by the integrator's
//!   serialized settings: the next step after an accepted or a rejected trial, with exponents
//!   from the order of the error estimate;
//! - and the rest, written once in [`StepControl::integrate_segment`]: the error norm,
//!   accept/reject, the last step stretched to the segment's end, the step-size floor and
//!   budget, no growth right after a rejection, the step-size memory carried to the next
//!   segment and the counts of accepted and rejected steps.
//!
//! Everything is generic and inlined into one loop per method and system, as before the split:
//! `[f64; N]` on the stack, no allocation, no dynamic dispatch.

use serde::{Deserialize, Serialize};
use std::fmt;

/// Counts of work done, for the benchmarks and the closing notes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct IntegratorStats {
    /// Right-hand-side evaluations.
    pub rhs_evaluations: u64,
    /// Accepted steps.
    pub accepted_steps: u64,
    /// Rejected steps.
    pub rejected_steps: u64,
    /// Jacobian evaluations (the Rosenbrock method only).
    pub jacobian_evaluations: u64,
}

/// Integration failed: the step size collapsed or the step budget ran out.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum IntegrationError {
    /// The controller asked for a step below the floating-point resolution of time.
    StepSizeUnderflow {
        /// Local time at which it happened, s.
        tau: f64,
    },
    /// More than [`MAX_STEPS_PER_CALL`] steps were needed.
    TooManySteps,
    /// The state became non-finite.
    NonFinite,
}

impl fmt::Display for IntegrationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            IntegrationError::StepSizeUnderflow { tau } => write!(
                f,
                "the plant integrator's step size underflowed {tau:e} s into the step \
                 (inputs far outside the device's range?)"
            ),
            IntegrationError::TooManySteps => write!(
                f,
                "the plant integrator needed more than {MAX_STEPS_PER_CALL} steps for one \
                 communication step (inputs far outside the device's range?)"
            ),
            IntegrationError::NonFinite => {
                write!(f, "the plant state became non-finite")
            }
        }
    }
}

impl std::error::Error for IntegrationError {}

/// Step budget of one call: at the Spencer preset's stiffness a 1 ms step needs about ten.
pub const MAX_STEPS_PER_CALL: u64 = 200_000;

/// Smallest first step of a segment, as a fraction of the segment.
const MIN_START_FRACTION: f64 = 1e-8;

/// One trial step: the state at its end and the norm of its local error estimate.
pub(crate) struct Trial<const N: usize> {
    pub y: [f64; N],
    /// RMS of the error estimate relative to the tolerance, [`ErrorNorm::rms`].
    pub error: f64,
}

/// How a trial's error is measured: component i against `rtol·(scale[i] + max(|y_old|,
/// |y_new|))`, an absolute floor of `rtol·scale`.
pub(crate) struct ErrorNorm<'a, const N: usize> {
    pub rtol: f64,
    pub scale: &'a [f64; N],
}

impl<const N: usize> ErrorNorm<'_, N> {
    /// RMS of `error(i)` relative to the tolerance of component i.
    #[inline]
    pub fn rms(&self, y: &[f64; N], y_new: &[f64; N], error: impl Fn(usize) -> f64) -> f64 {
        let mut sum = 0.0;
        for i in 0..N {
            let e = error(i);
            let tolerance = self.rtol * (self.scale[i] + y[i].abs().max(y_new[i].abs()));
            let r = e / tolerance;
            sum += r * r;
        }
        (sum / N as f64).sqrt()
    }
}

/// The method-specific half of an adaptive integrator: its stages over one segment of the
/// system `S` and what it carries from one step to the next (f at the current point, the
/// Jacobian there). The system is passed to every call rather than held, so that it stays a
/// plain argument the compiler can see is loop invariant.
pub(crate) trait Stepper<S, const N: usize> {
    /// Evaluates what the method needs at the segment's start (0, y).
    fn start(system: &S, y: &[f64; N], stats: &mut IntegratorStats) -> Self;

    /// The first step of a segment that starts without a proposal of the previous one.
    fn first_step(
        &mut self,
        system: &S,
        duration: f64,
        y: &[f64; N],
        norm: &ErrorNorm<N>,
        stats: &mut IntegratorStats,
    ) -> f64;

    /// One trial step of size `h` from (τ, y), its error measured by `norm`; `None` when the
    /// step cannot be taken (a singular step matrix), a hard rejection like a non-finite error.
    fn trial(
        &mut self,
        system: &S,
        tau: f64,
        h: f64,
        y: &[f64; N],
        norm: &ErrorNorm<N>,
        stats: &mut IntegratorStats,
    ) -> Option<Trial<N>>;

    /// The last trial was accepted and the integration goes on from its end (τ, y); not called
    /// after the segment's last step.
    fn advance(&mut self, system: &S, tau: f64, y: &[f64; N], stats: &mut IntegratorStats);
}

/// An integrator's settings, its step-size memory and its step-size law: the state it carries
/// from one segment to the next (a field of the serialized FMU state). The shared loop is the
/// provided [`StepControl::integrate_segment`].
pub(crate) trait StepControl {
    /// Smallest step ratio; also the shrink of a hard rejection.
    const FAC_MIN: f64;

    /// Relative tolerance.
    fn rtol(&self) -> f64;

    /// The step the controller proposes next (0 = none yet), carried between segments.
    fn next_step(&mut self) -> &mut f64;

    /// The step after an accepted trial of size `h` with error norm `error` ≤ 1; may update
    /// the law's memory.
    fn accepted(&mut self, error: f64, h: f64) -> f64;

    /// The step after a rejected trial (`error` > 1, finite).
    fn rejected(&self, error: f64, h: f64) -> f64;

    /// Integrates `system` from τ = 0 to τ = `duration` with the method `M`, updating `y` in
    /// place; `scale[i]` is the nominal size of component i ([`ErrorNorm`]).
    #[inline]
    fn integrate_segment<M: Stepper<S, N>, S, const N: usize>(
        &mut self,
        system: &S,
        duration: f64,
        y: &mut [f64; N],
        scale: &[f64; N],
        stats: &mut IntegratorStats,
    ) -> Result<(), IntegrationError> {
        if duration <= 0.0 {
            return Ok(());
        }
        let norm = ErrorNorm {
            rtol: self.rtol(),
            scale,
        };
        let mut tau = 0.0;
        let mut stepper = M::start(system, y, stats);
        let mut h = if *self.next_step() > 0.0 {
            // The hint of the previous segment, but not below 1e-8 of this one: a tiny segment
            // (a master's sliver of a step) must not leave a hint that the next, ordinary
            // segment cannot grow from before the step-size floor.
            self.next_step().max(MIN_START_FRACTION * duration)
        } else {
            stepper.first_step(system, duration, y, &norm, stats)
        };
        let mut steps = 0u64;
        let mut last_rejected = false;
        loop {
            let remaining = duration - tau;
            // Stretch the last step by up to 1 % rather than leave a sliver (HNW's DOPRI5).
            let truncated = 1.01 * h >= remaining;
            let hs = if truncated { remaining } else { h };
            if hs <= f64::EPSILON * duration.max(tau) {
                return Err(IntegrationError::StepSizeUnderflow { tau });
            }
            steps += 1;
            if steps > MAX_STEPS_PER_CALL {
                return Err(IntegrationError::TooManySteps);
            }
            let trial = match stepper.trial(system, tau, hs, y, &norm, stats) {
                Some(trial) if trial.error.is_finite() => trial,
                _ => {
                    // A hard rejection: shrink the step a lot and retry.
                    stats.rejected_steps += 1;
                    last_rejected = true;
                    h = hs * Self::FAC_MIN;
                    continue;
                }
            };
            let error = trial.error;
            if error <= 1.0 {
                let mut h_new = self.accepted(error, hs);
                if last_rejected {
                    // HNW: no growth right after a rejection (damps reject cascades at the
                    // stability boundary).
                    h_new = h_new.min(hs);
                }
                last_rejected = false;
                stats.accepted_steps += 1;
                *y = trial.y;
                tau += hs;
                if truncated {
                    // Keep the controller's proposal for a full step, not the truncated one.
                    *self.next_step() = h.max(h_new);
                    break;
                }
                h = h_new;
                stepper.advance(system, tau, y, stats);
            } else {
                stats.rejected_steps += 1;
                last_rejected = true;
                h = self.rejected(error, hs);
            }
        }
        if y.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(IntegrationError::NonFinite)
        }
    }
}
