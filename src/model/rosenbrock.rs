//! A linearly implicit integrator for the stiff plant: Shampine's 4-stage Rosenbrock method of
//! order 4 with an embedded order-3 error estimate (L. F. Shampine, *Implementation of
//! Rosenbrock methods*, ACM TOMS 8(2), 1982; γ = 1/2).
//!
//! Why: along the paper's experiments the plant's fastest eigenvalue reaches −2.7e4 1/s
//! (docs/model.md §1). An explicit method's step is capped by stability there (DOPRI5: ≈ 0.12 ms,
//! 36 right-hand sides per 1 ms step for `spencer1997`), while the solution is smooth on the
//! scale of the excitation. A Rosenbrock method's step is set by accuracy alone. The fourth
//! stage is evaluated at the third stage's point, so a step costs three right-hand sides (one
//! of them together with the Jacobian), one LU and four triangular solves of an N×N system
//! (N = 3 or 4 here). Measured on experiment 1: about 1.5 steps per 1 ms communication step.
//!
//! Formulation (Hairer & Wanner, *Solving ODEs II*, §IV.7, transformed variables):
//! `G = I/(γ·h) − J`, `G·g_i = f(τ + α_i·h, y + Σ a_ij·g_j) + Σ (c_ij/h)·g_j + h·γ_i·∂f/∂τ`,
//! `y⁺ = y + Σ b_i·g_i`, error estimate `Σ e_i·g_i`. The adaptive loop around the step is
//! `step_control`'s (src/model/step_control.rs), shared with Dormand-Prince.

use super::integrator::{IntegrationError, IntegratorStats, OdeSystem};
use super::step_control::{ErrorNorm, StepControl, Stepper, Trial};
use serde::{Deserialize, Serialize};
use std::marker::PhantomData;

/// f, ∂f/∂y and ∂f/∂τ at one point.
#[derive(Clone, Copy, Debug)]
pub struct Linearization<const N: usize> {
    /// f(τ, y).
    pub f: [f64; N],
    /// ∂f/∂y; row i is the gradient of f_i.
    pub jacobian: [[f64; N]; N],
    /// ∂f/∂τ (the explicit time dependence through the inputs).
    pub time_derivative: [f64; N],
}

/// An ODE system that can also give its Jacobian and explicit time derivative.
pub trait StiffSystem<const N: usize>: OdeSystem<N> {
    /// Whether rows 2.. of ∂f/∂y are zero off the diagonal (components 2.. do not depend on
    /// the others). The matrix of each step is then block upper triangular with a 2×2 leading
    /// block and is solved in closed form instead of by a pivoted LU. True for the plant:
    /// u (Eq. 3) and ẑ (Eq. 12) do not depend on y and z.
    const UPPER_BLOCK_2: bool = false;

    /// f, ∂f/∂y and ∂f/∂τ at (τ, y), computed together because they share most of the work.
    fn linearize(&self, tau: f64, y: &[f64; N]) -> Linearization<N>;
}

/// A factorization of the step matrix G = I/(γ·h) − J, solved once per stage.
trait Factors<const N: usize>: Sized {
    /// Factors `g`; `None` when it is singular to working precision.
    fn new(g: [[f64; N]; N]) -> Option<Self>;
    /// Solves G·x = b.
    fn solve(&self, b: [f64; N]) -> [f64; N];
}

/// The coefficients of Shampine (1982).
mod tableau {
    pub const GAMMA: f64 = 0.5;
    pub const A21: f64 = 2.0;
    pub const A31: f64 = 48.0 / 25.0;
    pub const A32: f64 = 6.0 / 25.0;
    pub const C21: f64 = -8.0;
    pub const C31: f64 = 372.0 / 25.0;
    pub const C32: f64 = 12.0 / 5.0;
    pub const C41: f64 = -112.0 / 125.0;
    pub const C42: f64 = -54.0 / 125.0;
    pub const C43: f64 = -2.0 / 5.0;
    pub const B1: f64 = 19.0 / 9.0;
    pub const B2: f64 = 1.0 / 2.0;
    pub const B3: f64 = 25.0 / 108.0;
    pub const B4: f64 = 125.0 / 108.0;
    /// Error weights b − b̂ (e3 = 0).
    pub const E1: f64 = 17.0 / 54.0;
    pub const E2: f64 = 7.0 / 36.0;
    pub const E4: f64 = 125.0 / 108.0;
    /// γ_i, the weights of h·∂f/∂τ.
    pub const GAMMA1: f64 = 1.0 / 2.0;
    pub const GAMMA2: f64 = -3.0 / 2.0;
    pub const GAMMA3: f64 = 121.0 / 50.0;
    pub const GAMMA4: f64 = 29.0 / 250.0;
    /// Stage times α2 = 1, α3 = α4 = 3/5.
    pub const ALPHA2: f64 = 1.0;
    pub const ALPHA3: f64 = 3.0 / 5.0;
}

const SAFETY: f64 = 0.9;
const FAC_MIN: f64 = 0.2;
const FAC_MAX: f64 = 6.0;

/// LU factors of a small dense matrix with partial pivoting, on the stack.
struct Lu<const N: usize> {
    lu: [[f64; N]; N],
    pivot: [usize; N],
}

// Index loops read like the textbook elimination and unroll for the small const N.
#[allow(clippy::needless_range_loop)]
impl<const N: usize> Factors<N> for Lu<N> {
    #[inline]
    fn new(mut a: [[f64; N]; N]) -> Option<Self> {
        let mut pivot = [0; N];
        for k in 0..N {
            let mut p = k;
            for i in k + 1..N {
                if a[i][k].abs() > a[p][k].abs() {
                    p = i;
                }
            }
            pivot[k] = p;
            a.swap(k, p);
            let d = a[k][k];
            if d == 0.0 || !d.is_finite() {
                return None;
            }
            let inv = 1.0 / d;
            a[k][k] = inv;
            for i in k + 1..N {
                let l = a[i][k] * inv;
                a[i][k] = l;
                for j in k + 1..N {
                    a[i][j] -= l * a[k][j];
                }
            }
        }
        Some(Lu { lu: a, pivot })
    }

    /// Solves A·x = b (the diagonal holds the pivots' reciprocals). The rows of L were
    /// swapped with A, so all interchanges are applied to b before the substitutions.
    #[inline]
    fn solve(&self, mut b: [f64; N]) -> [f64; N] {
        for k in 0..N {
            b.swap(k, self.pivot[k]);
        }
        for k in 0..N {
            for i in k + 1..N {
                b[i] -= self.lu[i][k] * b[k];
            }
        }
        for k in (0..N).rev() {
            let mut s = b[k];
            for j in k + 1..N {
                s -= self.lu[k][j] * b[j];
            }
            b[k] = s * self.lu[k][k];
        }
        b
    }
}

/// G = [[A, B], [0, D]] with A 2×2 and D diagonal ([`StiffSystem::UPPER_BLOCK_2`]):
/// x₂.. = b₂.. / D, then A·x₀₁ = b₀₁ − B·x₂.. with the explicit inverse of A.
struct BlockUpper2<const N: usize> {
    /// A⁻¹.
    a_inverse: [[f64; 2]; 2],
    /// Rows 0 and 1 of G (their columns 2.. are B).
    head: [[f64; N]; 2],
    /// 1/D.
    d_inverse: [f64; N],
}

impl<const N: usize> Factors<N> for BlockUpper2<N> {
    #[inline]
    fn new(g: [[f64; N]; N]) -> Option<Self> {
        debug_assert!(
            (2..N).all(|i| (0..N).all(|j| i == j || g[i][j] == 0.0)),
            "UPPER_BLOCK_2 promised zeros off the diagonal of rows 2.. of the Jacobian"
        );
        let det = g[0][0] * g[1][1] - g[0][1] * g[1][0];
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let r = 1.0 / det;
        let mut d_inverse = [0.0; N];
        for i in 2..N {
            let d = g[i][i];
            if d == 0.0 || !d.is_finite() {
                return None;
            }
            d_inverse[i] = 1.0 / d;
        }
        Some(BlockUpper2 {
            a_inverse: [[g[1][1] * r, -g[0][1] * r], [-g[1][0] * r, g[0][0] * r]],
            head: [g[0], g[1]],
            d_inverse,
        })
    }

    #[inline]
    fn solve(&self, b: [f64; N]) -> [f64; N] {
        let mut x = [0.0; N];
        let (mut r0, mut r1) = (b[0], b[1]);
        for i in 2..N {
            x[i] = b[i] * self.d_inverse[i];
            r0 -= self.head[0][i] * x[i];
            r1 -= self.head[1][i] * x[i];
        }
        let m = &self.a_inverse;
        x[0] = m[0][0] * r0 + m[0][1] * r1;
        x[1] = m[1][0] * r0 + m[1][1] * r1;
        x
    }
}

/// `base + Σ c_j·v_j`.
#[inline(always)]
fn axpy<const N: usize, const M: usize>(
    base: &[f64; N],
    c: [f64; M],
    v: [&[f64; N]; M],
) -> [f64; N] {
    let mut out = *base;
    for i in 0..N {
        for j in 0..M {
            out[i] += c[j] * v[j][i];
        }
    }
    out
}

/// Settings and the step-size memory carried from one segment to the next.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Rosenbrock4 {
    /// Relative tolerance.
    pub rtol: f64,
    /// The step the controller proposes next (0 = none yet).
    pub next_step: f64,
}

impl Rosenbrock4 {
    /// A fresh integrator with relative tolerance `rtol`.
    pub fn new(rtol: f64) -> Self {
        Rosenbrock4 {
            rtol,
            next_step: 0.0,
        }
    }

    /// Integrates `system` from τ = 0 to τ = `duration`, updating `y` in place. `scale[i]` is
    /// the nominal size of component i: its error is measured against
    /// `rtol·(scale[i] + max(|y_old|, |y_new|))`.
    pub fn integrate<S: StiffSystem<N>, const N: usize>(
        &mut self,
        system: &S,
        duration: f64,
        y: &mut [f64; N],
        scale: &[f64; N],
        stats: &mut IntegratorStats,
    ) -> Result<(), IntegrationError> {
        // resolved at compile time: one monomorphized loop per system
        if S::UPPER_BLOCK_2 && N >= 2 {
            self.integrate_with::<BlockUpper2<N>, S, N>(system, duration, y, scale, stats)
        } else {
            self.integrate_with::<Lu<N>, S, N>(system, duration, y, scale, stats)
        }
    }

    #[inline]
    fn integrate_with<F: Factors<N>, S: StiffSystem<N>, const N: usize>(
        &mut self,
        system: &S,
        duration: f64,
        y: &mut [f64; N],
        scale: &[f64; N],
        stats: &mut IntegratorStats,
    ) -> Result<(), IntegrationError> {
        self.integrate_segment::<RosenbrockStepper<F, N>, S, N>(system, duration, y, scale, stats)
    }
}

/// The elementary controller of the order-3 error estimate: local error ∝ h⁴, exponent 1/4.
impl StepControl for Rosenbrock4 {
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
        h * step_factor(error)
    }

    #[inline]
    fn rejected(&self, error: f64, h: f64) -> f64 {
        h * step_factor(error).min(1.0)
    }
}

/// SAFETY·err^(−1/4) within the step-ratio bounds.
#[inline]
fn step_factor(error: f64) -> f64 {
    (SAFETY / error.sqrt().sqrt()).clamp(FAC_MIN, FAC_MAX)
}

/// The stages of Shampine's method, solved with the factorization `F`, carrying f and its
/// derivatives at the current point.
struct RosenbrockStepper<F, const N: usize> {
    /// f and its derivatives at the current (τ, y); recomputed only after an accepted step.
    lin: Linearization<N>,
    factors: PhantomData<F>,
}

impl<F: Factors<N>, S: StiffSystem<N>, const N: usize> Stepper<S, N> for RosenbrockStepper<F, N> {
    #[inline]
    fn start(system: &S, y: &[f64; N], stats: &mut IntegratorStats) -> Self {
        let lin = system.linearize(0.0, y);
        stats.rhs_evaluations += 1;
        stats.jacobian_evaluations += 1;
        RosenbrockStepper {
            lin,
            factors: PhantomData,
        }
    }

    /// Small enough for the stiffest start; the controller grows it within a few steps.
    #[inline]
    fn first_step(
        &mut self,
        _: &S,
        duration: f64,
        _: &[f64; N],
        _: &ErrorNorm<N>,
        _: &mut IntegratorStats,
    ) -> f64 {
        duration.min(1e-5)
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
        let lin = &self.lin;
        let mut g = lin.jacobian;
        let diagonal = 1.0 / (GAMMA * hs);
        for (i, row) in g.iter_mut().enumerate() {
            for v in row.iter_mut() {
                *v = -*v;
            }
            row[i] += diagonal;
        }
        let lu = F::new(g)?;
        let ft = &lin.time_derivative;
        let inv_h = 1.0 / hs;
        let g1 = lu.solve(axpy(&lin.f, [hs * GAMMA1], [ft]));
        let f2 = system.rhs(tau + ALPHA2 * hs, &axpy(y, [A21], [&g1]));
        let g2 = lu.solve(axpy(&f2, [hs * GAMMA2, C21 * inv_h], [ft, &g1]));
        let f3 = system.rhs(tau + ALPHA3 * hs, &axpy(y, [A31, A32], [&g1, &g2]));
        let g3 = lu.solve(axpy(
            &f3,
            [hs * GAMMA3, C31 * inv_h, C32 * inv_h],
            [ft, &g1, &g2],
        ));
        // Stage 4 is evaluated at the point of stage 3: reuse f3.
        let g4 = lu.solve(axpy(
            &f3,
            [hs * GAMMA4, C41 * inv_h, C42 * inv_h, C43 * inv_h],
            [ft, &g1, &g2, &g3],
        ));
        stats.rhs_evaluations += 2;
        let y_new = axpy(y, [B1, B2, B3, B4], [&g1, &g2, &g3, &g4]);
        let error = norm.rms(y, &y_new, |i| E1 * g1[i] + E2 * g2[i] + E4 * g4[i]);
        Some(Trial { y: y_new, error })
    }

    /// A new linearization at the accepted trial's end.
    #[inline]
    fn advance(&mut self, system: &S, tau: f64, y: &[f64; N], stats: &mut IntegratorStats) {
        self.lin = system.linearize(tau, y);
        stats.rhs_evaluations += 1;
        stats.jacobian_evaluations += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lu_solves_a_system_that_needs_pivoting() {
        let a = [[0.0, 2.0, 1.0], [1.0, 1.0, 0.0], [3.0, 0.0, 1.0]];
        let x = [1.0, -2.0, 0.5];
        let mut b = [0.0; 3];
        for i in 0..3 {
            for j in 0..3 {
                b[i] += a[i][j] * x[j];
            }
        }
        let got = Lu::new(a).unwrap().solve(b);
        for i in 0..3 {
            assert!((got[i] - x[i]).abs() < 1e-14, "{got:?}");
        }
        assert!(Lu::new([[1.0, 2.0], [2.0, 4.0]]).is_none());
    }

    /// The closed-form block solve agrees with the pivoted LU on a block upper triangular
    /// matrix shaped like the plant's step matrix (stiff 2×2 block, coupled to u and ẑ).
    #[test]
    fn block_solve_agrees_with_lu() {
        let g = [
            [2.0e4 + 3.1e3, -7.5e-2, 4.2e2, 0.0],
            [-6.3e9, 2.0e4 + 2.7e4, -1.1e7, 0.0],
            [0.0, 0.0, 2.0e4 + 190.0, 0.0],
            [0.0, 0.0, 0.0, 2.0e4 + 5.0e3],
        ];
        let b = [1.5e-3, -2.0e2, 0.7, -3.0e-4];
        let lu = Lu::new(g).unwrap().solve(b);
        let block = BlockUpper2::new(g).unwrap().solve(b);
        for i in 0..4 {
            assert!(
                (lu[i] - block[i]).abs() <= 1e-13 * lu[i].abs().max(1e-300),
                "{i}: LU {} vs block {}",
                lu[i],
                block[i]
            );
        }
        // and it solves the system
        for i in 0..4 {
            let r: f64 = (0..4).map(|j| g[i][j] * block[j]).sum();
            assert!(
                (r - b[i]).abs() <= 1e-12 * b[i].abs(),
                "row {i}: {r} vs {}",
                b[i]
            );
        }
        assert!(BlockUpper2::new([[1.0, 2.0, 0.0], [2.0, 4.0, 0.0], [0.0, 0.0, 1.0]]).is_none());
        assert!(BlockUpper2::new([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0]]).is_none());
    }

    /// y' = −λ·(y − sin τ) + cos τ, y(0) = 1: y = sin τ + e^(−λτ). Non-autonomous, so it also
    /// checks the ∂f/∂τ terms.
    struct Prothero {
        lambda: f64,
    }
    impl OdeSystem<1> for Prothero {
        fn rhs(&self, t: f64, y: &[f64; 1]) -> [f64; 1] {
            [-self.lambda * (y[0] - t.sin()) + t.cos()]
        }
    }
    impl StiffSystem<1> for Prothero {
        fn linearize(&self, t: f64, y: &[f64; 1]) -> Linearization<1> {
            Linearization {
                f: self.rhs(t, y),
                jacobian: [[-self.lambda]],
                time_derivative: [self.lambda * t.cos() - t.sin()],
            }
        }
    }

    fn run(lambda: f64, rtol: f64) -> (f64, u64) {
        let mut integrator = Rosenbrock4::new(rtol);
        let mut stats = IntegratorStats::default();
        let mut y = [1.0];
        let t = 10.0;
        integrator
            .integrate(&Prothero { lambda }, t, &mut y, &[1.0], &mut stats)
            .unwrap();
        let exact = t.sin() + (-lambda * t).exp();
        (
            (y[0] - exact).abs(),
            stats.accepted_steps + stats.rejected_steps,
        )
    }

    /// On a smooth problem the error falls as N⁻⁴ with the number of steps N: the tableau and
    /// the time-derivative weights are of order 4 (a wrong coefficient drops it to ≤ 3).
    #[test]
    fn converges_at_fourth_order() {
        let (e0, n0) = run(1.0, 1e-6);
        let (e1, n1) = run(1.0, 1e-12);
        let order = -(e1 / e0).ln() / (n1 as f64 / n0 as f64).ln();
        assert!(
            (3.5..=5.0).contains(&order),
            "order {order} ({e0:e}/{n0}, {e1:e}/{n1})"
        );
    }
}
