//! The `[optimize]` and `[sensitivity]` sections resolved into their specs, every value checked
//! against its documented range (`studies/README.md`).

use super::raw::{RawBounds, RawBumpKind, RawContact, RawOptimize, RawSensitivity};
use super::resolve::in_range;
use super::source::{InputError, Source};
use crate::keypath::KeyPath;
use crate::optimize::design::{Constraints, Crossing, DesignKind, DesignSpec, Method, Objective};
use crate::optimize::sensitivity::{self, SensitivitySpec};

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
    in_range(src, key.key("min"), b.min, b.min > 0.0, "min > 0 m")?;
    if !(b.max.is_finite() && b.max > b.min) {
        return Err(src.error(
            key.key("max"),
            format!(
                "{} is out of range: max > min = {} m (the bounds may not be empty)",
                b.max, b.min
            ),
        ));
    }
    Ok((b.min, b.max))
}

fn whole(
    src: &Source,
    key: KeyPath,
    v: Option<i64>,
    default: i64,
    lo: i64,
    hi: i64,
) -> Result<usize, InputError> {
    let v = v.unwrap_or(default);
    if (lo..=hi).contains(&v) {
        Ok(v as usize)
    } else {
        Err(src.error(key, format!("{v} is out of range: {lo} <= value <= {hi}")))
    }
}

/// `[optimize]`; `has_scale` says whether the study has a `[scale]` (for `d_class`).
pub fn design(src: &Source, raw: &RawOptimize, has_scale: bool) -> Result<DesignSpec, InputError> {
    let key = KeyPath::root().key("optimize");
    let kind = match raw.kind {
        RawBumpKind::Arc => DesignKind::Arc,
        RawBumpKind::Cosine => DesignKind::Cosine,
        RawBumpKind::Trapezoid => DesignKind::Trapezoid,
        RawBumpKind::Polyline => {
            return Err(src.error(
                key.key("kind"),
                "a polyline has no dimensions to optimise: use `arc`, `cosine` or `trapezoid`",
            ));
        }
    };
    let mut b = vec![
        bounds(src, key.key("height"), &raw.height, JTT713_HEIGHT)?,
        bounds(src, key.key("width"), &raw.width, JTT713_WIDTH)?,
    ];
    if kind == DesignKind::Trapezoid {
        b.push(bounds(src, key.key("ramp"), &raw.ramp, DEFAULT_RAMP)?);
    } else if raw.ramp.is_some() {
        return Err(src.error(key.key("ramp"), "`ramp` applies only to `trapezoid`"));
    }
    let crossing = match &raw.speeds_kmh {
        None => Crossing::Critical { margin: 1.0 },
        Some(toml::Value::String(s)) if s == "critical" => {
            let m = raw.critical_margin.unwrap_or(1.0);
            in_range(
                src,
                key.key("critical_margin"),
                m,
                m > 0.0 && m <= 2.0,
                "0 < critical_margin <= 2",
            )?;
            Crossing::Critical { margin: m }
        }
        Some(toml::Value::Array(items)) if !items.is_empty() => {
            let mut v = Vec::new();
            for (i, it) in items.iter().enumerate() {
                let x = it.as_float().or_else(|| it.as_integer().map(|i| i as f64));
                match x {
                    Some(x) if x > 0.0 && x <= super::resolve::MAX_SPEED_KMH => v.push(x),
                    _ => {
                        return Err(src.error(
                            key.key("speeds_kmh").index(i),
                            format!(
                                "{it} is out of range: 0 < speed <= {} km/h",
                                super::resolve::MAX_SPEED_KMH
                            ),
                        ));
                    }
                }
            }
            Crossing::Speeds(v)
        }
        Some(other) => {
            return Err(src.error(
                key.key("speeds_kmh"),
                format!("{other}: expected \"critical\" or a non-empty list of speeds in km/h"),
            ));
        }
    };
    let c = &raw.constraints;
    let ck = key.key("constraints");
    let scale = c.scale_speed_kmh.unwrap_or(DEFAULT_SCALE_SPEED_KMH);
    in_range(
        src,
        ck.key("scale_speed_kmh"),
        scale,
        scale > 0.0,
        "scale_speed_kmh > 0",
    )?;
    let comfort = c.max_body_acc_ms2.unwrap_or(DEFAULT_COMFORT_MS2);
    in_range(
        src,
        ck.key("max_body_acc_ms2"),
        comfort,
        comfort > 0.0,
        "max_body_acc_ms2 > 0",
    )?;
    let constraints = Constraints {
        no_jump: c.no_jump.unwrap_or(true),
        enforcement_kmh: c.enforcement.unwrap_or(true).then_some(scale),
        comfort_ms2: c.comfort.unwrap_or(false).then_some(comfort),
        no_lift_off: c.no_lift_off.unwrap_or(false),
    };
    let s = &raw.solver;
    let sk = key.key("solver");
    let method = match s.method.as_deref().unwrap_or("particle_swarm") {
        "particle_swarm" => Method::ParticleSwarm {
            particles: whole(src, sk.key("particles"), s.particles, 24, 4, 10_000)?,
            iterations: whole(src, sk.key("iterations"), s.iterations, 30, 1, 100_000)? as u64,
            seed: whole(src, sk.key("seed"), s.seed, 1, 0, i64::MAX)? as u64,
        },
        "grid_nelder_mead" => Method::GridNelderMead {
            grid: whole(src, sk.key("grid"), s.grid, 7, 2, 1_000)?,
            iterations: whole(src, sk.key("iterations"), s.iterations, 60, 1, 100_000)? as u64,
        },
        other => {
            return Err(src.error(
                sk.key("method"),
                format!("`{other}`: use `particle_swarm` or `grid_nelder_mead`"),
            ));
        }
    };
    let objective = match raw.objective.as_deref().unwrap_or("distance") {
        "distance" => Objective::Distance,
        "d_class" => Objective::DClass,
        other => {
            return Err(src.error(
                key.key("objective"),
                format!("`{other}`: use `distance` or `d_class`"),
            ));
        }
    };
    let max_d_class_m = c.max_d_class_m;
    if let Some(m) = max_d_class_m {
        in_range(
            src,
            ck.key("max_d_class_m"),
            m,
            m > 0.0,
            "max_d_class_m > 0 m",
        )?;
    }
    let needs_scale = objective == Objective::DClass || max_d_class_m.is_some();
    if needs_scale && !has_scale {
        let k = if objective == Objective::DClass {
            key.key("objective")
        } else {
            ck.key("max_d_class_m")
        };
        return Err(src.error(
            k,
            "the weighing-class distance needs a `[scale]` section in the study",
        ));
    }
    Ok(DesignSpec {
        objective,
        max_d_class_m,
        kind,
        rolling: raw.contact == RawContact::Rolling,
        bounds: b,
        crossing,
        constraints,
        method,
    })
}

/// `[sensitivity]`.
pub fn sensitivity(
    src: &Source,
    raw: &RawSensitivity,
    n_cases: usize,
) -> Result<SensitivitySpec, InputError> {
    let key = KeyPath::root().key("sensitivity");
    let case = raw.case.unwrap_or(0);
    if case < 0 || case as usize >= n_cases {
        return Err(src.error(
            key.key("case"),
            format!("{case} is out of range: 0 <= case < {n_cases}"),
        ));
    }
    let step = raw.step.unwrap_or(0.05);
    in_range(
        src,
        key.key("step"),
        step,
        step > 0.0 && step < 0.5,
        "0 < step < 0.5",
    )?;
    let method = match raw.method.as_deref().unwrap_or("one_at_a_time") {
        "one_at_a_time" => sensitivity::Method::OneAtATime,
        "morris" => sensitivity::Method::Morris {
            trajectories: whole(
                src,
                key.key("trajectories"),
                raw.trajectories,
                10,
                2,
                10_000,
            )?,
            levels: whole(src, key.key("levels"), raw.levels, 4, 2, 100)?,
            seed: whole(src, key.key("seed"), raw.seed, 1, 0, i64::MAX)? as u64,
        },
        other => {
            return Err(src.error(
                key.key("method"),
                format!("`{other}`: use `one_at_a_time` or `morris`"),
            ));
        }
    };
    Ok(SensitivitySpec {
        case: case as usize,
        step,
        method,
    })
}
