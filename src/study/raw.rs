//! Study and vehicle files exactly as written: deserialised, not yet interpreted. Units are SI
//! unless the key says otherwise (`speeds_kmh`). `studies/README.md` documents every key.

use std::collections::BTreeMap;

use serde::Deserialize;

pub use super::values::{RawRange, RawValues};
use crate::road::Shape;

/// A vehicle file (`studies/vehicles/*.toml`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawVehicle {
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// `[body]` of a rigid vehicle, or `[[body]]`, several named bodies (the first the root).
    pub body: RawBodies,
    /// Pins (fifth wheels) joining each body after the first to the body that carries it.
    #[serde(default)]
    pub pin: Vec<RawPin>,
    pub axle: Vec<RawAxle>,
    pub suspension: Vec<RawSuspension>,
    pub payload: RawPayload,
    /// The driver's seat, for ride comfort.
    pub seat: Option<RawSeat>,
}

/// `[seat]` of a vehicle file.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSeat {
    /// m behind the front axle.
    pub x: f64,
}

/// One `[body]` table, or an array `[[body]]` of named bodies.
#[derive(Debug, Clone)]
pub enum RawBodies {
    One(RawBody),
    Many(Vec<RawBody>),
}

/// Read by the form it is written in, so that an error inside a body names its key and line
/// (an untagged enum would only say that neither form matched).
impl<'de> Deserialize<'de> for RawBodies {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::value::{MapAccessDeserializer, SeqAccessDeserializer};
        struct Form;
        impl<'de> serde::de::Visitor<'de> for Form {
            type Value = RawBodies;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a `[body]` table or `[[body]]` tables")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                map: A,
            ) -> Result<RawBodies, A::Error> {
                RawBody::deserialize(MapAccessDeserializer::new(map)).map(RawBodies::One)
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                seq: A,
            ) -> Result<RawBodies, A::Error> {
                Vec::<RawBody>::deserialize(SeqAccessDeserializer::new(seq)).map(RawBodies::Many)
            }
        }
        d.deserialize_any(Form)
    }
}

/// `[[pin]]`: body `body` hangs at `x` (m behind the front axle) on body `on`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawPin {
    pub name: String,
    pub body: String,
    pub on: String,
    pub x: f64,
    pub height: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawBody {
    /// Required with several bodies; a rigid vehicle's one body is `body`.
    pub name: Option<String>,
    pub mass: f64,
    pub pitch_inertia: f64,
    pub cog_x: f64,
    pub cog_height: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawAxle {
    pub name: String,
    /// The body it belongs to; required with several bodies.
    pub body: Option<String>,
    pub x: f64,
    pub mass: f64,
    pub tyre_stiffness: f64,
    #[serde(default)]
    pub tyre_damping: f64,
    pub tyre_radius: f64,
    /// The tyre's tandem elliptical cam, for envelope contact.
    pub cam: Option<RawCam>,
}

/// `cam = { a_e, b_e, c_e, l_s }` of an axle (m, m, -, m).
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawCam {
    pub a_e: f64,
    pub b_e: f64,
    pub c_e: f64,
    pub l_s: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RawSuspensionKind {
    Plain,
    WalkingBeam,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSuspension {
    pub name: String,
    pub kind: RawSuspensionKind,
    /// Axle names: one for `plain`, two adjacent ones for `walking_beam`.
    pub axles: Vec<String>,
    /// The body it acts on, its axles' (it may be left out).
    pub body: Option<String>,
    pub stiffness: f64,
    pub damping: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawPayload {
    /// The body that carries it; required with several bodies.
    pub body: Option<String>,
    pub x: f64,
    pub length: f64,
    pub rated: f64,
    pub cog_height: f64,
}

/// `[overrides]`, read as element, field and values, whether a path is written as dotted keys
/// (`tandem.damping = [...]`, a table per element) or quoted as one key (`"tandem.damping" =
/// [...]`, split at its first dot); a path given twice is an error.
fn override_paths<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> Result<BTreeMap<String, BTreeMap<String, RawValues>>, D::Error> {
    type Paths = BTreeMap<String, BTreeMap<String, RawValues>>;
    struct Form;
    impl<'de> serde::de::Visitor<'de> for Form {
        type Value = Paths;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("a table of override paths (`tandem.damping = [20e3, 30e3]`)")
        }
        fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<Paths, A::Error> {
            let mut paths = Paths::new();
            while let Some(key) = map.next_key::<String>()? {
                let fields: Vec<(String, String, RawValues)> = match key.split_once('.') {
                    Some((element, field)) => {
                        vec![(element.into(), field.into(), map.next_value()?)]
                    }
                    None => map
                        .next_value::<BTreeMap<String, RawValues>>()?
                        .into_iter()
                        .map(|(field, values)| (key.clone(), field, values))
                        .collect(),
                };
                for (element, field, values) in fields {
                    let entry = paths.entry(element.clone()).or_default();
                    if entry.insert(field.clone(), values).is_some() {
                        return Err(serde::de::Error::custom(format!(
                            "the override `{element}.{field}` is given twice"
                        )));
                    }
                }
            }
            Ok(paths)
        }
    }
    d.deserialize_map(Form)
}

/// A study file (`studies/*.toml`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawStudy {
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// Vehicle files, relative to the study file.
    pub vehicles: Vec<String>,
    /// The traffic's share of each vehicle file, in the order of `vehicles` (any positive
    /// scale: they are normalised).
    pub traffic_shares: Option<Vec<f64>>,
    /// Vehicle parameters replaced or swept: element name, then field, then values
    /// (`tandem.damping = [20e3, 30e3]`, or the path quoted as one key, as `zip` writes it:
    /// `"tandem.damping" = [20e3, 30e3]`).
    #[serde(default, deserialize_with = "override_paths")]
    pub overrides: BTreeMap<String, BTreeMap<String, RawValues>>,
    /// Groups of override paths that vary together instead of as a grid.
    #[serde(default)]
    pub zip: Vec<Vec<String>>,
    /// Crossing speeds, km/h (may be left out when the speed is drawn).
    pub speeds_kmh: Option<RawValues>,
    /// Load states (may be left out when the payload is drawn).
    #[serde(default)]
    pub load: Vec<RawLoad>,
    pub bump: Vec<RawBump>,
    /// Tyre models run side by side (`[[model]]`); none: one model from the bumps' contact,
    /// `settings.tyre` and the vehicle files' tyre damping.
    #[serde(default)]
    pub model: Vec<RawModel>,
    #[serde(default)]
    pub settings: RawSettings,
    #[serde(default)]
    pub output: RawOutput,
    /// Bump design optimisation.
    pub optimize: Option<RawOptimize>,
    /// Sensitivity screening around one case.
    pub sensitivity: Option<RawSensitivity>,
    /// The scale: weighing error and the distance each accuracy class needs.
    pub scale: Option<RawScale>,
    /// How a drawn study's runs are sampled.
    pub sampling: Option<RawSampling>,
    /// The drawn inputs.
    #[serde(default)]
    pub random: Vec<RawRandom>,
    /// An ISO 8608 rough road before the bump and up to the scale.
    pub road: Option<RawRoad>,
}

/// `[sampling]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSampling {
    /// `sobol` (default) or `lhs`.
    pub method: Option<String>,
    pub n: Option<i64>,
    pub seed: Option<i64>,
    /// The probability of the design distance `d_p`.
    pub p: Option<f64>,
}

/// `[[random]]`: one drawn input.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawRandom {
    /// `speed_kmh`, `payload_kg`, `payload_fraction`, `vehicle`, `road.gd_n0` or an override
    /// path.
    pub path: String,
    /// `uniform`, `normal`, `lognormal` or `discrete`.
    pub dist: String,
    /// A uniform law's ends; for the others, truncation bounds.
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub mean: Option<f64>,
    pub sd: Option<f64>,
    pub mu: Option<f64>,
    pub sigma: Option<f64>,
    pub values: Option<Vec<f64>>,
    pub shares: Option<Vec<f64>>,
}

/// `[road]`: ISO 8608 roughness.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawRoad {
    /// Class `A` to `H`.
    pub iso8608: Option<String>,
    /// `G_d(n_0)`, m³, instead of a class.
    pub gd_n0: Option<f64>,
    /// Waviness `w` (default 2).
    pub w: Option<f64>,
    /// The band, cycles/m (default `[0.01, 10.0]`).
    pub band: Option<Vec<f64>>,
    /// Rough road before the bump, m (default 30).
    pub approach: Option<f64>,
}

/// `[scale]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawScale {
    /// Platform length, m.
    pub platform_length: Option<f64>,
    /// The layout's bump-to-scale distance, m (default: each case's v·t_s).
    pub planned_distance_m: Option<f64>,
    /// End and step of the distance search, m.
    pub search_to: Option<f64>,
    pub search_step: Option<f64>,
    /// `mean`.
    pub estimator: Option<String>,
    /// OIML R134 vehicle-mass class: "0.2", "0.5", "1", "2", "5", "10".
    pub class: Option<String>,
    /// Limits for single axles and axle groups, % (no default: no citable source).
    pub axle_limit_pct: Option<f64>,
    pub group_limit_pct: Option<f64>,
}

/// `[optimize]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawOptimize {
    /// `arc`, `cosine` or `trapezoid`.
    pub kind: RawBumpKind,
    #[serde(default)]
    pub contact: RawContact,
    /// Bounds `{ min, max }` of each variable, m.
    pub height: Option<RawBounds>,
    pub width: Option<RawBounds>,
    pub ramp: Option<RawBounds>,
    /// `"critical"` or a list of speeds, km/h.
    pub speeds_kmh: Option<toml::Value>,
    /// Crossing speed as a multiple of the bump's critical speed when `speeds_kmh = "critical"`.
    pub critical_margin: Option<f64>,
    #[serde(default)]
    pub constraints: RawConstraints,
    #[serde(default)]
    pub solver: RawSolver,
    /// `distance` (default) or `d_class` (needs `[scale]`).
    pub objective: Option<String>,
    /// The decay criterion of the distances (default `envelope`).
    pub decay: Option<RawDecay>,
    /// The worst case over a speed band and the bump's tolerances.
    pub robust: Option<RawRobust>,
}

/// `[optimize.robust]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawRobust {
    /// Half-width of the speed band about each crossing speed, a fraction (0.1: ±10 %).
    pub speed_band: Option<f64>,
    /// Speeds across the band, its ends included.
    pub speed_points: Option<i64>,
    /// Tolerances on the built and worn bump, ± m.
    pub height_tolerance: Option<f64>,
    pub width_tolerance: Option<f64>,
    pub ramp_tolerance: Option<f64>,
}

/// `{ min, max }`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawBounds {
    pub min: f64,
    pub max: f64,
}

/// `[optimize.constraints]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawConstraints {
    pub no_jump: Option<bool>,
    pub enforcement: Option<bool>,
    pub scale_speed_kmh: Option<f64>,
    pub comfort: Option<bool>,
    pub max_body_acc_ms2: Option<f64>,
    pub no_lift_off: Option<bool>,
    /// Longest time a tyre may spend off the road, s (unilateral tyres; 0: none may leave it).
    pub max_airborne_s: Option<f64>,
    /// Ride comfort limits at the seat (ISO 2631-1): VDV, m/s^1.75; MTVV, m/s²; peak weighted
    /// acceleration, m/s².
    pub max_vdv_ms175: Option<f64>,
    pub max_mtvv_ms2: Option<f64>,
    pub max_seat_aw_peak_ms2: Option<f64>,
    /// The required distance at most this, m.
    pub max_distance_m: Option<f64>,
    /// The weighing class's distance at most this, m (needs `[scale]`).
    pub max_d_class_m: Option<f64>,
}

/// `[optimize.solver]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSolver {
    /// `particle_swarm` or `grid_nelder_mead`.
    pub method: Option<String>,
    pub particles: Option<i64>,
    pub iterations: Option<i64>,
    pub grid: Option<i64>,
    pub seed: Option<i64>,
}

/// `[sensitivity]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSensitivity {
    /// The base case number.
    pub case: Option<i64>,
    /// Relative perturbation, e.g. 0.05.
    pub step: Option<f64>,
    /// `one_at_a_time` or `morris`.
    pub method: Option<String>,
    pub trajectories: Option<i64>,
    pub levels: Option<i64>,
    pub seed: Option<i64>,
    /// The decay criterion the screening measures (default `envelope`).
    pub decay: Option<RawDecay>,
    /// Relative disagreement of the full- and half-step elasticities that marks a parameter
    /// non-smooth.
    pub smoothness_tolerance: Option<f64>,
    /// Sobol indices of a drawn study (a Saltelli design) instead of a screening.
    pub sobol: Option<bool>,
}

/// What to write besides the summary.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawOutput {
    /// Cases whose time series are written to `series.parquet`.
    #[serde(default)]
    pub series_cases: Vec<i64>,
    /// A filter on case parameters (`vehicle`, `load`, `bump`, `speed_kmh`, `payload_kg`,
    /// `bump_height_m`, `bump_width_m`, or an override path): cases matching every entry also
    /// get their time series written.
    #[serde(default)]
    pub series_where: BTreeMap<String, toml::Value>,
    /// Published or measured distances drawn beside the computed ones.
    #[serde(default)]
    pub reference: Vec<RawReference>,
}

/// A reference distance at a speed, such as a published figure.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawReference {
    pub label: String,
    pub speed_kmh: f64,
    pub distance_m: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawLoad {
    pub name: String,
    /// Payload, kg.
    pub payload: Option<RawValues>,
    /// Payload as a fraction of the vehicle's rated payload.
    pub payload_fraction: Option<RawValues>,
    /// The traffic's share of this load state (split evenly over a swept one's values).
    pub share: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RawBumpKind {
    Arc,
    Cosine,
    Trapezoid,
    Polyline,
}

impl RawBumpKind {
    /// The shape built from dimensions; `None` for a polyline.
    pub fn shape(self) -> Option<Shape> {
        match self {
            RawBumpKind::Arc => Some(Shape::Arc),
            RawBumpKind::Cosine => Some(Shape::Cosine),
            RawBumpKind::Trapezoid => Some(Shape::Trapezoid),
            RawBumpKind::Polyline => None,
        }
    }

    /// The name a study file uses.
    pub fn name(self) -> &'static str {
        self.shape().map_or("polyline", |s| s.name())
    }
}

/// `point`, `rolling` or `envelope` (the default: a flexible tyre).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RawContact {
    Point,
    Rolling,
    #[default]
    Envelope,
}

impl RawContact {
    /// As the study layer names it.
    pub fn kind(self) -> super::ContactKind {
        match self {
            RawContact::Point => super::ContactKind::Point,
            RawContact::Rolling => super::ContactKind::Rolling,
            RawContact::Envelope => super::ContactKind::Envelope,
        }
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawBump {
    pub name: String,
    pub kind: RawBumpKind,
    pub height: Option<RawValues>,
    pub width: Option<RawValues>,
    /// Ramp length of a trapezoid, m.
    pub ramp: Option<RawValues>,
    /// Dimensions of this bump that vary together instead of as a grid.
    #[serde(default)]
    pub zip: Vec<String>,
    /// CSV file of a polyline (columns `s_m,h_m`), relative to the study file.
    pub file: Option<String>,
    /// A polyline's points given inline, `[[s_m, h_m], ...]`, instead of `file`.
    pub points: Option<Vec<RawPoint>>,
    /// `point` (the seed study), `rolling` (a rigid wheel of each axle's tyre radius) or
    /// `envelope` (each axle's flexible tyre, its cam: the default).
    pub contact: Option<RawContact>,
}

/// `[[model]]`: how the tyres meet the road in one of the study's models. A key left out is the
/// study's: each bump's `contact`, `settings.tyre`, each axle's `tyre_damping`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawModel {
    pub name: String,
    pub contact: Option<RawContact>,
    pub tyre: Option<RawTyre>,
    /// Damping of every tyre, N·s/m.
    pub tyre_damping: Option<f64>,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSettings {
    pub dt: Option<f64>,
    pub epsilon: Option<f64>,
    pub criterion: Option<String>,
    pub max_horizon: Option<f64>,
    pub horizon_safety: Option<f64>,
    /// `linear` (the seed study's: the tyre may pull) or `unilateral` (the default).
    pub tyre: Option<RawTyre>,
    /// `crossing` (the seed study's) or `envelope` (the default).
    pub decay: Option<RawDecay>,
    /// Ride comfort at the driver's seat (ISO 2631-1), default off.
    pub comfort: Option<bool>,
}

/// Which decay time sets the distance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RawDecay {
    Crossing,
    Envelope,
}

impl RawDecay {
    /// As the engine names it.
    pub fn criterion(self) -> crate::sim::DecayCriterion {
        match self {
            RawDecay::Crossing => crate::sim::DecayCriterion::Crossing,
            RawDecay::Envelope => crate::sim::DecayCriterion::Envelope,
        }
    }
}

/// How a tyre meets the road.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RawTyre {
    Linear,
    Unilateral,
}

impl RawTyre {
    /// As the engine names it.
    pub fn law(self) -> crate::sim::TyreLaw {
        match self {
            RawTyre::Linear => crate::sim::TyreLaw::Linear,
            RawTyre::Unilateral => crate::sim::TyreLaw::Unilateral,
        }
    }
}

/// A polyline's point `[s_m, h_m]`: exactly two numbers. (A tuple would take the first two of
/// a longer array and drop the rest without a word, where a CSV row of three is refused.)
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RawPoint(pub f64, pub f64);

impl<'de> Deserialize<'de> for RawPoint {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::{Error, IgnoredAny, SeqAccess, Visitor};
        struct Pair;
        impl<'de> Visitor<'de> for Pair {
            type Value = RawPoint;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a point [s_m, h_m] of two numbers")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<RawPoint, A::Error> {
                let s = seq
                    .next_element()?
                    .ok_or_else(|| A::Error::invalid_length(0, &self))?;
                let h = seq
                    .next_element()?
                    .ok_or_else(|| A::Error::invalid_length(1, &self))?;
                let mut n = 2;
                while seq.next_element::<IgnoredAny>()?.is_some() {
                    n += 1;
                }
                if n > 2 {
                    return Err(A::Error::invalid_length(n, &self));
                }
                Ok(RawPoint(s, h))
            }
        }
        d.deserialize_seq(Pair)
    }
}
