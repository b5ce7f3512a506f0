//! The path of a rigid wheel of radius `R` rolling over a cosine bump
//! `h(x) = (A/2)(1 - cos kx)`, `k = 2π/B`, which has no closed form.
//!
//! Rather than scanning `ξ` for the maximum of `f(ξ) = h(s + ξ) + sqrt(R² - ξ²)`, the contact
//! point `x = s + ξ` is solved for, because the geometry shows it is unique. At a stationary
//! point `h'(x) = ξ/sqrt(R² - ξ²)`, so the centre sits at `S(x) = x - R·h'/sqrt(1 + h'²)`, and
//! `f'' = (1 + h'²)^(3/2)·(κ(x) - 1/R)` with `κ = h''/(1 + h'²)^(3/2)`: a stationary point is a
//! maximum exactly where `S' = 1 - R·κ > 0`. On `[0, B/2]`, `κ` falls monotonically from
//! `κ₀ = 2π²A/B²` at the foot to 0 at `B/4` and is negative beyond, so `κ >= 1/R` only on a
//! foot interval `[0, x₁]` (empty when `κ₀ <= 1/R`), and symmetrically at the other foot. `S`
//! is therefore strictly increasing on `[x₁, B - x₁]`, and each centre position has at most one
//! maximum on the bump; the only other candidate is the ground (`p = 0`). The wheel leaves the
//! ground where the lift `q(x) = h(x) - R·(1 - 1/sqrt(1 + h'²))` of that maximum crosses 0;
//! `q' = h'·(1 - R·κ) > 0` on `(x₁, B/2)` makes that crossing `x₀` unique. So, per evaluation,
//! one monotone equation `S(x) = s` on `[x₀, B - x₀]` is solved by safeguarded Newton, and
//! `p = q(x)`, `p' = h'(x)` (envelope theorem). With a gentle bump (`κ₀ <= 1/R`) the wheel
//! follows it from the very foot: `x₀ = 0` and the support is exactly `[0, B]`.
//!
//! References: the seed study, JIFS 2018, doi 10.3233/JIFS-169402 (rolling over a bump).

use std::f64::consts::PI;

/// Newton stops once a step is below this, m: quadratic convergence then leaves the contact
/// point within rounding of the root (and an error `δx` would move `p` by `q'·δx < δx`).
const X_TOL: f64 = 1e-13;

/// Bracketing guarantees convergence; 200 halvings exhaust any f64 interval.
const MAX_ITER: usize = 200;

/// The rolling-wheel path over a cosine bump.
#[derive(Debug, Clone)]
pub(super) struct CosineRollingPath {
    /// `A`, m.
    height: f64,
    /// `k = 2π/B`, 1/m.
    wavenumber: f64,
    /// `R`, m.
    radius: f64,
    /// `[x₀, B - x₀]`, m: the contact points the wheel uses while it is off the ground.
    contacts: (f64, f64),
    /// `[S(x₀), S(B - x₀)]`, m.
    support: (f64, f64),
}

impl CosineRollingPath {
    /// `height`, `width` and `radius` > 0, m.
    pub(super) fn new(height: f64, width: f64, radius: f64) -> Self {
        let mut path = CosineRollingPath {
            height,
            wavenumber: 2.0 * PI / width,
            radius,
            contacts: (0.0, width),
            support: (0.0, width),
        };
        let x0 = path.first_contact(width);
        path.contacts = (x0, width - x0);
        path.support = (path.centre(x0), path.centre(width - x0));
        path
    }

    /// `[s_start, s_end]`, m: where the wheel first and last touches the bump.
    pub(super) fn support(&self) -> (f64, f64) {
        self.support
    }

    /// `(p(s), p'(s))`, m and dimensionless; `p'` is the right derivative at the kinks where
    /// the wheel leaves and regains the ground.
    pub(super) fn eval(&self, s: f64) -> (f64, f64) {
        let (start, end) = self.support;
        if s < start || s >= end {
            return (0.0, 0.0);
        }
        let x = self.contact_for(s);
        (self.lift(x).max(0.0), self.slope(x))
    }

    /// `x₀`: the contact point at which the wheel leaves the ground.
    fn first_contact(&self, width: f64) -> f64 {
        let fold = bisect(|x| 1.0 / self.radius - self.curvature(x), 0.0, width / 4.0);
        if fold <= 0.0 {
            return 0.0;
        }
        bisect(|x| self.lift(x), fold, width / 2.0)
    }

    /// Solves `S(x) = s` for the contact point, with `s` inside the support: Newton's method,
    /// kept inside a bracket that bisection shrinks whenever a step would leave it.
    fn contact_for(&self, s: f64) -> f64 {
        let (mut lo, mut hi) = self.contacts;
        let mut x = s.clamp(lo, hi);
        for _ in 0..MAX_ITER {
            let miss = self.centre(x) - s;
            let rate = 1.0 - self.radius * self.curvature(x);
            let step = miss / rate;
            // Tested before the bracket: once converged, rounding may put the Newton point a
            // hair outside, and bisecting from there would throw the answer away.
            if rate > 0.0 && step.abs() <= X_TOL {
                return x - step;
            }
            if miss > 0.0 {
                hi = x;
            } else {
                lo = x;
            }
            let newton = x - step;
            x = if rate > 0.0 && newton > lo && newton < hi {
                newton
            } else {
                0.5 * (lo + hi)
            };
            if hi - lo <= X_TOL {
                return x;
            }
        }
        x
    }

    fn h(&self, x: f64) -> f64 {
        self.height * (0.5 * self.wavenumber * x).sin().powi(2)
    }

    fn slope(&self, x: f64) -> f64 {
        0.5 * self.height * self.wavenumber * (self.wavenumber * x).sin()
    }

    /// Signed curvature `h''/(1 + h'²)^(3/2)`, positive where the bump is concave upwards.
    fn curvature(&self, x: f64) -> f64 {
        let h2 = 0.5 * self.height * self.wavenumber.powi(2) * (self.wavenumber * x).cos();
        h2 / (1.0 + self.slope(x).powi(2)).powf(1.5)
    }

    /// `S(x)`: the centre position of the wheel touching the bump at `x`.
    fn centre(&self, x: f64) -> f64 {
        let u = self.slope(x);
        x - self.radius * u / u.hypot(1.0)
    }

    /// `q(x)`: the centre height above `R` of the wheel touching the bump at `x`.
    fn lift(&self, x: f64) -> f64 {
        let u = self.slope(x);
        let w = u.hypot(1.0);
        // R·(1 - 1/w) without cancellation at the flat feet.
        self.h(x) - self.radius * u * u / (w * (w + 1.0))
    }
}

/// Root of `f`, increasing through 0 on `[lo, hi]`, to full precision; `lo` if `f(lo) >= 0`.
fn bisect(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    if f(lo) >= 0.0 {
        return lo;
    }
    for _ in 0..MAX_ITER {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if f(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    hi
}
