//! The model's transcendental functions, with the same bits on every platform.
//!
//! `f64::exp`, `exp_m1` and `powf` call the platform's C library, and those libraries differ in
//! the last bit of some results: MinGW-w64's `expm1` (the Windows DLL's) is one ulp off glibc's
//! in 5-13 % of the calls of experiment 1, and the identifiers' recursive least squares carry
//! such a difference up to 1e-8 (the paper's), 5e-4 (the observer bank's) and 1e-5 (the
//! Bouc-Wen bank's) relative in their estimates (docs/platforms.md); macOS's libm is a third
//! implementation. These are the `libm` crate's instead (Rust's port of musl's, itself
//! FreeBSD's msun): plain IEEE operations compiled into this crate, and Rust never contracts
//! a·b + c into a fused multiply-add, so the same arguments give the same bits on every target.
//! Accuracy: below 1 ulp (musl's bounds), as glibc's.
//!
//! `sqrt`, `abs` and `copysign` need no such care: IEEE 754 defines their results exactly, and
//! the compiler emits them as instructions. So does a fused multiply-add, where the processor
//! has one; the Bouc-Wen bank's least squares, the one user, takes the `libm` crate's `fma`
//! where it has not (`rls::update_padded`), as the C library's is not always exact (MinGW-w64's).

/// e^x.
#[inline]
pub fn exp(x: f64) -> f64 {
    libm::exp(x)
}

/// e^x − 1, accurate for small x.
#[inline]
pub fn exp_m1(x: f64) -> f64 {
    libm::expm1(x)
}

/// x^y.
#[inline]
pub fn pow(x: f64, y: f64) -> f64 {
    libm::pow(x, y)
}

/// [`exp`] of the last `N` arguments asked for. The model asks for the same factors at every
/// step (the voltage filters' e^(−η·τ) of a fixed step, the Bouc-Wen bank's selection weight),
/// and `exp` was up to a tenth of a step. A cache of a pure function: the same bits as calling
/// it, equal to any other cache, and not part of a run's state (not serialized).
#[derive(Clone, Copy, Debug)]
pub struct ExpMemo<const N: usize> {
    /// The arguments' bits; at first all ones, a NaN, whose cached value (NaN) is right too.
    arguments: [u64; N],
    values: [f64; N],
    /// The entry the next miss replaces.
    next: usize,
}

impl<const N: usize> Default for ExpMemo<N> {
    fn default() -> Self {
        ExpMemo {
            arguments: [u64::MAX; N],
            values: [f64::NAN; N],
            next: 0,
        }
    }
}

impl<const N: usize> PartialEq for ExpMemo<N> {
    /// Always: a cache, not state.
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl<const N: usize> ExpMemo<N> {
    /// e^x.
    #[inline]
    pub fn exp(&mut self, x: f64) -> f64 {
        let key = x.to_bits();
        if let Some(i) = self.arguments.iter().position(|&a| a == key) {
            return self.values[i];
        }
        let value = exp(x);
        self.arguments[self.next] = key;
        self.values[self.next] = value;
        self.next = (self.next + 1) % N;
        value
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn agrees_with_the_c_library_to_an_ulp() {
        // Both are below one ulp of the exact result, so never more than one ulp apart (with
        // glibc they differ in about 6 % of these arguments, by one ulp).
        let ulps = |a: f64, b: f64| (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs();
        let mut x = -40.0;
        while x < 40.0 {
            for (ours, theirs) in [
                (exp(x), x.exp()),
                (exp_m1(x), x.exp_m1()),
                (pow(x.abs(), 1.7), x.abs().powf(1.7)),
            ] {
                assert!(ulps(ours, theirs) <= 1, "{x}: {ours:e} vs {theirs:e}");
            }
            x += 0.0137;
        }
        assert_eq!(exp_m1(-1e-300), -1e-300);
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(exp_m1(-800.0), -1.0);
        assert_eq!(exp(-800.0), 0.0);
        assert!(exp(800.0).is_infinite());
        assert_eq!(pow(2.0, 0.5), std::f64::consts::SQRT_2);
    }

    #[test]
    fn the_memo_gives_exp_and_keeps_the_last_arguments() {
        let mut memo = ExpMemo::<2>::default();
        for x in [
            -0.19,
            -0.2,
            -0.19,
            -0.2,
            -0.3,
            -0.19,
            f64::NAN,
            -0.0,
            0.0,
            -745.2,
        ] {
            let got = memo.exp(x);
            assert!(got.to_bits() == exp(x).to_bits(), "{x}: {got:e}");
        }
        // the two latest arguments are kept, the older one was replaced
        let mut memo = ExpMemo::<2>::default();
        memo.exp(1.0);
        memo.exp(2.0);
        memo.exp(3.0);
        assert_eq!(memo.arguments, [3.0_f64.to_bits(), 2.0_f64.to_bits()]);
        assert_eq!(ExpMemo::<1>::default(), memo_of_one(5.0));
    }

    fn memo_of_one(x: f64) -> ExpMemo<1> {
        let mut memo = ExpMemo::default();
        memo.exp(x);
        memo
    }
}
