//! The `[settings]` and `[scale]` tables resolved, and the checks that tie the time step to
//! what the cases need: enough samples to resolve the bump, and few enough that every case
//! runs in bounded memory.
//!
//! A case stores its samples from the first tyre meeting the bump to the proven horizon (plain
//! stepping, `sim::case::run_case_stepped`, keeps every one): at most
//! `n = (L/v_min + horizon_safety·max_horizon + t_scale)/dt`, where `L` is the distance from the
//! first tyre meeting the bump to the last leaving it (wheelbase plus the bump's support, which a
//! rolling tyre widens by at most its radius each side), `v_min` the slowest speed (a study's
//! own, its design optimiser's and its sensitivity screening's: `resolve.rs`), and, with a
//! `[scale]`, `t_scale = (search_to + platform_length + wheelbase)/v_min`, the time for the last
//! axle to cross the farthest platform. A time step for which `n` exceeds
//! [`MAX_SAMPLES_PER_CASE`] is refused.
//!
//! References: docs/physics.md sections 4 and 9; `studies/README.md` (`[settings]`, `[scale]`).

use super::Bump;
use super::check::{Range, num};
use super::raw::{RawScale, RawSettings};
use super::source::{InputError, Source};
use crate::keypath::KeyPath;
use crate::model::{Signal, Vehicle};
use crate::sim::Settings;
use crate::sim::weigh::{OIML_CLASSES, Scale, class_mpe};

/// Most samples one case may store. Each sample holds every output signal (about a dozen
/// numbers), so a case stays near 1 GB at most; the default settings need about 2.4·10⁵ samples
/// at the slowest speed of the paper study.
pub const MAX_SAMPLES_PER_CASE: f64 = 1e7;

/// The `[settings]` table; `n_axles` is the fewest axles of any vehicle (for `axle{i}`).
pub fn resolve_settings(
    src: &Source,
    raw: &RawSettings,
    n_bodies: usize,
    n_axles: usize,
) -> Result<Settings, InputError> {
    let key = KeyPath::root().key("settings");
    let d = Settings::default();
    let dt = raw.dt.unwrap_or(d.dt);
    let dt = Range::open_closed(0.0, 0.01)
        .unit("s")
        .check(src, key.key("dt"), dt)?;
    let epsilon = raw.epsilon.unwrap_or(d.epsilon);
    let epsilon = Range::open(0.0, 1.0).check(src, key.key("epsilon"), epsilon)?;
    let max_horizon = raw.max_horizon.unwrap_or(d.max_horizon);
    let max_horizon = Range::open_closed(0.0, 3600.0).unit("s").check(
        src,
        key.key("max_horizon"),
        max_horizon,
    )?;
    let horizon_safety = raw.horizon_safety.unwrap_or(d.horizon_safety);
    let horizon_safety =
        Range::closed(1.0, 10.0).check(src, key.key("horizon_safety"), horizon_safety)?;
    let criterion = match raw.criterion.as_deref() {
        None => d.criterion,
        Some(name) => parse_criterion(name, n_bodies, n_axles).ok_or_else(|| {
            let bodies = match n_bodies {
                0 | 1 => String::new(),
                2 => ", `body2`, `pitch2`".into(),
                n => format!(", `body2`/`pitch2` to `body{n}`/`pitch{n}`"),
            };
            src.error(
                key.key("criterion"),
                format!(
                    "`{name}` is not a signal: use `body`, `pitch`{bodies} or `axle1` to \
                     `axle{n_axles}`"
                ),
            )
        })?,
    };
    Ok(Settings {
        dt,
        epsilon,
        criterion,
        max_horizon,
        horizon_safety,
        keep_series: false,
        scale: None,
        tyre: raw.tyre.map_or(d.tyre, |t| t.law()),
        decay: raw.decay.map_or(d.decay, |c| c.criterion()),
    })
}

/// A criterion signal by name: `body`, `pitch` (the root body's), `body{k}` or `pitch{k}` with
/// 2 <= k <= n_bodies (a further body's, docs/physics.md section 13), or `axle{i}` with
/// 1 <= i <= n_axles.
pub fn parse_criterion(name: &str, n_bodies: usize, n_axles: usize) -> Option<Signal> {
    // The number as it is written: digits alone, no sign and no leading zero (`body02` is not
    // `body2`).
    let numbered = |prefix: &str| -> Option<usize> {
        let digits = name.strip_prefix(prefix)?;
        let plain = digits.bytes().all(|c| c.is_ascii_digit()) && !digits.starts_with('0');
        plain.then(|| digits.parse().ok()).flatten()
    };
    match name {
        "body" => Some(Signal::BodyAcc),
        "pitch" => Some(Signal::PitchAcc),
        _ => {
            if let Some(i) = numbered("axle") {
                (1..=n_axles).contains(&i).then(|| Signal::AxleAcc(i - 1))
            } else if let Some(k) = numbered("body") {
                (2..=n_bodies)
                    .contains(&k)
                    .then(|| Signal::BodyAccOf(k - 1))
            } else {
                let k = numbered("pitch")?;
                (2..=n_bodies)
                    .contains(&k)
                    .then(|| Signal::PitchAccOf(k - 1))
            }
        }
    }
}

fn dt_key() -> KeyPath {
    KeyPath::root().key("settings").key("dt")
}

/// The hold must resolve the bump: at least 10 samples while a tyre crosses it at the fastest
/// speed (km/h).
pub fn check_dt(
    src: &Source,
    s: &Settings,
    bumps: &[Bump],
    speeds: &[f64],
) -> Result<(), InputError> {
    let v_max = speeds.iter().copied().fold(0.0, f64::max) / 3.6;
    let narrowest = bumps
        .iter()
        .map(|b| b.profile.width())
        .fold(f64::INFINITY, f64::min);
    let limit = narrowest / v_max / 10.0;
    let range = Range::at_most(limit)
        .unit("s")
        .note("a tenth of the time the fastest speed takes to cross the narrowest bump");
    if !range.contains(s.dt) {
        return Err(src.error(
            dt_key(),
            format!("{} s is out of range: {}", num(s.dt), range.describe("dt")),
        ));
    }
    Ok(())
}

/// The longest distance a tyre is on one of `bumps`, m: the width, widened by at most the
/// tyre's reach each side ([`super::ContactKind::reach`]: its radius rolling, its cam's half
/// length and half spacing under envelope contact) for the vehicles `vehicles`.
pub fn bump_support(bumps: &[Bump], vehicles: &[Vehicle]) -> f64 {
    bumps
        .iter()
        .map(|b| {
            let reach = vehicles
                .iter()
                .map(|v| b.contact.reach(v))
                .fold(0.0, f64::max);
            b.profile.width() + 2.0 * reach
        })
        .fold(0.0, f64::max)
}

/// Every case must store at most [`MAX_SAMPLES_PER_CASE`] samples (see the module header):
/// `v_min_kmh` is the slowest speed, `wheelbase` the longest wheelbase and `support` the longest
/// [`bump_support`] (m).
pub fn check_samples(
    src: &Source,
    s: &Settings,
    v_min_kmh: f64,
    wheelbase: f64,
    support: f64,
) -> Result<(), InputError> {
    let v = v_min_kmh / 3.6;
    let mut parts = vec![
        ((wheelbase + support) / v, "crossing"),
        (
            s.horizon_safety * s.max_horizon,
            "horizon_safety·max_horizon",
        ),
    ];
    if let Some(scale) = &s.scale {
        parts.push((
            (scale.d_max + scale.platform + wheelbase) / v,
            "scale search",
        ));
    }
    let t: f64 = parts.iter().map(|p| p.0).sum();
    let n = t / s.dt;
    if n <= MAX_SAMPLES_PER_CASE {
        return Ok(());
    }
    let what: Vec<String> = parts
        .iter()
        .map(|(t, w)| format!("{} s {w}", num(*t)))
        .collect();
    Err(src.error(
        dt_key(),
        format!(
            "{} s is out of range: a case at {} km/h would store {} samples ({}), more than \
             the limit of {} per case: use dt >= {} s, a shorter settings.max_horizon or faster \
             speeds",
            num(s.dt),
            num(v_min_kmh),
            num(n),
            what.join(" + "),
            num(MAX_SAMPLES_PER_CASE),
            num(t / MAX_SAMPLES_PER_CASE),
        ),
    ))
}

/// `[scale]`: the weighing platform and the search for `d_class` (docs/physics.md section 9).
pub fn resolve_scale(src: &Source, raw: &RawScale) -> Result<Scale, InputError> {
    let key = KeyPath::root().key("scale");
    let platform = raw.platform_length.unwrap_or(3.0);
    let platform =
        Range::open_closed(0.0, 50.0)
            .unit("m")
            .check(src, key.key("platform_length"), platform)?;
    let d_max = raw.search_to.unwrap_or(40.0);
    let d_max = Range::open_closed(0.0, 500.0)
        .unit("m")
        .check(src, key.key("search_to"), d_max)?;
    let d_step = raw.search_step.unwrap_or(0.05);
    let d_step = Range::closed(d_max / 100_000.0, d_max)
        .unit("m")
        .note("at most 100000 steps up to search_to")
        .check(src, key.key("search_step"), d_step)?;
    if let Some(p) = raw.planned_distance_m {
        Range::closed(0.0, d_max)
            .unit("m")
            .note("up to search_to")
            .check(src, key.key("planned_distance_m"), p)?;
    }
    let class = raw.class.clone().unwrap_or_else(|| "1".into());
    if class_mpe(&class).is_none() {
        let names: Vec<&str> = OIML_CLASSES.iter().map(|c| c.0).collect();
        return Err(src.error(
            key.key("class"),
            format!(
                "`{class}` is not an OIML R134 vehicle-mass class: use one of {}",
                names.join(", ")
            ),
        ));
    }
    if let Some(other) = raw.estimator.as_deref().filter(|e| *e != "mean") {
        return Err(src.error(
            key.key("estimator"),
            format!("`{other}`: the estimator built in is `mean`"),
        ));
    }
    let pct = |k: &str, v: Option<f64>| -> Result<Option<f64>, InputError> {
        v.map(|v| Range::open(0.0, 100.0).unit("%").check(src, key.key(k), v))
            .transpose()
            .map(|v| v.map(|v| v / 100.0))
    };
    Ok(Scale {
        platform,
        d_max,
        d_step,
        planned: raw.planned_distance_m,
        class,
        axle_limit: pct("axle_limit_pct", raw.axle_limit_pct)?,
        group_limit: pct("group_limit_pct", raw.group_limit_pct)?,
    })
}
