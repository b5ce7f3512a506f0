//! How the tyre follows the profile, and the closed-form rolling path over the arc.
//!
//! A rigid wheel of radius `R` rolling over the arc (circle of radius `r` about
//! `O = (B/2, -(r - A))`) keeps its centre at distance `r + R` from `O` while it touches the
//! arc, so `p(s) = max(0, sqrt((r + R)² - (s - B/2)²) - (r - A) - R)`, a crest of radius
//! `r + R`. The contact is always on the arc's surface, never on its corners with the ground:
//! it lies on the line of centres, at `r/(r + R)` of the way from `O` to the wheel centre, whose
//! height is at least `R` once the wheel is off the ground; so the contact height is at least
//! `-(r - A) + r·(R + r - A)/(r + R) = A·R/(r + R) > 0`, and the part of the circle above the
//! ground is exactly the arc.
//!
//! References: the seed study, JIFS 2018, doi 10.3233/JIFS-169402 (the arc hump).

use super::cam::Cam;
use super::error::ProfileError;
use super::profile::arc_radius;

/// How the tyre follows the profile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Contact {
    /// The seed study's assumption: the tyre touches the road at one point, `p(s) = h(s)`.
    Point,
    /// A rigid wheel of radius `radius` (m, `0 < radius < inf`) rolls over the profile; its
    /// centre follows `p(s) = max_{|ξ| <= R} [h(s + ξ) + sqrt(R² - ξ²)] - R`.
    Rolling {
        /// Loaded tyre radius `R`, m.
        radius: f64,
    },
    /// A flexible tyre: its centre follows the effective road of the tandem elliptical cam
    /// ([`Cam`]; docs/physics.md section 10).
    Envelope {
        /// The tyre's cam.
        cam: Cam,
    },
}

impl Contact {
    /// The name a study file uses: `point`, `rolling` or `envelope`.
    pub fn name(&self) -> &'static str {
        match self {
            Contact::Point => "point",
            Contact::Rolling { .. } => "rolling",
            Contact::Envelope { .. } => "envelope",
        }
    }

    /// Checks a rolling radius is finite and positive, and a cam's fields.
    pub(super) fn validate(&self) -> Result<(), ProfileError> {
        match *self {
            Contact::Point => Ok(()),
            Contact::Rolling { radius } if radius.is_finite() && radius > 0.0 => Ok(()),
            Contact::Rolling { radius } => {
                Err(ProfileError::tyre("radius", radius, "0 < radius < inf"))
            }
            Contact::Envelope { cam } => cam.validate(),
        }
    }
}

/// The rolling-wheel path over the arc, in closed form.
#[derive(Debug, Clone)]
pub(super) struct ArcEnvelope {
    /// `B/2`, m: the arc centre's position.
    middle: f64,
    /// `r + R`, m: the radius of the wheel centre's circle.
    reach: f64,
    /// `r + R - A`, m: the height of `R` above the arc centre.
    drop: f64,
    /// `sqrt((r + R)² - (r + R - A)²)`, m: half the support's length.
    half: f64,
}

impl ArcEnvelope {
    /// `height`, `width` of a valid arc and `radius > 0`, m.
    pub(super) fn new(height: f64, width: f64, radius: f64) -> Self {
        let reach = arc_radius(height, width) + radius;
        ArcEnvelope {
            middle: width / 2.0,
            reach,
            drop: reach - height,
            // (r + R)² - (r + R - A)² = A·(2(r + R) - A), without cancellation.
            half: (height * (2.0 * reach - height)).sqrt(),
        }
    }

    /// `[B/2 - half, B/2 + half]`, m: where the wheel first and last touches the arc.
    pub(super) fn support(&self) -> (f64, f64) {
        (self.middle - self.half, self.middle + self.half)
    }

    /// `(p(s), p'(s))`, m and dimensionless; `p'` is the right derivative at the support ends.
    pub(super) fn eval(&self, s: f64) -> (f64, f64) {
        let d = s - self.middle;
        if d < -self.half || d >= self.half {
            return (0.0, 0.0);
        }
        let root = ((self.reach - d) * (self.reach + d)).sqrt();
        // root - drop, rewritten as (half² - d²)/(root + drop): exactly 0 at the support ends.
        let p = (self.half - d) * (self.half + d) / (root + self.drop);
        (p.max(0.0), -d / root)
    }
}
