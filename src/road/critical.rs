//! The bump height at which a profile of given kind and width has a given critical speed: the
//! contour a design map draws between bumps a truck can and cannot cross at that speed.
//!
//! `v_c = sqrt(g/κ)` with `κ` the crest curvature of the followed path, so the height solves
//! `κ(A) = g/v²`. It has closed forms where `κ` does:
//! - arc, point contact: `1/κ = r = (A² + B²/4)/(2A)`, so `A = ρ - sqrt(ρ² - B²/4)` with
//!   `ρ = v²/g` (the smaller root: `A <= B/2 <= r`), when `ρ >= B/2`;
//! - arc, rolling: the crest radius is `r + R`, so the same with `ρ = v²/g - R`;
//! - cosine, point contact: `κ = 2π²A/B²`, so `A = B²/(2π²ρ)`;
//! - cosine, rolling: `1/κ_path = 1/κ + R`, so the same with `ρ = v²/g - R`.
//!
//! A piecewise-linear bump's critical speed does not depend on its height (a corner under
//! point contact, the tyre radius rolling), so it has no such height. Under envelope contact
//! there is no closed form (the crest curvature of the tabulated effective road): `None`.
//!
//! The contour over a height × width window is that height at evenly spaced widths
//! ([`critical_contour`]); where there is no closed form, it is interpolated between bumps whose
//! critical speeds were computed one by one ([`critical_contour_on_grid`]).
//!
//! References: docs/physics.md section 2.

use std::f64::consts::PI;

use super::{Contact, Profile};
use crate::G;

/// The height (m) within `heights = (lo, hi)` at which a bump of `profile`'s kind and width
/// (and ramp) has critical speed `speed` (m/s, > 0) under `contact`; `None` if no height in the
/// bracket gives it.
///
/// ```
/// use speedbump::road::{Contact, Profile, critical_height};
/// // JT/T 713 type B (A = 0.05 m, B = 0.38 m) has v_c = sqrt(g·r), r = 0.386 m.
/// let b = Profile::Arc { height: 0.05, width: 0.38 };
/// let v = (speedbump::G * 0.386_f64).sqrt();
/// let h = critical_height(&b, Contact::Point, v, (0.02, 0.08)).unwrap();
/// assert!((h - 0.05).abs() < 1e-12);
/// ```
pub fn critical_height(
    profile: &Profile,
    contact: Contact,
    speed: f64,
    heights: (f64, f64),
) -> Option<f64> {
    let within = |h: f64| (heights.0..=heights.1).contains(&h).then_some(h);
    let rho = match contact {
        Contact::Point => speed * speed / G,
        Contact::Rolling { radius } => speed * speed / G - radius,
        // The effective road's crest curvature has no closed form in the bump's height.
        Contact::Envelope { .. } => return None,
    };
    match *profile {
        Profile::Arc { width, .. } => {
            let half = width / 2.0;
            if rho < half {
                return None;
            }
            // ρ - sqrt(ρ² - B²/4), written as (B²/4)/(ρ + sqrt(ρ² - B²/4)) to keep its
            // precision for a flat arc.
            within(half * half / (rho + ((rho - half) * (rho + half)).sqrt()))
        }
        Profile::Cosine { width, .. } if rho > 0.0 => within(width * width / (2.0 * PI * PI * rho)),
        Profile::Cosine { .. } | Profile::Trapezoid { .. } | Profile::Polyline { .. } => None,
    }
}

/// The curve `(B, A)` (m, m) along which a bump of `profile`'s kind has critical speed `speed`
/// (m/s, > 0) under `contact`: at `intervals + 1` evenly spaced widths `B` from `widths.0` to
/// `widths.1`, the height [`critical_height`] gives within `heights = (lo, hi)`. Widths with no
/// such height are left out. `None` under [`Contact::Envelope`], which has no closed form: its
/// contour comes from [`critical_contour_on_grid`].
///
/// ```
/// use speedbump::road::{Contact, Profile, critical_contour};
/// // Point contact over an arc: A = ρ - sqrt(ρ² - B²/4), ρ = v²/g.
/// let arc = Profile::Arc { height: 0.05, width: 0.38 };
/// let v = 2.0;
/// let curve = critical_contour(&arc, Contact::Point, v, (0.0, 0.2), (0.3, 0.5), 4).unwrap();
/// assert_eq!(curve.len(), 5);
/// let rho = v * v / speedbump::G;
/// for (b, a) in curve {
///     assert!((a - (rho - (rho * rho - b * b / 4.0).sqrt())).abs() < 1e-12);
/// }
/// ```
pub fn critical_contour(
    profile: &Profile,
    contact: Contact,
    speed: f64,
    heights: (f64, f64),
    widths: (f64, f64),
    intervals: usize,
) -> Option<Vec<(f64, f64)>> {
    if let Contact::Envelope { .. } = contact {
        return None;
    }
    let (lo, hi) = widths;
    let curve = (0..=intervals)
        .filter_map(|k| {
            let width = lo + (hi - lo) * k as f64 / intervals as f64;
            let at_width = profile.with_dimensions(&[("width", width)])?;
            critical_height(&at_width, contact, speed, heights).map(|h| (width, h))
        })
        .collect();
    Some(curve)
}

/// The curve `(B, A)` (m, m) along which the critical speed tabulated over a grid of bumps,
/// `vc[height][width]` (m/s; infinite where unknown), equals `speed` (m/s): in each width's
/// column, linearly between the first two adjacent heights it falls across. `heights` and
/// `widths` (m) are the grid's sorted axes; columns it never falls across are left out.
///
/// ```
/// use speedbump::road::critical_contour_on_grid;
/// // v_c falls from 3 to 1 m/s up each column: 2 m/s is met halfway up.
/// let vc = vec![vec![3.0, 3.0], vec![1.0, f64::INFINITY]];
/// let curve = critical_contour_on_grid(&vc, 2.0, &[0.04, 0.06], &[0.3, 0.4]);
/// assert_eq!(curve.len(), 1);
/// assert!(curve[0].0 == 0.3 && (curve[0].1 - 0.05).abs() < 1e-15);
/// ```
pub fn critical_contour_on_grid(
    vc: &[Vec<f64>],
    speed: f64,
    heights: &[f64],
    widths: &[f64],
) -> Vec<(f64, f64)> {
    (0..widths.len())
        .filter_map(|ix| {
            (0..heights.len().saturating_sub(1)).find_map(|iy| {
                let (a, b) = (vc[iy][ix], vc[iy + 1][ix]);
                let crosses =
                    a.is_finite() && b.is_finite() && (a - speed) * (b - speed) <= 0.0 && a != b;
                let (h0, h1) = (heights[iy], heights[iy + 1]);
                crosses.then(|| (widths[ix], h0 + (h1 - h0) * (a - speed) / (a - b)))
            })
        })
        .collect()
}
