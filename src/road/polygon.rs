//! Piecewise-linear bumps (trapezoid, polyline): interpolation, and the exact path of a rigid
//! wheel of radius `R` rolling over them.
//!
//! With the ground as two half-lines at `h = 0`, the wheel-centre height over a straight piece
//! of slope `m` is `f(ξ) = h(s + ξ) + sqrt(R² - ξ²)`: a line plus a concave function, so on
//! each piece its maximum is either the stationary point `ξ = R·m/sqrt(1 + m²)` (the wheel
//! tangent to the segment, centre at `h_line(s) + R·sqrt(1 + m²)`) or an end of the piece (the
//! wheel resting on a vertex, centre at `h_k + sqrt(R² - (s - s_k)²)`). The window ends
//! `ξ = ±R` are never maxima, since `f' → ∓∞` there. The path `p(s)` is therefore exactly the
//! largest of these candidates; only vertices and segments within `R` of `s` can take part.
//!
//! References: the seed study, JIFS 2018, doi 10.3233/JIFS-169402 (rolling over a bump).

/// Index `k` of the segment with `s_k <= s < s_{k+1}`, if any.
fn segment_at(points: &[(f64, f64)], s: f64) -> Option<usize> {
    let above = points.partition_point(|p| p.0 <= s);
    (above > 0 && above < points.len()).then(|| above - 1)
}

/// Linear interpolation of `points` at `s` (in the points' own coordinates), m; 0 outside.
pub(super) fn height_at(points: &[(f64, f64)], s: f64) -> f64 {
    segment_at(points, s).map_or(0.0, |k| {
        let (s_a, h_a) = points[k];
        let (s_b, h_b) = points[k + 1];
        h_a + (h_b - h_a) * (s - s_a) / (s_b - s_a)
    })
}

/// Right-hand slope of the interpolation at `s`; 0 outside.
pub(super) fn slope_at(points: &[(f64, f64)], s: f64) -> f64 {
    segment_at(points, s).map_or(0.0, |k| slope(points[k], points[k + 1]))
}

fn slope(a: (f64, f64), b: (f64, f64)) -> f64 {
    (b.1 - a.1) / (b.0 - a.0)
}

/// Whether some interior vertex is a convex corner (the slope drops across it), which point
/// contact cannot follow at any speed.
pub(super) fn has_convex_vertex(points: &[(f64, f64)]) -> bool {
    points
        .windows(3)
        .any(|w| slope(w[1], w[2]) < slope(w[0], w[1]))
}

/// A straight piece of the profile, with what a wheel of radius `R` tangent to it needs.
#[derive(Debug, Clone, Copy)]
struct Segment {
    s_a: f64,
    s_b: f64,
    h_a: f64,
    slope: f64,
    /// `R·(sqrt(1 + m²) - 1)`: how much higher than the line the tangent wheel's centre is,
    /// minus `R`.
    rise: f64,
    /// `R·m/sqrt(1 + m²)`: how far ahead of the centre the tangent contact point is.
    shift: f64,
}

impl Segment {
    fn new(a: (f64, f64), b: (f64, f64), radius: f64) -> Self {
        let m = slope(a, b);
        let w = m.hypot(1.0);
        Segment {
            s_a: a.0,
            s_b: b.0,
            h_a: a.1,
            slope: m,
            rise: radius * m * m / (w + 1.0),
            shift: radius * m / w,
        }
    }

    /// `p` candidate with the wheel tangent to the line through the segment, as a function of
    /// the centre position `s` (valid or not).
    fn tangent_lift(&self, s: f64) -> f64 {
        self.h_a + self.slope * (s - self.s_a) + self.rise
    }

    /// Centre positions at which the tangent contact lies on the segment itself.
    fn valid_centres(&self) -> (f64, f64) {
        (self.s_a - self.shift, self.s_b - self.shift)
    }

    /// `(p, p')` with the wheel tangent to this segment at centre `s`, if the contact point
    /// lies on it.
    fn candidate(&self, s: f64) -> Option<(f64, f64)> {
        let contact = s + self.shift;
        (self.s_a..=self.s_b)
            .contains(&contact)
            .then(|| (self.tangent_lift(s), self.slope))
    }

    /// The open interval of centre positions where this candidate is valid and above ground.
    fn positive_interval(&self) -> Option<(f64, f64)> {
        let (lo, hi) = self.valid_centres();
        let (lo, hi) = if self.slope > 0.0 {
            (lo.max(self.zero_crossing()), hi)
        } else if self.slope < 0.0 {
            (lo, hi.min(self.zero_crossing()))
        } else if self.h_a > 0.0 {
            (lo, hi)
        } else {
            return None;
        };
        (lo < hi).then_some((lo, hi))
    }

    /// Centre position where the tangent line candidate crosses 0 (slope non-zero).
    fn zero_crossing(&self) -> f64 {
        self.s_a - (self.h_a + self.rise) / self.slope
    }
}

/// `(p, p')` with the wheel resting on vertex `(s_k, h_k)` at centre `s`, if within reach.
fn vertex_candidate(vertex: (f64, f64), radius: f64, s: f64) -> Option<(f64, f64)> {
    let d = s - vertex.0;
    if d.abs() >= radius {
        return None;
    }
    let root = ((radius - d) * (radius + d)).sqrt();
    // h_k + root - R, written to keep its precision when d << R.
    Some((vertex.1 - d * d / (radius + root), -d / root))
}

/// The open interval of centre positions where the vertex candidate is above ground.
fn vertex_positive_interval(vertex: (f64, f64), radius: f64) -> Option<(f64, f64)> {
    if vertex.1 <= 0.0 {
        return None;
    }
    // Solves h_k + sqrt(R² - d²) = R; a vertex at least R high is above ground wherever the
    // wheel reaches it.
    let h = vertex.1.min(radius);
    let half = (h * (2.0 * radius - h)).sqrt();
    Some((vertex.0 - half, vertex.0 + half))
}

/// Candidates closer than this are a tie, m: a few rounding errors of a height of order 1 m,
/// so that at a kink (e.g. where the wheel leaves the ground) rounding cannot pick the wrong
/// side's slope.
const TIE: f64 = 1e-15;

/// Larger of two `(p, p')` candidates; on a tie the larger slope, which is the right
/// derivative of their maximum.
fn higher(best: (f64, f64), other: (f64, f64)) -> (f64, f64) {
    let value = best.0.max(other.0);
    if other.0 > best.0 + TIE || (other.0 >= best.0 - TIE && other.1 > best.1) {
        (value, other.1)
    } else {
        (value, best.1)
    }
}

/// The exact rolling-wheel path over a piecewise-linear bump.
#[derive(Debug, Clone)]
pub(super) struct PolygonEnvelope {
    /// Wheel radius `R`, m.
    radius: f64,
    /// Vertices `(s, h)`, m, from `(0, 0)` to `(B, 0)`.
    vertices: Vec<(f64, f64)>,
    /// `segments[k]` joins `vertices[k]` and `vertices[k + 1]`.
    segments: Vec<Segment>,
    /// `[s_start, s_end]`, m: `p = 0` outside.
    support: (f64, f64),
}

impl PolygonEnvelope {
    /// `vertices` must come from a valid profile; `radius > 0`, m.
    pub(super) fn new(vertices: Vec<(f64, f64)>, radius: f64) -> Self {
        let segments: Vec<Segment> = vertices
            .windows(2)
            .map(|w| Segment::new(w[0], w[1], radius))
            .collect();
        let support = vertices
            .iter()
            .filter_map(|&v| vertex_positive_interval(v, radius))
            .chain(segments.iter().filter_map(Segment::positive_interval))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (a, b)| {
                (lo.min(a), hi.max(b))
            });
        PolygonEnvelope {
            radius,
            vertices,
            segments,
            support,
        }
    }

    /// `[s_start, s_end]`, m: where the wheel first and last touches the bump.
    pub(super) fn support(&self) -> (f64, f64) {
        self.support
    }

    /// `(p(s), p'(s))`, m and dimensionless; `p'` is the right derivative at a kink.
    pub(super) fn eval(&self, s: f64) -> (f64, f64) {
        let (start, end) = self.support;
        if s < start || s >= end {
            return (0.0, 0.0);
        }
        let r = self.radius;
        let first = self.vertices.partition_point(|v| v.0 <= s - r);
        let last = self.vertices.partition_point(|v| v.0 < s + r);
        // The bump is never below ground, so the ground wheel (0, 0) is a lower bound.
        let on_vertices = self.vertices[first..last]
            .iter()
            .filter_map(|&v| vertex_candidate(v, r, s));
        let segments = &self.segments[first.saturating_sub(1)..last.min(self.segments.len())];
        let on_segments = segments.iter().filter_map(|seg| seg.candidate(s));
        on_vertices.chain(on_segments).fold((0.0, 0.0), higher)
    }
}
