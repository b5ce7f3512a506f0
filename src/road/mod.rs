//! The road input: bump profiles, how a tyre follows them, and the critical (jump) speed.
//!
//! A [`Profile`] is a height `h(s) >= 0` over `0 <= s <= B`, zero outside (`s` in m from the
//! bump's leading edge). The axle is driven by the path `p(s)` its tyre follows
//! ([`RoadPath`]): under [`Contact::Point`] `p = h`; under [`Contact::Rolling`] a rigid wheel of
//! radius `R` rolls over the profile and its centre follows the rolling path
//! `p(s) = max_{|ξ| <= R} [h(s + ξ) + sqrt(R² - ξ²)] - R`, which starts before the bump and
//! rounds every convex corner to radius `R`. The road inputs at speed `v` are
//! `u_i(t) = p(v·t - x_i)`, `u̇_i(t) = v·p'(v·t - x_i)`. A wheel stays on a convex crest of
//! curvature `κ` only while `v² <= g/κ`, so the critical speed is `v_c = sqrt(g/κ)` with `κ`
//! the largest crest curvature of `p`: `v_c = sqrt(g·r)` on the arc of radius
//! `r = (A² + B²/4)/(2A)` under point contact, `sqrt(g·(r + R))` rolling, and 0 at a corner
//! under point contact.
//!
//! References: the seed study, "Reasonable position of speed bump before truck scale based on
//! triaxial truck vibration characteristics", J. Intelligent & Fuzzy Systems, 2018,
//! doi 10.3233/JIFS-169402; JT/T 713-2008 (type B hump: A = 0.05 m, B = 0.38 m).

mod cam;
mod contact;
mod cosine;
mod critical;
mod error;
pub mod iso8608;
mod lift;
mod polygon;
mod profile;

pub use cam::{CURVATURE_BASE, Cam, enveloped};
pub use contact::Contact;
pub use critical::{critical_contour, critical_contour_on_grid, critical_height};
pub use error::ProfileError;
use profile::ArcSurface;
pub use profile::{Profile, Shape};

use cam::EffectiveRoad;
use contact::ArcEnvelope;
use cosine::CosineRollingPath;
use polygon::PolygonEnvelope;

/// The path the wheel centre (or, under [`Contact::Point`], the contact point) follows over a
/// bump: `p(s)` in m above the road and its slope `p'(s)`, for `s` in m from the bump's leading
/// edge.
///
/// Built once per (profile, contact); [`eval`](RoadPath::eval) is then cheap: closed form for
/// the arc and under point contact, a search over the few vertices within `R` for a
/// piecewise-linear bump, and a few safeguarded Newton steps for the rolling cosine.
///
/// ```
/// use speedbump::road::{Contact, Profile, RoadPath};
/// let type_b = Profile::Arc { height: 0.05, width: 0.38 };
/// let path = RoadPath::new(type_b, Contact::Rolling { radius: 0.53 })?;
/// let (start, end) = path.support();
/// assert!(start < 0.0 && end > 0.38);
/// // On top of the hump the wheel centre is lifted by the full height.
/// assert!((path.eval(0.19).0 - 0.05).abs() < 1e-15);
/// # Ok::<(), speedbump::road::ProfileError>(())
/// ```
#[derive(Debug, Clone)]
pub struct RoadPath {
    profile: Profile,
    contact: Contact,
    follower: Follower,
}

/// What [`RoadPath::eval`] evaluates, prepared for the (profile, contact) pair.
#[derive(Debug, Clone)]
enum Follower {
    /// Point contact: the profile itself.
    Surface,
    /// Point contact on an arc, its constant terms worked out once.
    SurfaceArc(ArcSurface),
    Arc(ArcEnvelope),
    Cosine(CosineRollingPath),
    Polygon(PolygonEnvelope),
    /// The flexible tyre's effective road, shared by every path over this bump on this tyre.
    Effective(std::sync::Arc<EffectiveRoad>),
}

/// Work along a path that takes the path's evaluation `s ↦ (p(s), p'(s))` as a parameter
/// ([`RoadPath::with_eval`]).
pub trait AlongPath {
    type Output;
    fn run<F: Fn(f64) -> (f64, f64)>(self, eval: F) -> Self::Output;
}

impl RoadPath {
    /// Validates `profile` and `contact` (a rolling radius must be finite and > 0, m) and
    /// prepares the path.
    pub fn new(profile: Profile, contact: Contact) -> Result<RoadPath, ProfileError> {
        profile.validate()?;
        contact.validate()?;
        let follower = match contact {
            Contact::Point => match profile {
                Profile::Arc { height, width } => {
                    Follower::SurfaceArc(ArcSurface::new(height, width))
                }
                _ => Follower::Surface,
            },
            Contact::Rolling { radius } => rolling_follower(&profile, radius),
            Contact::Envelope { cam } => Follower::Effective(EffectiveRoad::new(&profile, cam)),
        };
        Ok(RoadPath {
            profile,
            contact,
            follower,
        })
    }

    /// A path tabulated at the nodes `x0 + k·step` (m), interpolated linearly and zero outside
    /// its nonzero nodes: the bump's own part of an effective road over a rough road
    /// (docs/physics.md section 14). `profile` and `contact` say what it stands for.
    pub fn from_nodes(
        profile: Profile,
        contact: Contact,
        x0: f64,
        step: f64,
        w: Vec<f64>,
    ) -> RoadPath {
        RoadPath {
            profile,
            contact,
            follower: Follower::Effective(EffectiveRoad::from_nodes(x0, step, w)),
        }
    }

    /// The bump profile.
    pub fn profile(&self) -> &Profile {
        &self.profile
    }

    /// The contact model.
    pub fn contact(&self) -> Contact {
        self.contact
    }

    /// `(p(s), p'(s))`: the path height in m and its slope, at `s` m from the bump's leading
    /// edge: exactly at `s` for point and rolling contact, by the shared table for envelope
    /// contact. At a kink `p'` is the right derivative.
    ///
    /// The arc under point contact and the effective road are evaluated in the caller's code
    /// (so that a stepping loop compiled for a processor's vector units evaluates them with
    /// it); the other paths are a call.
    #[inline(always)]
    pub fn eval(&self, s: f64) -> (f64, f64) {
        match &self.follower {
            Follower::SurfaceArc(arc) => arc.h_dh(s),
            Follower::Effective(road) => road.eval(s),
            _ => self.eval_other(s),
        }
    }

    /// Runs `along` with this path's evaluation, [`RoadPath::eval`] as a closure of the path's
    /// own kind: a loop over many positions then picks the kind once, not at every position.
    #[inline(always)]
    pub fn with_eval<L: AlongPath>(&self, along: L) -> L::Output {
        match &self.follower {
            Follower::SurfaceArc(arc) => along.run(|s| arc.h_dh(s)),
            Follower::Effective(road) => along.run(|s| road.eval(s)),
            _ => along.run(|s| self.eval_other(s)),
        }
    }

    /// [`RoadPath::eval`] of the paths it does not evaluate itself.
    #[inline(never)]
    fn eval_other(&self, s: f64) -> (f64, f64) {
        match &self.follower {
            Follower::Surface => self.profile.h_dh(s),
            Follower::SurfaceArc(arc) => arc.h_dh(s),
            Follower::Arc(arc) => arc.eval(s),
            Follower::Cosine(cosine) => cosine.eval(s),
            Follower::Polygon(polygon) => polygon.eval(s),
            Follower::Effective(road) => road.eval(s),
        }
    }

    /// The effective slope at `s`, dimensionless: under [`Contact::Envelope`] the slope of the
    /// line through the two cam centres, `β = (Z(s + l_s/2) - Z(s - l_s/2))/l_s`
    /// (docs/physics.md section 10), which the pitch-plane model reports but does not use;
    /// otherwise the path's own slope `p'(s)`.
    pub fn effective_slope(&self, s: f64) -> f64 {
        match &self.follower {
            Follower::Effective(road) => road.effective_slope(s),
            _ => self.eval(s).1,
        }
    }

    /// Whether another path is the same road for the stepping: the same follower of the same
    /// table (paths of axles whose tyres are alike share one).
    pub fn shares_table(&self, other: &RoadPath) -> bool {
        match (&self.follower, &other.follower) {
            (Follower::Effective(a), Follower::Effective(b)) => std::sync::Arc::ptr_eq(a, b),
            _ => false,
        }
    }

    /// `[s_start, s_end]`, m: `p` is exactly 0 outside. `[0, B]` under point contact; rolling,
    /// where the wheel first and last touches the bump: before 0 and after `B`, except on a
    /// cosine gentle enough for the wheel to follow its feet (`2π²A/B² <= 1/R`), where it is
    /// `[0, B]`.
    pub fn support(&self) -> (f64, f64) {
        match &self.follower {
            Follower::Surface | Follower::SurfaceArc(_) => (0.0, self.profile.width()),
            Follower::Arc(arc) => arc.support(),
            Follower::Cosine(cosine) => cosine.support(),
            Follower::Polygon(polygon) => polygon.support(),
            Follower::Effective(road) => road.support(),
        }
    }

    /// Largest curvature of a convex crest of `p`, 1/m: `κ` of the profile's crest under point
    /// contact (`1/r`, `2π²A/B²`, or `∞` at a corner); rolling, the offset curve's
    /// `κ/(1 + R·κ)`, which is `1/(r + R)` on the arc and `1/R` at a corner.
    ///
    /// ```
    /// use speedbump::road::{Contact, Profile, RoadPath};
    /// let cosine = Profile::Cosine { height: 0.05, width: 0.38 };
    /// let path = RoadPath::new(cosine, Contact::Point)?;
    /// let kappa = 2.0 * std::f64::consts::PI.powi(2) * 0.05 / 0.38_f64.powi(2);
    /// assert!((path.crest_curvature() - kappa).abs() < 1e-12);
    /// # Ok::<(), speedbump::road::ProfileError>(())
    /// ```
    pub fn crest_curvature(&self) -> f64 {
        let kappa = self.profile.crest_curvature();
        match (self.contact, &self.follower) {
            (_, Follower::Effective(road)) => road.crest_curvature(),
            // 1/(1/κ + R) rather than κ/(1 + Rκ), so that a corner (κ = ∞) gives 1/R.
            (Contact::Rolling { radius }, _) => 1.0 / (1.0 / kappa + radius),
            _ => kappa,
        }
    }

    /// `v_c = sqrt(g/κ)`, m/s, with `κ` the [crest curvature](RoadPath::crest_curvature) and
    /// `g` = [`crate::G`]; 0 when `κ` is infinite (point contact over a corner).
    ///
    /// ```
    /// use speedbump::road::{Contact, Profile, RoadPath};
    /// // JT/T 713-2008 type B: r = 0.386 m, v_c = sqrt(g·r) = 7.0 km/h (the seed study).
    /// let type_b = Profile::Arc { height: 0.05, width: 0.38 };
    /// let v_c = RoadPath::new(type_b, Contact::Point)?.critical_speed();
    /// assert!((v_c * 3.6 - 7.0).abs() < 0.007);
    /// # Ok::<(), speedbump::road::ProfileError>(())
    /// ```
    pub fn critical_speed(&self) -> f64 {
        let kappa = self.crest_curvature();
        if kappa.is_infinite() {
            0.0
        } else {
            (crate::G / kappa).sqrt()
        }
    }
}

fn rolling_follower(profile: &Profile, radius: f64) -> Follower {
    match *profile {
        Profile::Arc { height, width } => Follower::Arc(ArcEnvelope::new(height, width, radius)),
        Profile::Cosine { height, width } => {
            Follower::Cosine(CosineRollingPath::new(height, width, radius))
        }
        Profile::Trapezoid { .. } | Profile::Polyline { .. } => {
            let vertices = profile.vertices().unwrap_or_default();
            Follower::Polygon(PolygonEnvelope::new(vertices, radius))
        }
    }
}
