//! The Spencer Bouc-Wen MR damper (docs/model.md §1): Eqs. (1a)-(1c), (2) and (3).

use super::math;
use super::params::PlantParameters;
use serde::{Deserialize, Serialize};

/// Plant states: internal displacement `y` (m), Bouc-Wen variable `z` (m), filtered voltage `u` (V).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PlantState {
    /// y, m: internal displacement, Eq. (1a).
    pub y: f64,
    /// z, m: Bouc-Wen evolutionary variable, Eq. (1b).
    pub z: f64,
    /// u, V: filtered voltage, Eq. (3).
    pub u: f64,
}

impl PlantState {
    /// The initial state of docs/model.md §1: `y(0) = x(0)`, `z(0) = 0`, `u(0) = 0`.
    pub fn initial(x: f64) -> Self {
        PlantState {
            y: x,
            z: 0.0,
            u: 0.0,
        }
    }
}

/// The voltage-dependent coefficients of Eq. (2) at one filtered voltage `u`.
#[derive(Clone, Copy, Debug)]
pub struct Coefficients {
    /// α(u) = αa + αb·u, Eq. (2a).
    pub alpha: f64,
    /// c0(u) = c0a + c0b·u, Eq. (2b).
    pub c0: f64,
    /// c1(u) = c1a + c1b·u, Eq. (2c).
    pub c1: f64,
    /// 1/(c0 + c1), the factor of Eq. (1a).
    pub inv_c0_plus_c1: f64,
}

impl PlantParameters {
    /// Eq. (2): α, c0 and c1 at the filtered voltage `u`.
    #[inline]
    pub fn coefficients(&self, u: f64) -> Coefficients {
        let c0 = self.c0a + self.c0b * u;
        let c1 = self.c1a + self.c1b * u;
        Coefficients {
            alpha: self.alpha_a + self.alpha_b * u,
            c0,
            c1,
            inv_c0_plus_c1: 1.0 / (c0 + c1),
        }
    }

    /// Eq. (1a): ẏ = (α·z + c0·ẋ + k0·(x − y)) / (c0 + c1).
    #[inline]
    pub fn ydot(&self, k: &Coefficients, x: f64, xdot: f64, y: f64, z: f64) -> f64 {
        (k.alpha * z + k.c0 * xdot + self.k0 * (x - y)) * k.inv_c0_plus_c1
    }

    /// |z|ⁿ⁻¹ and |z|ⁿ; n = 2 (both presets) and n = 1 avoid `powf`, and the branch is
    /// perfectly predictable.
    #[inline]
    fn z_powers(&self, abs_z: f64) -> (f64, f64) {
        if self.n == 2.0 {
            (abs_z, abs_z * abs_z)
        } else if self.n == 1.0 {
            (1.0, abs_z)
        } else {
            let p = math::pow(abs_z, self.n - 1.0);
            (p, p * abs_z)
        }
    }

    /// Eq. (1b): ż = −γ·|r|·z·|z|ⁿ⁻¹ − β·r·|z|ⁿ + A·r with r = ẋ − ẏ.
    #[inline]
    pub fn zdot(&self, relative_velocity: f64, z: f64) -> f64 {
        let r = relative_velocity;
        let (abs_z_n_minus_1, abs_z_n) = self.z_powers(z.abs());
        -self.gamma * r.abs() * z * abs_z_n_minus_1 - self.beta * r * abs_z_n + self.a * r
    }

    /// Eq. (1b) with its partial derivatives `(ż, ∂ż/∂r, ∂ż/∂z)`, for the Rosenbrock
    /// Jacobian. At r = 0 or z = 0 (kinks of |·|) a one-sided derivative is used.
    #[inline]
    pub fn zdot_with_partials(&self, relative_velocity: f64, z: f64) -> (f64, f64, f64) {
        let r = relative_velocity;
        let (p1, pn) = self.z_powers(z.abs());
        let sign_r = if r >= 0.0 { 1.0 } else { -1.0 };
        let sign_z = if z >= 0.0 { 1.0 } else { -1.0 };
        let value = -self.gamma * r.abs() * z * p1 - self.beta * r * pn + self.a * r;
        let d_r = -self.gamma * sign_r * z * p1 - self.beta * pn + self.a;
        // d(z·|z|ⁿ⁻¹)/dz = n·|z|ⁿ⁻¹ and d|z|ⁿ/dz = n·|z|ⁿ⁻¹·sgn z.
        let d_z = -self.n * p1 * (self.gamma * r.abs() + self.beta * r * sign_z);
        (value, d_r, d_z)
    }

    /// Eq. (1c), first form: F = α·z + c0·(ẋ − ẏ) + k0·(x − y) + k1·(x − x0).
    pub fn force_expanded(&self, state: &PlantState, x: f64, xdot: f64) -> f64 {
        let k = self.coefficients(state.u);
        let ydot = self.ydot(&k, x, xdot, state.y, state.z);
        k.alpha * state.z + k.c0 * (xdot - ydot) + self.k0 * (x - state.y) + self.k1 * (x - self.x0)
    }

    /// Eq. (1c), second form: F = c1·ẏ + k1·(x − x0). Identical to the first by Eq. (1a),
    /// and cheaper; this is the force the simulation reports.
    #[inline]
    pub fn force(&self, state: &PlantState, x: f64, xdot: f64) -> f64 {
        let k = self.coefficients(state.u);
        let ydot = self.ydot(&k, x, xdot, state.y, state.z);
        k.c1 * ydot + self.k1 * (x - self.x0)
    }
}

/// A voltage that varies linearly over a step, `v(τ) = v0 + slope·τ`, clipped at 0 because
/// an MR damper's voltage is non-negative (docs/model.md §1: `v < 0` is treated as 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VoltageRamp {
    /// v at τ = 0, V (already non-negative).
    pub v0: f64,
    /// dv/dτ, V/s.
    pub slope: f64,
}

impl VoltageRamp {
    /// The clipped voltage at τ.
    #[inline]
    pub fn at(&self, tau: f64) -> f64 {
        (self.v0 + self.slope * tau).max(0.0)
    }

    /// Exact solution of Eq. (3), u̇ = −η·(u − v(τ)), from u(0) = `u0` to τ.
    ///
    /// For a linear v = a + b·τ: u(τ) = a + b·τ − b/η + (u0 − a + b/η)·e^(−ητ). Where the
    /// clipped ramp meets 0 at τc the solution is continued piecewise from u(τc).
    pub fn filtered(&self, eta: f64, u0: f64, tau: f64) -> f64 {
        self.filtered_with(eta, u0, tau, &mut DecayMemo::default())
    }

    /// [`VoltageRamp::filtered`] with e^(−ητ) of a held voltage from `memo` (the same bits).
    pub fn filtered_with(&self, eta: f64, u0: f64, tau: f64, memo: &mut DecayMemo) -> f64 {
        let decay = |u: f64, dt: f64| u * math::exp(-eta * dt);
        if self.slope == 0.0 {
            let v = self.v0.max(0.0);
            return v + (u0 - v) * memo.exp(-eta * tau);
        }
        // τc: where the unclipped ramp crosses 0.
        let crossing = -self.v0 / self.slope;
        if self.slope > 0.0 {
            if crossing <= 0.0 {
                self.filtered_linear(eta, u0, self.v0, tau)
            } else if crossing >= tau {
                decay(u0, tau)
            } else {
                // Zero until τc, then rising from 0.
                self.filtered_linear(eta, decay(u0, crossing), 0.0, tau - crossing)
            }
        } else if crossing <= 0.0 {
            decay(u0, tau)
        } else if crossing >= tau {
            self.filtered_linear(eta, u0, self.v0, tau)
        } else {
            // Falling to 0 at τc, zero after.
            decay(
                self.filtered_linear(eta, u0, self.v0, crossing),
                tau - crossing,
            )
        }
    }

    /// Eq. (3) for the unclipped linear voltage a + slope·τ.
    fn filtered_linear(&self, eta: f64, u0: f64, a: f64, tau: f64) -> f64 {
        let lag = self.slope / eta;
        a + self.slope * tau - lag + (u0 - a + lag) * math::exp(-eta * tau)
    }
}

/// e^(−η·τ) of the last two η·τ asked for: a master with a fixed communication step asks for the
/// same factor at every step (one segment of h, or two around a sample).
pub type DecayMemo = math::ExpMemo<2>;
