//! Recursive least squares with a forgetting factor on scaled quantities, shared by the observer
//! bank (docs/model.md §7) and the Bouc-Wen bank (§8): the update of Eq. (14) with the trace cap,
//! an exactly symmetric covariance and the rule that an update which is not representable is
//! not kept. The dead zone and the dropout rule (a non-finite target is never fed in) are
//! decided by the caller, whose regressor knows which terms vanish without motion.
//!
//! The paper's identifier (§3) keeps its own, unscaled update in [`super::paper`]: its trace cap
//! is on the P0-normalized covariance, and its results must not change by a bit.

use nalgebra::{SMatrix, SVector};

/// Whether a sample's update goes ahead: the target is finite (a non-finite one is a dropout
/// and never reaches P), identification is on, and the motion excitation is not below the dead
/// zone's threshold (`excitation` = F_ref²·P0·Σ u_i² over the regressor's motion terms, in N²).
#[inline(always)]
pub fn updates(target: f64, enabled: bool, excitation: f64, excitation_min: f64) -> bool {
    target.is_finite() && enabled && excitation >= excitation_min
}

/// The rules of an update: λ and the trace cap on P.
#[derive(Clone, Copy, Debug)]
pub struct Limits {
    /// λ, in (0, 1].
    pub forgetting_factor: f64,
    /// The bound on trace(P).
    pub trace_max: f64,
}

impl Limits {
    /// The factor that divides P by λ and, where its new trace would exceed the cap, scales it
    /// down to the cap (without excitation P grows as λ^(−k)).
    #[inline(always)]
    fn factor(self, trace: f64) -> f64 {
        if trace > self.trace_max {
            self.trace_max / trace / self.forgetting_factor
        } else {
            1.0 / self.forgetting_factor
        }
    }
}

/// One RLS update of the scaled estimate `theta` and covariance `covariance` for the scaled
/// regressor `u` and the scaled a-priori error `error` (Eq. 14): L = P·u/(λ + uᵀ·P·u),
/// θ += L·e, P = (P − L·uᵀ·P)/λ, with P scaled down to the trace cap when it would exceed
/// it (without excitation P grows as λ^(−k)). Returns false, and leaves both untouched, when
/// the update is not representable (θ not finite, or P's new diagonal not finite and positive).
#[multiversion::multiversion(targets("x86_64+avx2"))]
pub fn update<const N: usize>(
    theta: &mut SVector<f64, N>,
    covariance: &mut SMatrix<f64, N, N>,
    u: &SVector<f64, N>,
    error: f64,
    limits: Limits,
) -> bool {
    let lambda = limits.forgetting_factor;
    // L = P·u / (λ + uᵀ·P·u); θs += L·e. P·u column by column, y_i += P_ij·u_j for j in order:
    // the operations and the order of nalgebra's gemv (so the bits of `&P * u`), written out so
    // that it is compiled for the dispatched target too.
    let mut product = [0.0; N];
    for (column, &uj) in covariance.data.0.iter().zip(u.iter()) {
        for (y, &pij) in product.iter_mut().zip(column) {
            *y += pij * uj;
        }
    }
    let pu = SVector::<f64, N>::from(product);
    let denominator = lambda + u.dot(&pu);
    let gain = pu / denominator;
    let next_theta = *theta + gain * error;
    // P = (P − L·uᵀ·P)/λ = (P − (P·u)(P·u)ᵀ/d)/λ, element by element as (P_ij − (q_i·q_j)/d)·f:
    // q_i·q_j = q_j·q_i exactly, so P stays exactly symmetric while every column is computed
    // the same (vectorizable) way. The new diagonal comes first: it decides the trace cap,
    // folded into the factor f, and whether the update is representable at all.
    let inverse_denominator = 1.0 / denominator;
    let q: [f64; N] = pu.into();
    // On fixed-size arrays, so that the loops below have known bounds and vectorize.
    let p: &mut [[f64; N]; N] = &mut covariance.data.0;
    let reduced: [f64; N] = std::array::from_fn(|i| p[i][i] - q[i] * q[i] * inverse_denominator);
    let mut trace = 0.0;
    let mut diagonal_ok = true;
    for &r in &reduced {
        let d = r / lambda;
        trace += d;
        diagonal_ok &= d > 0.0 && d <= f64::MAX;
    }
    let factor = limits.factor(trace);
    // Kept only if representable: θ finite, and P's new diagonal finite and positive after the
    // cap (rounding or a tiny cap can break the latter); otherwise the last good P stays. A
    // finite positive diagonal bounds the rest: |q_i·q_j| ≤ max(q_i², q_j²), and P_ij was
    // finite.
    let representable = diagonal_ok
        && next_theta.iter().all(|v| v.is_finite())
        && reduced.iter().all(|&r| {
            let d = r * factor;
            d > 0.0 && d <= f64::MAX
        });
    if !representable {
        return false;
    }
    *theta = next_theta;
    // Column-major storage: p[j] is column j.
    for (column, &qj) in p.iter_mut().zip(&q) {
        for (pij, &qi) in column.iter_mut().zip(&q) {
            *pij = (*pij - qi * qj * inverse_denominator) * factor;
        }
    }
    true
}

/// Whether a covariance is one a run can reach: finite, exactly symmetric, positive diagonal.
pub fn is_consistent<const N: usize>(covariance: &SMatrix<f64, N, N>) -> bool {
    covariance.iter().all(|v| v.is_finite())
        && (0..N).all(|i| covariance[(i, i)] > 0.0)
        && *covariance == covariance.transpose()
}

/// [`update`] on a covariance whose columns are padded to R ≥ N rows (`columns[j][i]` = P_ij;
/// the rows N..R are 0 and stay 0): with R a multiple of the vector width every column is whole
/// vectors, without the scalar tail an odd N leaves (the Bouc-Wen bank's N = 23: R = 24). The
/// same rules as [`update`] (trace cap, representability), and one more: an update with uᵀ·P·u
/// negative or above `information_max`·λ is refused too. Such a sample would shrink P along u by
/// more than that factor at once, and the rounding of the rank-one update then leaves P
/// indefinite (a 1e6 V spike through the Bouc-Wen bank's û² terms did). The rank-one
/// term is r_i·r_j with r = q·√(f/d), q = P·u, and each element is one product and one fused
/// multiply-add, fma(−r_i, r_j, P_ij·f), where [`update`] needs four operations. Still exactly
/// symmetric: a fused multiply-add rounds the exact P_ij·f − r_i·r_j once, and r_i·r_j = r_j·r_i
/// exactly. Every sum of products here is fused and exactly rounded, so the bits are the same on
/// every target: the FMA instruction where the code is compiled with it (the dispatched
/// AVX2+FMA version; aarch64, where it is part of the base architecture), else the `libm`
/// crate's software `fma` (slower; x86_64 processors from before 2013). Not `f64::mul_add` there:
/// without the instruction it calls the C library's `fma`, and MinGW-w64's, which the Windows
/// DLL links, is not correctly rounded.
#[multiversion::multiversion(targets("x86_64+avx2+fma"))]
pub fn update_padded<const N: usize, const R: usize>(
    theta: &mut SVector<f64, N>,
    columns: &mut [[f64; R]; N],
    u: &SVector<f64, N>,
    error: f64,
    limits: Limits,
    information_max: f64,
) -> bool {
    // a·b + c rounded once: the instruction where this version has it (decided at compile time)
    let hardware_fma = cfg!(target_arch = "aarch64")
        || multiversion::target::target_cfg_f!(target_feature = "fma");
    let fused = |a: f64, b: f64, c: f64| {
        if hardware_fma {
            a.mul_add(b, c)
        } else {
            libm::fma(a, b, c)
        }
    };
    let lambda = limits.forgetting_factor;
    let p = columns;
    // On plain arrays: loops over nalgebra's iterators did not vectorize.
    let u: [f64; N] = (*u).into();
    // q = P·u over the padded rows (the padding stays 0)
    let mut q = [0.0; R];
    for (column, &uj) in p.iter().zip(&u) {
        for (qi, &pij) in q.iter_mut().zip(column) {
            *qi = fused(pij, uj, *qi);
        }
    }
    // uᵀ·q in four interleaved partial sums over whole vectors. The padding lanes of q are 0
    // (P's padding rows are), so any finite u there adds an exact 0: they repeat u's last
    // element. (Zeros there made LLVM build the last vector with vmovq xmm, xmm in its
    // 66 0F D6 encoding, which valgrind 3.19 — Debian 12's, the benchmarks' callgrind and the
    // sanitizers' memcheck — cannot decode; a non-finite u makes the sum NaN either way.)
    let padded_u: [f64; R] = std::array::from_fn(|i| u[i.min(N - 1)]);
    let information = lane_sum(&padded_u, &q, fused);
    if !(information >= 0.0 && information <= information_max * lambda) {
        return false;
    }
    let denominator = lambda + information;
    let gain_error = error / denominator;
    // Everything below runs over whole padded vectors, the padding lanes (i ≥ N) masked out of
    // the checks: a scalar loop over N = 23 with its tail cost as much as the rank-one update.
    let mut next_theta = [0.0; R];
    next_theta[..N].copy_from_slice(theta.as_slice());
    for (t, &qi) in next_theta.iter_mut().zip(&q) {
        *t += qi * gain_error;
    }
    // The new diagonal first: it decides the trace cap (folded into the factor f) and whether
    // the update is representable. Its padding lanes are 1 (q is 0 there): they pass every
    // check below and the trace weighs them by 0.
    let inverse_denominator = 1.0 / denominator;
    let mut diagonal = [1.0; R];
    for (i, d) in diagonal.iter_mut().enumerate().take(N) {
        *d = p[i][i];
    }
    let reduced: [f64; R] =
        std::array::from_fn(|i| diagonal[i] - q[i] * q[i] * inverse_denominator);
    let in_trace: [f64; R] = std::array::from_fn(|i| if i < N { 1.0 } else { 0.0 });
    let trace = lane_sum(&reduced, &in_trace, fused) / lambda;
    let factor = limits.factor(trace);
    let scale = (factor * inverse_denominator).sqrt();
    let r: [f64; R] = std::array::from_fn(|i| q[i] * scale);
    // Representable: θ finite, and the new diagonal, as the update below stores it, finite and
    // positive (before and after the cap), checked over whole arrays without branches (`&`).
    let mut ok = scale.is_finite() & trace.is_finite();
    for i in 0..R {
        // P_ii − q_i²/d before the cap and λ (dividing by λ ∈ (0, 1] keeps its sign)
        let after = fused(-r[i], r[i], diagonal[i] * factor);
        ok &= (reduced[i] > 0.0) & (after > 0.0) & (after <= f64::MAX) & next_theta[i].is_finite();
    }
    if !ok {
        return false;
    }
    theta.as_mut_slice().copy_from_slice(&next_theta[..N]);
    for (column, &rj) in p.iter_mut().zip(&r) {
        for (pij, &ri) in column.iter_mut().zip(&r) {
            *pij = fused(-ri, rj, *pij * factor);
        }
    }
    true
}

/// Σ a_i·b_i over whole 4-wide vectors (R, the padded length, is a multiple of four): four
/// interleaved fused sums, then (s0 + s1) + (s2 + s3). One vector instruction per four terms
/// where a single running sum is one per term.
#[inline(always)]
fn lane_sum<const R: usize>(
    a: &[f64; R],
    b: &[f64; R],
    fused: impl Fn(f64, f64, f64) -> f64,
) -> f64 {
    const {
        assert!(
            R % 4 == 0,
            "pad the covariance's columns to whole 4-wide vectors"
        )
    };
    let mut lanes = [0.0; 4];
    for (ca, cb) in a.chunks_exact(4).zip(b.chunks_exact(4)) {
        for l in 0..4 {
            lanes[l] = fused(ca[l], cb[l], lanes[l]);
        }
    }
    (lanes[0] + lanes[1]) + (lanes[2] + lanes[3])
}
