//! A drawn study: `[sampling]` and `[[random]]`, resolved into a [`Drawn`] design that gives
//! every run's input values from its number alone.
//!
//! Each `[[random]]` input sets one thing a case is made of: the crossing speed
//! (`speed_kmh`), the payload (`payload_kg`, or `payload_fraction` of each vehicle's rated
//! payload), the vehicle itself (`vehicle`: one of the study's vehicle files, with shares), the
//! road's roughness (`road.gd_n0`, m³, with `[road]`), or any vehicle parameter by its override
//! path (`tandem.damping`, `semitrailer.mass`). The design's point of run `j` in the unit cube
//! is mapped through each input's inverse CDF. Inputs are drawn independently: a correlation
//! between two inputs is not modelled (docs/physics.md section 14).
//!
//! References: docs/physics.md section 14; `crate::uq` for the laws and the designs.

use super::check::Range;
use super::raw::{RawRandom, RawSampling};
use super::source::{InputError, Source};
use crate::keypath::KeyPath;
use crate::model::Vehicle;
use crate::uq::{Design, Distribution, Law, Method, Saltelli};

/// What a drawn input sets.
#[derive(Debug, Clone, PartialEq)]
pub enum Target {
    /// The crossing speed, km/h.
    Speed,
    /// The payload, kg.
    PayloadKg,
    /// The payload as a fraction of the vehicle's rated payload.
    PayloadFraction,
    /// The vehicle: an index into the study's vehicles.
    Vehicle,
    /// The ISO 8608 roughness `G_d(n_0)`, m³.
    RoadGd,
    /// The rough road's realisation: a value in `[0, 1)` whose bits pick the road's phases
    /// (docs/physics.md section 14), so that runs with the same value cross the same road.
    RoadRealisation,
    /// A vehicle parameter, by its override path.
    Parameter(String),
}

impl Target {
    /// The summary's column of the drawn value.
    pub fn column(&self) -> String {
        match self {
            Target::Speed => "speed_kmh".into(),
            Target::PayloadKg => "payload_kg".into(),
            Target::PayloadFraction => "payload_fraction".into(),
            Target::Vehicle => "vehicle".into(),
            Target::RoadGd => "road_gd_n0_m3".into(),
            Target::RoadRealisation => "road_realisation".into(),
            Target::Parameter(p) => p.clone(),
        }
    }
}

/// One `[[random]]` input.
#[derive(Debug, Clone)]
pub struct RandomInput {
    pub target: Target,
    pub dist: Distribution,
}

/// The unit-cube points of the runs: plain, or Saltelli's for Sobol indices.
#[derive(Debug, Clone)]
enum Points {
    Plain(Design),
    Saltelli(Saltelli),
}

/// A resolved drawn design.
#[derive(Debug, Clone)]
pub struct Drawn {
    pub method: Method,
    /// Base samples `n` (a Saltelli design runs `n·(d + 2)`).
    pub n: usize,
    pub seed: u64,
    /// The probability `p` of the design distance `d_p` (`[sampling] p`, default 0.95).
    pub p: f64,
    pub inputs: Vec<RandomInput>,
    points: Points,
}

impl Drawn {
    /// Number of runs per combination of the listed values.
    pub fn n_runs(&self) -> usize {
        match &self.points {
            Points::Plain(d) => d.n(),
            Points::Saltelli(s) => s.n_runs(),
        }
    }

    /// Whether the runs form a Saltelli design (`[sensitivity] sobol = true`).
    pub fn is_saltelli(&self) -> bool {
        matches!(self.points, Points::Saltelli(_))
    }

    /// The drawn value of every input in run `run`, in the order of `inputs` (a vehicle as its
    /// index). Computed from the run's number alone: the same on any thread and any shard.
    pub fn values(&self, run: usize) -> Vec<f64> {
        let mut u = vec![0.0; self.inputs.len()];
        match &self.points {
            Points::Plain(d) => d.point(run, &mut u),
            Points::Saltelli(s) => s.point(run, &mut u),
        }
        self.inputs
            .iter()
            .zip(&u)
            .map(|(inp, &u)| inp.dist.quantile(u))
            .collect()
    }

    /// Whether `target` is drawn.
    pub fn draws(&self, target: &Target) -> bool {
        self.inputs.iter().any(|i| &i.target == target)
    }

    /// The smallest and largest values a drawn input can take (its truncation, a uniform's
    /// ends, a discrete law's extreme values), each `None` where unbounded; `None` when the
    /// input is not drawn.
    pub fn bounds(&self, target: &Target) -> Option<(Option<f64>, Option<f64>)> {
        let i = self.inputs.iter().find(|i| &i.target == target)?;
        Some(bounds(&i.dist))
    }

    /// The position of `target` among the inputs.
    pub fn index_of(&self, target: &Target) -> Option<usize> {
        self.inputs.iter().position(|i| &i.target == target)
    }
}

/// The smallest and largest values `d` can take, each `None` where unbounded.
fn bounds(d: &Distribution) -> (Option<f64>, Option<f64>) {
    (lower(d), upper(d))
}

fn lower(d: &Distribution) -> Option<f64> {
    let law = match &d.law {
        Law::Uniform { min, .. } => Some(*min),
        Law::Discrete { values, .. } => values.iter().copied().reduce(f64::min),
        Law::LogNormal { .. } => Some(0.0),
        Law::Normal { .. } => None,
    };
    match (law, d.lo) {
        (Some(a), Some(b)) => Some(a.max(b)),
        (a, b) => a.or(b),
    }
}

fn upper(d: &Distribution) -> Option<f64> {
    let law = match &d.law {
        Law::Uniform { max, .. } => Some(*max),
        Law::Discrete { values, .. } => values.iter().copied().reduce(f64::max),
        _ => None,
    };
    match (law, d.hi) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, b) => a.or(b),
    }
}

/// Resolves `[sampling]` and `[[random]]`; `None` when the study draws nothing. `vehicles` are
/// the study's vehicle files; `sobol` asks for a Saltelli design.
pub fn resolve(
    src: &Source,
    sampling: Option<&RawSampling>,
    random: &[RawRandom],
    vehicles: &[Vehicle],
    sobol: bool,
) -> Result<Option<Drawn>, InputError> {
    let root = KeyPath::root();
    let Some(s) = sampling else {
        if !random.is_empty() {
            return Err(src.error(
                root.key("random").index(0),
                "a drawn study needs `[sampling]` (method, n, seed) beside its `[[random]]` \
                 inputs",
            ));
        }
        return Ok(None);
    };
    if random.is_empty() {
        return Err(src.error(
            root.key("sampling"),
            "`[sampling]` draws nothing: give at least one `[[random]]` input",
        ));
    }
    let key = root.key("sampling");
    let (method, n, seed, p) = sampling_keys(src, &key, s)?;
    let mut inputs = Vec::with_capacity(random.len());
    for (i, r) in random.iter().enumerate() {
        let k = root.key("random").index(i);
        let input = resolve_input(src, &k, r, vehicles)?;
        if inputs
            .iter()
            .any(|x: &RandomInput| x.target == input.target)
        {
            return Err(src.error(
                k.key("path"),
                format!("`{}` is drawn twice: draw each input once", r.path),
            ));
        }
        if let Some(other) = same_parameter(&inputs, &input, vehicles) {
            return Err(src.error(
                k.key("path"),
                format!(
                    "`{other}` and `{}` name the same parameter (the root body's own name and \
                     `body` are one): draw it once",
                    r.path
                ),
            ));
        }
        inputs.push(input);
    }
    if inputs.iter().any(|i| i.target == Target::PayloadKg)
        && inputs.iter().any(|i| i.target == Target::PayloadFraction)
    {
        return Err(src.error(
            root.key("random"),
            "draw the payload once: as `payload_kg` or as `payload_fraction`, not both",
        ));
    }
    for (i, input) in inputs.iter().enumerate() {
        check_listed_range(src, &root.key("random").index(i), input)?;
    }
    let d = inputs.len();
    let points = if sobol {
        Points::Saltelli(Saltelli::new(method, n, d, seed).map_err(|e| src.error(key.key("n"), e))?)
    } else {
        Points::Plain(Design::new(method, n, d, seed).map_err(|e| src.error(key.key("n"), e))?)
    };
    Ok(Some(Drawn {
        method,
        n,
        seed,
        p,
        inputs,
        points,
    }))
}

/// A drawn payload or roughness can take only the values its listed form may: a payload of at
/// least 0 kg, a fraction from 0 to 2, a roughness above 0 m³. Its law's or truncation's ends
/// must lie in that range, and a law unbounded towards an end of the range needs `min` or `max`
/// there; a lognormal law is positive by itself. A drawn speed's ends are checked with the
/// speeds; a drawn vehicle parameter's values are checked case by case, an out-of-range value
/// being that case's outcome.
fn check_listed_range(src: &Source, k: &KeyPath, input: &RandomInput) -> Result<(), InputError> {
    let (range, name, path) = match input.target {
        Target::PayloadKg => (Range::at_least(0.0).unit("kg"), "payload", "payload_kg"),
        Target::PayloadFraction => (
            Range::closed(0.0, super::check::MAX_PAYLOAD_FRACTION),
            "payload_fraction",
            "payload_fraction",
        ),
        Target::RoadGd => (Range::above(0.0).unit("m³"), "gd_n0", "road.gd_n0"),
        _ => return Ok(()),
    };
    let d = &input.dist;
    let discrete = matches!(d.law, Law::Discrete { .. });
    let positive_law = matches!(d.law, Law::LogNormal { .. }) && d.lo.is_none();
    let (needs_lo, needs_hi) = range.ends();
    let ends = [
        (lower(d), "min", needs_lo && !positive_law),
        (upper(d), "max", needs_hi),
    ];
    for (end, key, needed) in ends {
        match end {
            Some(v) if !(positive_law && key == "min") => {
                let at = if discrete && d.lo.is_none() && d.hi.is_none() {
                    "values"
                } else {
                    key
                };
                range.clone().named(name).check(src, k.key(at), v)?;
            }
            None if needed => {
                return Err(src.error(
                    k.key(key),
                    format!(
                        "a drawn `{path}` must stay within {}: give `{key}` to truncate the \
                         `{}` law",
                        range.describe(name),
                        law_name(&d.law)
                    ),
                ));
            }
            _ => {}
        }
    }
    Ok(())
}

/// The name a study file gives `law`.
fn law_name(law: &Law) -> &'static str {
    match law {
        Law::Uniform { .. } => "uniform",
        Law::Normal { .. } => "normal",
        Law::LogNormal { .. } => "lognormal",
        Law::Discrete { .. } => "discrete",
    }
}

/// `[sampling]`'s method, `n`, seed and `p`.
fn sampling_keys(
    src: &Source,
    key: &KeyPath,
    s: &RawSampling,
) -> Result<(Method, usize, u64, f64), InputError> {
    let method = match s.method.as_deref().unwrap_or("sobol") {
        "sobol" => Method::Sobol,
        "lhs" => Method::Lhs,
        other => {
            return Err(src.error(
                key.key("method"),
                format!("unknown sampling method `{other}`: use \"sobol\" or \"lhs\""),
            ));
        }
    };
    let n =
        Range::closed(2.0, 1e7)
            .named("n")
            .check_whole(src, key.key("n"), s.n.unwrap_or(1024))?;
    // The Sobol scramble takes a 32-bit seed: a larger one would fold onto a smaller one and
    // draw the same points.
    let seed = Range::closed(0.0, f64::from(u32::MAX))
        .named("seed")
        .note("the scramble's 32 bits")
        .check_whole(src, key.key("seed"), s.seed.unwrap_or(0))? as u64;
    let p =
        Range::open_closed(0.0, 1.0)
            .named("p")
            .check(src, key.key("p"), s.p.unwrap_or(0.95))?;
    Ok((method, n, seed, p))
}

/// The path of an input drawn before `input` that names the same vehicle parameter in some
/// vehicle under another path (`body.mass` and `tractor.mass`, say).
fn same_parameter<'a>(
    inputs: &'a [RandomInput],
    input: &RandomInput,
    vehicles: &[Vehicle],
) -> Option<&'a str> {
    let Target::Parameter(path) = &input.target else {
        return None;
    };
    inputs.iter().find_map(|x| match &x.target {
        Target::Parameter(other) => vehicles
            .iter()
            .any(|v| matches!((v.locate(other), v.locate(path)), (Ok(a), Ok(b)) if a == b))
            .then_some(other.as_str()),
        _ => None,
    })
}

/// One `[[random]]` table at `k`.
fn resolve_input(
    src: &Source,
    k: &KeyPath,
    r: &RawRandom,
    vehicles: &[Vehicle],
) -> Result<RandomInput, InputError> {
    let target = match r.path.as_str() {
        "speed_kmh" => Target::Speed,
        "payload_kg" => Target::PayloadKg,
        "payload_fraction" => Target::PayloadFraction,
        "vehicle" => Target::Vehicle,
        "road.gd_n0" => Target::RoadGd,
        "road.realisation" => Target::RoadRealisation,
        path => {
            for v in vehicles {
                v.locate(path).map_err(|e| {
                    src.error(
                        k.key("path"),
                        format!(
                            "{e}; a drawn input is `speed_kmh`, `payload_kg`, \
                             `payload_fraction`, `vehicle`, `road.gd_n0`, \
                             `road.realisation` or a vehicle parameter's override path"
                        ),
                    )
                })?;
            }
            Target::Parameter(path.to_owned())
        }
    };
    let law = law(src, k, r, &target, vehicles.len())?;
    let truncate = |v: Option<f64>| v.filter(|_| r.dist != "uniform");
    let dist = Distribution::new(law, truncate(r.min), truncate(r.max))
        .map_err(|e| src.error(k.key(key_of(&e, r)), e))?;
    Ok(RandomInput { target, dist })
}

/// The key a law's error is about: the parameter its message starts with, the truncation
/// bounds for a probability the bounds exclude, else `dist`.
fn key_of(message: &str, r: &RawRandom) -> &'static str {
    let first = match message.split([' ', ',', ':']).next().unwrap_or("") {
        // "share 2 of 5 must be >= 0": one of the `shares`.
        "share" => "shares",
        // "value 1 of 2 must be a finite number": one of the `values`.
        "value" => "values",
        word => word,
    };
    let named = [
        "sd", "sigma", "mean", "mu", "min", "max", "shares", "values",
    ]
    .into_iter()
    .find(|k| *k == first);
    match named {
        Some(k) => k,
        None if message.contains("truncation") || message.contains("bounds") => {
            if r.max.is_some() {
                "max"
            } else {
                "min"
            }
        }
        None => "dist",
    }
}

/// The law of one `[[random]]` table.
fn law(
    src: &Source,
    k: &KeyPath,
    r: &RawRandom,
    target: &Target,
    n_vehicles: usize,
) -> Result<Law, InputError> {
    let need = |name: &str, v: Option<f64>| {
        v.ok_or_else(|| src.error(k.key(name), format!("`{}` needs `{name}`", r.dist)))
    };
    if *target == Target::Vehicle && r.dist != "discrete" {
        return Err(src.error(
            k.key("dist"),
            "the vehicle is drawn from a discrete law: dist = \"discrete\" with one share per \
             file of `vehicles`",
        ));
    }
    if *target == Target::RoadRealisation {
        return realisation_law(src, k, r);
    }
    if !["uniform", "normal", "lognormal", "discrete"].contains(&r.dist.as_str()) {
        return Err(src.error(
            k.key("dist"),
            format!(
                "unknown distribution `{}`: use \"uniform\" (min, max), \"normal\" (mean, sd), \
                 \"lognormal\" (mu, sigma) or \"discrete\" (values, shares)",
                r.dist
            ),
        ));
    }
    let given = law_keys_given(r);
    let takes: &[&str] = match r.dist.as_str() {
        "uniform" => &[],
        "normal" => &["mean", "sd"],
        "lognormal" => &["mu", "sigma"],
        _ => &["values", "shares"],
    };
    if let Some((key, _)) = given.iter().find(|(k, g)| *g && !takes.contains(k)) {
        return Err(src.error(
            k.key(key),
            format!(
                "a {} law takes no `{key}`: it takes {}",
                r.dist,
                match r.dist.as_str() {
                    "uniform" => "`min` and `max`",
                    "normal" => "`mean` and `sd` (and `min`, `max` to truncate)",
                    "lognormal" => "`mu` and `sigma` (and `min`, `max` to truncate)",
                    _ => "`values` and `shares` (and `min`, `max` to truncate)",
                }
            ),
        ));
    }
    Ok(match r.dist.as_str() {
        "uniform" => Law::Uniform {
            min: need("min", r.min)?,
            max: need("max", r.max)?,
        },
        "normal" => Law::Normal {
            mean: need("mean", r.mean)?,
            sd: need("sd", r.sd)?,
        },
        "lognormal" => Law::LogNormal {
            mu: need("mu", r.mu)?,
            sigma: need("sigma", r.sigma)?,
        },
        _ => discrete(src, k, r, target, n_vehicles)?,
    })
}

/// Which of a law's own keys (all but `min` and `max`) `r` gives.
fn law_keys_given(r: &RawRandom) -> [(&'static str, bool); 6] {
    [
        ("mean", r.mean.is_some()),
        ("sd", r.sd.is_some()),
        ("mu", r.mu.is_some()),
        ("sigma", r.sigma.is_some()),
        ("values", r.values.is_some()),
        ("shares", r.shares.is_some()),
    ]
}

/// The law of the road's realisation: uniform on `[0, 1)`, written `dist = "uniform"` with no
/// other key (or with `min = 0`, `max = 1`).
fn realisation_law(src: &Source, k: &KeyPath, r: &RawRandom) -> Result<Law, InputError> {
    let unit = Law::Uniform { min: 0.0, max: 1.0 };
    let ends = [
        ("min", r.min.is_some_and(|v| v != 0.0)),
        ("max", r.max.is_some_and(|v| v != 1.0)),
    ];
    let extra = ends
        .into_iter()
        .chain(law_keys_given(r))
        .find(|(_, given)| *given);
    let key = match extra {
        _ if r.dist != "uniform" => "dist",
        Some((key, _)) => key,
        None => return Ok(unit),
    };
    Err(src.error(
        k.key(key),
        "the road's realisation is drawn uniformly on [0, 1): write dist = \"uniform\" and no \
         other key; the value picks the road's random phases",
    ))
}

/// A discrete law: `values` with `shares` (the vehicle: the study's vehicles, by index).
fn discrete(
    src: &Source,
    k: &KeyPath,
    r: &RawRandom,
    target: &Target,
    n_vehicles: usize,
) -> Result<Law, InputError> {
    let values = if *target == Target::Vehicle {
        if r.values.is_some() {
            return Err(src.error(
                k.key("values"),
                "a drawn vehicle takes no `values`: it is one of the study's `vehicles`, with \
                 one share per file in `shares`",
            ));
        }
        (0..n_vehicles).map(|i| i as f64).collect()
    } else {
        r.values.clone().ok_or_else(|| {
            src.error(
                k.key("values"),
                "\"discrete\" needs `values` (and `shares`, equal when left out)",
            )
        })?
    };
    let shares = r.shares.clone().unwrap_or_else(|| vec![1.0; values.len()]);
    if shares.len() != values.len() {
        return Err(src.error(
            k.key("shares"),
            format!(
                "{} shares for {} {}",
                shares.len(),
                values.len(),
                if r.values.is_none() {
                    "vehicle files: give one share per file of `vehicles`, in its order"
                } else {
                    "values: give one share per value"
                }
            ),
        ));
    }
    Ok(Law::Discrete { values, shares })
}
