//! The `[optimize]` and `[sensitivity]` sections: the specs they resolve into (plain data the
//! optimiser and the screening in `optimize/` read) and their resolution, every value checked
//! against its documented range (`studies/README.md`).
//!
//! References: JT/T 713-2008 (the default bounds of a bump's height and width).

use super::ContactKind;
use super::check::{Range, speed_range};
use super::raw::{RawBounds, RawOptimize, RawRobust, RawSensitivity};
use super::source::{InputError, Source};
use crate::keypath::KeyPath;
use crate::road::Shape;
use crate::sim::DecayCriterion;

/// At what speed trucks cross the candidate bump.
#[derive(Debug, Clone, PartialEq)]
pub enum DesignSpeeds {
    /// These speeds, km/h.
    Speeds(Vec<f64>),
    /// The bump's own critical speed times `margin` (the fastest a truck can cross it).
    Critical { margin: f64 },
}

/// The constraints, each switchable.
#[derive(Debug, Clone, PartialEq)]
pub struct Constraints {
    /// No jump at the crossing speed (crossing speed <= critical speed).
    pub no_jump: bool,
    /// The bump's critical speed must be at most this, km/h (the speed the scale allows).
    pub enforcement_kmh: Option<f64>,
    /// Peak body acceleration at the crossing speed at most this, m/s².
    pub comfort_ms2: Option<f64>,
    /// No tyre lift-off: under the linear law, no negative tyre force (outside that model).
    pub no_lift_off: bool,
    /// Longest time a tyre may spend off the road, s, under the unilateral law (0: no wheel may
    /// leave the road).
    pub max_airborne_s: Option<f64>,
    /// Ride comfort at the driver's seat (ISO 2631-1, docs/physics.md section 11), worst over
    /// the crossings: the vibration dose value, m/s^1.75; the maximum transient vibration value,
    /// m/s²; the peak weighted acceleration, m/s².
    pub max_vdv_ms175: Option<f64>,
    pub max_mtvv_ms2: Option<f64>,
    pub max_seat_aw_peak_ms2: Option<f64>,
    /// The required distance at most this, m (the budget of `objective = "vdv"`).
    pub max_distance_m: Option<f64>,
}

/// What the optimiser minimises, worst over vehicles, loads and crossing speeds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Objective {
    /// The required distance `v·t_s` (the seed study's criterion).
    Distance,
    /// The distance the study's weighing class needs (`[scale]`, docs/physics.md section 9).
    DClass,
    /// The vibration dose value at the driver's seat (ISO 2631-1), worst over the crossings,
    /// within a distance budget (`constraints.max_distance_m`).
    Vdv,
}

/// The solver and its budget.
#[derive(Debug, Clone, PartialEq)]
pub enum DesignMethod {
    ParticleSwarm {
        particles: usize,
        iterations: u64,
        seed: u64,
    },
    GridNelderMead {
        /// Points per variable of the starting grid.
        grid: usize,
        iterations: u64,
    },
}

/// An `[optimize]` section, resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignSpec {
    /// The shape optimised; its dimensions are the variables.
    pub kind: Shape,
    pub contact: ContactKind,
    /// `(lower, upper)` of each variable, m.
    pub bounds: Vec<(f64, f64)>,
    pub speeds: DesignSpeeds,
    pub constraints: Constraints,
    pub method: DesignMethod,
    pub objective: Objective,
    /// Constraint: the weighing class's distance at most this, m (needs `[scale]`).
    pub max_d_class_m: Option<f64>,
    /// The decay criterion of the distances (default the envelope: the crossing's staircase
    /// misleads a search, docs/physics.md section 12).
    pub decay: DecayCriterion,
    /// The worst case over a speed band and the bump's tolerances, optimised beside the nominal.
    pub robust: Option<Robust>,
}

impl DesignSpec {
    /// The same design with its ride-comfort limits lifted (its objective kept, so comfort
    /// is still measured), when it sets any and minimises a distance.
    pub fn without_comfort_limits(&self) -> Option<DesignSpec> {
        let c = &self.constraints;
        let limited = c.max_vdv_ms175.is_some()
            || c.max_mtvv_ms2.is_some()
            || c.max_seat_aw_peak_ms2.is_some();
        (limited && self.objective != Objective::Vdv).then(|| {
            let mut free = self.clone();
            free.constraints.max_vdv_ms175 = None;
            free.constraints.max_mtvv_ms2 = None;
            free.constraints.max_seat_aw_peak_ms2 = None;
            free.robust = None;
            free
        })
    }

    /// Whether a constraint or the objective measures ride comfort at the seat.
    pub fn needs_comfort(&self) -> bool {
        let c = &self.constraints;
        self.objective == Objective::Vdv
            || c.max_vdv_ms175.is_some()
            || c.max_mtvv_ms2.is_some()
            || c.max_seat_aw_peak_ms2.is_some()
    }
}

/// `[optimize.robust]`: each candidate judged by its worst distance over a band of speeds about
/// each crossing speed and over its dimensions within their tolerances (as built and as worn).
#[derive(Debug, Clone, PartialEq)]
pub struct Robust {
    /// Half-width of the band, a fraction of each crossing speed.
    pub speed_band: f64,
    /// Speeds across the band, evenly spaced, its ends included (odd: the nominal among them).
    pub speed_points: usize,
    /// `±` tolerance of each dimension, m, in the order of the shape's dimensions.
    pub tolerances: Vec<f64>,
}

impl Robust {
    /// The band's factors on a crossing speed: `1 + b·(2k/(n-1) - 1)`, k = 0..n.
    pub fn speed_factors(&self) -> Vec<f64> {
        let n = self.speed_points.max(1);
        if n == 1 {
            return vec![1.0];
        }
        (0..n)
            .map(|k| 1.0 + self.speed_band * (2.0 * k as f64 / (n - 1) as f64 - 1.0))
            .collect()
    }

    /// The dimension offsets of the tolerance grid: every combination of `-t, 0, +t` per
    /// dimension (a dimension without tolerance only 0), the nominal first.
    pub fn offsets(&self) -> Vec<Vec<f64>> {
        let mut out: Vec<Vec<f64>> = vec![Vec::new()];
        for &t in &self.tolerances {
            let levels: &[f64] = if t > 0.0 { &[0.0, -1.0, 1.0] } else { &[0.0] };
            out = out
                .iter()
                .flat_map(|o| {
                    levels.iter().map(move |l| {
                        let mut v = o.clone();
                        v.push(l * t);
                        v
                    })
                })
                .collect();
        }
        out
    }
}

/// Default half-width of the robust speed band: ±10 %.
pub const DEFAULT_SPEED_BAND: f64 = 0.1;
/// Default speeds across the band.
pub const DEFAULT_SPEED_POINTS: usize = 5;

/// How to screen.
#[derive(Debug, Clone, PartialEq)]
pub enum SensitivityMethod {
    /// One at a time, ±δ.
    OneAtATime,
    /// Morris: `trajectories` (r) over `levels` (p).
    Morris {
        trajectories: usize,
        levels: usize,
        seed: u64,
    },
}

/// A `[sensitivity]` section, resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct SensitivitySpec {
    /// The study case perturbed.
    pub case: usize,
    /// Relative perturbation δ, e.g. 0.05 for ±5 %.
    pub step: f64,
    pub method: SensitivityMethod,
    /// The decay criterion of the distances the screening measures (default the envelope,
    /// whatever the study's: a staircase has no derivative).
    pub decay: DecayCriterion,
    /// A parameter is non-smooth when its central elasticity at `±δ` and at `±δ/2` differ by
    /// more than this times the larger, plus [`SMOOTHNESS_FLOOR`].
    pub smoothness_tolerance: f64,
}

/// Absolute disagreement of two elasticities below which they always agree: the central
/// difference's own error at the default step on a smooth output is far below it.
pub const SMOOTHNESS_FLOOR: f64 = 0.01;
/// Default relative tolerance of the smoothness check.
pub const DEFAULT_SMOOTHNESS_TOLERANCE: f64 = 0.1;

/// JT/T 713-2008 speed-hump heights, m.
pub const JTT713_HEIGHT: (f64, f64) = (0.025, 0.070);
/// JT/T 713-2008 speed-hump widths, m.
pub const JTT713_WIDTH: (f64, f64) = (0.30, 0.40);
/// Default ramp bounds of a flat-top bump, m (JT/T 713 does not cover flat-tops).
pub const DEFAULT_RAMP: (f64, f64) = (0.05, 0.15);
/// Default speed the scale allows, km/h: the seed study's highest speed, type B's critical speed.
pub const DEFAULT_SCALE_SPEED_KMH: f64 = 7.0;
/// Default comfort limit on peak body acceleration, m/s² (used only when comfort is on).
pub const DEFAULT_COMFORT_MS2: f64 = 3.0;

fn bounds(
    src: &Source,
    key: KeyPath,
    raw: &Option<RawBounds>,
    default: (f64, f64),
) -> Result<(f64, f64), InputError> {
    let Some(b) = raw else { return Ok(default) };
    let min = Range::above(0.0)
        .unit("m")
        .check(src, key.key("min"), b.min)?;
    let max = Range::above(min)
        .unit("m")
        .note("the lower bound `min`: the bounds may not be empty")
        .check(src, key.key("max"), b.max)?;
    Ok((min, max))
}

/// A whole number at `key`, `default` when absent, within `range`.
fn whole(
    src: &Source,
    key: KeyPath,
    v: Option<i64>,
    default: i64,
    range: Range,
) -> Result<usize, InputError> {
    range.check_whole(src, key, v.unwrap_or(default))
}

/// `[optimize]`; `has_scale` says whether the study has a `[scale]` (for `d_class`).
pub fn design(src: &Source, raw: &RawOptimize, has_scale: bool) -> Result<DesignSpec, InputError> {
    let key = KeyPath::root().key("optimize");
    let kind = raw.kind.shape().ok_or_else(|| {
        src.error(
            key.key("kind"),
            "a polyline has no dimensions to optimise: use `arc`, `cosine` or `trapezoid`",
        )
    })?;
    let mut b = vec![
        bounds(src, key.key("height"), &raw.height, JTT713_HEIGHT)?,
        bounds(src, key.key("width"), &raw.width, JTT713_WIDTH)?,
    ];
    if kind == Shape::Trapezoid {
        b.push(bounds(src, key.key("ramp"), &raw.ramp, DEFAULT_RAMP)?);
    } else if raw.ramp.is_some() {
        return Err(src.error(key.key("ramp"), "`ramp` applies only to `trapezoid`"));
    }
    let speeds = design_speeds(src, &key, raw)?;
    let (constraints, max_d_class_m) = constraints(src, &key.key("constraints"), raw)?;
    let method = design_method(src, &key.key("solver"), raw)?;
    let objective = match raw.objective.as_deref().unwrap_or("distance") {
        "distance" => Objective::Distance,
        "d_class" => Objective::DClass,
        "vdv" => Objective::Vdv,
        other => {
            return Err(src.error(
                key.key("objective"),
                format!("`{other}`: use `distance`, `d_class` or `vdv`"),
            ));
        }
    };
    if objective == Objective::Vdv && constraints.max_distance_m.is_none() {
        return Err(src.error(
            key.key("constraints").key("max_distance_m"),
            "`objective = \"vdv\"` minimises discomfort within a distance budget: give \
             `constraints.max_distance_m` (m), the longest bump-to-scale distance the site allows",
        ));
    }
    let needs_scale = objective == Objective::DClass || max_d_class_m.is_some();
    if needs_scale && !has_scale {
        let k = if objective == Objective::DClass {
            key.key("objective")
        } else {
            key.key("constraints").key("max_d_class_m")
        };
        return Err(src.error(
            k,
            "the weighing-class distance needs a `[scale]` section in the study",
        ));
    }
    let robust = match &raw.robust {
        Some(r) => Some(robust(src, &key.key("robust"), r, kind)?),
        None => None,
    };
    Ok(DesignSpec {
        decay: raw
            .decay
            .map_or(DecayCriterion::Envelope, |d| d.criterion()),
        robust,
        objective,
        max_d_class_m,
        kind,
        contact: raw.contact.kind(),
        bounds: b,
        speeds,
        constraints,
        method,
    })
}

/// `[optimize.robust]`.
fn robust(src: &Source, key: &KeyPath, r: &RawRobust, kind: Shape) -> Result<Robust, InputError> {
    let band = r.speed_band.unwrap_or(DEFAULT_SPEED_BAND);
    let speed_band = Range::closed_open(0.0, 1.0).check(src, key.key("speed_band"), band)?;
    let speed_points = whole(
        src,
        key.key("speed_points"),
        r.speed_points,
        DEFAULT_SPEED_POINTS as i64,
        Range::closed(1.0, 101.0),
    )?;
    let tolerance = |name: &str, value: Option<f64>| -> Result<f64, InputError> {
        let t = value.unwrap_or(0.0);
        Range::closed(0.0, 0.05)
            .unit("m")
            .check(src, key.key(&format!("{name}_tolerance")), t)
    };
    let mut tolerances = vec![
        tolerance("height", r.height_tolerance)?,
        tolerance("width", r.width_tolerance)?,
    ];
    if kind == Shape::Trapezoid {
        tolerances.push(tolerance("ramp", r.ramp_tolerance)?);
    } else if r.ramp_tolerance.is_some() {
        return Err(src.error(
            key.key("ramp_tolerance"),
            "`ramp_tolerance` applies only to `trapezoid`",
        ));
    }
    Ok(Robust {
        speed_band,
        speed_points,
        tolerances,
    })
}

/// `optimize.speeds_kmh` and `optimize.critical_margin`.
fn design_speeds(
    src: &Source,
    key: &KeyPath,
    raw: &RawOptimize,
) -> Result<DesignSpeeds, InputError> {
    match &raw.speeds_kmh {
        None => Ok(DesignSpeeds::Critical { margin: 1.0 }),
        Some(toml::Value::String(s)) if s == "critical" => {
            let m = raw.critical_margin.unwrap_or(1.0);
            let margin = Range::open_closed(0.0, 2.0).check(src, key.key("critical_margin"), m)?;
            Ok(DesignSpeeds::Critical { margin })
        }
        Some(toml::Value::Array(items)) if !items.is_empty() => {
            let mut v = Vec::new();
            for (i, it) in items.iter().enumerate() {
                let k = key.key("speeds_kmh").index(i);
                match it.as_float().or_else(|| it.as_integer().map(|i| i as f64)) {
                    Some(x) => v.push(speed_range().check(src, k, x)?),
                    None => {
                        let why = format!("{it} is out of range: {}", speed_range());
                        return Err(src.error(k, why));
                    }
                }
            }
            Ok(DesignSpeeds::Speeds(v))
        }
        Some(other) => Err(src.error(
            key.key("speeds_kmh"),
            format!("{other}: expected \"critical\" or a non-empty list of speeds in km/h"),
        )),
    }
}

/// `[optimize.constraints]`, and the `max_d_class_m` bound on the weighing-class distance.
fn constraints(
    src: &Source,
    ck: &KeyPath,
    raw: &RawOptimize,
) -> Result<(Constraints, Option<f64>), InputError> {
    let c = &raw.constraints;
    let scale = c.scale_speed_kmh.unwrap_or(DEFAULT_SCALE_SPEED_KMH);
    Range::above(0.0).check(src, ck.key("scale_speed_kmh"), scale)?;
    let comfort = c.max_body_acc_ms2.unwrap_or(DEFAULT_COMFORT_MS2);
    Range::above(0.0).check(src, ck.key("max_body_acc_ms2"), comfort)?;
    let max_airborne_s = match c.max_airborne_s {
        Some(t) => Some(Range::closed(0.0, 60.0).unit("s").check(
            src,
            ck.key("max_airborne_s"),
            t,
        )?),
        None => None,
    };
    let positive =
        |name: &str, unit: &'static str, v: Option<f64>| -> Result<Option<f64>, InputError> {
            match v {
                Some(x) => Ok(Some(Range::above(0.0).unit(unit).check(
                    src,
                    ck.key(name),
                    x,
                )?)),
                None => Ok(None),
            }
        };
    let max_vdv_ms175 = positive("max_vdv_ms175", "m/s^1.75", c.max_vdv_ms175)?;
    let max_mtvv_ms2 = positive("max_mtvv_ms2", "m/s²", c.max_mtvv_ms2)?;
    let max_seat_aw_peak_ms2 = positive("max_seat_aw_peak_ms2", "m/s²", c.max_seat_aw_peak_ms2)?;
    let max_distance_m = positive("max_distance_m", "m", c.max_distance_m)?;
    let max_d_class_m = match c.max_d_class_m {
        Some(m) => Some(
            Range::above(0.0)
                .unit("m")
                .check(src, ck.key("max_d_class_m"), m)?,
        ),
        None => None,
    };
    let constraints = Constraints {
        no_jump: c.no_jump.unwrap_or(true),
        enforcement_kmh: c.enforcement.unwrap_or(true).then_some(scale),
        comfort_ms2: c.comfort.unwrap_or(false).then_some(comfort),
        no_lift_off: c.no_lift_off.unwrap_or(false),
        max_airborne_s,
        max_vdv_ms175,
        max_mtvv_ms2,
        max_seat_aw_peak_ms2,
        max_distance_m,
    };
    Ok((constraints, max_d_class_m))
}

/// `[optimize.solver]`.
fn design_method(
    src: &Source,
    sk: &KeyPath,
    raw: &RawOptimize,
) -> Result<DesignMethod, InputError> {
    let s = &raw.solver;
    let iterations = |default| {
        let n = whole(
            src,
            sk.key("iterations"),
            s.iterations,
            default,
            Range::closed(1.0, 1e5),
        )?;
        Ok::<u64, InputError>(n as u64)
    };
    match s.method.as_deref().unwrap_or("particle_swarm") {
        "particle_swarm" => Ok(DesignMethod::ParticleSwarm {
            particles: whole(
                src,
                sk.key("particles"),
                s.particles,
                24,
                Range::closed(4.0, 1e4),
            )?,
            iterations: iterations(30)?,
            seed: whole(src, sk.key("seed"), s.seed, 1, Range::at_least(0.0))? as u64,
        }),
        "grid_nelder_mead" => Ok(DesignMethod::GridNelderMead {
            grid: whole(src, sk.key("grid"), s.grid, 7, Range::closed(2.0, 1e3))?,
            iterations: iterations(60)?,
        }),
        other => Err(src.error(
            sk.key("method"),
            format!("`{other}`: use `particle_swarm` or `grid_nelder_mead`"),
        )),
    }
}

/// `[sensitivity]`.
pub fn sensitivity(
    src: &Source,
    raw: &RawSensitivity,
    n_cases: usize,
) -> Result<SensitivitySpec, InputError> {
    let key = KeyPath::root().key("sensitivity");
    let cases = Range::closed_open(0.0, n_cases as f64);
    let case = whole(src, key.key("case"), raw.case, 0, cases)?;
    let step = raw.step.unwrap_or(0.05);
    let step = Range::open(0.0, 0.5).check(src, key.key("step"), step)?;
    let method = match raw.method.as_deref().unwrap_or("one_at_a_time") {
        "one_at_a_time" => SensitivityMethod::OneAtATime,
        "morris" => SensitivityMethod::Morris {
            trajectories: whole(
                src,
                key.key("trajectories"),
                raw.trajectories,
                10,
                Range::closed(2.0, 1e4),
            )?,
            levels: whole(
                src,
                key.key("levels"),
                raw.levels,
                4,
                Range::closed(2.0, 100.0),
            )?,
            seed: whole(src, key.key("seed"), raw.seed, 1, Range::at_least(0.0))? as u64,
        },
        other => {
            return Err(src.error(
                key.key("method"),
                format!("`{other}`: use `one_at_a_time` or `morris`"),
            ));
        }
    };
    let tolerance = raw
        .smoothness_tolerance
        .unwrap_or(DEFAULT_SMOOTHNESS_TOLERANCE);
    let smoothness_tolerance =
        Range::open(0.0, 10.0).check(src, key.key("smoothness_tolerance"), tolerance)?;
    Ok(SensitivitySpec {
        case,
        step,
        method,
        decay: raw
            .decay
            .map_or(DecayCriterion::Envelope, |d| d.criterion()),
        smoothness_tolerance,
    })
}
