//! Which parameters the answer hangs on: one-at-a-time elasticities, or Morris screening.
//!
//! Around a base case of the study, every vehicle parameter (masses, pitch inertia, CoG
//! position, axle positions, spring and damper rates, tyre rates and damping, payload bay), the
//! payload, the speed and the bump dimensions is perturbed by ±δ (relative). The elasticity of an
//! output `y` to a parameter `x` is the central difference
//! `E = (y(x·(1+δ)) - y(x·(1-δ))) / (2·δ·y(x))`: the relative change of the output per relative
//! change of the input. Outputs: the required distance and the peak accelerations. A parameter
//! whose base value is 0 (a tyre damping of 0, the front axle's position) has no relative
//! perturbation and is left out, said so.
//!
//! The distances are by the spec's decay criterion, the envelope by default (docs/physics.md
//! section 12): the paper's last crossing is a staircase, on which a difference measures the
//! steps. Whatever the criterion, the distance's central difference at `±δ` is checked against
//! the one at `±δ/2`: on a smooth output they agree to `O(δ²)`; where they differ by more than
//! the spec's tolerance times the larger (plus [`SMOOTHNESS_FLOOR`]) the parameter is marked
//! non-smooth, listed after the smooth ones with both values, never ranked among them.
//!
//! Morris screening moves every factor over `[x·(1-δ), x·(1+δ)]` on a `p`-level grid along `r`
//! random one-at-a-time trajectories; each step gives an elementary effect
//! `EE = (y(u + Δ·e_i) - y(u))/Δ` in the factor's unit range, `Δ = p/(2(p-1))`; `μ*` is the
//! mean of `|EE|` (overall influence) and `σ` their standard deviation (non-linearity and
//! interactions).
//!
//! The simulations of a screening are independent; they run as the [`Par`] given says, on a
//! pool of that many threads or on the calling thread, with the same result.
//!
//! References: A. Saltelli et al., *Global Sensitivity Analysis: The Primer*, Wiley 2008,
//! ch. 3 (Morris, with the μ* of Campolongo et al. 2007); M. D. Morris, Technometrics 33(2), 1991.

use std::sync::atomic::{AtomicBool, Ordering};

use rand::{Rng, SeedableRng};

use super::OptimizeError;
use crate::model::{ParamId, Signal};
use crate::road::Profile;
use crate::run::setup::{VehicleSetup, case_settings};
use crate::run::{Par, RunError, map_items};
use crate::sim::{DecayCriterion, Settings, Workspace, run_case};
use crate::study::spec::{SMOOTHNESS_FLOOR, SensitivityMethod, SensitivitySpec};
use crate::study::{Bump, Case, ContactKind, Study};

/// What one simulation gives for the screening.
#[derive(Debug, Clone, PartialEq)]
pub struct Outputs {
    pub distance: Option<f64>,
    /// Peaks of body, pitch, then each axle.
    pub peaks: Vec<f64>,
}

/// One perturbed parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Factor {
    /// `tandem.damping`, `payload_kg`, `speed_kmh`, `bump.height`, ...
    pub name: String,
    pub base: f64,
    pub perturbs: Perturbed,
}

/// What a factor moves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Perturbed {
    /// A parameter of the base case's vehicle, located in its own table.
    Vehicle(ParamId),
    /// The payload, kg.
    Payload,
    /// The crossing speed, km/h.
    Speed,
    /// A dimension of the bump (`height`, `width`, `ramp`), m.
    Bump(&'static str),
}

/// One row of the one-at-a-time table.
#[derive(Debug, Clone, PartialEq)]
pub struct Elasticity {
    pub factor: Factor,
    pub minus: Outputs,
    pub plus: Outputs,
    /// Elasticity of the required distance.
    pub distance: Option<f64>,
    /// The same by the central difference at `±δ/2`.
    pub distance_half: Option<f64>,
    /// Whether the two agree (`None` when either is missing): `Some(false)` marks the
    /// parameter non-smooth.
    pub smooth: Option<bool>,
    /// Elasticities of the peaks (body, pitch, axles).
    pub peaks: Vec<Option<f64>>,
}

/// One row of the Morris table.
#[derive(Debug, Clone, PartialEq)]
pub struct MorrisRow {
    pub factor: Factor,
    /// μ* and σ of the required distance's elementary effects, m.
    pub distance_mu_star: f64,
    pub distance_sigma: f64,
    /// μ* and σ of the peak body acceleration's, m/s².
    pub body_mu_star: f64,
    pub body_sigma: f64,
}

/// The screening's result.
#[derive(Debug, Clone, PartialEq)]
pub struct Sensitivity {
    pub base: Outputs,
    /// Output names, matching `Outputs::peaks`.
    pub peak_names: Vec<String>,
    /// One-at-a-time rows, ranked by |elasticity of the distance| (largest first).
    pub elasticities: Vec<Elasticity>,
    /// Morris rows, ranked by distance μ*, when Morris was asked for.
    pub morris: Vec<MorrisRow>,
    /// Parameters left out (zero base value), with why.
    pub skipped: Vec<String>,
    pub evaluations: usize,
    /// The decay criterion of every distance the screening measured.
    pub decay: DecayCriterion,
}

/// The base point and how to move each factor.
struct Setup {
    /// The base case's vehicle, its model's tyres in its variant (so that a factor on a tyre's
    /// damping moves the simulated value).
    vehicle: VehicleSetup,
    speed_kmh: f64,
    profile: Profile,
    contact: ContactKind,
    settings: Settings,
}

impl Setup {
    /// Simulates with factor values `x` (one per factor, in `factors` order).
    fn run(&self, factors: &[Factor], x: &[f64]) -> Outputs {
        let mut v = self.vehicle.clone();
        let mut speed = self.speed_kmh;
        let mut dims: Vec<(&str, f64)> = Vec::new();
        for (f, value) in factors.iter().zip(x) {
            match f.perturbs {
                Perturbed::Payload => v.payload_kg = *value,
                Perturbed::Speed => speed = *value,
                Perturbed::Bump(dim) => dims.push((dim, *value)),
                Perturbed::Vehicle(id) => v.variant.set_value(id, *value),
            }
        }
        let profile = self
            .profile
            .with_dimensions(&dims)
            .expect("bump factors are the dimensions of the profile's own shape");
        let failed = Outputs {
            distance: None,
            peaks: vec![
                f64::NAN;
                Signal::peaks_of(v.variant.bodies.len(), v.variant.n_axles()).len()
            ],
        };
        let Ok(plant) = v.plant() else {
            return failed;
        };
        let bump = Bump {
            name: String::new(),
            profile,
            contact: self.contact,
        };
        let Ok(paths) = bump.paths(&plant.vehicle) else {
            return failed;
        };
        let r = run_case(
            &plant,
            &paths,
            speed / 3.6,
            &self.settings,
            &mut Workspace::default(),
        );
        let signals = Signal::peaks_of(plant.vehicle.bodies.len(), plant.vehicle.n_axles());
        Outputs {
            distance: r.required_distance.clone().ok(),
            peaks: signals
                .iter()
                .map(|s| r.signal(*s).map_or(f64::NAN, |x| x.peak))
                .collect(),
        }
    }
}

/// The factors of a base case: vehicle parameters, payload, speed, bump dimensions; those with
/// a zero base value are returned apart.
pub fn factors(study: &Study, case: &Case) -> (Vec<Factor>, Vec<String>) {
    let v = &VehicleSetup::of(study, case.vehicle, case.load, case.model).unladen();
    let bump = &study.bumps[case.bump];
    let mut all: Vec<(String, f64, Perturbed)> = v
        .parameters()
        .into_iter()
        .filter(|p| p.dynamic)
        .map(|p| (p.path, p.value, Perturbed::Vehicle(p.id)))
        .collect();
    let payload = study.loads[case.load].payload.kg(v);
    all.push(("payload_kg".into(), payload, Perturbed::Payload));
    all.push(("speed_kmh".into(), case.speed_kmh, Perturbed::Speed));
    for (dim, value) in bump.profile.dimensions() {
        all.push((format!("bump.{dim}"), value, Perturbed::Bump(dim)));
    }
    let mut keep = Vec::new();
    let mut skipped = Vec::new();
    for (name, base, perturbs) in all {
        if base == 0.0 {
            skipped.push(format!("{name} (base value 0: no relative perturbation)"));
        } else {
            keep.push(Factor {
                name,
                base,
                perturbs,
            });
        }
    }
    (keep, skipped)
}

fn central(minus: Option<f64>, plus: Option<f64>, base: Option<f64>, step: f64) -> Option<f64> {
    let (m, p, b) = (minus?, plus?, base?);
    let e = (p - m) / (2.0 * step * b);
    e.is_finite().then_some(e)
}

/// Runs the screening of `spec` on `study`, its simulations run as `par` says (the result is the
/// same for every `par`).
pub fn screen(
    study: &Study,
    spec: &SensitivitySpec,
    par: Par,
) -> Result<Sensitivity, OptimizeError> {
    screen_until(study, spec, par, &AtomicBool::new(false))
}

/// As [`screen`], given up once `stop` is set (by another thread): no factor's runs nor
/// trajectory start after that, and the screening ends with [`RunError::Stopped`]. A screening
/// that is not stopped gives what [`screen`] gives.
pub fn screen_until(
    study: &Study,
    spec: &SensitivitySpec,
    par: Par,
    stop: &AtomicBool,
) -> Result<Sensitivity, OptimizeError> {
    let cases = study.cases();
    let case = *cases.get(spec.case).ok_or(OptimizeError::CaseOutOfRange {
        case: spec.case,
        cases: cases.len(),
    })?;
    let bump = &study.bumps[case.bump];
    let vehicle = VehicleSetup {
        // The screening measures distances and peaks, not comfort: no seat filter to step.
        comfort: false,
        ..VehicleSetup::of(study, case.vehicle, case.load, case.model)
    }
    .with_tyres_in_variant();
    let n_axles = vehicle.variant.n_axles();
    let setup = Setup {
        vehicle,
        speed_kmh: case.speed_kmh,
        profile: bump.profile.clone(),
        contact: study.contact(&case),
        settings: Settings {
            decay: spec.decay,
            ..case_settings(study, case.model)
        },
    };
    let (factors, skipped) = factors(study, &case);
    let base_x: Vec<f64> = factors.iter().map(|f| f.base).collect();
    let base = setup.run(&factors, &base_x);
    let n_bodies = setup.vehicle.variant.bodies.len();
    let peak_names = Signal::peaks_of(n_bodies, n_axles)
        .iter()
        .map(Signal::name)
        .collect();
    let (elasticities, morris, evaluations) = par.install(|parallel| {
        let elasticities = one_at_a_time(&setup, &factors, &base, spec, parallel, stop);
        let mut evaluations = 1 + 4 * factors.len();
        let morris = match spec.method {
            SensitivityMethod::OneAtATime => Vec::new(),
            SensitivityMethod::Morris {
                trajectories,
                levels,
                seed,
            } => {
                let plan = MorrisPlan::new(factors.len(), spec.step, trajectories, levels, seed);
                evaluations += plan.simulations();
                plan.screen(&setup, &factors, parallel, stop)
            }
        };
        (elasticities, morris, evaluations)
    })?;
    // What was skipped once the flag was set is not a result.
    if stop.load(Ordering::Relaxed) {
        return Err(RunError::Stopped.into());
    }
    Ok(Sensitivity {
        base,
        peak_names,
        elasticities,
        morris,
        skipped,
        evaluations,
        decay: spec.decay,
    })
}

/// Every factor moved by `±δ` and by `±δ/2` about `base`: the smooth ones ranked by
/// |elasticity of the distance|, then the non-smooth ones and those without one.
fn one_at_a_time(
    setup: &Setup,
    factors: &[Factor],
    base: &Outputs,
    spec: &SensitivitySpec,
    parallel: bool,
    stop: &AtomicBool,
) -> Vec<Elasticity> {
    let step = spec.step;
    let base_x: Vec<f64> = factors.iter().map(|f| f.base).collect();
    let indices: Vec<usize> = (0..factors.len()).collect();
    let perturbed: Vec<[Outputs; 4]> = map_items(parallel, &indices, |&i| {
        if stop.load(Ordering::Relaxed) {
            return std::array::from_fn(|_| base.clone());
        }
        let run = |rel: f64| {
            let mut x = base_x.clone();
            x[i] *= 1.0 + rel;
            setup.run(factors, &x)
        };
        [run(-step), run(step), run(-0.5 * step), run(0.5 * step)]
    });
    let mut elasticities: Vec<Elasticity> = factors
        .iter()
        .zip(perturbed)
        .map(|(f, [minus, plus, half_minus, half_plus])| {
            let distance = central(minus.distance, plus.distance, base.distance, step);
            let distance_half = central(
                half_minus.distance,
                half_plus.distance,
                base.distance,
                0.5 * step,
            );
            let smooth = distance.zip(distance_half).map(|(a, b)| {
                (a - b).abs() <= spec.smoothness_tolerance * a.abs().max(b.abs()) + SMOOTHNESS_FLOOR
            });
            Elasticity {
                factor: f.clone(),
                distance,
                distance_half,
                smooth,
                peaks: (0..base.peaks.len())
                    .map(|k| {
                        central(
                            minus.peaks.get(k).copied(),
                            plus.peaks.get(k).copied(),
                            base.peaks.get(k).copied(),
                            step,
                        )
                    })
                    .collect(),
                minus,
                plus,
            }
        })
        .collect();
    // Smooth first (0), then non-smooth (1), then those without an elasticity (2); each by
    // |E| falling.
    let class = |e: &Elasticity| match e.smooth {
        Some(true) => 0,
        Some(false) => 1,
        None => 2,
    };
    elasticities.sort_by(|a, b| {
        let m = |e: &Elasticity| e.distance.map_or(-1.0, f64::abs);
        class(a).cmp(&class(b)).then(m(b).total_cmp(&m(a)))
    });
    elasticities
}

/// Morris trajectories over a `p`-level grid: each a start on the grid
/// `{0, 1/(p-1), ..., 1 - Δ}` and a random order of the factors, drawn from the seed.
struct MorrisPlan {
    step: f64,
    delta: f64,
    trajectories: Vec<(Vec<f64>, Vec<usize>)>,
}

impl MorrisPlan {
    fn new(k: usize, step: f64, r: usize, p: usize, seed: u64) -> Self {
        let p = p.max(2);
        let delta = p as f64 / (2.0 * (p as f64 - 1.0));
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
        let starts_max = ((1.0 - delta) * (p as f64 - 1.0)).floor() as usize;
        let trajectories = (0..r)
            .map(|_| {
                let u: Vec<f64> = (0..k)
                    .map(|_| rng.random_range(0..=starts_max) as f64 / (p as f64 - 1.0))
                    .collect();
                let mut order: Vec<usize> = (0..k).collect();
                for i in (1..k).rev() {
                    order.swap(i, rng.random_range(0..=i));
                }
                (u, order)
            })
            .collect();
        Self {
            step,
            delta,
            trajectories,
        }
    }

    /// Simulations the plan takes: `r·(k + 1)`.
    fn simulations(&self) -> usize {
        self.trajectories.iter().map(|(u, _)| u.len() + 1).sum()
    }

    /// Factor values of a point `u` of the unit cube.
    fn values(&self, factors: &[Factor], u: &[f64]) -> Vec<f64> {
        factors
            .iter()
            .zip(u)
            .map(|(f, ui)| f.base * (1.0 + self.step * (2.0 * ui - 1.0)))
            .collect()
    }

    /// The elementary effects `(factor, distance, body peak)` along one trajectory.
    fn effects(
        &self,
        setup: &Setup,
        factors: &[Factor],
        u0: &[f64],
        order: &[usize],
    ) -> Vec<(usize, f64, f64)> {
        let delta = self.delta;
        let mut u = u0.to_vec();
        let mut prev = setup.run(factors, &self.values(factors, &u));
        let mut out = Vec::with_capacity(order.len());
        for &i in order {
            u[i] += delta;
            let next = setup.run(factors, &self.values(factors, &u));
            let dd = match (next.distance, prev.distance) {
                (Some(a), Some(b)) => (a - b) / delta,
                _ => f64::NAN,
            };
            let db = (next.peaks[0] - prev.peaks[0]) / delta;
            out.push((i, dd, db));
            prev = next;
        }
        out
    }

    /// μ* and σ of every factor's elementary effects, ranked by distance μ*.
    fn screen(
        &self,
        setup: &Setup,
        factors: &[Factor],
        parallel: bool,
        stop: &AtomicBool,
    ) -> Vec<MorrisRow> {
        let effects: Vec<Vec<(usize, f64, f64)>> =
            map_items(parallel, &self.trajectories, |(u0, order)| {
                if stop.load(Ordering::Relaxed) {
                    return Vec::new();
                }
                self.effects(setup, factors, u0, order)
            });
        let of = |i: usize, pick: fn(&(usize, f64, f64)) -> f64| -> Vec<f64> {
            effects
                .iter()
                .flatten()
                .filter(|e| e.0 == i)
                .map(pick)
                .collect()
        };
        let mut rows: Vec<MorrisRow> = (0..factors.len())
            .map(|i| {
                let (dm, ds) = mu_star_sigma(&of(i, |e| e.1));
                let (bm, bs) = mu_star_sigma(&of(i, |e| e.2));
                MorrisRow {
                    factor: factors[i].clone(),
                    distance_mu_star: dm,
                    distance_sigma: ds,
                    body_mu_star: bm,
                    body_sigma: bs,
                }
            })
            .collect();
        rows.sort_by(|a, b| {
            let m = |r: &MorrisRow| {
                if r.distance_mu_star.is_finite() {
                    r.distance_mu_star
                } else {
                    -1.0
                }
            };
            m(b).total_cmp(&m(a))
        });
        rows
    }
}

/// `μ* = mean |x|` and the sample standard deviation `σ` of the finite `xs` (NaN for none).
fn mu_star_sigma(xs: &[f64]) -> (f64, f64) {
    let xs: Vec<f64> = xs.iter().copied().filter(|x| x.is_finite()).collect();
    if xs.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let n = xs.len() as f64;
    let mu_star = xs.iter().map(|x| x.abs()).sum::<f64>() / n;
    let mean = xs.iter().sum::<f64>() / n;
    let var = if xs.len() > 1 {
        xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    (mu_star, var.sqrt())
}
