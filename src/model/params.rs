//! Plant parameters of the Spencer et al. (1997) Bouc-Wen MR damper (docs/model.md §1, Eqs. 1-3),
//! the two named presets, and their validation.

use super::math;
use serde::{Deserialize, Serialize};
use std::fmt;

/// Parameters of the Bouc-Wen MR damper, Eqs. (1)-(3), all in SI units (m, m/s, N, V, s).
///
/// `gamma` and `beta` are in m⁻ⁿ; the paper's cm⁻² values convert with 100ⁿ.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlantParameters {
    /// c0a, N·s/m: voltage-independent part of c0, Eq. (2b).
    pub c0a: f64,
    /// c0b, N·s/(m·V): voltage slope of c0, Eq. (2b).
    pub c0b: f64,
    /// k0, N/m: stiffness in series with the Bouc-Wen element, Eq. (1a).
    pub k0: f64,
    /// c1a, N·s/m: voltage-independent part of c1, Eq. (2c).
    pub c1a: f64,
    /// c1b, N·s/(m·V): voltage slope of c1, Eq. (2c).
    pub c1b: f64,
    /// k1, N/m: accumulator stiffness, Eq. (1c).
    pub k1: f64,
    /// x0, m: initial displacement of the accumulator spring, Eq. (1c).
    pub x0: f64,
    /// αa, N/m: voltage-independent part of α, Eq. (2a).
    pub alpha_a: f64,
    /// αb, N/(m·V): voltage slope of α, Eq. (2a).
    pub alpha_b: f64,
    /// γ, m⁻ⁿ: Bouc-Wen shape parameter multiplying |ẋ−ẏ|·z·|z|ⁿ⁻¹, Eq. (1b).
    pub gamma: f64,
    /// β, m⁻ⁿ: Bouc-Wen shape parameter multiplying (ẋ−ẏ)·|z|ⁿ, Eq. (1b).
    pub beta: f64,
    /// A, dimensionless: Bouc-Wen gain, Eq. (1b).
    pub a: f64,
    /// n, dimensionless: Bouc-Wen exponent, Eq. (1b).
    pub n: f64,
    /// η, 1/s: bandwidth of the first-order voltage filter, Eq. (3).
    pub eta: f64,
}

/// A named parameter set of docs/model.md §1.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Preset {
    /// The paper's Table 1 with the transcription's dropped zeros restored (the default).
    Alvarez2002,
    /// The well-known set of Spencer, Dyke, Sain and Carlson (1997).
    Spencer1997,
}

impl Preset {
    /// All presets, in the order they are documented.
    pub const ALL: [Preset; 2] = [Preset::Alvarez2002, Preset::Spencer1997];

    /// The preset's name as used by the CLI and the Python helpers.
    pub fn name(self) -> &'static str {
        match self {
            Preset::Alvarez2002 => "alvarez2002",
            Preset::Spencer1997 => "spencer1997",
        }
    }

    /// Looks a preset up by its name.
    pub fn from_name(name: &str) -> Option<Preset> {
        Preset::ALL.into_iter().find(|p| p.name() == name)
    }

    /// The preset's parameter values (docs/model.md §1 table).
    pub fn parameters(self) -> PlantParameters {
        match self {
            Preset::Alvarez2002 => PlantParameters {
                c0a: 2020.0,
                c0b: 268.0,
                k0: 1500.0,
                c1a: 35000.0,
                c1b: 7070.0,
                k1: 0.0,
                x0: 0.0,
                alpha_a: 4490.0,
                alpha_b: 63800.0,
                gamma: 3.93e5,
                beta: 3.93e5,
                a: 47.2,
                n: 2.0,
                eta: 251.0,
            },
            Preset::Spencer1997 => PlantParameters {
                c0a: 2100.0,
                c0b: 350.0,
                k0: 4690.0,
                c1a: 28300.0,
                c1b: 295.0,
                k1: 500.0,
                x0: 0.143,
                alpha_a: 14000.0,
                alpha_b: 69500.0,
                gamma: 3.63e6,
                beta: 3.63e6,
                a: 301.0,
                n: 2.0,
                eta: 190.0,
            },
        }
    }
}

impl fmt::Display for Preset {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl Default for PlantParameters {
    fn default() -> Self {
        Preset::Alvarez2002.parameters()
    }
}

/// A parameter value outside its valid range; names the parameter and the range.
#[derive(Clone, Debug, PartialEq)]
pub struct ParameterError {
    /// The parameter's name as in the FMU interface (e.g. `c0a`, `lambda`).
    pub name: &'static str,
    /// The rejected value.
    pub value: f64,
    /// The valid range, in words (e.g. `>= 0`).
    pub valid: &'static str,
}

impl fmt::Display for ParameterError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "invalid parameter {} = {}: must be finite and {}",
            self.name,
            Number(self.value),
            self.valid
        )
    }
}

/// A number in a message: as `{}` writes it where that is short (0 and 1e-4 ≤ |x| < 1e16),
/// otherwise in exponent form (`{}` writes 1e300 with 301 digits, 1e-9 as 0.000000001).
#[derive(Clone, Copy, Debug)]
pub struct Number(pub f64);

impl fmt::Display for Number {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let magnitude = self.0.abs();
        if magnitude == 0.0 || !magnitude.is_finite() || (1e-4..1e16).contains(&magnitude) {
            write!(f, "{}", self.0)
        } else {
            write!(f, "{:e}", self.0)
        }
    }
}

impl std::error::Error for ParameterError {}

/// Checks `value` with `ok`; the error names the parameter and the valid range.
pub(crate) fn check(
    name: &'static str,
    value: f64,
    valid: &'static str,
    ok: impl Fn(f64) -> bool,
) -> Result<(), ParameterError> {
    if value.is_finite() && ok(value) {
        Ok(())
    } else {
        Err(ParameterError { name, value, valid })
    }
}

/// Largest Bouc-Wen exponent accepted: |z|ⁿ with larger n under- or overflows for any
/// displacement-sized z, and no MR damper model uses more.
pub const MAX_EXPONENT: f64 = 20.0;

impl PlantParameters {
    /// Rejects nonsense: negative damping or stiffness, a non-positive total damping
    /// c0a + c1a (the denominator of Eq. 1a), a Bouc-Wen element without a bound
    /// (A > 0, γ > 0, −γ < β ≤ γ), n outside [1, 20], η ≤ 0, or any non-finite value.
    pub fn validate(&self) -> Result<(), ParameterError> {
        let nonneg = |v: f64| v >= 0.0;
        check("c0a", self.c0a, ">= 0", nonneg)?;
        check("c0b", self.c0b, ">= 0", nonneg)?;
        check("k0", self.k0, ">= 0", nonneg)?;
        check("c1a", self.c1a, ">= 0", nonneg)?;
        check("c1b", self.c1b, ">= 0", nonneg)?;
        check("k1", self.k1, ">= 0", nonneg)?;
        check("x0", self.x0, "a finite length in m", |_| true)?;
        check("alpha_a", self.alpha_a, ">= 0", nonneg)?;
        check("alpha_b", self.alpha_b, ">= 0", nonneg)?;
        check("gamma", self.gamma, "> 0", |v| v > 0.0)?;
        let gamma = self.gamma;
        check("beta", self.beta, "in (-gamma, gamma]", |v| {
            v > -gamma && v <= gamma
        })?;
        check("A", self.a, "> 0", |v| v > 0.0)?;
        check("n", self.n, "in [1, 20]", |v| {
            (1.0..=MAX_EXPONENT).contains(&v)
        })?;
        check("eta", self.eta, "> 0", |v| v > 0.0)?;
        check("c0a", self.c0a, "> 0 or c1a > 0 (c0 + c1 > 0)", |v| {
            v + self.c1a > 0.0
        })?;
        Ok(())
    }

    /// The bound of |z| once the Bouc-Wen element has saturated, (A/(γ+β))^(1/n)
    /// (docs/model.md §1).
    pub fn z_bound(&self) -> f64 {
        let base = self.a / (self.gamma + self.beta);
        // Called once per integration segment: spare the presets' n = 2 a `powf`.
        if self.n == 2.0 {
            base.sqrt()
        } else {
            math::pow(base, 1.0 / self.n)
        }
    }

    /// Looks a parameter up by its interface name (`alpha_a`, `A`, …).
    pub fn get(&self, name: &str) -> Option<f64> {
        let mut copy = *self;
        copy.field_mut(name).map(|value| *value)
    }

    /// Sets a parameter by its interface name; returns `None` for an unknown name.
    /// The value is not validated here: call [`PlantParameters::validate`].
    pub fn set(&mut self, name: &str, value: f64) -> Option<()> {
        *self.field_mut(name)? = value;
        Some(())
    }

    /// The interface names of the plant parameters, in the order of docs/interface.md.
    pub const NAMES: [&'static str; 14] = [
        "c0a", "c0b", "k0", "c1a", "c1b", "k1", "x0", "alpha_a", "alpha_b", "gamma", "beta", "A",
        "n", "eta",
    ];

    fn field_mut(&mut self, name: &str) -> Option<&mut f64> {
        Some(match name {
            "c0a" => &mut self.c0a,
            "c0b" => &mut self.c0b,
            "k0" => &mut self.k0,
            "c1a" => &mut self.c1a,
            "c1b" => &mut self.c1b,
            "k1" => &mut self.k1,
            "x0" => &mut self.x0,
            "alpha_a" => &mut self.alpha_a,
            "alpha_b" => &mut self.alpha_b,
            "gamma" => &mut self.gamma,
            "beta" => &mut self.beta,
            "A" => &mut self.a,
            "n" => &mut self.n,
            "eta" => &mut self.eta,
            _ => return None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_in_messages_are_short() {
        let cases = [
            (0.0, "0"),
            (-1.5, "-1.5"),
            (2100.0, "2100"),
            (1e300, "1e300"),
            (-1e300, "-1e300"),
            (1e-9, "1e-9"),
            (0.001, "0.001"),
            (1e16, "1e16"),
            (f64::NAN, "NaN"),
            (f64::INFINITY, "inf"),
        ];
        for (x, text) in cases {
            assert_eq!(Number(x).to_string(), text);
        }
        let e = ParameterError {
            name: "c0a",
            value: 1e300,
            valid: "> 0",
        };
        assert_eq!(
            e.to_string(),
            "invalid parameter c0a = 1e300: must be finite and > 0"
        );
    }
}
