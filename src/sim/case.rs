//! One crossing: a plant at a speed over a road path, stepped to a horizon that the free-response
//! bound proves long enough, then reduced to peaks, decay times, flags and the required distance.
//!
//! Time `t = 0` is the instant the front tyre meets the bump's leading edge; under rolling
//! contact the first input comes a little earlier. Road inputs are evaluated at each axle's own
//! position, `u_i(t) = p(v·t - x_i)`, `u̇_i(t) = v·p'(v·t - x_i)`.
//!
//! References: MODEL.md sections 2, 4 and 6.

use super::bound::Unsettled;
use super::discretize::dot;
use super::metrics::{last_crossing, peak};
use super::plant::Plant;
use super::weigh::{self, Scale, WeighSummary};
use crate::model::Signal;
use crate::road::RoadPath;

/// How a crossing is simulated and judged.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// Time step, s; > 0. The default keeps every reported figure within 0.1 % of its value at
    /// dt/4 on the seed study.
    pub dt: f64,
    /// Band half-width as a fraction of the peak, `ε`; 0 < ε < 1. Default 0.05 (the paper's 5 %).
    pub epsilon: f64,
    /// The signal whose decay time sets the required distance. Default: body acceleration.
    pub criterion: Signal,
    /// Longest time after the last tyre leaves the bump that a signal may take to settle, s;
    /// > 0. Default 120 s; beyond it a signal is reported as not settling.
    pub max_horizon: f64,
    /// Factor (>= 1) on the horizon the bound proves sufficient, against round-off in the
    /// eigenvectors. Default 1.1.
    pub horizon_safety: f64,
    /// Keep the time series of the case. Default false.
    pub keep_series: bool,
    /// The scale, when the weighing error is computed (MODEL.md section 9). Default none.
    pub scale: Option<Scale>,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            dt: 1e-3,
            epsilon: 0.05,
            criterion: Signal::BodyAcc,
            max_horizon: 120.0,
            horizon_safety: 1.1,
            keep_series: false,
            scale: None,
        }
    }
}

/// A signal that never settles into its band, and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{signal} does not settle: {reason}")]
pub struct NotSettled {
    pub signal: String,
    pub reason: String,
}

/// Peak and decay of one signal.
#[derive(Debug, Clone, PartialEq)]
pub struct SignalResult {
    pub signal: Signal,
    /// Peak absolute value, in the signal's unit.
    pub peak: f64,
    /// Time of the peak, s.
    pub peak_time: f64,
    /// Decay time from t = 0, s, or why there is none.
    pub decay: Result<f64, NotSettled>,
}

/// The first instant a tyre's total force goes below zero.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LiftOff {
    /// 0-based axle index.
    pub axle: usize,
    /// Time, s.
    pub time: f64,
}

/// Sampled time histories of one case.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Series {
    /// Sample times, s.
    pub time: Vec<f64>,
    /// Road input under each axle, `u[i][k]`, m.
    pub road: Vec<Vec<f64>>,
    /// Every output signal, `y[r][k]`, in the order of the plant's `outputs.signals`.
    pub outputs: Vec<Vec<f64>>,
}

/// What one crossing gives.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseResult {
    /// Speed, m/s.
    pub speed: f64,
    /// Critical (jump) speed of the road path, m/s.
    pub critical_speed: f64,
    /// The speed is above the critical speed: the linear model does not hold.
    pub jumps: bool,
    /// The first tyre lift-off, if any.
    pub lift_off: Option<LiftOff>,
    /// Smallest total tyre force of each axle, N.
    pub min_tyre_force: Vec<f64>,
    /// One entry per output signal, in the plant's order.
    pub signals: Vec<SignalResult>,
    /// Required bump-to-scale distance `v·t_s` of the criterion signal, m.
    pub required_distance: Result<f64, NotSettled>,
    /// Time the last tyre leaves the bump, s.
    pub t_exit: f64,
    /// Last simulated time, s.
    pub t_end: f64,
    pub series: Option<Series>,
    /// Weighing at the scale, when the settings have one.
    pub weighing: Option<WeighSummary>,
}

impl CaseResult {
    /// The result of one signal.
    pub fn signal(&self, s: Signal) -> Option<&SignalResult> {
        self.signals.iter().find(|r| r.signal == s)
    }
}

/// Reusable buffers, so that a sweep allocates once per thread, not once per case.
#[derive(Debug, Default)]
pub struct Workspace {
    fast: super::fast::FastWorkspace,
    x: Vec<f64>,
    next: Vec<f64>,
    w0: Vec<f64>,
    w1: Vec<f64>,
    /// Outputs, sample-major: `ys[k·ny + r]`.
    ys: Vec<f64>,
    road: Vec<f64>,
}

/// Road inputs `w = [u; u̇]` of every axle at time `t`; `paths[i]` is the path axle i follows.
pub fn road_input(paths: &[RoadPath], axle_x: &[f64], speed: f64, t: f64, w: &mut [f64]) {
    let n = axle_x.len();
    for (i, (x, path)) in axle_x.iter().zip(paths).enumerate() {
        let (s0, s1) = path.support();
        let s = speed * t - x;
        let (p, dp) = if s > s0 && s < s1 {
            path.eval(s)
        } else {
            (0.0, 0.0)
        };
        w[i] = p;
        w[n + i] = speed * dp;
    }
}

/// `y = Cy·x`, appended to `ys`: the outputs of the input-free phase, where `Dy·w = 0`.
fn push_free_outputs(plant: &Plant, x: &[f64], ys: &mut Vec<f64>) {
    let nx = x.len();
    ys.extend(plant.c_rm.chunks_exact(nx).map(|c| dot(c, x)));
}

/// `y = Cy·x + Dy·w`, appended to `ys`.
fn push_outputs(plant: &Plant, x: &[f64], w: &[f64], ys: &mut Vec<f64>) {
    let (nx, nw) = (x.len(), w.len());
    for r in 0..plant.n_outputs() {
        let c = &plant.c_rm[r * nx..(r + 1) * nx];
        let d = &plant.d_rm[r * nw..(r + 1) * nw];
        ys.push(dot(c, x) + dot(d, w));
    }
}

/// Simulates one crossing at `speed` (m/s, > 0); axle i follows `paths[i]` (the same path for
/// every axle under point contact; under rolling contact each axle's own tyre radius).
///
/// Evaluates only the samples that can change a reported number (the fast path, `sim::fast`) when the
/// plant's modal form is accurate (a weighing search or a kept time series then has its samples
/// produced in modal form); otherwise it steps every sample ([`run_case_stepped`]). Both give
/// the same results to round-off.
///
/// # Panics
/// If `paths` does not hold one path per axle.
pub fn run_case(
    plant: &Plant,
    paths: &[RoadPath],
    speed: f64,
    settings: &Settings,
    ws: &mut Workspace,
) -> CaseResult {
    match &plant.modal {
        Some(form) => {
            let job = super::fast::Job {
                plant,
                form,
                paths,
                speed,
                settings,
            };
            super::fast::run(job, &mut ws.fast)
        }
        _ => run_case_stepped(plant, paths, speed, settings, ws),
    }
}

/// [`run_case`] by plain stepping: every sample from the first input to the proven horizon is
/// stepped, stored and reduced. The reference the shortcuts of [`run_case`] are tested against.
///
/// # Panics
/// If `paths` does not hold one path per axle.
pub fn run_case_stepped(
    plant: &Plant,
    paths: &[RoadPath],
    speed: f64,
    settings: &Settings,
    ws: &mut Workspace,
) -> CaseResult {
    let dt = plant.disc.dt;
    let nx = plant.disc.n_states();
    let nw = plant.disc.n_inputs();
    let ny = plant.n_outputs();
    let na = plant.vehicle.n_axles();
    let Timing {
        axle_x,
        t_exit,
        t_start,
    } = Timing::new(plant, paths, speed);

    ws.x.clear();
    ws.x.resize(nx, 0.0);
    ws.next.resize(nx, 0.0);
    ws.w0.clear();
    ws.w0.resize(nw, 0.0);
    ws.w1.resize(nw, 0.0);
    ws.ys.clear();
    ws.road.clear();
    push_outputs(plant, &ws.x, &ws.w0, &mut ws.ys);
    if settings.keep_series {
        ws.road.extend_from_slice(&ws.w0[..na]);
    }

    // Forced phase: until the first sample at which every axle is past the bump.
    let mut k = 0usize;
    loop {
        let t1 = t_start + (k + 1) as f64 * dt;
        road_input(paths, &axle_x, speed, t1, &mut ws.w1);
        plant.disc.step(&ws.x, &ws.w0, &ws.w1, &mut ws.next);
        std::mem::swap(&mut ws.x, &mut ws.next);
        std::mem::swap(&mut ws.w0, &mut ws.w1);
        push_outputs(plant, &ws.x, &ws.w0, &mut ws.ys);
        if settings.keep_series {
            ws.road.extend_from_slice(&ws.w0[..na]);
        }
        k += 1;
        if t1 >= t_exit {
            break;
        }
    }
    let t_free = t_start + k as f64 * dt;

    // Free phase: the bound says how long each signal can still leave its band.
    let z = plant.bound.modal_coordinates(&ws.x);
    let max_tau = settings.max_horizon;
    let mut settle: Vec<Result<f64, Unsettled>> = Vec::with_capacity(ny);
    for r in 0..ny {
        let p_so_far = (0..=k).map(|j| ws.ys[j * ny + r].abs()).fold(0.0, f64::max);
        let threshold = settings.epsilon * p_so_far;
        settle.push(plant.bound.settle_time(r, &z, threshold, max_tau));
    }
    let tau = settle
        .iter()
        .filter_map(|s| s.as_ref().ok())
        .fold(0.0, |a: f64, b| a.max(*b));
    let mut n_free = ((settings.horizon_safety * tau) / dt).ceil() as usize + 1;
    if let Some(scale) = &settings.scale {
        // The last axle must have crossed the farthest platform of the search.
        let t_need = (scale.d_max + scale.platform + plant.vehicle.wheelbase()) / speed + dt;
        n_free = n_free.max(((t_need - t_free) / dt).ceil().max(0.0) as usize + 1);
    }
    ws.w0.iter_mut().for_each(|w| *w = 0.0);
    for _ in 0..n_free {
        plant.disc.step_free(&ws.x, &mut ws.next);
        std::mem::swap(&mut ws.x, &mut ws.next);
        push_free_outputs(plant, &ws.x, &mut ws.ys);
        if settings.keep_series {
            ws.road.extend_from_slice(&ws.w0[..na]);
        }
    }
    let n_samples = ws.ys.len() / ny;
    let t_end = t_start + (n_samples - 1) as f64 * dt;
    debug_assert!(t_end >= t_free);

    let mut signal_buf = vec![0.0; n_samples];
    let mut signals = Vec::with_capacity(ny);
    for (r, sig) in plant.outputs.signals.iter().enumerate() {
        for (j, v) in signal_buf.iter_mut().enumerate() {
            *v = ws.ys[j * ny + r];
        }
        signals.push(signal_result(
            *sig,
            &signal_buf,
            t_start,
            dt,
            settings.epsilon,
            &settle[r],
        ));
    }

    let min_tyre_force: Vec<f64> = (0..na)
        .map(|i| {
            let r = plant
                .outputs
                .row(Signal::TyreForce(i))
                .expect("tyre force row");
            let w = plant.static_loads.tyre_force[i];
            (0..n_samples)
                .map(|j| w + ws.ys[j * ny + r])
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    let lift_off = first_lift_off(plant, &ws.ys, t_start, dt);

    let critical_speed = critical_speed(paths);
    let criterion = signals
        .iter()
        .find(|s| s.signal == settings.criterion)
        .expect("the criterion is one of the plant's signals");
    let required_distance = criterion.decay.clone().map(|t| speed * t);
    let series = settings.keep_series.then(|| Series {
        time: (0..n_samples).map(|j| t_start + j as f64 * dt).collect(),
        road: (0..na)
            .map(|i| (0..n_samples).map(|j| ws.road[j * na + i]).collect())
            .collect(),
        outputs: (0..ny)
            .map(|r| (0..n_samples).map(|j| ws.ys[j * ny + r]).collect())
            .collect(),
    });
    let weighing = settings.scale.as_ref().map(|scale| {
        let ny = plant.n_outputs();
        let w = &plant.static_loads.tyre_force;
        let force: Vec<Vec<f64>> = (0..na)
            .map(|i| {
                let r = plant
                    .outputs
                    .row(Signal::TyreForce(i))
                    .expect("tyre force row");
                (0..n_samples).map(|j| w[i] + ws.ys[j * ny + r]).collect()
            })
            .collect();
        weigh_case(plant, &force, t_start, speed, scale, &signals, settings)
    });
    CaseResult {
        speed,
        critical_speed,
        jumps: speed > critical_speed,
        lift_off,
        min_tyre_force,
        signals,
        required_distance,
        t_exit,
        t_end,
        series,
        weighing,
    }
}

/// When a crossing starts and ends.
pub(super) struct Timing {
    /// Each axle's distance behind the front axle, m.
    pub axle_x: Vec<f64>,
    /// The last tyre leaves the bump, s.
    pub t_exit: f64,
    /// The first sample: one step before the first input, at rest in static equilibrium, s.
    pub t_start: f64,
}

impl Timing {
    /// # Panics
    /// If `paths` does not hold one path per axle.
    pub(super) fn new(plant: &Plant, paths: &[RoadPath], speed: f64) -> Self {
        let axle_x: Vec<f64> = plant.vehicle.axles.iter().map(|a| a.x).collect();
        assert_eq!(paths.len(), axle_x.len(), "one road path per axle");
        let t_first = axle_x
            .iter()
            .zip(paths)
            .map(|(x, p)| (x + p.support().0) / speed)
            .fold(f64::INFINITY, f64::min);
        let t_exit = axle_x
            .iter()
            .zip(paths)
            .map(|(x, p)| (x + p.support().1) / speed)
            .fold(f64::NEG_INFINITY, f64::max);
        Self {
            axle_x,
            t_exit,
            t_start: t_first - plant.disc.dt,
        }
    }
}

/// The lowest critical speed of the paths, m/s.
pub(super) fn critical_speed(paths: &[RoadPath]) -> f64 {
    paths
        .iter()
        .map(RoadPath::critical_speed)
        .fold(f64::INFINITY, f64::min)
}

/// Axle groups of a vehicle: the axles of each walking beam, by the beam's name.
pub fn axle_groups(v: &crate::model::Vehicle) -> Vec<(String, Vec<usize>)> {
    v.suspensions
        .iter()
        .filter_map(|s| match s.mount {
            crate::model::Mount::WalkingBeam(j, k) => Some((s.name.clone(), vec![j, k])),
            crate::model::Mount::Axle(_) => None,
        })
        .collect()
}

/// The weighing of a case from the total tyre force of every axle, `force[i][k]` at
/// `t_start + k·dt`, N.
pub(super) fn weigh_case(
    plant: &Plant,
    force: &[Vec<f64>],
    t_start: f64,
    speed: f64,
    scale: &Scale,
    signals: &[SignalResult],
    settings: &Settings,
) -> WeighSummary {
    let dt = plant.disc.dt;
    let w = &plant.static_loads.tyre_force;
    let x: Vec<f64> = plant.vehicle.axles.iter().map(|a| a.x).collect();
    let groups = axle_groups(&plant.vehicle);
    let forces = weigh::Forces {
        force,
        t0: t_start,
        dt,
    };
    let curves = weigh::weigh(forces, &x, speed, w, &groups, scale);
    let t_s = signals
        .iter()
        .find(|s| s.signal == settings.criterion)
        .and_then(|s| s.decay.clone().ok());
    let decay_distance = t_s.map(|t| speed * t);
    let planned = scale.planned.or(decay_distance);
    let mpe = weigh::class_mpe(&scale.class).unwrap_or(f64::NAN);
    let at = |curve: &[f64], d: Option<f64>| d.map_or(f64::NAN, |d| weigh::at(&curves.d, curve, d));
    WeighSummary {
        class: scale.class.clone(),
        d_class: weigh::d_class(&curves, mpe, scale.axle_limit, scale.group_limit),
        d_class_all: weigh::OIML_CLASSES
            .iter()
            .map(|(_, m)| weigh::d_class(&curves, *m, scale.axle_limit, scale.group_limit))
            .collect(),
        planned,
        error_vehicle: at(&curves.vehicle, planned),
        error_axles: curves.axle.iter().map(|a| at(a, planned)).collect(),
        error_at_decay_distance: at(&curves.vehicle, decay_distance),
        dlc: force
            .iter()
            .map(|f| weigh::dlc(f, t_start, dt, t_s.unwrap_or(f64::NAN)))
            .collect(),
        curves: settings.keep_series.then_some(curves),
    }
}

fn signal_result(
    signal: Signal,
    y: &[f64],
    t_start: f64,
    dt: f64,
    eps: f64,
    settle: &Result<f64, Unsettled>,
) -> SignalResult {
    let (p, k) = peak(y);
    let decay = match settle {
        Err(why) => Err(NotSettled {
            signal: signal.name(),
            reason: describe(why, eps),
        }),
        Ok(_) if p == 0.0 => Ok(0.0),
        Ok(_) => match last_crossing(y, eps * p) {
            Some(kc) if kc < (y.len() - 1) as f64 => Ok(t_start + kc * dt),
            _ => Err(NotSettled {
                signal: signal.name(),
                reason: "still outside its band at the end of the proven horizon".into(),
            }),
        },
    };
    SignalResult {
        signal,
        peak: p,
        peak_time: t_start + k as f64 * dt,
        decay,
    }
}

pub(super) fn describe(why: &Unsettled, eps: f64) -> String {
    match why {
        Unsettled::UndampedMode {
            frequency_hz,
            amplitude,
        } => format!(
            "it carries an undamped mode at {frequency_hz:.3} Hz (ζ = 0) of amplitude {amplitude:.4e}, \
             which never falls below ε·P (ε = {eps})"
        ),
        Unsettled::BeyondHorizon { horizon_s } => format!(
            "its free-response bound is still above ε·P (ε = {eps}) {horizon_s} s after the last \
             tyre leaves the bump (settings.max_horizon)"
        ),
    }
}

fn first_lift_off(plant: &Plant, ys: &[f64], t_start: f64, dt: f64) -> Option<LiftOff> {
    let ny = plant.n_outputs();
    let n_samples = ys.len() / ny;
    let rows: Vec<(usize, usize)> = (0..plant.vehicle.n_axles())
        .map(|i| (i, plant.outputs.row(Signal::TyreForce(i)).expect("row")))
        .collect();
    for j in 0..n_samples {
        for &(i, r) in &rows {
            if plant.static_loads.tyre_force[i] + ys[j * ny + r] < 0.0 {
                return Some(LiftOff {
                    axle: i,
                    time: t_start + j as f64 * dt,
                });
            }
        }
    }
    None
}
