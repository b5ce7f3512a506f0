//! The effective road of a flexible tyre over a bump: the tandem elliptical cam.
//!
//! A real tyre swallows a short obstacle, so its centre follows an effective road that is lower,
//! longer and smoother than the obstacle. The tandem elliptical cam (Schmeitz 2004; Pacejka 2012,
//! section 10.1.3) models this with two cams a distance `l_s` apart sliding over the profile `h`:
//!
//! - cam shape `z_e(x) = b_e·(1 - (|x|/a_e)^c_e)^(1/c_e)` for `|x| <= a_e`;
//! - cam centre height `Z(X) = max_{|x| <= a_e} [h(X + x) + z_e(x)] - b_e`;
//! - effective height under the wheel centre `w(X) = (Z(X + l_s/2) + Z(X - l_s/2))/2`;
//! - effective slope `β(X) = (Z(X + l_s/2) - Z(X - l_s/2))/l_s`.
//!
//! `w`, its slope and `β` are computed once per (profile, cam) on a grid of spacing `δ` (about
//! 1 mm), with `Z` evaluated at both cam centres of every node; evaluating the road at a sample
//! is then a linear interpolation. For a piecewise-linear profile each cam position's maximum is exact: on a
//! straight piece of slope `m` the sum of the line and the concave cam peaks where
//! `z_e'(x) = -m`, at `x = a_e·(r/(1 + r))^(1/c_e)`, `r = (|m|·a_e/b_e)^(c_e/(c_e - 1))` (with the
//! sign of `m`), clamped to the piece; the largest over the pieces within reach is `Z`. For a
//! curved profile the maximum is taken over the profile sampled at the grid's points, which errs
//! by at most the cam's drop over half a grid step (below 2 µm for a truck tyre at δ = 1 mm).
//! The flat road before and after the bump holds the cam at `Z = 0`.
//!
//! A wheel following the effective road stays on its crests while `v² <= g/κ`; `κ`, the largest
//! crest curvature of `w`, is measured over a [`CURVATURE_BASE`] stencil: the cam's own top has
//! unbounded curvature where it passes a corner of the profile, which a wheel of finite mass
//! does not resolve.
//!
//! References: A. J. C. Schmeitz, *A semi-empirical three-dimensional model of the pneumatic tyre
//! rolling over arbitrarily uneven road surfaces*, PhD thesis, TU Delft, 2004; H. B. Pacejka,
//! *Tire and Vehicle Dynamics*, 3rd ed., Butterworth-Heinemann, 2012, section 10.1.3;
//! docs/physics.md section 10.

use std::sync::Arc;

use super::error::ProfileError;
use super::lift::Surface;
use super::profile::Profile;

/// Grid spacing of the effective road, m (adjusted so that the bump's width is a whole number
/// of steps).
const GRID: f64 = 1e-3;
/// Length over which the crest curvature of the effective road is measured, m.
pub const CURVATURE_BASE: f64 = 0.01;

/// The tandem elliptical cam of one tyre (Schmeitz 2004): two cams of half-length `a_e`,
/// height `b_e` and exponent `c_e`, `l_s` apart.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cam {
    /// Cam half-length `a_e`, m; > 0.
    pub a_e: f64,
    /// Cam height `b_e`, m; > 0.
    pub b_e: f64,
    /// Cam exponent `c_e`; > 1 (2 is an ellipse).
    pub c_e: f64,
    /// Distance between the two cams `l_s`, m; >= 0 (0: one cam).
    pub l_s: f64,
}

impl Cam {
    /// A cam with every field unset (`NaN`): what validation rejects until each is given.
    pub const UNSET: Cam = Cam {
        a_e: f64::NAN,
        b_e: f64::NAN,
        c_e: f64::NAN,
        l_s: f64::NAN,
    };

    /// A rigid wheel of radius `radius` (m) as a cam: one circle, `a_e = b_e = R`, `c_e = 2`,
    /// `l_s = 0`, whose envelope `max_{|ξ| <= R} [h(s + ξ) + sqrt(R² - ξ²)] - R` is the wheel
    /// centre's rolling path (docs/physics.md section 2.4): how rolling contact envelops a
    /// rough road.
    pub fn circle(radius: f64) -> Cam {
        Cam {
            a_e: radius,
            b_e: radius,
            c_e: 2.0,
            l_s: 0.0,
        }
    }

    /// Checks every field against its range; the error names the field.
    pub fn validate(&self) -> Result<(), ProfileError> {
        let checks: [(&str, f64, bool, &str); 4] = [
            ("a_e", self.a_e, self.a_e > 0.0, "0 < a_e < inf"),
            ("b_e", self.b_e, self.b_e > 0.0, "0 < b_e < inf"),
            ("c_e", self.c_e, self.c_e > 1.0, "1 < c_e < inf"),
            ("l_s", self.l_s, self.l_s >= 0.0, "0 <= l_s < inf"),
        ];
        for (field, value, ok, range) in checks {
            if !(value.is_finite() && ok) {
                return Err(ProfileError::tyre(field, value, range));
            }
        }
        Ok(())
    }

    /// `z_e(x)`, m: the cam's height at `x` from its centre; 0 beyond `a_e`.
    ///
    /// ```
    /// let cam = speedbump::road::Cam { a_e: 0.6, b_e: 0.5, c_e: 2.0, l_s: 0.2 };
    /// // c_e = 2: an ellipse.
    /// assert!((cam.height(0.3) - 0.5 * (1.0f64 - 0.25).sqrt()).abs() < 1e-15);
    /// assert_eq!(cam.height(0.7), 0.0);
    /// ```
    pub fn height(&self, x: f64) -> f64 {
        let u = (x.abs() / self.a_e).min(1.0);
        self.b_e * (1.0 - u.powf(self.c_e)).max(0.0).powf(1.0 / self.c_e)
    }

    /// The point `x` of the cam whose slope is `-m` (`z_e'(x) = -m`): where a road line of slope
    /// `m` plus the cam peaks.
    fn point_of_slope(&self, m: f64) -> f64 {
        if m == 0.0 {
            return 0.0;
        }
        let c = self.c_e;
        let r = (m.abs() * self.a_e / self.b_e).powf(c / (c - 1.0));
        let x = self.a_e * (r / (1.0 + r)).powf(1.0 / c);
        x.copysign(m)
    }
}

/// The effective road of one (profile, cam) pair, tabulated.
#[derive(Debug, Clone)]
pub(super) struct EffectiveRoad {
    /// Position of the first node, m, and the grid spacing, m.
    x0: f64,
    step: f64,
    inv_step: f64,
    /// `w` at every node, the slope of its interpolant after each node, and `β` at every node.
    w: Vec<f64>,
    slope: Vec<f64>,
    beta: Vec<f64>,
    support: (f64, f64),
    crest_curvature: f64,
}

impl EffectiveRoad {
    /// The effective road of a valid `profile` under a valid `cam`, shared by every case that
    /// crosses this bump on this tyre. `Z` is evaluated exactly at the two cam centres of every
    /// node, `X ± l_s/2`, so that `w` at the nodes carries no interpolation of `Z`.
    pub(super) fn new(profile: &Profile, cam: Cam) -> Arc<Self> {
        let width = profile.width();
        let n = (width / GRID).ceil().max(1.0) as usize;
        let step = width / n as f64;
        let half = 0.5 * cam.l_s;
        let reach = ((cam.a_e + half) / step).ceil() as i64 + 2;
        let (j_lo, j_hi) = (-reach, n as i64 + reach);
        let x0 = j_lo as f64 * step;
        let count = (j_hi - j_lo + 1) as usize;
        let (front, rear) = match profile.vertices() {
            Some(vertices) => {
                let pieces = Pieces::new(&vertices, cam);
                let z = |x: f64| pieces.lift(cam, x);
                let at = |j: usize| x0 + j as f64 * step;
                (
                    (0..count).map(|j| z(at(j) + half)).collect(),
                    (0..count).map(|j| z(at(j) - half)).collect(),
                )
            }
            None => sampled_lifts(profile, cam, Nodes { x0, step, count }),
        };
        let w: Vec<f64> = front
            .iter()
            .zip(&rear)
            .map(|(f, r): (&f64, &f64)| 0.5 * (f + r))
            .collect();
        let beta = front
            .iter()
            .zip(&rear)
            .zip(central_slopes(&front, step))
            .map(|((f, r), d)| if half > 0.0 { (f - r) / cam.l_s } else { d })
            .collect();
        Self::tabulated(x0, step, w, beta)
    }

    /// A table of effective heights `w` at the nodes `x0 + k·step` (a difference of two
    /// effective roads, docs/physics.md section 14), zero outside its nonzero nodes. The
    /// effective slope `β` is taken as the table's own slope.
    pub(super) fn from_nodes(x0: f64, step: f64, w: Vec<f64>) -> Arc<Self> {
        let beta = central_slopes(&w, step);
        Self::tabulated(x0, step, w, beta)
    }

    /// The table of heights `w` and effective slopes `β` at the nodes `x0 + k·step`: the
    /// interpolant's slopes, the support (the nonzero nodes, a node either side) and the crest
    /// curvature.
    fn tabulated(x0: f64, step: f64, w: Vec<f64>, beta: Vec<f64>) -> Arc<Self> {
        // The slope of the interpolant itself on each interval, so that `w` and `w'` agree.
        let slope: Vec<f64> = w
            .windows(2)
            .map(|p| (p[1] - p[0]) / step)
            .chain(std::iter::once(0.0))
            .collect();
        let first = w.iter().position(|v| *v != 0.0).unwrap_or(0);
        let last = w.iter().rposition(|v| *v != 0.0).unwrap_or(0);
        let support = (
            x0 + first.saturating_sub(1) as f64 * step,
            x0 + (last + 1).min(w.len().saturating_sub(1)) as f64 * step,
        );
        let crest_curvature = crest_curvature(&w, &slope, step);
        Arc::new(Self {
            x0,
            step,
            inv_step: 1.0 / step,
            w,
            slope,
            beta,
            support,
            crest_curvature,
        })
    }

    /// `[s_start, s_end]`, m: the effective road is exactly 0 outside.
    pub(super) fn support(&self) -> (f64, f64) {
        self.support
    }

    /// `(w(s), w'(s))`, m and dimensionless: `w` interpolated linearly between the nodes, `w'`
    /// the slope of that interpolant (the right derivative at a node).
    #[inline(always)]
    pub(super) fn eval(&self, s: f64) -> (f64, f64) {
        if s < self.support.0 || s >= self.support.1 {
            return (0.0, 0.0);
        }
        // Inside the support `u >= 0`, so truncation is the floor.
        let u = (s - self.x0) * self.inv_step;
        let j = (u as usize).min(self.w.len() - 2);
        let f = u - j as f64;
        (self.w[j] + f * (self.w[j + 1] - self.w[j]), self.slope[j])
    }

    /// `β(s) = (Z(s + l_s/2) - Z(s - l_s/2))/l_s`, the slope of the line through the two cam
    /// centres (the slope of `Z` itself when `l_s = 0`).
    pub(super) fn effective_slope(&self, s: f64) -> f64 {
        lerp(&self.beta, self.x0, self.step, s)
    }

    /// Largest curvature of a crest of `w`, 1/m (over a [`CURVATURE_BASE`] stencil).
    pub(super) fn crest_curvature(&self) -> f64 {
        self.crest_curvature
    }
}

/// The effective road `w` of a tyre over a surface `h(x)` (m, any sign: a rough road, with or
/// without a bump on it) at the `n` nodes `x0 + k·step`, as the flat road's table takes it over
/// a curved bump: `Z` evaluated at both cam centres `X ± l_s/2` of every node as
/// `max_{|m·step| <= a_e} [h(X ± l_s/2 + m·step) + z_e(m·step)] - b_e`, and
/// `w(X) = (Z(X + l_s/2) + Z(X - l_s/2))/2`. Two surfaces that agree within a cam's reach of a
/// node give the same `w` there, bit for bit (docs/physics.md section 14).
pub fn enveloped(h: &dyn Fn(f64) -> f64, x0: f64, step: f64, n: usize, cam: Cam) -> Vec<f64> {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has the one feature `enveloped_avx2` is compiled for.
            return unsafe { enveloped_avx2(h, x0, step, n, cam) };
        }
    }
    enveloped_any(h, x0, step, n, cam)
}

/// [`enveloped`] compiled for AVX2: the lift search's sums and maxima four lanes at a time,
/// the same operations in the same order, so the same bits.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn enveloped_avx2(h: &dyn Fn(f64) -> f64, x0: f64, step: f64, n: usize, cam: Cam) -> Vec<f64> {
    enveloped_any(h, x0, step, n, cam)
}

#[inline(always)]
fn enveloped_any(h: &dyn Fn(f64) -> f64, x0: f64, step: f64, n: usize, cam: Cam) -> Vec<f64> {
    let reach = (cam.a_e / step).floor() as usize;
    let zc: Vec<f64> = (0..=reach).map(|m| cam.height(m as f64 * step)).collect();
    let half = 0.5 * cam.l_s;
    let lift = |centre: f64| -> Vec<f64> {
        // Samples j = 0 .. n + 2·reach at centre - reach·step + j·step: node k's cam spans
        // samples k ..= k + 2·reach.
        let start = x0 + centre - reach as f64 * step;
        let samples: Vec<f64> = (0..n + 2 * reach)
            .map(|j| h(start + j as f64 * step))
            .collect();
        let surface = Surface::new(&samples, &zc);
        // A plain loop rather than an iterator chain, so that the search is inlined here and
        // compiled for the caller's target features.
        let mut out = Vec::with_capacity(n);
        for k in 0..n {
            let top = surface.lift((k + reach) as i64, k, k + 2 * reach, f64::NEG_INFINITY);
            out.push(top - cam.b_e);
        }
        out
    };
    let (front, rear) = (lift(half), lift(-half));
    front
        .iter()
        .zip(&rear)
        .map(|(f, r)| 0.5 * (f + r))
        .collect()
}

/// The cam positions `x0 + k·step`, `k = 0 .. count`.
#[derive(Debug, Clone, Copy)]
struct Nodes {
    x0: f64,
    step: f64,
    count: usize,
}

/// `Z` at both cam centres `X ± l_s/2` of every node `X` over a curved profile, `(front,
/// rear)`, with the cam's heights at whole steps from its centre tabulated once for both.
fn sampled_lifts(profile: &Profile, cam: Cam, nodes: Nodes) -> (Vec<f64>, Vec<f64>) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has the one feature `sampled_lifts_avx2` is compiled for.
            return unsafe { sampled_lifts_avx2(profile, cam, nodes) };
        }
    }
    sampled_lifts_any(profile, cam, nodes)
}

/// [`sampled_lifts`] compiled for AVX2, as [`enveloped_avx2`].
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn sampled_lifts_avx2(profile: &Profile, cam: Cam, nodes: Nodes) -> (Vec<f64>, Vec<f64>) {
    sampled_lifts_any(profile, cam, nodes)
}

#[inline(always)]
fn sampled_lifts_any(profile: &Profile, cam: Cam, nodes: Nodes) -> (Vec<f64>, Vec<f64>) {
    let reach = (cam.a_e / nodes.step).floor() as usize;
    let zc: Vec<f64> = (0..=reach)
        .map(|m| cam.height(m as f64 * nodes.step))
        .collect();
    let half = 0.5 * cam.l_s;
    let centre = |x0: f64| sampled_lift(profile, cam, &zc, Nodes { x0, ..nodes });
    (centre(nodes.x0 + half), centre(nodes.x0 - half))
}

/// `Z` at the cam positions `nodes` over a curved profile sampled at the points
/// `x0 + i·step` that lie on the bump (so that every cam offset is a whole number of steps).
///
/// `zc` holds the cam's heights at offsets `0 ..= ⌊a_e/step⌋` steps from its centre.
#[inline(always)]
fn sampled_lift(profile: &Profile, cam: Cam, zc: &[f64], nodes: Nodes) -> Vec<f64> {
    let Nodes { x0, step, count } = nodes;
    let width = profile.width();
    // Road samples i_lo..=i_hi: the points x0 + i·step with 0 <= x <= width.
    let i_lo = (-x0 / step).ceil().max(0.0) as usize;
    let i_hi = ((width - x0) / step).floor().max(0.0) as usize;
    let h: Vec<f64> = (i_lo..=i_hi)
        .map(|i| profile.h(x0 + i as f64 * step))
        .collect();
    let reach = zc.len() - 1;
    let surface = Surface::new(&h, zc);
    // A plain loop rather than an iterator chain, as in `enveloped_any`.
    let mut out = Vec::with_capacity(count);
    for k in 0..count {
        let x = x0 + k as f64 * step;
        // The flat road under the cam's top, before or after the bump.
        let mut best = if x <= 0.0 || x >= width { cam.b_e } else { 0.0 };
        let (lo, hi) = (k.saturating_sub(reach).max(i_lo), (k + reach).min(i_hi));
        if !h.is_empty() && lo <= hi {
            let centre = k as i64 - i_lo as i64;
            best = surface.lift(centre, lo - i_lo, hi - i_lo, best);
        }
        out.push((best - cam.b_e).max(0.0));
    }
    out
}

/// The straight pieces of a piecewise-linear profile, each with the cam point that peaks on it.
struct Pieces {
    /// `(s_a, h_a, s_b, m, x*)`: the piece from `(s_a, h_a)` to `s_b`, its slope `m`, and the
    /// cam offset `x*` with `z_e'(x*) = -m`.
    pieces: Vec<(f64, f64, f64, f64, f64)>,
    width: f64,
}

impl Pieces {
    fn new(vertices: &[(f64, f64)], cam: Cam) -> Self {
        let pieces = vertices
            .windows(2)
            .map(|p| {
                let ((sa, ha), (sb, hb)) = (p[0], p[1]);
                let m = (hb - ha) / (sb - sa);
                (sa, ha, sb, m, cam.point_of_slope(m))
            })
            .collect();
        Self {
            pieces,
            width: vertices.last().map_or(0.0, |v| v.0),
        }
    }

    /// `Z(X)`, exactly: on each piece within reach the line plus the concave cam peaks at the
    /// cam point `x*`, clamped to the piece.
    fn lift(&self, cam: Cam, x: f64) -> f64 {
        let mut best = if x <= 0.0 || x >= self.width {
            cam.b_e
        } else {
            0.0
        };
        for &(sa, ha, sb, m, peak) in &self.pieces {
            let lo = sa.max(x - cam.a_e);
            let hi = sb.min(x + cam.a_e);
            if lo > hi {
                continue;
            }
            let xi = (x + peak).clamp(lo, hi);
            best = best.max(ha + m * (xi - sa) + cam.height(xi - x));
        }
        (best - cam.b_e).max(0.0)
    }
}

/// Linear interpolation of nodes `v[k]` at `x0 + k·step`; 0 outside.
fn lerp(v: &[f64], x0: f64, step: f64, x: f64) -> f64 {
    let u = (x - x0) / step;
    if u < 0.0 || u >= (v.len() - 1) as f64 {
        return 0.0;
    }
    let k = u.floor() as usize;
    v[k] + (u - k as f64) * (v[k + 1] - v[k])
}

/// Central differences, one-sided at the ends.
fn central_slopes(w: &[f64], step: f64) -> Vec<f64> {
    let n = w.len();
    (0..n)
        .map(|j| {
            let (a, b) = (j.saturating_sub(1), (j + 1).min(n - 1));
            (w[b] - w[a]) / ((b - a) as f64 * step)
        })
        .collect()
}

/// Largest `-w''/(1 + w'²)^(3/2)` where `w'' < 0`, with `w''` the second difference over
/// [`CURVATURE_BASE`].
fn crest_curvature(w: &[f64], slope: &[f64], step: f64) -> f64 {
    let s = ((0.5 * CURVATURE_BASE / step).round() as usize).max(1);
    let base = s as f64 * step;
    (s..w.len().saturating_sub(s))
        .map(|j| {
            let second = (w[j + s] - 2.0 * w[j] + w[j - s]) / (base * base);
            -second / (1.0 + slope[j] * slope[j]).powf(1.5)
        })
        .fold(0.0, f64::max)
}
