//! One traversal (a truck driving over the bump, simulated): its settings, results and
//! bookkeeping, shared by every way of stepping it.
//!
//! Time `t = 0` is the instant the front tyre meets the bump's leading edge; under rolling
//! contact the first input comes a little earlier. Samples are `t_k = t_start + k·dt`, with
//! sample 0 one step before the first input, at rest in static equilibrium. Road inputs are
//! evaluated at each axle's own position, `u_i(t) = p(v·t - x_i)`, `u̇_i(t) = v·p'(v·t - x_i)`.
//! The forced phase ends at the first sample at or after the last tyre leaves the bump; the
//! free phase runs to the horizon the free-response bound proves long enough (times
//! `horizon_safety`), and with a scale at least until the last axle has crossed the farthest
//! platform of the search.
//!
//! A path (plain stepping, the fast modal path) measures the traversal into [`Readings`];
//! [`assemble`] turns it into the [`CaseResult`], with the same decisions for every path: a
//! signal whose bound never falls into its band does not settle, and says why; one whose
//! last crossing of the band is the end of the record is still outside it there.
//!
//! References: docs/physics.md sections 2, 4, 6 and 9.

use super::decay_bound::Unsettled;
use super::metrics;
use super::plant::Plant;
use super::weigh::{self, Scale, WeighSummary};
use crate::model::{Mount, Signal, Vehicle};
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
    /// The scale, when the weighing error is computed (docs/physics.md section 9). Default none.
    pub scale: Option<Scale>,
    /// How a tyre meets the road. Default: [`TyreLaw::Unilateral`].
    pub tyre: TyreLaw,
    /// Which decay time sets the distance. Default: [`DecayCriterion::Envelope`].
    pub decay: DecayCriterion,
}

/// Which decay time a case reports as its own (docs/physics.md sections 6 and 12).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DecayCriterion {
    /// The seed study's: the last instant `|y| > ε·P`. A staircase in every parameter.
    Crossing,
    /// The instant the bound of the free response ([`DecayBound`](super::decay_bound::DecayBound),
    /// its envelope) falls to `ε·P`: continuous in every parameter, never earlier than the
    /// crossing, and the signal is proven inside its band after it.
    Envelope,
}

impl DecayCriterion {
    /// `crossing` or `envelope`: the name a study file uses.
    pub fn name(&self) -> &'static str {
        match self {
            DecayCriterion::Crossing => "crossing",
            DecayCriterion::Envelope => "envelope",
        }
    }

    /// The other criterion (the one reported beside this).
    pub fn other(&self) -> Self {
        match self {
            DecayCriterion::Crossing => DecayCriterion::Envelope,
            DecayCriterion::Envelope => DecayCriterion::Crossing,
        }
    }
}

/// How a tyre meets the road (docs/physics.md section 10).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TyreLaw {
    /// Bilateral: the tyre force is linear in the compression and may pull (the seed study's
    /// assumption). A negative total force is flagged as a lift-off, outside the model.
    Linear,
    /// A tyre pushes and never pulls: it leaves the road when its force falls to zero and lands
    /// again, each switch located within its step. A lift-off is a simulated event.
    Unilateral,
}

impl TyreLaw {
    /// `linear` or `unilateral`: the name a study file uses.
    pub fn name(&self) -> &'static str {
        match self {
            TyreLaw::Linear => "linear",
            TyreLaw::Unilateral => "unilateral",
        }
    }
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
            tyre: TyreLaw::Unilateral,
            decay: DecayCriterion::Envelope,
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
    /// Decay time from t = 0 by the settings' criterion, s, or why there is none.
    pub decay: Result<f64, NotSettled>,
    /// The decay time by each criterion: the last crossing of the band, and the instant the
    /// envelope of the free response falls into it (docs/physics.md section 12).
    pub decay_crossing: Result<f64, NotSettled>,
    pub decay_envelope: Result<f64, NotSettled>,
}

/// The first instant a tyre leaves the road: under the linear law the first sample at which its
/// total force is below zero, under the unilateral law the located instant its force falls to
/// zero.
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
    /// Largest total tyre force of each axle, N.
    pub peak_tyre_force: Vec<f64>,
    /// Total time each tyre spends off the road, s (0 under the linear law).
    pub airborne: Vec<f64>,
    /// Number of lift-offs and landings (0 under the linear law).
    pub switches: usize,
    /// The tyre law the case was simulated with.
    pub tyre: TyreLaw,
    /// One entry per output signal, in the plant's order.
    pub signals: Vec<SignalResult>,
    /// Required bump-to-scale distance `v·t_s` of the criterion signal, m, by the settings'
    /// decay criterion.
    pub required_distance: Result<f64, NotSettled>,
    /// The decay criterion of `required_distance` and of every signal's `decay`.
    pub decay: DecayCriterion,
    /// Time the last tyre leaves the bump, s.
    pub t_exit: f64,
    /// Last simulated time, s.
    pub t_end: f64,
    pub series: Option<Series>,
    /// Weighing at the scale, when the settings have one.
    pub weighing: Option<WeighSummary>,
    /// Ride comfort at the driver's seat, on a comfort plant.
    pub comfort: Option<ComfortResult>,
}

/// Ride comfort at the driver's seat after ISO 2631-1 (docs/physics.md section 11), over the
/// whole run: from the first input until the weighted acceleration's bound has fallen below
/// [`COMFORT_FLOOR`] of its peak.
#[derive(Debug, Clone, PartialEq)]
pub struct ComfortResult {
    /// Peak unweighted seat acceleration `max |a_s|`, m/s².
    pub seat_peak: f64,
    /// Peak weighted seat acceleration `max |a_w|`, m/s².
    pub aw_peak: f64,
    /// Vibration dose value `(∫ a_w⁴ dt)^(1/4)`, m/s^1.75.
    pub vdv: f64,
    /// Maximum transient vibration value, the largest 1 s running r.m.s. of `a_w`, m/s².
    pub mtvv: f64,
    /// r.m.s. of `a_w` from the first input to the criterion's decay time `t_s`, m/s² (`None`
    /// when the criterion never settles).
    pub aw_rms: Option<f64>,
    /// Crest factor `max |a_w| / a_w r.m.s.`.
    pub crest_factor: Option<f64>,
}

/// Integration time of the running r.m.s. of the MTVV, s (ISO 2631-1:1997, 6.3.1: 1 s).
pub const MTVV_WINDOW: f64 = 1.0;

impl ComfortResult {
    /// The metrics of the seat's samples `seat = [a_s, a_w]`, taken at `t0 + k·dt`, with the
    /// criterion's decay time `t_s`.
    fn of(seat: &[Vec<f64>], t0: f64, dt: f64, t_s: Option<f64>) -> Self {
        let (a_s, a_w) = (&seat[0], &seat[1]);
        let aw_peak = metrics::peak(a_w).0;
        let aw_rms = t_s.and_then(|t| metrics::rms_to(a_w, t0, dt, t));
        Self {
            seat_peak: metrics::peak(a_s).0,
            aw_peak,
            vdv: metrics::vdv(a_w, dt),
            mtvv: metrics::mtvv(a_w, dt, MTVV_WINDOW),
            aw_rms,
            crest_factor: aw_rms.filter(|r| *r > 0.0).map(|r| aw_peak / r),
        }
    }
}

impl CaseResult {
    /// The result of one signal.
    pub fn signal(&self, s: Signal) -> Option<&SignalResult> {
        self.signals.iter().find(|r| r.signal == s)
    }

    /// The required distance by a given decay criterion, m: `v·t_s` of the criterion signal.
    pub fn distance_by(
        &self,
        criterion: DecayCriterion,
        signal: Signal,
    ) -> Result<f64, NotSettled> {
        let s = self
            .signal(signal)
            .expect("the criterion is one of the plant's signals");
        let t = match criterion {
            DecayCriterion::Crossing => &s.decay_crossing,
            DecayCriterion::Envelope => &s.decay_envelope,
        };
        t.clone().map(|t| self.speed * t)
    }
}

/// Per output, how long after the free response's start its envelope falls to `ε·P`, with the
/// final peaks `peaks`; `terms(r, out)` gives output r's envelope terms there.
pub(super) fn envelope_times(
    peaks: &[(f64, usize)],
    eps: f64,
    mut terms: impl FnMut(usize, &mut Vec<super::decay_bound::Term>),
) -> Vec<Option<f64>> {
    let mut buf = Vec::new();
    peaks
        .iter()
        .enumerate()
        .map(|(r, (p, _))| {
            terms(r, &mut buf);
            super::decay_bound::DecayBound(&buf).falls_to(eps * p)
        })
        .collect()
}

/// Road inputs `w = [u; u̇]` of every axle at time `t`; `paths[i]` is the path axle i follows.
pub fn road_input(paths: &[RoadPath], axle_x: &[f64], speed: f64, t: f64, w: &mut [f64]) {
    inputs_before(paths, axle_x, speed, t, exit_time(paths, axle_x, speed), w);
}

/// [`road_input`] with the last tyre's exit instant `t_exit` given ([`exit_time`]).
#[inline]
fn inputs_before(
    paths: &[RoadPath],
    axle_x: &[f64],
    speed: f64,
    t: f64,
    t_exit: f64,
    w: &mut [f64],
) {
    let n = axle_x.len();
    for (i, (x, path)) in axle_x.iter().zip(paths).enumerate() {
        let s = speed * t - x;
        let (p, dp) = if on_path(s, path.support(), t, t_exit) {
            path.eval(s)
        } else {
            (0.0, 0.0)
        };
        w[i] = p;
        w[n + i] = speed * dp;
    }
}

/// Whether an axle is on its path at time `t`, at `s = speed·t - x` along it: inside the
/// path's support `(s0, s1)` and before `t_exit`, the instant the last tyre leaves the bump
/// ([`exit_time`]). From the first sample at or after `t_exit` (the last forced one) the motion
/// is free, with no input; without the last test that sample could still fall inside the last
/// tyre's support by rounding and carry the path's end slope into the step out of it.
#[inline(always)]
pub(super) fn on_path(s: f64, (s0, s1): (f64, f64), t: f64, t_exit: f64) -> bool {
    s > s0 && s < s1 && t < t_exit
}

/// The instant the last tyre leaves the bump, s: the latest `(x_i + s1_i)/speed`.
pub(super) fn exit_time(paths: &[RoadPath], axle_x: &[f64], speed: f64) -> f64 {
    axle_x
        .iter()
        .zip(paths)
        .map(|(x, p)| (x + p.support().1) / speed)
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Samples kept either side of an axle's time on its path ([`Timing::own_window`]), so that
/// every sample outside its window has an input of exactly zero.
pub(super) const EDGE: f64 = 2.0;

/// One traversal: a plant at a speed over the paths its axles follow.
#[derive(Clone, Copy)]
pub(super) struct Traversal<'a> {
    pub plant: &'a Plant,
    /// `paths[i]` is the path axle i follows.
    pub paths: &'a [RoadPath],
    /// m/s, > 0.
    pub speed: f64,
    pub settings: &'a Settings,
}

/// When a crossing starts and ends.
pub(super) struct Timing {
    /// Each axle's distance behind the front axle, m.
    pub axle_x: Vec<f64>,
    /// The last tyre leaves the bump, s.
    pub t_exit: f64,
    /// The first sample: one step before the first input, at rest in static equilibrium, s.
    pub t_start: f64,
    pub dt: f64,
    /// The last forced sample: the first at or after `t_exit` (and at least sample 1).
    pub k_forced: usize,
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
        let t_exit = exit_time(paths, &axle_x, speed);
        let dt = plant.disc.dt;
        let t_start = t_first - dt;
        let time = |k: usize| t_start + k as f64 * dt;
        let mut k_forced = (((t_exit - t_start) / dt).floor() as usize)
            .saturating_sub(1)
            .max(1);
        while time(k_forced) < t_exit {
            k_forced += 1;
        }
        while k_forced > 1 && time(k_forced - 1) >= t_exit {
            k_forced -= 1;
        }
        Self {
            axle_x,
            t_exit,
            t_start,
            dt,
            k_forced,
        }
    }

    /// [`road_input`] of `paths` at `speed` at sample `k`, taking the exit instant this timing
    /// worked out once rather than again at every sample.
    #[inline]
    pub(super) fn road_input(&self, paths: &[RoadPath], speed: f64, k: usize, w: &mut [f64]) {
        inputs_before(paths, &self.axle_x, speed, self.time(k), self.t_exit, w);
    }

    /// The samples `(first, last)` of axle `i` on its path (support `(s0, s1)`), with
    /// [`EDGE`] samples either side, within `0 ..= k_forced`: outside them the axle's input is
    /// exactly zero.
    pub(super) fn own_window(&self, i: usize, (s0, s1): (f64, f64), speed: f64) -> (usize, usize) {
        let x = self.axle_x[i];
        let lo = (((x + s0) / speed - self.t_start) / self.dt).floor() - EDGE;
        let hi = (((x + s1) / speed - self.t_start) / self.dt).ceil() + EDGE;
        (
            lo.max(0.0) as usize,
            (hi.max(0.0) as usize).min(self.k_forced),
        )
    }

    /// Time of sample `k`, s.
    pub(super) fn time(&self, k: usize) -> f64 {
        self.t_start + k as f64 * self.dt
    }
}

impl<'a> Traversal<'a> {
    /// A crossing of `plant` at `speed` (m/s) over `paths` (one per axle).
    pub(super) fn new(
        plant: &'a Plant,
        paths: &'a [RoadPath],
        speed: f64,
        settings: &'a Settings,
    ) -> Self {
        Self {
            plant,
            paths,
            speed,
            settings,
        }
    }

    /// The input-free samples after the last forced one: the longest settling time the
    /// envelopes prove (times `horizon_safety`), and with a scale at least until the last axle
    /// has crossed the farthest platform of the search.
    pub(super) fn free_samples(&self, timing: &Timing, settle: &[Result<f64, Unsettled>]) -> usize {
        self.free_samples_from(timing, timing.k_forced, settle)
    }

    /// [`Self::free_samples`] after sample `base` (the last sample that is not free).
    pub(super) fn free_samples_from(
        &self,
        timing: &Timing,
        base: usize,
        settle: &[Result<f64, Unsettled>],
    ) -> usize {
        let dt = timing.dt;
        let tau = settle
            .iter()
            .filter_map(|s| s.as_ref().ok())
            .fold(0.0, |a: f64, b| a.max(*b));
        let mut n_free = ((self.settings.horizon_safety * tau) / dt).ceil() as usize + 1;
        if let Some(scale) = &self.settings.scale {
            let reach = scale.d_max + scale.platform + self.plant.vehicle.wheelbase();
            let t_need = reach / self.speed + dt;
            let t_free = timing.time(base);
            n_free = n_free.max(((t_need - t_free) / dt).ceil().max(0.0) as usize + 1);
        }
        n_free
    }

    /// Each output's settling threshold `ε·P`.
    pub(super) fn threshold(&self, peak: f64) -> f64 {
        self.settings.epsilon * peak
    }

    /// The level below which output `r`'s envelope must fall before the run may stop: `ε·P`,
    /// and for the weighted seat acceleration [`COMFORT_FLOOR`]`·P`, so that the comfort
    /// metrics never depend on a horizon cut short (docs/physics.md section 11).
    pub(super) fn settle_threshold(&self, r: usize, peak: f64) -> f64 {
        match self.plant.comfort {
            Some(rows) if rows.weighted == r => COMFORT_FLOOR * peak,
            _ => self.threshold(peak),
        }
    }
}

/// Fraction of its peak the weighted seat acceleration's bound must fall to before a comfort
/// plant's run stops.
pub const COMFORT_FLOOR: f64 = 1e-3;

/// A crossing as a path measured it: its timing and readings, for [`assemble`].
pub(super) type Measured = (Timing, Readings);

/// What a path measured of a crossing; sample indices count from `Timing::t_start`.
pub(super) struct Readings {
    /// Per output: peak `|y|` and the first sample it occurs at.
    pub peaks: Vec<(f64, usize)>,
    /// Per output: whether its envelope falls into the band, from the last forced sample.
    pub settle: Vec<Result<f64, Unsettled>>,
    /// Per output: where its last exceedance of `ε·P` ends, as a fractional sample (`None`:
    /// never exceeded); only for outputs that settle and have a peak.
    pub last_crossing: Vec<Option<f64>>,
    /// Per output: how long after sample `base` its envelope falls to `ε·P` (0 if it starts
    /// there), s; `None` where it never does or the motion never becomes free.
    pub envelope: Vec<Option<f64>>,
    /// The sample from which the motion is free, that the envelopes start at.
    pub base: usize,
    /// Smallest and largest total force of each tyre, N.
    pub min_tyre_force: Vec<f64>,
    pub peak_tyre_force: Vec<f64>,
    /// The first lift-off.
    pub lift_off: Option<LiftOff>,
    /// Per tyre, the time off the road, s, and the number of switches.
    pub airborne: Vec<f64>,
    pub switches: usize,
    /// The last sample.
    pub k_end: usize,
    /// Total tyre force of each axle at every sample, N, when a scale weighs the case.
    pub forces: Option<Vec<Vec<f64>>>,
    /// The seat's acceleration and its weighted value at every sample, m/s², on a comfort
    /// plant.
    pub seat: Option<Vec<Vec<f64>>>,
    /// Every output at every sample, when the series is kept.
    pub outputs: Option<Vec<Vec<f64>>>,
}

/// The decay times of output `r` from what was measured, by each criterion, or why there is
/// none: the last crossing of `ε·P`, and the instant the envelope falls to it (the last
/// crossing itself where the envelope is inside the band already when the motion becomes free).
fn decays(
    signal: Signal,
    m: &Readings,
    r: usize,
    timing: &Timing,
    eps: f64,
) -> (Result<f64, NotSettled>, Result<f64, NotSettled>) {
    let not_settled = |reason: String| NotSettled {
        signal: signal.name(),
        reason,
    };
    let peak = m.peaks[r].0;
    match &m.settle[r] {
        Err(why) => {
            let e = Err(not_settled(describe(why, eps)));
            (e.clone(), e)
        }
        Ok(_) if peak == 0.0 => (Ok(0.0), Ok(0.0)),
        Ok(_) => {
            let crossing = match m.last_crossing[r] {
                Some(kc) if kc < m.k_end as f64 => Ok(timing.t_start + kc * timing.dt),
                _ => Err(not_settled(
                    "still outside its band at the end of the proven horizon".into(),
                )),
            };
            let envelope = match m.envelope[r] {
                Some(tau) if tau > 0.0 => Ok(timing.time(m.base) + tau),
                Some(_) => crossing.clone(),
                None => Err(not_settled(
                    "its free-response envelope never falls to ε·P".into(),
                )),
            };
            (crossing, envelope)
        }
    }
}

/// Why an envelope does not settle, in words.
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
        Unsettled::StillSwitching { horizon_s } => format!(
            "a tyre still leaves the road {horizon_s} s after the last tyre leaves the bump \
             (settings.max_horizon): the motion never becomes free"
        ),
    }
}

/// The result of a crossing from what a path measured.
pub(super) fn assemble(c: Traversal<'_>, timing: &Timing, m: Readings) -> CaseResult {
    let Traversal {
        plant,
        paths,
        speed,
        settings,
    } = c;
    let signals: Vec<SignalResult> = plant
        .outputs
        .signals
        .iter()
        .enumerate()
        .map(|(r, sig)| {
            let (peak, at) = m.peaks[r];
            let (decay_crossing, decay_envelope) = decays(*sig, &m, r, timing, settings.epsilon);
            let decay = match settings.decay {
                DecayCriterion::Crossing => decay_crossing.clone(),
                DecayCriterion::Envelope => decay_envelope.clone(),
            };
            SignalResult {
                signal: *sig,
                peak,
                peak_time: timing.time(at),
                decay,
                decay_crossing,
                decay_envelope,
            }
        })
        .collect();
    let critical_speed = critical_speed(paths);
    let criterion = signals
        .iter()
        .find(|s| s.signal == settings.criterion)
        .expect("the criterion is one of the plant's signals");
    let required_distance = criterion.decay.clone().map(|t| speed * t);
    let weighing = settings
        .scale
        .as_ref()
        .zip(m.forces.as_ref())
        .map(|(scale, force)| weigh_case(c, timing, force, scale, &signals));
    let series = m.outputs.map(|outputs| Series {
        time: (0..=m.k_end).map(|k| timing.time(k)).collect(),
        road: road_series(c, timing, m.k_end),
        outputs,
    });
    let comfort = m.seat.as_ref().map(|seat| {
        let t_s = criterion.decay.as_ref().ok().copied();
        ComfortResult::of(seat, timing.t_start, timing.dt, t_s)
    });
    CaseResult {
        comfort,
        speed,
        critical_speed,
        jumps: speed > critical_speed,
        lift_off: m.lift_off,
        min_tyre_force: m.min_tyre_force,
        peak_tyre_force: m.peak_tyre_force,
        airborne: m.airborne,
        switches: m.switches,
        tyre: settings.tyre,
        signals,
        required_distance,
        decay: settings.decay,
        t_exit: timing.t_exit,
        t_end: timing.time(m.k_end),
        series,
        weighing,
    }
}

/// The road under each axle at every sample, as the stepping sees it: zero at the first
/// sample and after the last forced one, `road_input` in between.
fn road_series(c: Traversal<'_>, timing: &Timing, k_end: usize) -> Vec<Vec<f64>> {
    let na = c.plant.vehicle.n_axles();
    let mut w = vec![0.0; 2 * na];
    let mut road = vec![vec![0.0; k_end + 1]; na];
    for k in 1..=timing.k_forced.min(k_end) {
        timing.road_input(c.paths, c.speed, k, &mut w);
        for (i, r) in road.iter_mut().enumerate() {
            r[k] = w[i];
        }
    }
    road
}

/// The lowest critical speed of the paths, m/s.
pub(super) fn critical_speed(paths: &[RoadPath]) -> f64 {
    paths
        .iter()
        .map(RoadPath::critical_speed)
        .fold(f64::INFINITY, f64::min)
}

/// Axle groups of a vehicle, weighed as one: the axles of each walking beam, by the beam's
/// name, and for several bodies each vehicle unit's axles (a tractor's, a semitrailer's), by the
/// body's name (docs/physics.md sections 9 and 13).
pub fn axle_groups(v: &Vehicle) -> Vec<(String, Vec<usize>)> {
    let beams = v.suspensions.iter().filter_map(|s| match s.mount {
        Mount::WalkingBeam(j, k) => Some((s.name.clone(), vec![j, k])),
        Mount::Axle(_) => None,
    });
    let units = v.bodies.iter().enumerate().filter_map(|(k, b)| {
        let axles: Vec<usize> = (0..v.n_axles()).filter(|&i| v.axles[i].body == k).collect();
        (v.is_articulated() && !axles.is_empty()).then(|| (b.name.clone(), axles))
    });
    beams.chain(units).collect()
}

/// The weighing of a case from the total tyre force of every axle, `force[i][k]` at sample k,
/// N.
pub(super) fn weigh_case(
    c: Traversal<'_>,
    timing: &Timing,
    force: &[Vec<f64>],
    scale: &Scale,
    signals: &[SignalResult],
) -> WeighSummary {
    let plant = c.plant;
    let w = &plant.static_loads.tyre_force;
    let groups = axle_groups(&plant.vehicle);
    let forces = weigh::Forces {
        force,
        t0: timing.t_start,
        dt: timing.dt,
    };
    let weigher = weigh::Weigher::new(forces, &timing.axle_x, c.speed, w, &groups, scale);
    let curves = weigher.curves(scale);
    let t_s = signals
        .iter()
        .find(|s| s.signal == c.settings.criterion)
        .and_then(|s| s.decay.clone().ok());
    let decay_distance = t_s.map(|t| c.speed * t);
    let planned = scale.planned.or(decay_distance);
    // Exactly at the distance (within the search range), not interpolated between grid points.
    let at = |d: Option<f64>| d.map(|d| weigher.errors_at(d.clamp(0.0, scale.d_max)));
    let (at_planned, at_decay) = (at(planned), at(decay_distance));
    let limits = |vehicle: f64| weigh::Limits {
        vehicle,
        axle: scale.axle_limit,
        group: scale.group_limit,
    };
    let mpe = weigh::class_mpe(&scale.class).unwrap_or(f64::NAN);
    WeighSummary {
        class: scale.class.clone(),
        d_class: weigher.d_class(&curves, limits(mpe)),
        d_class_all: weigh::OIML_CLASSES
            .iter()
            .map(|(_, m)| weigher.d_class(&curves, limits(*m)))
            .collect(),
        planned,
        error_vehicle: at_planned.as_ref().map_or(f64::NAN, |e| e.vehicle),
        error_axles: match &at_planned {
            Some(e) => e.axles.clone(),
            None => vec![f64::NAN; w.len()],
        },
        error_at_decay_distance: at_decay.map_or(f64::NAN, |e| e.vehicle),
        dlc: force
            .iter()
            .map(|f| weigh::dlc(f, timing.t_start, timing.dt, t_s.unwrap_or(f64::NAN)))
            .collect(),
        within: weigh::OIML_CLASSES
            .iter()
            .map(|(_, m)| curves.within(limits(*m)))
            .collect(),
        curves: c.settings.keep_series.then_some(curves),
    }
}
