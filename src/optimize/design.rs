//! Bump design optimisation: the bump dimensions that give the shortest approach while still
//! forcing trucks to slow down.
//!
//! Variables: the dimensions of one profile kind (height, width, and ramp for a trapezoid)
//! within bounds (default: the JT/T 713-2008 range, height 25-70 mm, width 300-400 mm).
//! Objective: the required distance, worst over the study's vehicles, load states and crossing
//! speeds; the crossing speed is either a list or the bump's own critical speed times a margin.
//! Constraints, each switchable: no jump at the crossing speed; enforcement (the bump's critical
//! speed at most the speed the scale allows); comfort (peak body acceleration at most a limit);
//! no tyre lift-off (the linear law's negative force); the longest airborne time (the
//! unilateral law's flights, docs/physics.md section 10; a limit of 0 lets no wheel leave the
//! road).
//!
//! The candidates run under the study's first model (its tyre law and tyre damping; a study
//! without `[[model]]` has one, its settings and vehicle files) and the design's own contact.
//!
//! Under rolling contact each vehicle's tyres follow their own path, so the bump's critical
//! speed `v_c` differs between vehicles of different tyre radii (the lowest over a vehicle's
//! axles counts for it). Each constraint is judged for every vehicle: no jump holds when every
//! vehicle's crossing speeds are at most its own `v_c` (a crossing at the critical speed crosses
//! each vehicle at its own); enforcement holds when every vehicle's `v_c` is at most the scale's
//! speed, that is when the highest `v_c` is. A [`Candidate`] reports the lowest and the
//! highest `v_c` and every vehicle's own.
//!
//! The objective is discontinuous (a decay time jumps by half a period when an oscillation peak
//! crosses the band), so the solvers are derivative-free and bounded: argmin's particle swarm
//! (default), or a coarse grid refined by argmin's Nelder-Mead. Constraints enter as a finite
//! penalty, [`PENALTY`] m per violated constraint plus its relative violation, so a cost is never
//! infinite or NaN and every infeasible point costs more than any feasible one (whose distances
//! are far below the penalty). Candidates are evaluated as the [`Par`] given says: argmin's
//! `bulk_cost` and the grids on a pool of that many threads, or all on the calling thread; the
//! result is the same either way.
//!
//! References: JT/T 713-2008 (road speed humps); J. Kennedy, R. Eberhart, "Particle swarm
//! optimization", Proc. IEEE ICNN 1995; J. A. Nelder, R. Mead, Computer Journal 7(4), 1965.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use argmin::core::observers::{Observe, ObserverMode};
use argmin::core::{CostFunction, Error, Executor, IterState, KV, PopulationState, State};
use argmin::solver::neldermead::NelderMead;
use argmin::solver::particleswarm::{Particle, ParticleSwarm};
use rand::SeedableRng;

use super::OptimizeError;
use crate::model::ModelError;
use crate::road::{Profile, RoadPath};
use crate::run::setup::{VehicleSetup, case_settings};
use crate::run::{CaseRow, Par, RunError, map_items, run_study};
use crate::sim::{CaseResult, Plant, Settings, Workspace, run_case};
use crate::study::spec::{DesignMethod, DesignSpec, DesignSpeeds, Objective, Robust};
use crate::study::{Bump, Study};

/// Cost added per violated constraint, m. Far above any distance a bump needs, so every
/// infeasible point costs more than every feasible one.
pub const PENALTY: f64 = 1.0e3;

/// The cost of a candidate not simulated because the search was stopped: finite, as every cost
/// is, and far above any simulated point's (each violated constraint adds at most about
/// `PENALTY · 1e3`).
pub const STOPPED_COST: f64 = 1.0e12;

/// Relative slack under which a constraint counts as active at the optimum.
pub const ACTIVE_TOL: f64 = 0.01;

/// Everything one candidate gives.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// The candidate, m (clamped into the bounds).
    pub params: Vec<f64>,
    /// What the search minimises (the objective's worst over the cases), if every case gave
    /// one.
    pub objective: Option<f64>,
    /// Worst required distance, m, if every case gave one.
    pub distance: Option<f64>,
    /// Worst ride comfort at the seat over the crossings, when the plants measure it: VDV,
    /// m/s^1.75; MTVV, m/s²; peak weighted acceleration, m/s².
    pub vdv_ms175: Option<f64>,
    pub mtvv_ms2: Option<f64>,
    pub seat_aw_peak_ms2: Option<f64>,
    /// The bump's lowest critical speed over the vehicles, km/h: the speed from which the first
    /// of them jumps (0 when no vehicle could cross the candidate).
    pub critical_speed_kmh: f64,
    /// The bump's highest critical speed over the vehicles, km/h: what the enforcement
    /// constraint judges, since every vehicle must be slowed down to the scale's speed.
    pub critical_speed_max_kmh: f64,
    /// Crossing speeds used, km/h: the first vehicle's, then any other vehicle's not among them.
    pub crossing_kmh: Vec<f64>,
    /// Each (vehicle, load) crossed, in the study's order: its critical speed and crossing
    /// speeds.
    pub crossings: Vec<Crossed>,
    /// Largest peak body acceleration, m/s².
    pub peak_body_ms2: f64,
    /// Whether any case lifts a tyre off.
    pub lift_off: bool,
    /// Longest time any tyre of any case spends off the road, s (0 under the linear law).
    pub airborne_s: f64,
    /// Worst distance the weighing class needs, m, when the study has a scale.
    pub d_class: Option<f64>,
    /// Worst distance over the robust band and tolerances, m (robust problems only; `None`
    /// also when a case there gives none).
    pub robust_distance: Option<f64>,
    /// Worst weighing-class distance over them, m.
    pub robust_d_class: Option<f64>,
    /// Violated constraints and by how much (relative).
    pub violations: Vec<(String, f64)>,
    /// The penalised cost, m: finite always.
    pub cost: f64,
}

/// One (vehicle, load) crossing a candidate.
#[derive(Debug, Clone, PartialEq)]
pub struct Crossed {
    /// The bump's critical speed for this vehicle's tyres (the lowest over its axles), km/h.
    pub critical_speed_kmh: f64,
    /// The speeds it crosses at, km/h.
    pub speeds_kmh: Vec<f64>,
}

/// A (vehicle, load) whose model cannot be built, with why.
#[derive(Debug, Clone)]
struct Invalid {
    vehicle: String,
    load: String,
    error: ModelError,
}

/// The optimisation problem over a study's vehicles and loads.
pub struct DesignProblem<'a> {
    pub study: &'a Study,
    pub spec: &'a DesignSpec,
    /// The study's settings under its first model's tyre law and the spec's decay criterion.
    settings: Settings,
    /// When set, a candidate's objective is its worst over the band and the tolerances.
    robust: Option<Robust>,
    plants: Vec<Plant>,
    /// The first (vehicle, load) left out, for the error when none is left.
    first_invalid: Option<Invalid>,
    evaluations: AtomicU64,
    /// Once set, a candidate is not simulated and the solver stops ([`optimize_until`]).
    stop: &'a AtomicBool,
}

/// A stop flag that is never set.
static NEVER: AtomicBool = AtomicBool::new(false);

/// The worst figures over the cases of a candidate so far: `None` once a case gives none.
struct Worst {
    distance: Option<f64>,
    d_class: Option<f64>,
    vdv: Option<f64>,
    any_case: bool,
}

impl Worst {
    fn new() -> Self {
        Self {
            distance: Some(f64::NEG_INFINITY),
            d_class: Some(f64::NEG_INFINITY),
            vdv: Some(f64::NEG_INFINITY),
            any_case: false,
        }
    }

    /// A worst figure, once some case gave it and every case did.
    fn get(&self, x: Option<f64>) -> Option<f64> {
        x.filter(|w| w.is_finite() && self.any_case)
    }

    fn add(&mut self, r: &CaseResult) {
        self.any_case = true;
        self.vdv = match (self.vdv, r.comfort.as_ref()) {
            (Some(w), Some(c)) => Some(w.max(c.vdv)),
            _ => None,
        };
        self.distance = match (self.distance, r.required_distance.as_ref().ok()) {
            (Some(w), Some(d)) => Some(w.max(*d)),
            _ => None,
        };
        let class = r.weighing.as_ref().and_then(|w| w.d_class);
        self.d_class = match (self.d_class, class) {
            (Some(w), Some(d)) => Some(w.max(d)),
            _ => None,
        };
    }
}

impl<'a> DesignProblem<'a> {
    /// Builds the plants of every (vehicle, load) once, with the tyres of the study's first
    /// model; invalid ones are left out.
    pub fn new(study: &'a Study, spec: &'a DesignSpec) -> Self {
        let mut plants = Vec::new();
        let mut first_invalid = None;
        for v in 0..study.vehicles.len() {
            for l in 0..study.loads.len() {
                let setup = VehicleSetup {
                    comfort: spec.needs_comfort() || study.comfort,
                    ..VehicleSetup::of(study, v, l, 0)
                };
                match setup.plant() {
                    Ok(p) => plants.push(p),
                    Err(error) => {
                        first_invalid.get_or_insert_with(|| Invalid {
                            vehicle: study.vehicles[v].name.clone(),
                            load: study.loads[l].name.clone(),
                            error,
                        });
                    }
                }
            }
        }
        Self {
            study,
            spec,
            settings: Settings {
                decay: spec.decay,
                ..case_settings(study, 0)
            },
            robust: None,
            plants,
            first_invalid,
            evaluations: AtomicU64::new(0),
            stop: &NEVER,
        }
    }

    /// The same problem, given up once `stop` is set: a candidate evaluated after that is not
    /// simulated (its cost is [`STOPPED_COST`], and nothing of it is to be used), so that the
    /// solver's remaining iterations cost next to nothing.
    pub fn with_stop(mut self, stop: &'a AtomicBool) -> Self {
        self.stop = stop;
        self
    }

    fn stopped(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }

    /// The error when no (vehicle, load) can be simulated, naming the first and why.
    fn no_valid_plant(&self) -> Option<OptimizeError> {
        if !self.plants.is_empty() {
            return None;
        }
        let invalid = self.first_invalid.clone()?;
        Some(OptimizeError::NoValidPlant {
            vehicle: invalid.vehicle,
            load: invalid.load,
            source: invalid.error,
        })
    }

    /// The same problem judged by each candidate's worst distance over `robust`'s speed band
    /// and tolerances; the constraints stay on the nominal design.
    pub fn with_robust(mut self, robust: Robust) -> Self {
        self.robust = Some(robust);
        self
    }

    /// Candidates evaluated so far.
    pub fn evaluations(&self) -> u64 {
        self.evaluations.load(Ordering::Relaxed)
    }

    fn paths(&self, plant: &Plant, profile: &Profile) -> Option<Vec<RoadPath>> {
        let bump = Bump {
            name: String::new(),
            profile: profile.clone(),
            contact: self.spec.contact,
        };
        bump.paths(&plant.vehicle).ok()
    }

    /// Evaluates one candidate (never panics; a cost is always finite).
    pub fn evaluate(&self, raw: &[f64]) -> Candidate {
        self.evaluations.fetch_add(1, Ordering::Relaxed);
        let (params, violations) = self.clamp(raw);
        let profile = self.spec.kind.profile(&params);
        let mut eval = Candidate {
            params,
            objective: None,
            critical_speed_kmh: 0.0,
            critical_speed_max_kmh: 0.0,
            crossing_kmh: Vec::new(),
            crossings: Vec::new(),
            peak_body_ms2: 0.0,
            lift_off: false,
            airborne_s: 0.0,
            d_class: None,
            distance: None,
            vdv_ms175: None,
            mtvv_ms2: None,
            seat_aw_peak_ms2: None,
            robust_distance: None,
            robust_d_class: None,
            violations,
            cost: 0.0,
        };
        if self.stopped() {
            eval.cost = STOPPED_COST;
            return eval;
        }
        let mut worst = Worst::new();
        let mut ws = Workspace::default();
        for plant in &self.plants {
            let Some(paths) = self.paths(plant, &profile) else {
                eval.violations.push(("invalid profile".into(), 1.0));
                worst.distance = None;
                break;
            };
            self.cross(plant, &paths, &mut eval, &mut worst, &mut ws);
        }
        summarise_crossings(&mut eval);
        eval.distance = worst.get(worst.distance);
        eval.d_class = worst.get(worst.d_class);
        eval.vdv_ms175 = worst.get(worst.vdv);
        eval.objective = self.objective_of(&worst);
        if let Some(robust) = &self.robust {
            let band = self.worst_over_band(robust, &eval, &mut ws);
            eval.robust_distance = band.get(band.distance);
            eval.robust_d_class = band.get(band.d_class);
            eval.objective = self.objective_of(&band);
        }
        self.judge(&mut eval);
        eval
    }

    /// The objective's worst over the cases `w` gathered.
    fn objective_of(&self, w: &Worst) -> Option<f64> {
        match self.spec.objective {
            Objective::Distance => w.get(w.distance),
            Objective::DClass => w.get(w.d_class),
            Objective::Vdv => w.get(w.vdv),
        }
    }

    /// The worst figures over every dimension within its tolerance (the grid of
    /// `Robust::offsets`) and every speed of the band about each (vehicle, load)'s nominal
    /// crossing speeds; none once a variant cannot be built or a case gives none.
    fn worst_over_band(&self, robust: &Robust, eval: &Candidate, ws: &mut Workspace) -> Worst {
        let mut worst = Worst::new();
        let failed = Worst {
            distance: None,
            d_class: None,
            vdv: None,
            any_case: true,
        };
        let factors = robust.speed_factors();
        for offset in robust.offsets() {
            let dims: Vec<f64> = eval
                .params
                .iter()
                .zip(&offset)
                .map(|(x, o)| x + o)
                .collect();
            let profile = self.spec.kind.profile(&dims);
            for (plant, crossed) in self.plants.iter().zip(&eval.crossings) {
                let Some(paths) = self.paths(plant, &profile) else {
                    return failed;
                };
                for kmh in &crossed.speeds_kmh {
                    for f in &factors {
                        let v = kmh * f / 3.6;
                        if v.is_nan() || v <= 0.0 {
                            return failed;
                        }
                        worst.add(&run_case(plant, &paths, v, &self.settings, ws));
                    }
                }
            }
        }
        worst
    }

    /// The candidate clamped into the bounds (a non-finite value to the middle), and how far
    /// outside each clamped value was.
    fn clamp(&self, raw: &[f64]) -> (Vec<f64>, Vec<(String, f64)>) {
        let mut violations = Vec::new();
        let params = raw
            .iter()
            .zip(&self.spec.bounds)
            .map(|(x, (lo, hi))| {
                let x = if x.is_finite() { *x } else { 0.5 * (lo + hi) };
                let clamped = x.clamp(*lo, *hi);
                if clamped != x {
                    violations.push(("bounds".into(), (x - clamped).abs() / (hi - lo).max(1e-12)));
                }
                clamped
            })
            .collect();
        (params, violations)
    }

    /// Crosses the candidate with one (vehicle, load) at its crossing speeds.
    fn cross(
        &self,
        plant: &Plant,
        paths: &[RoadPath],
        eval: &mut Candidate,
        worst: &mut Worst,
        ws: &mut Workspace,
    ) {
        let vc = paths
            .iter()
            .map(RoadPath::critical_speed)
            .fold(f64::INFINITY, f64::min);
        let speeds: Vec<f64> = match &self.spec.speeds {
            DesignSpeeds::Speeds(v) => v.clone(),
            DesignSpeeds::Critical { margin } => vec![vc * 3.6 * margin],
        };
        for &kmh in &speeds {
            if kmh.is_nan() || kmh <= 0.0 {
                worst.distance = None;
                continue;
            }
            let r = run_case(plant, paths, kmh / 3.6, &self.settings, ws);
            eval.peak_body_ms2 = eval.peak_body_ms2.max(
                r.signal(crate::model::Signal::BodyAcc)
                    .map_or(0.0, |s| s.peak),
            );
            eval.lift_off |= r.lift_off.is_some();
            eval.airborne_s = r.airborne.iter().copied().fold(eval.airborne_s, f64::max);
            if let Some(c) = &r.comfort {
                let up = |w: &mut Option<f64>, x: f64| *w = Some(w.map_or(x, |w| w.max(x)));
                up(&mut eval.mtvv_ms2, c.mtvv);
                up(&mut eval.seat_aw_peak_ms2, c.aw_peak);
            }
            worst.add(&r);
        }
        eval.crossings.push(Crossed {
            critical_speed_kmh: vc * 3.6,
            speeds_kmh: speeds,
        });
    }

    /// The constraints of the form `value <= limit` that the spec sets, at `e`, in the order a
    /// violation is reported: the one list [`Self::judge`] and [`Self::active`] both read (a
    /// yes-or-no constraint is a limit of 0 on 0 or 1).
    fn limits(&self, e: &Candidate) -> Vec<UpperLimit> {
        let c = &self.spec.constraints;
        let always = |x: f64| Some(x);
        [
            UpperLimit {
                name: "enforcement",
                active: Some(("enforcement (critical speed", "km/h)")),
                limit: c.enforcement_kmh,
                value: always(e.critical_speed_max_kmh),
            },
            UpperLimit {
                name: "comfort",
                active: Some(("comfort (peak body acceleration", "m/s²)")),
                limit: c.comfort_ms2,
                value: always(e.peak_body_ms2),
            },
            UpperLimit {
                name: "weighing-class distance",
                active: None,
                limit: self.spec.max_d_class_m,
                value: e.d_class,
            },
            UpperLimit {
                name: "no lift-off",
                active: None,
                limit: c.no_lift_off.then_some(0.0),
                value: always(if e.lift_off { 1.0 } else { 0.0 }),
            },
            UpperLimit {
                name: "ride comfort: VDV",
                active: Some(("VDV", "m/s^1.75")),
                limit: c.max_vdv_ms175,
                value: e.vdv_ms175,
            },
            UpperLimit {
                name: "ride comfort: MTVV",
                active: Some(("MTVV", "m/s²")),
                limit: c.max_mtvv_ms2,
                value: e.mtvv_ms2,
            },
            UpperLimit {
                name: "ride comfort: peak weighted seat acceleration",
                active: Some(("peak weighted seat acceleration", "m/s²")),
                limit: c.max_seat_aw_peak_ms2,
                value: e.seat_aw_peak_ms2,
            },
            UpperLimit {
                name: "distance budget",
                active: Some(("distance budget", "m")),
                limit: c.max_distance_m,
                value: e.distance,
            },
        ]
        .into_iter()
        .filter(|l| l.limit.is_some())
        .collect()
    }

    /// Fills in `e`'s violations and its cost: the objective plus [`PENALTY`] (scaled by how
    /// far) for each violated constraint.
    fn judge(&self, e: &mut Candidate) {
        let c = &self.spec.constraints;
        if c.no_jump {
            // Every vehicle at its fastest crossing against its own critical speed.
            let excess = e
                .crossings
                .iter()
                .filter_map(|x| {
                    let (v, vc) = (fastest(&x.speeds_kmh), x.critical_speed_kmh);
                    (v > vc).then(|| (v - vc) / vc.max(1e-9))
                })
                .reduce(f64::max);
            if let Some(amount) = excess {
                e.violations.push(("no jump".into(), amount));
            }
        }
        for l in self.limits(e) {
            if let Some(v) = l.violation() {
                e.violations.push(v);
            }
        }
        if let Some(limit) = c.max_airborne_s {
            // With a limit of 0 any lift-off violates it, by its airborne time over 10 ms.
            let flies = e.airborne_s > limit || (limit == 0.0 && e.lift_off);
            if flies {
                let amount = (e.airborne_s - limit).max(0.0) / limit.max(0.01);
                e.violations.push(("airborne time".into(), amount));
            }
        }
        if e.objective.is_none() {
            e.violations.push((
                "no distance (a case never settles or cannot run)".into(),
                1.0,
            ));
        }
        let penalty: f64 = e
            .violations
            .iter()
            .map(|(_, amount)| PENALTY * (1.0 + amount.clamp(0.0, 1e3)))
            .sum();
        e.cost = e.objective.unwrap_or(0.0) + penalty;
        debug_assert!(e.cost.is_finite());
    }

    /// Constraints within [`ACTIVE_TOL`] of their limit at `e` (and variables at a bound).
    pub fn active(&self, e: &Candidate) -> Vec<String> {
        let c = &self.spec.constraints;
        let mut out = Vec::new();
        if c.no_jump
            && e.crossings
                .iter()
                .any(|x| x.speeds_kmh.iter().any(|v| near(*v, x.critical_speed_kmh)))
        {
            out.push("no jump (crossing at the critical speed)".into());
        }
        if let Some(l) = c.max_airborne_s
            && l > 0.0
            && near(e.airborne_s, l)
        {
            out.push(format!("airborne time = {l} s"));
        }
        out.extend(self.limits(e).iter().filter_map(UpperLimit::binding));
        for ((name, x), (lo, hi)) in self
            .spec
            .kind
            .dimensions()
            .iter()
            .zip(&e.params)
            .zip(&self.spec.bounds)
        {
            let tol = ACTIVE_TOL * (hi - lo);
            if (x - lo).abs() <= tol {
                out.push(format!("{name} at its lower bound {lo} m"));
            } else if (hi - x).abs() <= tol {
                out.push(format!("{name} at its upper bound {hi} m"));
            }
        }
        out
    }
}

/// Whether `x` is within [`ACTIVE_TOL`] of `limit`.
fn near(x: f64, limit: f64) -> bool {
    (x - limit).abs() <= ACTIVE_TOL * limit.abs()
}

/// A constraint `value <= limit` at a candidate.
struct UpperLimit {
    /// How a violation names it.
    name: &'static str,
    /// How the list of active constraints names it, before and after `= limit`; `None`: it
    /// is not listed.
    active: Option<(&'static str, &'static str)>,
    limit: Option<f64>,
    /// `None`: the candidate has no value (a case never settles, or the class is not reached).
    value: Option<f64>,
}

impl UpperLimit {
    /// The violation and its relative amount, if any (1 where the limit is 0: a yes-or-no
    /// constraint such as no lift-off).
    fn violation(&self) -> Option<(String, f64)> {
        let limit = self.limit?;
        match self.value {
            Some(v) if v > limit && limit == 0.0 => Some((self.name.into(), 1.0)),
            Some(v) if v > limit => Some((self.name.into(), (v - limit) / limit.max(1e-9))),
            Some(_) => None,
            None => Some((format!("{} ({})", self.name, self.missing()), 1.0)),
        }
    }

    /// Why a missing value violates the constraint.
    fn missing(&self) -> &'static str {
        if self.name == "weighing-class distance" {
            "not reached within the search"
        } else {
            "no value"
        }
    }

    /// How the list of active constraints names it when it binds.
    fn binding(&self) -> Option<String> {
        let ((before, after), l, v) = (self.active?, self.limit?, self.value?);
        near(v, l).then(|| format!("{before} = {l} {after}"))
    }
}

/// The fastest of `speeds`, km/h (0 when there is none).
fn fastest(speeds: &[f64]) -> f64 {
    speeds.iter().copied().fold(0.0, f64::max)
}

/// The lowest and highest critical speed over the crossings, and the crossing speeds used.
fn summarise_crossings(e: &mut Candidate) {
    let vcs = e.crossings.iter().map(|x| x.critical_speed_kmh);
    e.critical_speed_kmh = vcs.clone().reduce(f64::min).unwrap_or(0.0);
    e.critical_speed_max_kmh = vcs.reduce(f64::max).unwrap_or(0.0);
    let mut speeds: Vec<f64> = Vec::new();
    for (i, x) in e.crossings.iter().enumerate() {
        if i == 0 {
            speeds.clone_from(&x.speeds_kmh);
        } else {
            let new: Vec<f64> = x
                .speeds_kmh
                .iter()
                .copied()
                .filter(|v| !speeds.contains(v))
                .collect();
            speeds.extend(new);
        }
    }
    e.crossing_kmh = speeds;
}

/// The problem as argmin sees it: borrowed, so the plants are built once and the count of
/// evaluations survives the run; `parallel` says whether `bulk_cost` may use the pool it runs
/// in.
struct Borrowed<'p, 'a> {
    problem: &'p DesignProblem<'a>,
    parallel: bool,
}

impl CostFunction for Borrowed<'_, '_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, p: &Self::Param) -> Result<f64, Error> {
        // Not an error once stopped: argmin's solvers unwrap a cost's error (a panic). Each
        // evaluation left costs nothing, and the search's end is thrown away.
        Ok(self.problem.evaluate(p).cost)
    }

    fn parallelize(&self) -> bool {
        self.parallel
    }
}

/// One line of the convergence history.
#[derive(Debug, Clone, PartialEq)]
pub struct HistoryRow {
    pub iteration: u64,
    pub best_cost: f64,
    pub best_params: Vec<f64>,
}

#[derive(Clone, Default)]
struct Recorder(Arc<Mutex<Vec<HistoryRow>>>);

impl Recorder {
    fn record(&self, iteration: u64, best_cost: f64, best_params: Option<Vec<f64>>) {
        if let (Some(best_params), Ok(mut h)) = (best_params, self.0.lock()) {
            h.push(HistoryRow {
                iteration,
                best_cost,
                best_params,
            });
        }
    }
}

type SwarmState = PopulationState<Particle<Vec<f64>, f64>, f64>;
type SimplexState = IterState<Vec<f64>, (), (), (), (), f64>;

impl Observe<SwarmState> for Recorder {
    fn observe_iter(&mut self, state: &SwarmState, _kv: &KV) -> Result<(), Error> {
        let p = state.get_best_param().map(|p| p.position.clone());
        self.record(state.get_iter(), state.get_best_cost(), p);
        Ok(())
    }
}

impl Observe<SimplexState> for Recorder {
    fn observe_iter(&mut self, state: &SimplexState, _kv: &KV) -> Result<(), Error> {
        self.record(
            state.get_iter(),
            state.get_best_cost(),
            state.get_best_param().cloned(),
        );
        Ok(())
    }
}

/// What the optimiser found.
#[derive(Debug, Clone)]
pub struct DesignResult {
    pub best: Candidate,
    pub history: Vec<HistoryRow>,
    /// Constraints active at the optimum.
    pub active: Vec<String>,
    /// Cost evaluations used.
    pub evaluations: u64,
    /// The best point of the study's own bumps of the same kind and contact, evaluated the
    /// same way, when the study sweeps them.
    pub grid_best: Option<Candidate>,
    /// The optimum run as cases of the study, for its full summary rows; `None` when it has no
    /// crossing speed.
    pub optimum_rows: Option<OptimumRows>,
    /// The robust optimum beside the nominal one, when the spec asks for it.
    pub robust: Option<RobustResult>,
    /// The optimum without the ride-comfort limits, beside the comfort-constrained one, when
    /// the spec sets any (so that the report shows what comfort costs).
    pub without_comfort: Option<Candidate>,
}

/// The robust optimum: the candidate whose worst distance over the speed band and the bump's
/// tolerances is least, and the nominal optimum judged the same way.
#[derive(Debug, Clone)]
pub struct RobustResult {
    /// The robust optimum under the robust objective (its `robust_distance` is its worst case).
    pub best: Candidate,
    /// The robust optimum's nominal figures.
    pub best_nominal: Candidate,
    /// The nominal optimum under the robust objective: its worst case over the same band.
    pub nominal_worst: Candidate,
    /// Whether the robust search found no point better than the nominal optimum, which is then
    /// the robust optimum too.
    pub nominal_is_robust: bool,
    pub history: Vec<HistoryRow>,
    /// Cost evaluations of the robust search.
    pub evaluations: u64,
    /// The nominal optimum's own nominal objective (distance or weighing-class distance), m.
    pub nominal_objective: Option<f64>,
}

/// The optimum as a study of its own: the study's vehicles and loads over the optimum bump,
/// each crossing at every one of the optimum's crossing speeds ([`Candidate::crossing_kmh`]).
#[derive(Debug, Clone)]
pub struct OptimumRows {
    pub study: Study,
    pub rows: Vec<CaseRow>,
}

/// Runs the optimisation of `spec` over `study`'s vehicles, loads and settings, its candidates
/// evaluated as `par` says (the result is the same for every `par`), and then the optimum as
/// cases of the study.
pub fn optimize(study: &Study, spec: &DesignSpec, par: Par) -> Result<DesignResult, OptimizeError> {
    optimize_until(study, spec, par, &NEVER)
}

/// As [`optimize`], given up once `stop` is set (by another thread): no candidate is simulated
/// after that, the solver's remaining iterations run through at next to no cost, and the search
/// ends with [`RunError::Stopped`]. A search that is not stopped gives what [`optimize`] gives.
pub fn optimize_until(
    study: &Study,
    spec: &DesignSpec,
    par: Par,
    stop: &AtomicBool,
) -> Result<DesignResult, OptimizeError> {
    let result = optimize_with(study, spec, par, stop);
    // Whatever was found after the flag was set (a solver's error, a candidate not simulated)
    // is not a result.
    if stop.load(Ordering::Relaxed) {
        return Err(RunError::Stopped.into());
    }
    result
}

fn optimize_with(
    study: &Study,
    spec: &DesignSpec,
    par: Par,
    stop: &AtomicBool,
) -> Result<DesignResult, OptimizeError> {
    let problem = DesignProblem::new(study, spec).with_stop(stop);
    if let Some(e) = problem.no_valid_plant() {
        return Err(e);
    }
    let recorder = Recorder::default();
    let (best_param, evaluations, grid_best) =
        par.install(|parallel| -> Result<_, OptimizeError> {
            let best = search(&problem, spec, &recorder, parallel)?;
            // The solver's own evaluations, before the optimum's and the grid's.
            let evaluations = problem.evaluations();
            Ok((
                best,
                evaluations,
                study_grid_best(&problem, study, spec, parallel),
            ))
        })??;
    let best = problem.evaluate(&best_param);
    let active = problem.active(&best);
    let history = recorder.0.lock().map(|h| h.clone()).unwrap_or_default();
    let optimum_rows = optimum_rows(study, spec, &best, par)?;
    let robust = match &spec.robust {
        Some(r) => Some(robust_search(&problem, study, spec, r, &best, par)?),
        None => None,
    };
    let without_comfort = match spec.without_comfort_limits() {
        Some(free) => {
            let problem = DesignProblem::new(study, &free).with_stop(stop);
            let recorder = Recorder::default();
            let param = par.install(|parallel| search(&problem, &free, &recorder, parallel))??;
            Some(problem.evaluate(&param))
        }
        None => None,
    };
    Ok(DesignResult {
        best,
        history,
        active,
        evaluations,
        grid_best,
        optimum_rows,
        robust,
        without_comfort,
    })
}

/// The robust search, by the same solver; its optimum is the nominal one when that is no worse
/// under the robust objective, so that the robust optimum's worst case is never above the
/// nominal optimum's.
fn robust_search(
    nominal: &DesignProblem<'_>,
    study: &Study,
    spec: &DesignSpec,
    robust: &Robust,
    nominal_best: &Candidate,
    par: Par,
) -> Result<RobustResult, OptimizeError> {
    let problem = DesignProblem::new(study, spec)
        .with_robust(robust.clone())
        .with_stop(nominal.stop);
    let recorder = Recorder::default();
    let (param, evaluations) = par.install(|parallel| -> Result<_, OptimizeError> {
        let best = search(&problem, spec, &recorder, parallel)?;
        Ok((best, problem.evaluations()))
    })??;
    let found = problem.evaluate(&param);
    let nominal_worst = problem.evaluate(&nominal_best.params);
    let nominal_is_robust = nominal_worst.cost <= found.cost;
    let best = if nominal_is_robust {
        nominal_worst.clone()
    } else {
        found
    };
    Ok(RobustResult {
        best_nominal: nominal.evaluate(&best.params),
        best,
        nominal_worst,
        nominal_is_robust,
        history: recorder.0.lock().map(|h| h.clone()).unwrap_or_default(),
        evaluations,
        nominal_objective: nominal_best.objective,
    })
}

/// The solver's best point.
fn search(
    problem: &DesignProblem<'_>,
    spec: &DesignSpec,
    recorder: &Recorder,
    parallel: bool,
) -> Result<Vec<f64>, OptimizeError> {
    let cost = Borrowed { problem, parallel };
    let lower: Vec<f64> = spec.bounds.iter().map(|b| b.0).collect();
    let upper: Vec<f64> = spec.bounds.iter().map(|b| b.1).collect();
    let best = match spec.method {
        DesignMethod::ParticleSwarm {
            particles,
            iterations,
            seed,
        } => {
            let solver = ParticleSwarm::new((lower, upper), particles)
                .with_rng_generator(rand::rngs::StdRng::seed_from_u64(seed));
            let res = Executor::new(cost, solver)
                .configure(|s| s.max_iters(iterations))
                .add_observer(recorder.clone(), ObserverMode::Always)
                .run()
                .map_err(solver_error)?;
            res.state().get_best_param().map(|p| p.position.clone())
        }
        DesignMethod::GridNelderMead { grid, iterations } => {
            let start = best_of_grid(problem, spec, grid, parallel);
            let simplex = simplex_around(&start, spec, grid);
            let solver = NelderMead::new(simplex)
                .with_sd_tolerance(1e-9)
                .map_err(solver_error)?;
            let res = Executor::new(cost, solver)
                .configure(|s| s.max_iters(iterations))
                .add_observer(recorder.clone(), ObserverMode::Always)
                .run()
                .map_err(solver_error)?;
            res.state().get_best_param().cloned()
        }
    };
    best.ok_or(OptimizeError::NoPoint)
}

fn solver_error(e: Error) -> OptimizeError {
    OptimizeError::Solver(e.into())
}

/// The optimum as cases of the study's vehicles and loads, run as `par` says.
fn optimum_rows(
    study: &Study,
    spec: &DesignSpec,
    best: &Candidate,
    par: Par,
) -> Result<Option<OptimumRows>, RunError> {
    if best.crossing_kmh.is_empty() {
        return Ok(None);
    }
    let mut at = study.clone();
    at.bumps = vec![Bump {
        name: "optimum".into(),
        profile: spec.kind.profile(&best.params),
        contact: spec.contact,
    }];
    // The first model, as the candidates ran, on the design's own contact.
    at.models = vec![crate::study::Model {
        contact: None,
        ..study.models[0].clone()
    }];
    at.speeds_kmh = best.crossing_kmh.clone();
    at.series_cases.clear();
    let rows = run_study(&at, par)?;
    Ok(Some(OptimumRows { study: at, rows }))
}

/// All points of a `grid`-per-variable grid over the bounds.
fn grid_points(spec: &DesignSpec, grid: usize) -> Vec<Vec<f64>> {
    let n = grid.max(2);
    let mut out = vec![Vec::new()];
    for (lo, hi) in &spec.bounds {
        out = out
            .into_iter()
            .flat_map(|p| {
                (0..n).map(move |i| {
                    let mut q = p.clone();
                    q.push(lo + (hi - lo) * i as f64 / (n - 1) as f64);
                    q
                })
            })
            .collect();
    }
    out
}

fn best_of_grid(
    problem: &DesignProblem<'_>,
    spec: &DesignSpec,
    grid: usize,
    parallel: bool,
) -> Vec<f64> {
    let pts = grid_points(spec, grid);
    let costs: Vec<f64> = map_items(parallel, &pts, |p| problem.evaluate(p).cost);
    let best = (0..pts.len())
        .min_by(|a, b| costs[*a].total_cmp(&costs[*b]))
        .unwrap_or(0);
    pts[best].clone()
}

/// A simplex of one grid spacing around `p`, stepping inwards at the bounds.
fn simplex_around(p: &[f64], spec: &DesignSpec, grid: usize) -> Vec<Vec<f64>> {
    let mut out = vec![p.to_vec()];
    for (i, (lo, hi)) in spec.bounds.iter().enumerate() {
        let step = (hi - lo) / (grid.max(2) - 1) as f64;
        let mut q = p.to_vec();
        q[i] = if q[i] + step <= *hi {
            q[i] + step
        } else {
            q[i] - step
        };
        out.push(q);
    }
    out
}

/// The study's own bumps of the optimised kind and contact, inside the bounds, evaluated with
/// the optimiser's objective: the brute-force answer to compare with.
fn study_grid_best(
    problem: &DesignProblem<'_>,
    study: &Study,
    spec: &DesignSpec,
    parallel: bool,
) -> Option<Candidate> {
    let candidates: Vec<Vec<f64>> = study
        .bumps
        .iter()
        .filter(|b| b.contact == spec.contact)
        .filter(|b| b.profile.shape() == Some(spec.kind))
        .map(|b| {
            b.profile
                .dimensions()
                .iter()
                .map(|d| d.1)
                .collect::<Vec<f64>>()
        })
        .filter(|p| {
            p.iter()
                .zip(&spec.bounds)
                .all(|(x, (lo, hi))| x >= lo && x <= hi)
        })
        .collect();
    if candidates.len() < 2 {
        return None;
    }
    let evals = map_items(parallel, &candidates, |p| problem.evaluate(p));
    evals.into_iter().min_by(|a, b| a.cost.total_cmp(&b.cost))
}
