//! The plant (and, with input derivatives, the observer) as ODE systems over one segment of a
//! communication step: Eqs. (1a), (1b), (3) and (12), with the inputs extended from the
//! segment start as docs/model.md §4 prescribes (x = x0 + ẋ0·τ + ½ẍ·τ², ẋ = ẋ0 + ẍ·τ, v linear).

use super::identify::paper::{Identifier, IdentifierSettings};
use super::integrator::OdeSystem;
use super::params::PlantParameters;
use super::plant::VoltageRamp;
use super::rosenbrock::{Linearization, StiffSystem};

/// Eqs. (1a), (1b) and (3) in (y, z, u) over one segment.
///
/// u is a state here rather than its exact solution at each stage: an `exp` per stage cost a
/// quarter of a step. The caller resets u to the exact solution at the segment's end.
pub(crate) struct PlantSegment<'a> {
    pub plant: &'a PlantParameters,
    pub x0: f64,
    pub xdot0: f64,
    pub xddot: f64,
    pub ramp: VoltageRamp,
}

impl PlantSegment<'_> {
    #[inline]
    fn rhs3(&self, tau: f64, y: f64, z: f64, u: f64) -> [f64; 3] {
        let p = self.plant;
        let x = self.x0 + tau * (self.xdot0 + 0.5 * self.xddot * tau);
        let xdot = self.xdot0 + self.xddot * tau;
        let k = p.coefficients(u);
        let ydot = p.ydot(&k, x, xdot, y, z);
        let udot = -p.eta * (u - self.ramp.at(tau));
        [ydot, p.zdot(xdot - ydot, z), udot]
    }
}

impl PlantSegment<'_> {
    /// dv/dτ of the clipped ramp.
    #[inline]
    fn voltage_slope(&self, tau: f64) -> f64 {
        if self.ramp.at(tau) > 0.0 {
            self.ramp.slope
        } else {
            0.0
        }
    }

    /// f, ∂f/∂(y, z, u) and ∂f/∂τ of Eqs. (1a), (1b), (3). With ẏ = N/D,
    /// N = α(u)·z + c0(u)·ẋ + k0·(x − y), D = c0(u) + c1(u): ∂ẏ/∂y = −k0/D, ∂ẏ/∂z = α/D,
    /// ∂ẏ/∂u = (αb·z + c0b·ẋ − ẏ·(c0b + c1b))/D, ∂ẏ/∂τ = (c0·ẍ + k0·ẋ)/D; ż = g(r, z) with
    /// r = ẋ − ẏ by the chain rule; u̇ = −η·(u − v(τ)).
    #[inline]
    fn linearize3(&self, tau: f64, y: f64, z: f64, u: f64) -> Linearization<3> {
        let p = self.plant;
        let x = self.x0 + tau * (self.xdot0 + 0.5 * self.xddot * tau);
        let xdot = self.xdot0 + self.xddot * tau;
        let k = p.coefficients(u);
        let ydot = p.ydot(&k, x, xdot, y, z);
        let d = k.inv_c0_plus_c1;
        let ydot_y = -p.k0 * d;
        let ydot_z = k.alpha * d;
        let ydot_u = (p.alpha_b * z + p.c0b * xdot - ydot * (p.c0b + p.c1b)) * d;
        let ydot_tau = (k.c0 * self.xddot + p.k0 * xdot) * d;
        let (zdot, g_r, g_z) = p.zdot_with_partials(xdot - ydot, z);
        Linearization {
            f: [ydot, zdot, -p.eta * (u - self.ramp.at(tau))],
            jacobian: [
                [ydot_y, ydot_z, ydot_u],
                [-g_r * ydot_y, g_z - g_r * ydot_z, -g_r * ydot_u],
                [0.0, 0.0, -p.eta],
            ],
            time_derivative: [
                ydot_tau,
                g_r * (self.xddot - ydot_tau),
                p.eta * self.voltage_slope(tau),
            ],
        }
    }
}

impl StiffSystem<3> for PlantSegment<'_> {
    /// u̇ = −η·(u − v) depends on u only.
    const UPPER_BLOCK_2: bool = true;

    #[inline]
    fn linearize(&self, tau: f64, s: &[f64; 3]) -> Linearization<3> {
        self.linearize3(tau, s[0], s[1], s[2])
    }
}

impl OdeSystem<3> for PlantSegment<'_> {
    #[inline]
    fn rhs(&self, tau: f64, s: &[f64; 3]) -> [f64; 3] {
        self.rhs3(tau, s[0], s[1], s[2])
    }
}

/// The plant and the observer of Eq. (12) together in (y, z, u, ẑ), for segments with input
/// derivatives (the observer's coefficients then vary within the segment).
pub(crate) struct PlantObserverSegment<'a> {
    pub plant: PlantSegment<'a>,
    pub identifier: &'a Identifier,
    pub settings: &'a IdentifierSettings,
}

impl OdeSystem<4> for PlantObserverSegment<'_> {
    fn rhs(&self, tau: f64, s: &[f64; 4]) -> [f64; 4] {
        let [ydot, zdot, udot] = self.plant.rhs3(tau, s[0], s[1], s[2]);
        let xdot = self.plant.xdot0 + self.plant.xddot * tau;
        let v = self.plant.ramp.at(tau);
        let z_hat_dot = self.identifier.observer_rhs(self.settings, s[3], xdot, v);
        [ydot, zdot, udot, z_hat_dot]
    }
}

impl StiffSystem<4> for PlantObserverSegment<'_> {
    /// u̇ depends on u only, dẑ/dt on ẑ only.
    const UPPER_BLOCK_2: bool = true;

    /// Adds Eq. (12), dẑ/dt = ẋ − κ(v)·|ẋ|·ẑ: ∂/∂ẑ = −κ·|ẋ|,
    /// ∂/∂τ = ẍ − ẑ·(κ'(v)·v̇·|ẋ| + κ·sgn(ẋ)·ẍ).
    fn linearize(&self, tau: f64, s: &[f64; 4]) -> Linearization<4> {
        let plant = self.plant.linearize3(tau, s[0], s[1], s[2]);
        let xdot = self.plant.xdot0 + self.plant.xddot * tau;
        let v = self.plant.ramp.at(tau);
        let vdot = self.plant.voltage_slope(tau);
        let (kappa, kappa_v) = self.identifier.observer_rate_and_slope(self.settings, v);
        let z_hat = s[3];
        let sign_xdot = if xdot >= 0.0 { 1.0 } else { -1.0 };
        let (pf, pj, pt) = (plant.f, plant.jacobian, plant.time_derivative);
        Linearization {
            f: [pf[0], pf[1], pf[2], xdot - kappa * xdot.abs() * z_hat],
            jacobian: [
                [pj[0][0], pj[0][1], pj[0][2], 0.0],
                [pj[1][0], pj[1][1], pj[1][2], 0.0],
                [pj[2][0], pj[2][1], pj[2][2], 0.0],
                [0.0, 0.0, 0.0, -kappa * xdot.abs()],
            ],
            time_derivative: [
                pt[0],
                pt[1],
                pt[2],
                self.plant.xddot
                    - z_hat * (kappa_v * vdot * xdot.abs() + kappa * sign_xdot * self.plant.xddot),
            ],
        }
    }
}
