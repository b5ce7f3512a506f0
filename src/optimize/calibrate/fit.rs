//! One parameter set judged against the measurements ([`evaluate`]), and the search over the
//! box: a grid scan, then Nelder–Mead (argmin) in the unit box ([`run_calibration`]).

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use argmin::core::{CostFunction, Error as ArgminError, Executor, State};
use argmin::solver::neldermead::NelderMead;
use rayon::prelude::*;

use super::{Calibration, CalibrationResult, FittedParameter, MeasuredSeries, Target};
use crate::model::ModelError;
use crate::optimize::OptimizeError;
use crate::road::{ProfileError, RoadPath};
use crate::run::{Par, RunError, VehicleSetup};
use crate::sim::{CaseResult, NotSettled, Plant, Settings, Workspace, run_case};

/// The residual of every target and every series sample when a parameter set cannot be
/// simulated (an invalid vehicle): a miss of 1000 times the target, far worse than any
/// simulated one, so the search leaves such regions, yet finite.
pub const INVALID_RESIDUAL: f64 = 1e3;

/// Weight of the squared distance (in the unit box) of a point outside the box, added to the
/// cost at the nearest point of the box. A cost of 1 is a 100 % miss of every term, so a step
/// of 0.1 outside already costs as much as a 100 % miss.
const BOX_PENALTY: f64 = 100.0;

/// A target figure against its simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct TargetFit {
    pub label: String,
    pub speed_kmh: f64,
    /// The target distance, m.
    pub target_m: f64,
    /// The simulated required distance, m, or why there is none (the decay never settles, the
    /// parameter set cannot be simulated).
    pub simulated_m: Result<f64, NoDistance>,
    /// `(d_sim - d_target)/d_target`; a decay that never settles counts as the longest distance
    /// the engine could report, `v·(t_exit + max_horizon)`; an invalid set as
    /// [`INVALID_RESIDUAL`].
    pub residual: f64,
    /// A tyre lifted off in the simulated crossing.
    pub lift_off: bool,
    /// The speed is above the bump's critical speed.
    pub jumps: bool,
}

/// One measured signal against its simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct SeriesFit {
    /// Index of the `[[measured]]` entry.
    pub measured: usize,
    /// Index of the signal within it.
    pub signal: usize,
    /// Signal name (`body`, ...).
    pub name: String,
    pub speed_kmh: f64,
    /// The simulated signal at the measured sample times (empty when it cannot be simulated).
    pub simulated: Vec<f64>,
    /// `(y_sim(t_k) - y_meas(t_k)) / rms(y_meas)` at every sample.
    pub residuals: Vec<f64>,
    /// `sqrt(mean(r_k²))`.
    pub rms_residual: f64,
    /// `1 - Σ(y_sim - y_meas)² / Σ(y_meas - mean)²`; `None` when not simulated or the measured
    /// signal is constant.
    pub r_squared: Option<f64>,
}

/// A parameter set judged against every target and series.
#[derive(Debug, Clone, PartialEq)]
pub struct FitEvaluation {
    /// Parameter values, in the order of `[[parameter]]`.
    pub values: Vec<f64>,
    /// `S = Σ_targets w·r² + Σ_series w·mean(r²)`: finite, never NaN.
    pub cost: f64,
    /// `sqrt(S / Σ w)`.
    pub rms: f64,
    /// Why the set cannot be simulated, if it cannot.
    pub invalid: Option<Unsimulable>,
    pub targets: Vec<TargetFit>,
    pub series: Vec<SeriesFit>,
}

/// The required distance at one speed of the report's trend.
#[derive(Debug, Clone, PartialEq)]
pub struct TrendPoint {
    pub speed_kmh: f64,
    /// With the fitted parameters.
    pub fitted: TrendCell,
    /// With the vehicle file's parameters.
    pub nominal: TrendCell,
}

/// One simulated crossing of the trend.
#[derive(Debug, Clone, PartialEq)]
pub struct TrendCell {
    /// The required distance, m, or why there is none.
    pub distance_m: Result<f64, NoDistance>,
    /// A tyre lifts off.
    pub lift_off: bool,
    /// The speed is above the bump's critical speed.
    pub jumps: bool,
}

impl TrendCell {
    /// The figure is not a plain linear-model result: a lift-off, a jump, or no distance.
    pub fn flagged(&self) -> bool {
        self.lift_off || self.jumps || self.distance_m.is_err()
    }
}

/// Why a parameter set cannot be simulated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Unsimulable {
    /// A parameter value that is not a number.
    #[error("`{path}` = {value} is not a finite number")]
    NotFinite { path: String, value: f64 },
    /// A payload (a fraction of a rated payload that is itself fitted) below zero.
    #[error("the payload {kg} kg is out of range: >= 0")]
    Payload { kg: f64 },
    #[error(transparent)]
    Model(#[from] ModelError),
    #[error(transparent)]
    Profile(#[from] ProfileError),
}

/// Why a simulated crossing gives no required distance.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NoDistance {
    #[error(transparent)]
    NotSettled(#[from] NotSettled),
    #[error("cannot be simulated: {0}")]
    Unsimulable(Unsimulable),
}

/// The vehicle with `values` at the parameter paths, laden, as a plant, and its axles' paths.
fn build(c: &Calibration, values: &[f64]) -> Result<(Plant, Vec<RoadPath>), Unsimulable> {
    let mut v = c.vehicle.clone();
    for (p, &x) in c.parameters.iter().zip(values) {
        if !x.is_finite() {
            return Err(Unsimulable::NotFinite {
                path: p.path.clone(),
                value: x,
            });
        }
        v.set_value(p.id, x);
    }
    let kg = c.load.kg(&v);
    if !(kg.is_finite() && kg >= 0.0) {
        return Err(Unsimulable::Payload { kg });
    }
    let setup = VehicleSetup {
        variant: v,
        // The calibration file's tyre damping is already in its vehicle.
        tyre_damping: None,
        payload_kg: kg,
        dt: c.settings.dt,
        comfort: false,
    };
    let plant = setup.plant()?;
    let paths = c.bump.paths(&plant.vehicle)?;
    Ok((plant, paths))
}

/// Judges the parameter set `values` (in the order of the file's `[[parameter]]`) against every
/// target and measured series. A set that cannot be simulated gets [`INVALID_RESIDUAL`]
/// everywhere and a finite cost.
///
/// ```
/// use speedbump::optimize::calibrate::{evaluate, resolve_calibration};
/// use speedbump::study::Source;
/// let studies = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("studies");
/// let src = Source::from_text("cal.toml", r#"
/// name = "doc"
/// vehicle = "vehicles/sx3255dr434c.toml"
/// payload_fraction = 1.0
/// tyre_damping = 0.0
/// [bump]
/// kind = "arc"
/// height = 0.05
/// width = 0.38
/// contact = "point"
/// [settings]
/// tyre = "linear"
/// decay = "crossing"
/// [[parameter]]
/// path = "tandem.damping"
/// min = 5e3
/// max = 150e3
/// [[target]]
/// speed_kmh = 7.0
/// distance_m = 11.30
/// "#);
/// let c = resolve_calibration(&src, &studies)?;
/// // Under the paper's assumptions the preset's own 30 kN·s/m gives 12.88 m at 7.0 km/h:
/// // r = (12.88 - 11.30)/11.30.
/// let e = evaluate(&c, &[30e3]);
/// assert!((e.targets[0].residual - (12.88 / 11.30 - 1.0)).abs() < 1e-3);
/// assert_eq!(e.cost, e.targets[0].residual.powi(2));
/// # Ok::<(), speedbump::study::InputError>(())
/// ```
///
/// # Panics
/// If `values` does not hold one value per parameter.
pub fn evaluate(c: &Calibration, values: &[f64]) -> FitEvaluation {
    evaluate_with(c, values, &mut Workspace::default())
}

fn evaluate_with(c: &Calibration, values: &[f64], ws: &mut Workspace) -> FitEvaluation {
    assert_eq!(values.len(), c.parameters.len(), "one value per parameter");
    let (targets, series, invalid): (Vec<TargetFit>, Vec<SeriesFit>, _) = match build(c, values) {
        Ok((plant, paths)) => {
            let targets = c
                .targets
                .iter()
                .map(|t| target_fit(c, t, &plant, &paths, ws))
                .collect();
            let series = c
                .measured
                .iter()
                .enumerate()
                .flat_map(|(i, m)| series_fits(c, i, m, &plant, &paths, ws))
                .collect();
            (targets, series, None)
        }
        Err(why) => (
            c.targets.iter().map(|t| invalid_target(t, &why)).collect(),
            c.measured
                .iter()
                .enumerate()
                .flat_map(|(i, m)| invalid_series(i, m))
                .collect(),
            Some(why),
        ),
    };
    let target_terms = c
        .targets
        .iter()
        .zip(&targets)
        .map(|(t, f)| t.weight * f.residual * f.residual);
    let series_terms = series
        .iter()
        .map(|s| c.measured[s.measured].weight * s.rms_residual * s.rms_residual);
    let cost: f64 = target_terms.chain(series_terms).sum();
    let cost = if cost.is_finite() {
        cost
    } else {
        INVALID_RESIDUAL * INVALID_RESIDUAL * c.total_weight()
    };
    FitEvaluation {
        values: values.to_vec(),
        cost,
        rms: (cost / c.total_weight()).sqrt(),
        invalid,
        targets,
        series,
    }
}

/// A residual, or [`INVALID_RESIDUAL`] if it is not finite.
fn finite(r: f64) -> f64 {
    if r.is_finite() { r } else { INVALID_RESIDUAL }
}

fn target_fit(
    c: &Calibration,
    t: &Target,
    plant: &Plant,
    paths: &[RoadPath],
    ws: &mut Workspace,
) -> TargetFit {
    let v = t.speed_kmh / 3.6;
    let r = run_case(plant, paths, v, &c.settings, ws);
    let (simulated_m, d) = match &r.required_distance {
        Ok(d) => (Ok(*d), *d),
        Err(e) => (
            Err(NoDistance::NotSettled(e.clone())),
            v * (r.t_exit + c.settings.max_horizon),
        ),
    };
    TargetFit {
        label: t.label.clone(),
        speed_kmh: t.speed_kmh,
        target_m: t.distance_m,
        simulated_m,
        residual: finite((d - t.distance_m) / t.distance_m),
        lift_off: r.lift_off.is_some(),
        jumps: r.jumps,
    }
}

fn invalid_target(t: &Target, why: &Unsimulable) -> TargetFit {
    TargetFit {
        label: t.label.clone(),
        speed_kmh: t.speed_kmh,
        target_m: t.distance_m,
        simulated_m: Err(NoDistance::Unsimulable(why.clone())),
        residual: INVALID_RESIDUAL,
        lift_off: false,
        jumps: false,
    }
}

fn invalid_series(i: usize, m: &MeasuredSeries) -> Vec<SeriesFit> {
    m.signals
        .iter()
        .enumerate()
        .map(|(j, s)| SeriesFit {
            measured: i,
            signal: j,
            name: s.name.clone(),
            speed_kmh: m.speed_kmh,
            simulated: Vec::new(),
            residuals: vec![INVALID_RESIDUAL; m.time.len()],
            rms_residual: INVALID_RESIDUAL,
            r_squared: None,
        })
        .collect()
}

/// A crossing whose series reaches `t_last`. The engine stops once every signal that settles is
/// proven inside its band (times `horizon_safety`); a measurement may go on longer, so the
/// safety factor is stretched until the series covers it. Where even that cannot reach (no
/// signal settles), the simulated signal past the end is taken as 0.
fn crossing_until(
    plant: &Plant,
    paths: &[RoadPath],
    speed: f64,
    settings: &Settings,
    t_last: f64,
    ws: &mut Workspace,
) -> CaseResult {
    let dt = settings.dt;
    let mut s = Settings {
        keep_series: true,
        ..settings.clone()
    };
    let mut r = run_case(plant, paths, speed, &s, ws);
    for _ in 0..3 {
        let free = r.t_end - r.t_exit;
        if r.t_end >= t_last || free <= 2.0 * dt {
            break;
        }
        // The free phase lasts at least `safety·τ` and at most that plus two steps.
        s.horizon_safety *= (t_last - r.t_exit + 2.0 * dt) / (free - 2.0 * dt);
        r = run_case(plant, paths, speed, &s, ws);
    }
    r
}

/// `y` sampled at `t0 + j·dt`, interpolated linearly at `t`: 0 before the first sample (the
/// vehicle at rest) and past the last.
fn sample_at(t0: f64, dt: f64, y: &[f64], t: f64) -> f64 {
    let x = (t - t0) / dt;
    if x.is_nan() || x < 0.0 {
        return 0.0;
    }
    let j = x.floor() as usize;
    let f = x - j as f64;
    match (y.get(j), y.get(j + 1)) {
        (Some(a), Some(b)) => a + (b - a) * f,
        (Some(a), None) if f < 1e-9 => *a,
        _ => 0.0,
    }
}

fn series_fits(
    c: &Calibration,
    i: usize,
    m: &MeasuredSeries,
    plant: &Plant,
    paths: &[RoadPath],
    ws: &mut Workspace,
) -> Vec<SeriesFit> {
    let t_last = m.time.last().copied().unwrap_or(0.0);
    let r = crossing_until(plant, paths, m.speed_kmh / 3.6, &c.settings, t_last, ws);
    let series = r.series.as_ref().expect("the series was kept");
    let t0 = series.time.first().copied().unwrap_or(0.0);
    m.signals
        .iter()
        .enumerate()
        .map(|(j, s)| {
            let row = plant
                .outputs
                .signals
                .iter()
                .position(|sig| sig.name() == s.name)
                .expect("signal names were checked against the vehicle");
            let y = &series.outputs[row];
            let simulated: Vec<f64> = m
                .time
                .iter()
                .map(|&t| sample_at(t0, c.settings.dt, y, t))
                .collect();
            let residuals: Vec<f64> = simulated
                .iter()
                .zip(&s.values)
                .map(|(ys, ym)| finite((ys - ym) / s.rms))
                .collect();
            let n = residuals.len() as f64;
            let mean_sq = residuals.iter().map(|r| r * r).sum::<f64>() / n;
            let mean = s.values.iter().sum::<f64>() / n;
            let ss_tot: f64 = s.values.iter().map(|y| (y - mean).powi(2)).sum();
            let ss_res: f64 = simulated
                .iter()
                .zip(&s.values)
                .map(|(a, b)| (a - b).powi(2))
                .sum();
            SeriesFit {
                measured: i,
                signal: j,
                name: s.name.clone(),
                speed_kmh: m.speed_kmh,
                simulated,
                residuals,
                rms_residual: mean_sq.sqrt(),
                r_squared: (ss_tot > 0.0).then(|| 1.0 - ss_res / ss_tot),
            }
        })
        .collect()
}

/// The cost over the unit box `[0, 1]^n`, for argmin. Points outside are judged at the nearest
/// point of the box plus [`BOX_PENALTY`] times their squared distance to it.
struct UnitBoxCost<'a> {
    c: &'a Calibration,
    ws: Mutex<Workspace>,
    evaluations: AtomicUsize,
    /// Lowest cost seen inside the box and where (in the unit box).
    best: Mutex<(f64, Vec<f64>)>,
}

impl UnitBoxCost<'_> {
    fn eval(&self, u: &[f64]) -> f64 {
        let inside: Vec<f64> = u
            .iter()
            .map(|x| {
                if x.is_finite() {
                    x.clamp(0.0, 1.0)
                } else {
                    0.5
                }
            })
            .collect();
        let outside: f64 = u
            .iter()
            .zip(&inside)
            .map(|(x, y)| if x.is_finite() { (x - y).powi(2) } else { 1.0 })
            .sum();
        let cost = {
            let mut ws = self.ws.lock().unwrap_or_else(|e| e.into_inner());
            evaluate_with(self.c, &to_values(self.c, &inside), &mut ws).cost
        };
        self.evaluations.fetch_add(1, Ordering::Relaxed);
        let mut best = self.best.lock().unwrap_or_else(|e| e.into_inner());
        if cost < best.0 {
            *best = (cost, inside);
        }
        cost + BOX_PENALTY * outside
    }
}

/// By reference, so that the evaluation count and the best point stay readable after the run.
impl CostFunction for &UnitBoxCost<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, u: &Self::Param) -> Result<Self::Output, ArgminError> {
        Ok(self.eval(u))
    }
}

/// Parameter values of a point of the unit box.
fn to_values(c: &Calibration, u: &[f64]) -> Vec<f64> {
    c.parameters
        .iter()
        .zip(u)
        .map(|(p, x)| p.min + x * (p.max - p.min))
        .collect()
}

/// Point `k` of the scan grid: `scan` points per parameter, bounds included, the first
/// parameter fastest; the centre of the box when `scan` is 1.
fn grid_point(k: usize, n: usize, scan: usize) -> Vec<f64> {
    if scan <= 1 {
        return vec![0.5; n];
    }
    let mut rest = k;
    (0..n)
        .map(|_| {
            let i = rest % scan;
            rest /= scan;
            i as f64 / (scan - 1) as f64
        })
        .collect()
}

/// The scan: every grid point's cost, in grid order, whatever `par` is.
fn scan_costs(c: &Calibration, par: Par) -> Result<Vec<f64>, RunError> {
    let n = c.parameters.len();
    let scan = c.solver.scan;
    let total = if scan <= 1 { 1 } else { scan.pow(n as u32) };
    let cost = |ws: &mut Workspace, k: usize| {
        evaluate_with(c, &to_values(c, &grid_point(k, n, scan)), ws).cost
    };
    par.install(|parallel| {
        if parallel {
            (0..total)
                .into_par_iter()
                .map_init(Workspace::default, cost)
                .collect()
        } else {
            let mut ws = Workspace::default();
            (0..total).map(|k| cost(&mut ws, k)).collect()
        }
    })
}

/// Fits the parameters of `c` (scan on a thread per core, then Nelder–Mead), and evaluates the
/// fit, the vehicle file's values and the trend.
pub fn run_calibration(c: &Calibration) -> Result<CalibrationResult, OptimizeError> {
    run_calibration_with(c, Par::Threads(0))
}

/// As [`run_calibration`], with the scan run as `par` says (Nelder–Mead evaluates one point at
/// a time, on the calling thread). The result is the same for every `par`.
pub fn run_calibration_with(c: &Calibration, par: Par) -> Result<CalibrationResult, OptimizeError> {
    let n = c.parameters.len();
    let scan = c.solver.scan;
    let costs = scan_costs(c, par)?;
    let (k_best, &scan_cost) = costs
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
        .expect("the scan has at least one point");
    let u0 = grid_point(k_best, n, scan);

    let problem = UnitBoxCost {
        c,
        ws: Mutex::new(Workspace::default()),
        evaluations: AtomicUsize::new(0),
        best: Mutex::new((scan_cost, u0.clone())),
    };
    // Half a grid cell: the refinement starts inside the cell the scan found.
    let h = if scan > 1 {
        0.5 / (scan - 1) as f64
    } else {
        0.25
    };
    let mut simplex = vec![u0.clone()];
    for i in 0..n {
        let mut v = u0.clone();
        v[i] += if v[i] + h <= 1.0 { h } else { -h };
        simplex.push(v);
    }
    let (iterations, termination) = match NelderMead::new(simplex)
        .with_sd_tolerance(c.solver.tolerance)
        .and_then(|nm| {
            Executor::new(&problem, nm)
                .configure(|s| s.max_iters(c.solver.max_iters))
                .run()
        }) {
        Ok(res) => (
            res.state().get_iter(),
            res.state()
                .get_termination_reason()
                .map_or_else(|| "not terminated".to_owned(), |r| r.text().to_owned()),
        ),
        Err(e) => (0, format!("Nelder–Mead failed: {e}")),
    };
    let evaluations = problem.evaluations.load(Ordering::Relaxed) + costs.len();
    let (_, u_best) = problem.best.into_inner().unwrap_or_else(|e| e.into_inner());
    let values = to_values(c, &u_best);
    let nominal_values: Vec<f64> = c.parameters.iter().map(|p| p.nominal).collect();
    let parameters = c
        .parameters
        .iter()
        .zip(&u_best)
        .zip(&values)
        .map(|((p, &u), &value)| FittedParameter {
            path: p.path.clone(),
            value,
            min: p.min,
            max: p.max,
            nominal: p.nominal,
            at_bound: !(1e-6..=1.0 - 1e-6).contains(&u),
        })
        .collect();
    Ok(CalibrationResult {
        name: c.name.clone(),
        parameters,
        fit: evaluate(c, &values),
        nominal: evaluate(c, &nominal_values),
        evaluations,
        scan_evaluations: costs.len(),
        iterations,
        termination,
        trend: trend(c, &values, &nominal_values),
    })
}

/// Required distances at the report's speeds, fitted and nominal.
fn trend(c: &Calibration, fitted: &[f64], nominal: &[f64]) -> Vec<TrendPoint> {
    let mut ws = Workspace::default();
    let fitted = build(c, fitted);
    let nominal = build(c, nominal);
    let mut at = |b: &Result<(Plant, Vec<RoadPath>), Unsimulable>, v: f64| match b {
        Ok((plant, paths)) => {
            let r = run_case(plant, paths, v, &c.settings, &mut ws);
            TrendCell {
                distance_m: r.required_distance.map_err(NoDistance::from),
                lift_off: r.lift_off.is_some(),
                jumps: r.jumps,
            }
        }
        Err(why) => TrendCell {
            distance_m: Err(NoDistance::Unsimulable(why.clone())),
            lift_off: false,
            jumps: false,
        },
    };
    c.report
        .speeds_kmh
        .iter()
        .map(|&kmh| TrendPoint {
            speed_kmh: kmh,
            fitted: at(&fitted, kmh / 3.6),
            nominal: at(&nominal, kmh / 3.6),
        })
        .collect()
}
