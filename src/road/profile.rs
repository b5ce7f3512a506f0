//! Bump profiles: the height `h(s) >= 0` of a bump over `0 <= s <= width`, zero outside.
//!
//! - arc: `h(s) = sqrt(r² - (s - B/2)²) - (r - A)`, `r = (A² + B²/4)/(2A)`;
//! - cosine: `h(s) = (A/2)(1 - cos(2πs/B))`;
//! - trapezoid: linear ramps of length `ramp` up to and down from a plateau at `A`;
//! - polyline: linear interpolation between measured points.
//!
//! References: the seed study, JIFS 2018, doi 10.3233/JIFS-169402 (the arc hump); JT/T 713-2008
//! (type B: A = 0.05 m, B = 0.38 m).

use std::f64::consts::PI;

use super::error::ProfileError;
use super::polygon;

/// A bump's height over `0 <= s <= width` (m), zero outside.
///
/// `s` is the distance along the road from the bump's leading edge, m. All fields are lengths
/// in metres. Evaluation ([`h`](Profile::h), [`dh`](Profile::dh), …) is meaningful only for a
/// profile that passes [`validate`](Profile::validate).
#[derive(Debug, Clone, PartialEq)]
pub enum Profile {
    /// The seed study's rubber hump: a circular arc of height `A` over the chord (width) `B`,
    /// radius `r = (A² + B²/4)/(2A)`. Valid range: `0 < height <= width/2`, `0 < width`.
    Arc {
        /// `A`, m.
        height: f64,
        /// `B`, m.
        width: f64,
    },
    /// `h(s) = (A/2)(1 - cos(2πs/B))`: smooth everywhere, zero slope at both ends.
    /// Valid range: `0 < height`, `0 < width`.
    Cosine {
        /// `A`, m.
        height: f64,
        /// `B`, m.
        width: f64,
    },
    /// Flat-top: a linear ramp up over `ramp`, a plateau at `height`, a linear ramp down over
    /// `ramp`. Valid range: `0 < height`, `0 < width`, `0 < ramp <= width/2` (`ramp = width/2`
    /// is a triangle).
    Trapezoid {
        /// `A`, m.
        height: f64,
        /// `B`, m.
        width: f64,
        /// Length of each ramp, m.
        ramp: f64,
    },
    /// A measured bump: points `(s, h)` in metres, linearly interpolated. At least 3 points,
    /// `s` strictly increasing, `h >= 0`, `h = 0` at the first and last point, some `h > 0`.
    /// `s` is shifted so that the first point is at `s = 0`.
    Polyline {
        /// `(s, h)` pairs, m.
        points: Vec<(f64, f64)>,
    },
}

/// The profiles built from dimensions, named as a study file names them. A polyline has no
/// dimensions: its points are its shape.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    Arc,
    Cosine,
    Trapezoid,
}

impl Shape {
    /// `"arc"`, `"cosine"` or `"trapezoid"`.
    pub fn name(&self) -> &'static str {
        match self {
            Shape::Arc => "arc",
            Shape::Cosine => "cosine",
            Shape::Trapezoid => "trapezoid",
        }
    }

    /// Its dimensions, in the order [`Shape::profile`] takes them: `height`, `width`, and
    /// `ramp` for a trapezoid.
    pub fn dimensions(&self) -> &'static [&'static str] {
        match self {
            Shape::Arc | Shape::Cosine => &["height", "width"],
            Shape::Trapezoid => &["height", "width", "ramp"],
        }
    }

    /// The profile of this shape with `values` (m) of its [`dimensions`](Shape::dimensions),
    /// in order. The one place a profile is built from numbers; it is not validated here.
    ///
    /// ```
    /// use speedbump::road::{Profile, Shape};
    /// let p = Shape::Arc.profile(&[0.05, 0.38]);
    /// assert_eq!(p, Profile::Arc { height: 0.05, width: 0.38 });
    /// ```
    ///
    /// # Panics
    /// If `values` does not hold one value per dimension.
    pub fn profile(&self, values: &[f64]) -> Profile {
        assert_eq!(
            values.len(),
            self.dimensions().len(),
            "one value per dimension of a {} bump",
            self.name()
        );
        let (height, width) = (values[0], values[1]);
        match self {
            Shape::Arc => Profile::Arc { height, width },
            Shape::Cosine => Profile::Cosine { height, width },
            Shape::Trapezoid => Profile::Trapezoid {
                height,
                width,
                ramp: values[2],
            },
        }
    }
}

impl Profile {
    /// The shape of a profile built from dimensions; `None` for a polyline.
    pub fn shape(&self) -> Option<Shape> {
        match self {
            Profile::Arc { .. } => Some(Shape::Arc),
            Profile::Cosine { .. } => Some(Shape::Cosine),
            Profile::Trapezoid { .. } => Some(Shape::Trapezoid),
            Profile::Polyline { .. } => None,
        }
    }

    /// Its dimensions by name, in its shape's order (m); none for a polyline.
    pub fn dimensions(&self) -> Vec<(&'static str, f64)> {
        match self {
            Profile::Arc { height, width } | Profile::Cosine { height, width } => {
                vec![("height", *height), ("width", *width)]
            }
            Profile::Trapezoid {
                height,
                width,
                ramp,
            } => vec![("height", *height), ("width", *width), ("ramp", *ramp)],
            Profile::Polyline { .. } => Vec::new(),
        }
    }

    /// The same shape with the named dimensions set (m) and the others kept: how a sweep, a
    /// sensitivity step or a design map rebuilds a bump. `None` if the profile has no dimension
    /// of one of the names (a polyline has none); the result is not validated.
    ///
    /// ```
    /// use speedbump::road::Profile;
    /// let flat_top = Profile::Trapezoid { height: 0.05, width: 0.6, ramp: 0.1 };
    /// let taller = flat_top.with_dimensions(&[("height", 0.07)]).unwrap();
    /// assert_eq!(taller, Profile::Trapezoid { height: 0.07, width: 0.6, ramp: 0.1 });
    /// assert!(Profile::Arc { height: 0.05, width: 0.38 }.with_dimensions(&[("ramp", 0.1)]).is_none());
    /// ```
    pub fn with_dimensions(&self, values: &[(&str, f64)]) -> Option<Profile> {
        let shape = self.shape()?;
        let mut dims: Vec<(&str, f64)> = self.dimensions();
        for (name, value) in values {
            let slot = dims.iter_mut().find(|(n, _)| n == name)?;
            slot.1 = *value;
        }
        let values: Vec<f64> = dims.iter().map(|d| d.1).collect();
        Some(shape.profile(&values))
    }
}

impl Profile {
    /// Checks every field is finite and in its range (see each variant); the error names the
    /// first offending field, its value and the valid range.
    ///
    /// ```
    /// use speedbump::road::Profile;
    /// let err = Profile::Arc { height: 0.3, width: 0.38 }.validate().unwrap_err();
    /// assert_eq!(
    ///     err.to_string(),
    ///     "bump height = 0.3 m is out of range: 0 < height <= width/2 = 0.19 m"
    /// );
    /// ```
    pub fn validate(&self) -> Result<(), ProfileError> {
        match self {
            Profile::Arc { height, width } => {
                positive("width", *width)?;
                at_most_half_width("height", *height, *width)
            }
            Profile::Cosine { height, width } => {
                positive("width", *width)?;
                positive("height", *height)
            }
            Profile::Trapezoid {
                height,
                width,
                ramp,
            } => {
                positive("width", *width)?;
                positive("height", *height)?;
                at_most_half_width("ramp", *ramp, *width)
            }
            Profile::Polyline { points } => validate_points(points),
        }
    }

    /// `"arc"`, `"cosine"`, `"trapezoid"` or `"polyline"`: the name a study file uses.
    pub fn kind(&self) -> &'static str {
        match self {
            Profile::Arc { .. } => "arc",
            Profile::Cosine { .. } => "cosine",
            Profile::Trapezoid { .. } => "trapezoid",
            Profile::Polyline { .. } => "polyline",
        }
    }

    /// Maximum height `A`, m (for a polyline, its highest point).
    pub fn height(&self) -> f64 {
        match self {
            Profile::Arc { height, .. }
            | Profile::Cosine { height, .. }
            | Profile::Trapezoid { height, .. } => *height,
            Profile::Polyline { points } => points.iter().map(|p| p.1).fold(0.0, f64::max),
        }
    }

    /// Base length `B`, m (for a polyline, last `s` minus first `s`).
    pub fn width(&self) -> f64 {
        match self {
            Profile::Arc { width, .. }
            | Profile::Cosine { width, .. }
            | Profile::Trapezoid { width, .. } => *width,
            Profile::Polyline { points } => match (points.first(), points.last()) {
                (Some(first), Some(last)) => last.0 - first.0,
                _ => 0.0,
            },
        }
    }

    /// Height `h(s)` in m at `s` m from the leading edge; `0` outside `[0, width]`.
    ///
    /// ```
    /// use speedbump::road::Profile;
    /// let type_b = Profile::Arc { height: 0.05, width: 0.38 };
    /// assert!((type_b.h(0.19) - 0.05).abs() < 1e-15);
    /// assert_eq!(type_b.h(-0.1), 0.0);
    /// ```
    pub fn h(&self, s: f64) -> f64 {
        match self {
            Profile::Arc { height, width } => arc_h(*height, *width, s),
            Profile::Cosine { height, width } => cosine_h(*height, *width, s),
            Profile::Trapezoid {
                height,
                width,
                ramp,
            } => trapezoid_h(*height, *width, *ramp, s),
            Profile::Polyline { points } => polygon::height_at(points, s + first_s(points)),
        }
    }

    /// Slope `dh/ds` (dimensionless) at `s` m. At a corner it is the right derivative, so a
    /// wheel moving forwards sees the slope it is about to climb. Outside the bump it is 0.
    /// A semicircular arc (`height = width/2`) has a vertical tangent at `s = 0`: `+∞` there.
    pub fn dh(&self, s: f64) -> f64 {
        match self {
            Profile::Arc { height, width } => arc_dh(*height, *width, s),
            Profile::Cosine { height, width } => cosine_dh(*height, *width, s),
            Profile::Trapezoid {
                height,
                width,
                ramp,
            } => trapezoid_dh(*height, *width, *ramp, s),
            Profile::Polyline { points } => polygon::slope_at(points, s + first_s(points)),
        }
    }

    /// `(h(s), dh(s))` together: the same values as the two calls, computed once where they
    /// share work (the arc's radius and square root).
    pub fn h_dh(&self, s: f64) -> (f64, f64) {
        match self {
            Profile::Arc { height, width } => arc_h_dh(*height, *width, s),
            _ => (self.h(s), self.dh(s)),
        }
    }

    /// Largest curvature of a convex crest of `h`, 1/m: `1/r` for the arc, `2π²A/B²` for the
    /// cosine (at its top, where the slope is zero), `∞` for a piecewise-linear bump with a
    /// convex corner.
    pub(super) fn crest_curvature(&self) -> f64 {
        match self {
            Profile::Arc { height, width } => 1.0 / arc_radius(*height, *width),
            Profile::Cosine { height, width } => cosine_crest_curvature(*height, *width),
            Profile::Trapezoid { .. } | Profile::Polyline { .. } => {
                let vertices = self.vertices().unwrap_or_default();
                if polygon::has_convex_vertex(&vertices) {
                    f64::INFINITY
                } else {
                    0.0
                }
            }
        }
    }

    /// The vertices `(s, h)` of a piecewise-linear profile, starting at `s = 0`, without
    /// repeated `s` (the triangle's two top vertices coincide); `None` for a curved profile.
    pub(super) fn vertices(&self) -> Option<Vec<(f64, f64)>> {
        match self {
            Profile::Trapezoid {
                height,
                width,
                ramp,
            } => {
                let mut v = vec![(0.0, 0.0), (*ramp, *height)];
                if width - ramp > *ramp {
                    v.push((width - ramp, *height));
                }
                v.push((*width, 0.0));
                Some(v)
            }
            Profile::Polyline { points } => {
                let s0 = first_s(points);
                Some(points.iter().map(|&(s, h)| (s - s0, h)).collect())
            }
            Profile::Arc { .. } | Profile::Cosine { .. } => None,
        }
    }
}

/// Arc radius `r = (A² + B²/4)/(2A)`, m: the circle through both ends and the top.
pub(super) fn arc_radius(height: f64, width: f64) -> f64 {
    (height * height + width * width / 4.0) / (2.0 * height)
}

/// `2π²A/B²`, 1/m: `h''` at the cosine's top.
pub(super) fn cosine_crest_curvature(height: f64, width: f64) -> f64 {
    2.0 * PI * PI * height / (width * width)
}

fn first_s(points: &[(f64, f64)]) -> f64 {
    points.first().map_or(0.0, |p| p.0)
}

fn arc_h(height: f64, width: f64, s: f64) -> f64 {
    if !(0.0..=width).contains(&s) {
        return 0.0;
    }
    let r = arc_radius(height, width);
    let d = s - width / 2.0;
    let half = width / 2.0;
    // sqrt(r² - d²) - (r - A), rewritten with r² - (r - A)² = B²/4 so that it is exactly 0
    // at both ends and free of cancellation on a flat arc (r >> A).
    (half - d) * (half + d) / ((r * r - d * d).max(0.0).sqrt() + (r - height))
}

fn arc_dh(height: f64, width: f64, s: f64) -> f64 {
    if !(0.0..width).contains(&s) {
        return 0.0;
    }
    let r = arc_radius(height, width);
    let d = s - width / 2.0;
    -d / (r * r - d * d).max(0.0).sqrt()
}

/// `(arc_h, arc_dh)` with their common terms computed once, in the same operations.
fn arc_h_dh(height: f64, width: f64, s: f64) -> (f64, f64) {
    ArcSurface::new(height, width).h_dh(s)
}

/// An arc profile under point contact with the terms that do not depend on `s` worked out
/// once, for the stepping loops: [`ArcSurface::h_dh`] does the operations of `arc_h` and
/// `arc_dh` that depend on `s`, so it gives the same bits, without the radius's division.
#[derive(Debug, Clone, Copy)]
pub(super) struct ArcSurface {
    height: f64,
    width: f64,
    half: f64,
    r: f64,
    r2: f64,
}

impl ArcSurface {
    pub(super) fn new(height: f64, width: f64) -> Self {
        let r = arc_radius(height, width);
        Self {
            height,
            width,
            half: width / 2.0,
            r,
            r2: r * r,
        }
    }

    /// `(h(s), dh(s))` of the arc, as `Profile::h_dh` gives them.
    #[inline(always)]
    pub(super) fn h_dh(&self, s: f64) -> (f64, f64) {
        if !(0.0..=self.width).contains(&s) {
            return (0.0, 0.0);
        }
        let d = s - self.half;
        let root = (self.r2 - d * d).max(0.0).sqrt();
        let h = (self.half - d) * (self.half + d) / (root + (self.r - self.height));
        // The slope is the right derivative: 0 at the far end, like `arc_dh`.
        let dh = if s < self.width { -d / root } else { 0.0 };
        (h, dh)
    }
}

fn cosine_h(height: f64, width: f64, s: f64) -> f64 {
    if !(0.0..=width).contains(&s) {
        return 0.0;
    }
    // (A/2)(1 - cos 2θ) = A sin²θ: no cancellation near the feet.
    height * (PI * s / width).sin().powi(2)
}

fn cosine_dh(height: f64, width: f64, s: f64) -> f64 {
    if !(0.0..=width).contains(&s) {
        return 0.0;
    }
    PI * height / width * (2.0 * PI * s / width).sin()
}

fn trapezoid_h(height: f64, width: f64, ramp: f64, s: f64) -> f64 {
    if !(0.0..=width).contains(&s) {
        return 0.0;
    }
    height * (s / ramp).min((width - s) / ramp).min(1.0)
}

fn trapezoid_dh(height: f64, width: f64, ramp: f64, s: f64) -> f64 {
    let rate = height / ramp;
    if !(0.0..width).contains(&s) {
        0.0
    } else if s < ramp {
        rate
    } else if s < width - ramp {
        0.0
    } else {
        -rate
    }
}

fn positive(field: &str, value: f64) -> Result<(), ProfileError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ProfileError::bump(
            field,
            value,
            format!("0 < {field} < inf"),
        ))
    }
}

fn at_most_half_width(field: &str, value: f64, width: f64) -> Result<(), ProfileError> {
    let half = width / 2.0;
    if value.is_finite() && value > 0.0 && value <= half {
        Ok(())
    } else {
        let range = format!("0 < {field} <= width/2 = {half} m");
        Err(ProfileError::bump(field, value, range))
    }
}

fn validate_points(points: &[(f64, f64)]) -> Result<(), ProfileError> {
    if points.len() < 3 {
        return Err(ProfileError::TooFewPoints {
            count: points.len(),
        });
    }
    for (i, &(s, h)) in points.iter().enumerate() {
        validate_point(points, i, s, h)?;
    }
    validate_ends(points)?;
    let top = points.iter().map(|p| p.1).fold(0.0, f64::max);
    if top > 0.0 {
        Ok(())
    } else {
        Err(ProfileError::bump("points", top, "max h > 0"))
    }
}

fn validate_point(points: &[(f64, f64)], i: usize, s: f64, h: f64) -> Result<(), ProfileError> {
    if !s.is_finite() {
        return Err(ProfileError::bump(format!("points[{i}].s"), s, "finite"));
    }
    if i > 0 {
        let previous = points[i - 1].0;
        if s <= previous {
            let range = format!("s > points[{}].s = {previous} m", i - 1);
            return Err(ProfileError::bump(format!("points[{i}].s"), s, range));
        }
    }
    if h.is_finite() && h >= 0.0 {
        Ok(())
    } else {
        Err(ProfileError::bump(
            format!("points[{i}].h"),
            h,
            "0 <= h < inf",
        ))
    }
}

fn validate_ends(points: &[(f64, f64)]) -> Result<(), ProfileError> {
    let last = points.len() - 1;
    for i in [0, last] {
        let h = points[i].1;
        if h != 0.0 {
            let field = format!("points[{i}].h");
            return Err(ProfileError::bump(
                field,
                h,
                "h = 0 at the first and last point",
            ));
        }
    }
    Ok(())
}
