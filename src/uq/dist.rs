//! Probability laws of the drawn inputs of a study, optionally truncated, and their inverse
//! cumulative distribution functions.
//!
//! A drawn study turns each coordinate `u` of a unit-cube point (see [`crate::uq::design`]) into
//! an input value by the inverse-CDF (quantile) transform `x = F⁻¹(u)`. Applied to uniformly
//! spread `u`, the transform gives values distributed by `F`; applied to a stratified point set
//! (Latin hypercube, Owen-scrambled Sobol) it keeps the stratification of each margin, which is
//! what makes those designs more accurate than independent draws.
//!
//! Truncation to `[lo, hi]` conditions the law on that interval: a continuous law with CDF `F`
//! becomes `F_T(x) = (F(x) − F(lo)) / (F(hi) − F(lo))`, so its quantile is
//! `F⁻¹(F(lo) + u·(F(hi) − F(lo)))`. The normal and lognormal laws are evaluated through the
//! standard normal `Φ`, choosing between `Φ` and its complement `1 − Φ` (computed directly, not
//! by subtraction) so that a window far in the upper tail keeps its precision.
//!
//! The units of every value are those of the input the law describes (kg, m/s, ...): the laws
//! themselves are dimensionless maps from probabilities to values.

use std::fmt::Write as _;

use statrs::distribution::{ContinuousCDF, Normal};

/// Smallest probability mass a truncation may leave (dimensionless). Below it the conditioned law
/// is numerically meaningless, so [`Distribution::new`] refuses the bounds.
pub const MIN_MASS: f64 = 1e-12;

/// The value of `u` used in place of `u = 0` for a law whose support is unbounded below (an
/// untruncated normal; a lognormal, whose infimum 0 is not in its support), where the exact
/// quantile would be −∞ or 0: 2⁻²⁴, half the spacing of the `f32` values of an Owen-scrambled
/// Sobol coordinate. It is the only value of `u` the transform alters.
pub const U_FLOOR: f64 = 1.0 / 16_777_216.0;

/// The largest `f64` below 1: arguments `u >= 1` are taken as this value.
const ONE_BELOW: f64 = 1.0 - f64::EPSILON / 2.0;

/// A probability law before truncation. Parameters are in the units of the described input,
/// except the lognormal's `mu` and `sigma`, which are the mean and standard deviation of its
/// natural logarithm.
#[derive(Debug, Clone, PartialEq)]
pub enum Law {
    /// Uniform on `[min, max]` (input units), `min < max`.
    Uniform {
        /// Lower end of the support (input units).
        min: f64,
        /// Upper end of the support (input units).
        max: f64,
    },
    /// Normal (Gaussian) with the given mean and standard deviation (input units), `sd > 0`.
    Normal {
        /// Mean (input units).
        mean: f64,
        /// Standard deviation (input units), > 0.
        sd: f64,
    },
    /// Lognormal: `ln x` is normal with mean `mu` and standard deviation `sigma` (both in units
    /// of `ln(input unit)`), `sigma > 0`; its median is `e^mu` (input units).
    LogNormal {
        /// Mean of `ln x`.
        mu: f64,
        /// Standard deviation of `ln x`, > 0.
        sigma: f64,
    },
    /// Finitely many values (input units) taken with probabilities proportional to `shares`
    /// (non-negative, positive sum, not necessarily normalised), in the given order.
    Discrete {
        /// The possible values (input units).
        values: Vec<f64>,
        /// Relative weights of the values (dimensionless, >= 0).
        shares: Vec<f64>,
    },
}

/// A law with optional truncation bounds `lo`, `hi` (input units) that apply to every law. For
/// [`Law::Uniform`] the bounds narrow the support `[min, max]` to its intersection with
/// `[lo, hi]`.
///
/// Build it with [`Distribution::new`], which validates it. A value assembled field by field is
/// not validated: its methods then never panic but may return NaN.
#[derive(Debug, Clone, PartialEq)]
pub struct Distribution {
    /// The untruncated law.
    pub law: Law,
    /// Lower truncation bound (input units), or none.
    pub lo: Option<f64>,
    /// Upper truncation bound (input units), or none.
    pub hi: Option<f64>,
}

/// The standard normal law.
fn std_normal() -> Normal {
    Normal::standard()
}

/// `Φ(z)`, the standard normal CDF.
fn phi_cdf(z: f64) -> f64 {
    std_normal().cdf(z)
}

/// `1 − Φ(z)`, computed directly.
fn phi_sf(z: f64) -> f64 {
    std_normal().sf(z)
}

/// `Φ⁻¹(p)` for `p` in [0, 1] (clamped; NaN stays NaN), to full `f64` precision: statrs's
/// inverse (good to about 1e-10) refined by one Newton step on the lower half, `p <= 1/2`, the
/// upper half following by symmetry, `Φ⁻¹(p) = −Φ⁻¹(1 − p)` (`1 − p` is exact there).
pub(crate) fn phi_inv(p: f64) -> f64 {
    if p.is_nan() {
        return f64::NAN;
    }
    let p = p.clamp(0.0, 1.0);
    if p > 0.5 {
        return -phi_inv_lower(1.0 - p);
    }
    phi_inv_lower(p)
}

/// `Φ⁻¹(p)` for `p` in [0, 1/2].
fn phi_inv_lower(p: f64) -> f64 {
    let z = std_normal().inverse_cdf(p);
    if !z.is_finite() {
        return z;
    }
    let step = (phi_cdf(z) - p) / phi_pdf(z);
    if step.is_finite() { z - step } else { z }
}

/// The standard normal density `φ(z)`; 0 at ±∞.
fn phi_pdf(z: f64) -> f64 {
    if z.is_infinite() {
        return 0.0;
    }
    (-0.5 * z * z).exp() / (2.0 * std::f64::consts::PI).sqrt()
}

/// `P(a < Z < b)` for a standard normal `Z`, using the upper tail when `a > 0` so that windows
/// far in that tail do not lose their digits to `1 − ε`.
fn std_mass(a: f64, b: f64) -> f64 {
    if a > 0.0 {
        (phi_sf(a) - phi_sf(b)).max(0.0)
    } else {
        (phi_cdf(b) - phi_cdf(a)).max(0.0)
    }
}

/// The quantile at `u` of the standard normal truncated to `(a, b)`, clamped into `[a, b]`.
/// Uses `Φ⁻¹(Φ(a) + u·(Φ(b) − Φ(a)))` when that probability is below one half and the mirrored
/// form `−Φ⁻¹(S(b) + (1 − u)·(S(a) − S(b)))`, with `S = 1 − Φ`, otherwise.
fn std_trunc_quantile(a: f64, b: f64, u: f64) -> f64 {
    let (ca, cb) = (phi_cdf(a), phi_cdf(b));
    let p = ca + u * (cb - ca);
    let z = if p <= 0.5 {
        phi_inv(p)
    } else {
        let (sa, sb) = (phi_sf(a), phi_sf(b));
        -phi_inv(sb + (1.0 - u) * (sa - sb))
    };
    z.clamp(a, b)
}

/// Formats an optional bound for messages: the number, or `-inf` / `+inf`.
fn bound_text(b: Option<f64>, lower: bool) -> String {
    match (b, lower) {
        (Some(v), _) => format!("{v}"),
        (None, true) => "-inf".to_string(),
        (None, false) => "+inf".to_string(),
    }
}

/// Refuses a non-finite parameter.
fn check_finite(name: &str, v: f64) -> Result<(), String> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(format!("{name} must be a finite number, got {v}"))
    }
}

impl Law {
    /// A short description of the untruncated law, e.g. `normal(mean 5, sd 1)`.
    pub fn describe(&self) -> String {
        match self {
            Law::Uniform { min, max } => format!("uniform(min {min}, max {max})"),
            Law::Normal { mean, sd } => format!("normal(mean {mean}, sd {sd})"),
            Law::LogNormal { mu, sigma } => format!("lognormal(mu {mu}, sigma {sigma})"),
            Law::Discrete { values, shares } => {
                format!("discrete(values {}, shares {})", list(values), list(shares))
            }
        }
    }

    /// Checks the parameters of the law alone (no truncation).
    fn validate(&self) -> Result<(), String> {
        match self {
            Law::Uniform { min, max } => {
                check_finite("min", *min)?;
                check_finite("max", *max)?;
                if min >= max {
                    return Err(format!(
                        "the bounds [{min}, {max}] exclude every value: need min < max"
                    ));
                }
            }
            Law::Normal { mean, sd } => {
                check_finite("mean", *mean)?;
                check_finite("sd", *sd)?;
                if *sd <= 0.0 {
                    return Err(format!("sd must be > 0, got {sd}"));
                }
            }
            Law::LogNormal { mu, sigma } => {
                check_finite("mu", *mu)?;
                check_finite("sigma", *sigma)?;
                if *sigma <= 0.0 {
                    return Err(format!("sigma must be > 0, got {sigma}"));
                }
            }
            Law::Discrete { values, shares } => validate_discrete(values, shares)?,
        }
        Ok(())
    }
}

/// Formats a list of numbers as `[a, b, c]`.
fn list(v: &[f64]) -> String {
    let mut s = String::from("[");
    for (i, x) in v.iter().enumerate() {
        if i > 0 {
            s.push_str(", ");
        }
        let _ = write!(s, "{x}");
    }
    s.push(']');
    s
}

/// Checks the values and shares of a discrete law.
fn validate_discrete(values: &[f64], shares: &[f64]) -> Result<(), String> {
    if values.len() != shares.len() {
        return Err(format!(
            "values and shares must have the same length, got {} values and {} shares",
            values.len(),
            shares.len()
        ));
    }
    if values.is_empty() {
        return Err("values must hold at least one number, got an empty list".to_string());
    }
    let count = values.len();
    for (i, (v, s)) in values.iter().zip(shares).enumerate() {
        check_finite(&format!("value {} of {count}", i + 1), *v)?;
        check_finite(&format!("share {} of {count}", i + 1), *s)?;
        if *s < 0.0 {
            return Err(format!("share {} of {count} must be >= 0, got {s}", i + 1));
        }
    }
    let total: f64 = shares.iter().sum();
    if total <= 0.0 {
        return Err(format!("shares must have a positive sum, got {total}"));
    }
    Ok(())
}

impl Distribution {
    /// Builds and validates a (possibly truncated) law.
    ///
    /// Refuses, with a message naming the fault and the valid range: non-finite parameters or
    /// bounds, `sd <= 0`, `sigma <= 0`, `min >= max`, negative shares or shares summing to 0,
    /// `values` and `shares` of different or zero length, `lo >= hi`, and bounds that keep a
    /// probability of at most [`MIN_MASS`] (continuous laws) or no value with a positive share
    /// (discrete law).
    pub fn new(law: Law, lo: Option<f64>, hi: Option<f64>) -> Result<Self, String> {
        law.validate()?;
        if let Some(l) = lo {
            check_finite("the lower truncation bound lo", l)?;
        }
        if let Some(h) = hi {
            check_finite("the upper truncation bound hi", h)?;
        }
        if let (Some(l), Some(h)) = (lo, hi)
            && l >= h
        {
            return Err(format!(
                "the truncation bounds [{l}, {h}] exclude every value: need lo < hi"
            ));
        }
        let dist = Distribution { law, lo, hi };
        dist.check_mass()?;
        Ok(dist)
    }

    /// Refuses a truncation that leaves (almost) no probability.
    fn check_mass(&self) -> Result<(), String> {
        if self.lo.is_none() && self.hi.is_none() {
            return Ok(());
        }
        let window = format!(
            "[{}, {}]",
            bound_text(self.lo, true),
            bound_text(self.hi, false)
        );
        if let Law::Discrete { .. } = self.law {
            if self.inside_total() > 0.0 {
                return Ok(());
            }
            return Err(format!(
                "truncation to {window} keeps no value with a positive share of {}: the bounds \
                 must include at least one such value",
                self.law.describe()
            ));
        }
        let mass = self.mass();
        if mass > MIN_MASS {
            return Ok(());
        }
        Err(format!(
            "truncation to {window} leaves no probability of {}: the bounds must keep a \
             probability above {MIN_MASS:e}, they keep {}",
            self.law.describe(),
            if mass > 0.0 {
                format!("{mass:.3e}")
            } else {
                "none".into()
            }
        ))
    }

    /// The window `(a, b)` of a normal or lognormal law in standard-normal units `z` (±∞ where
    /// unbounded), with `x = mean + sd·z` (normal) or `ln x = mu + sigma·z` (lognormal).
    fn std_window(&self) -> (f64, f64) {
        let (loc, scale, log) = match self.law {
            Law::Normal { mean, sd } => (mean, sd, false),
            Law::LogNormal { mu, sigma } => (mu, sigma, true),
            _ => return (f64::NEG_INFINITY, f64::INFINITY),
        };
        let to_z = |x: f64| {
            if log {
                if x <= 0.0 {
                    f64::NEG_INFINITY
                } else {
                    (x.ln() - loc) / scale
                }
            } else {
                (x - loc) / scale
            }
        };
        let a = self.lo.map_or(f64::NEG_INFINITY, to_z);
        let b = self.hi.map_or(f64::INFINITY, to_z);
        (a, b)
    }

    /// The support `[a, b]` of a (truncated) uniform law.
    fn uniform_window(&self, min: f64, max: f64) -> (f64, f64) {
        let a = self.lo.map_or(min, |l| l.max(min));
        let b = self.hi.map_or(max, |h| h.min(max));
        (a, b)
    }

    /// Probability the untruncated continuous law gives to `[lo, hi]` (dimensionless); for a
    /// discrete law, the normalised share of the values inside.
    pub fn mass(&self) -> f64 {
        match &self.law {
            Law::Uniform { min, max } => {
                let (a, b) = self.uniform_window(*min, *max);
                ((b - a) / (max - min)).max(0.0)
            }
            Law::Normal { .. } | Law::LogNormal { .. } => {
                let (a, b) = self.std_window();
                std_mass(a, b)
            }
            Law::Discrete { shares, .. } => {
                let total: f64 = shares.iter().sum();
                self.inside_total() / total
            }
        }
    }

    /// Whether `v` lies inside the truncation bounds.
    fn inside(&self, v: f64) -> bool {
        self.lo.is_none_or(|l| v >= l) && self.hi.is_none_or(|h| v <= h)
    }

    /// Sum of the shares of the discrete values inside the bounds (0 for other laws).
    fn inside_total(&self) -> f64 {
        match &self.law {
            Law::Discrete { values, shares } => values
                .iter()
                .zip(shares)
                .filter(|(v, _)| self.inside(**v))
                .map(|(_, s)| *s)
                .sum(),
            _ => 0.0,
        }
    }

    /// The value (input units) at probability `u` of the truncated law, by the inverse CDF.
    ///
    /// `u` is meant to lie in [0, 1); values at or above 1 are taken as the largest `f64` below
    /// 1, negative values as 0, and NaN gives NaN. For a law unbounded below (untruncated normal,
    /// lognormal without a positive `lo`) `u = 0` is taken as [`U_FLOOR`], so the result is
    /// always finite. The result lies in `[lo, hi]` and in the support of the law.
    ///
    /// A discrete law returns the value `k` (in the given order, among those inside the bounds)
    /// with `C_{k−1} <= u < C_k`, where `C_k` is the normalised cumulative share.
    pub fn quantile(&self, u: f64) -> f64 {
        if u.is_nan() {
            return f64::NAN;
        }
        let u = u.clamp(0.0, ONE_BELOW);
        match &self.law {
            Law::Uniform { min, max } => {
                let (a, b) = self.uniform_window(*min, *max);
                (a + u * (b - a)).clamp(a, b)
            }
            Law::Normal { mean, sd } => {
                let z = self.std_quantile(u);
                self.clamp_bounds(mean + sd * z)
            }
            Law::LogNormal { mu, sigma } => {
                let z = self.std_quantile(u);
                self.clamp_bounds((mu + sigma * z).exp())
            }
            Law::Discrete { values, shares } => self.discrete_quantile(values, shares, u),
        }
    }

    /// The standard-normal quantile behind a normal or lognormal law, with the [`U_FLOOR`] rule.
    fn std_quantile(&self, u: f64) -> f64 {
        let (a, b) = self.std_window();
        let u = if u == 0.0 && a == f64::NEG_INFINITY {
            U_FLOOR
        } else {
            u
        };
        std_trunc_quantile(a, b, u)
    }

    /// Clamps a value into the truncation bounds (against round-off in the transform).
    fn clamp_bounds(&self, x: f64) -> f64 {
        let x = self.lo.map_or(x, |l| x.max(l));
        self.hi.map_or(x, |h| x.min(h))
    }

    /// Inverse of the cumulative shares over the values inside the bounds.
    fn discrete_quantile(&self, values: &[f64], shares: &[f64], u: f64) -> f64 {
        let total = self.inside_total();
        let mut cum = 0.0;
        let mut last = f64::NAN;
        for (v, s) in values.iter().zip(shares) {
            if !self.inside(*v) || *s <= 0.0 {
                continue;
            }
            cum += s;
            last = *v;
            if u < cum / total {
                return *v;
            }
        }
        // Round-off can leave the last cumulative share a hair below 1.
        last
    }

    /// The mean (input units) of the truncated law.
    pub fn mean(&self) -> f64 {
        match &self.law {
            Law::Uniform { min, max } => {
                let (a, b) = self.uniform_window(*min, *max);
                0.5 * (a + b)
            }
            Law::Normal { mean, sd } => {
                let (a, b) = self.std_window();
                mean + sd * (phi_pdf(a) - phi_pdf(b)) / std_mass(a, b)
            }
            Law::LogNormal { mu, sigma } => {
                // E[X | a < Z < b] = e^(mu + sigma²/2)·P(a − sigma < Z < b − sigma)/P(a < Z < b).
                let (a, b) = self.std_window();
                (mu + 0.5 * sigma * sigma).exp() * std_mass(a - sigma, b - sigma) / std_mass(a, b)
            }
            Law::Discrete { values, shares } => {
                let weighted: f64 = values
                    .iter()
                    .zip(shares)
                    .filter(|(v, _)| self.inside(**v))
                    .map(|(v, s)| v * s)
                    .sum();
                weighted / self.inside_total()
            }
        }
    }

    /// A short description for reports, e.g. `normal(mean 5, sd 1) truncated to [1, 9]`.
    pub fn describe(&self) -> String {
        let law = self.law.describe();
        if self.lo.is_none() && self.hi.is_none() {
            return law;
        }
        format!(
            "{law} truncated to [{}, {}]",
            bound_text(self.lo, true),
            bound_text(self.hi, false)
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Φ⁻¹(0.975), from tables.
    const Z975: f64 = 1.959_963_984_540_054;

    fn dist(law: Law, lo: Option<f64>, hi: Option<f64>) -> Distribution {
        match Distribution::new(law, lo, hi) {
            Ok(d) => d,
            Err(e) => panic!("valid law refused: {e}"),
        }
    }

    fn refused(law: Law, lo: Option<f64>, hi: Option<f64>) -> String {
        match Distribution::new(law, lo, hi) {
            Ok(d) => panic!("bad law accepted: {}", d.describe()),
            Err(e) => e,
        }
    }

    fn normal(mean: f64, sd: f64) -> Law {
        Law::Normal { mean, sd }
    }

    #[test]
    fn uniform_quantile_is_linear() {
        let d = dist(Law::Uniform { min: 2.0, max: 6.0 }, None, None);
        for k in 0..100 {
            let u = k as f64 / 100.0;
            assert!((d.quantile(u) - (2.0 + 4.0 * u)).abs() < 1e-12);
        }
        assert_eq!(d.quantile(0.0), 2.0);
        assert_eq!(d.mean(), 4.0);
        // Truncation narrows the support: uniform on [3, 6].
        let t = dist(Law::Uniform { min: 2.0, max: 6.0 }, Some(3.0), Some(8.0));
        assert!((t.quantile(0.5) - 4.5).abs() < 1e-12);
        assert!((t.mass() - 0.75).abs() < 1e-12);
    }

    #[test]
    fn normal_quantiles_match_closed_form() {
        let d = dist(normal(5.0, 2.0), None, None);
        assert!((d.quantile(0.5) - 5.0).abs() < 1e-12);
        assert!((d.quantile(0.975) - (5.0 + 1.959964 * 2.0)).abs() < 1e-6);
        assert!((d.quantile(0.025) - (5.0 - 1.959964 * 2.0)).abs() < 1e-6);
        assert!((d.mean() - 5.0).abs() < 1e-12);
    }

    #[test]
    fn lognormal_quantiles_match_closed_form() {
        let d = dist(
            Law::LogNormal {
                mu: 1.5,
                sigma: 0.4,
            },
            None,
            None,
        );
        assert!((d.quantile(0.5) - 1.5f64.exp()).abs() < 1e-12);
        let q = (1.5 + 0.4 * Z975).exp();
        assert!((d.quantile(0.975) / q - 1.0).abs() < 1e-9);
        assert!((d.mean() / (1.5 + 0.08f64).exp() - 1.0).abs() < 1e-12);
        // Truncated at its median: the median of the rest is the 75 % point of the whole.
        let t = dist(
            Law::LogNormal {
                mu: 1.5,
                sigma: 0.4,
            },
            Some(1.5f64.exp()),
            None,
        );
        let q75 = (1.5 + 0.4 * 0.674_489_750_196_081_7_f64).exp();
        assert!((t.quantile(0.5) / q75 - 1.0).abs() < 1e-9);
    }

    #[test]
    fn truncated_normal_stays_inside_and_is_symmetric() {
        let d = dist(normal(5.0, 1.0), Some(4.0), Some(6.0));
        let mut prev = f64::NEG_INFINITY;
        for k in 0..=1000 {
            let u = k as f64 / 1000.0;
            let x = d.quantile(u);
            assert!((4.0..=6.0).contains(&x), "u {u}: {x}");
            assert!(x >= prev);
            prev = x;
        }
        assert!((d.quantile(0.5) - 5.0).abs() < 1e-12);
        assert!((d.mean() - 5.0).abs() < 1e-12);
        assert_eq!(d.quantile(0.0), 4.0);
    }

    #[test]
    fn half_normal_matches_closed_form() {
        // Normal(0, 1) truncated to [0, inf): F_T(x) = 2Φ(x) − 1, mean sqrt(2/π).
        let d = dist(normal(0.0, 1.0), Some(0.0), None);
        assert!((d.quantile(0.95) - Z975).abs() < 1e-9);
        assert!((d.mean() - (2.0 / std::f64::consts::PI).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn far_upper_tail_keeps_its_precision() {
        // Normal(0, 1) truncated to [7, inf): the median m has 1 − Φ(m) = (1 − Φ(7))/2.
        let d = dist(normal(0.0, 1.0), Some(7.0), None);
        let m = d.quantile(0.5);
        let s = Normal::standard();
        assert!(
            (s.sf(m) / (0.5 * s.sf(7.0)) - 1.0).abs() < 1e-9,
            "median {m}"
        );
        assert!(d.quantile(0.0) == 7.0 && d.quantile(0.999_999) > m);
    }

    #[test]
    fn zero_and_one_give_finite_values() {
        let d = dist(normal(0.0, 1.0), None, None);
        let z_floor = d.quantile(0.0);
        assert!((z_floor - d.quantile(U_FLOOR)).abs() < 1e-15);
        assert!(z_floor.is_finite() && z_floor < -5.0);
        assert!(d.quantile(1.0).is_finite());
        assert!(d.quantile(f64::NAN).is_nan());
        let l = dist(
            Law::LogNormal {
                mu: 0.0,
                sigma: 1.0,
            },
            None,
            None,
        );
        assert!(l.quantile(0.0) > 0.0);
    }

    #[test]
    fn discrete_shares_reproduce_frequencies() {
        let law = Law::Discrete {
            values: vec![10.0, 30.0, 20.0],
            shares: vec![1.0, 2.0, 1.0],
        };
        let d = dist(law.clone(), None, None);
        let grid = 10_000;
        let mut counts = [0usize; 3];
        for k in 0..grid {
            let x = d.quantile((k as f64 + 0.5) / grid as f64);
            let slot = [10.0, 30.0, 20.0].iter().position(|v| *v == x);
            counts[slot.unwrap_or_else(|| panic!("value {x} not in the law"))] += 1;
        }
        assert_eq!(counts, [2500, 5000, 2500]);
        // The given order sets the cumulative shares: 10 below 0.25, then 30 up to 0.75.
        assert_eq!(d.quantile(0.2499), 10.0);
        assert_eq!(d.quantile(0.25), 30.0);
        assert_eq!(d.quantile(0.75), 20.0);
        assert!((d.mean() - 22.5).abs() < 1e-12);
        // Truncation to [15, 40] keeps 30 and 20 with shares 2/3 and 1/3.
        let t = dist(law, Some(15.0), Some(40.0));
        assert_eq!(t.quantile(0.66), 30.0);
        assert_eq!(t.quantile(0.67), 20.0);
        assert!((t.mean() - 80.0 / 3.0).abs() < 1e-12);
    }

    #[test]
    fn describe_names_law_and_bounds() {
        let d = dist(normal(5.0, 1.0), Some(1.0), Some(9.0));
        assert_eq!(d.describe(), "normal(mean 5, sd 1) truncated to [1, 9]");
        let u = dist(Law::Uniform { min: 0.0, max: 1.5 }, None, Some(1.0));
        assert_eq!(
            u.describe(),
            "uniform(min 0, max 1.5) truncated to [-inf, 1]"
        );
    }

    #[test]
    fn bad_parameters_are_refused_with_their_range() {
        let e = refused(normal(5.0, -1.0), None, None);
        assert_eq!(e, "sd must be > 0, got -1");
        let e = refused(normal(f64::NAN, 1.0), None, None);
        assert_eq!(e, "mean must be a finite number, got NaN");
        let e = refused(
            Law::LogNormal {
                mu: 0.0,
                sigma: 0.0,
            },
            None,
            None,
        );
        assert_eq!(e, "sigma must be > 0, got 0");
        let e = refused(Law::Uniform { min: 3.0, max: 2.0 }, None, None);
        assert_eq!(e, "the bounds [3, 2] exclude every value: need min < max");
        let e = refused(normal(5.0, 1.0), Some(3.0), Some(2.0));
        assert_eq!(
            e,
            "the truncation bounds [3, 2] exclude every value: need lo < hi"
        );
        let e = refused(normal(5.0, 1.0), Some(f64::INFINITY), None);
        assert!(e.contains("lo must be a finite number"), "{e}");
    }

    #[test]
    fn empty_truncations_are_refused() {
        let e = refused(normal(5.0, 1.0), Some(20.0), Some(25.0));
        assert!(
            e.starts_with("truncation to [20, 25] leaves no probability of normal(mean 5, sd 1)"),
            "{e}"
        );
        let e = refused(Law::Uniform { min: 0.0, max: 1.0 }, Some(2.0), None);
        assert!(
            e.contains("leaves no probability of uniform(min 0, max 1)"),
            "{e}"
        );
        let e = refused(
            Law::LogNormal {
                mu: 0.0,
                sigma: 1.0,
            },
            None,
            Some(-1.0),
        );
        assert!(e.contains("leaves no probability of lognormal"), "{e}");
        let law = Law::Discrete {
            values: vec![1.0, 2.0, 3.0],
            shares: vec![1.0, 0.0, 1.0],
        };
        let e = refused(law, Some(1.5), Some(2.5));
        assert!(e.contains("keeps no value with a positive share"), "{e}");
    }

    #[test]
    fn bad_discrete_laws_are_refused() {
        let disc = |values: Vec<f64>, shares: Vec<f64>| Law::Discrete { values, shares };
        let e = refused(disc(vec![1.0, 2.0], vec![1.0]), None, None);
        assert_eq!(
            e,
            "values and shares must have the same length, got 2 values and 1 shares"
        );
        let e = refused(disc(vec![], vec![]), None, None);
        assert!(e.contains("at least one number"), "{e}");
        let e = refused(disc(vec![1.0, 2.0], vec![1.0, -0.5]), None, None);
        assert_eq!(e, "share 2 of 2 must be >= 0, got -0.5");
        let e = refused(disc(vec![1.0, 2.0], vec![0.0, 0.0]), None, None);
        assert_eq!(e, "shares must have a positive sum, got 0");
        let e = refused(disc(vec![1.0, f64::INFINITY], vec![1.0, 1.0]), None, None);
        assert_eq!(e, "value 2 of 2 must be a finite number, got inf");
    }
}
