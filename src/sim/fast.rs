//! A crossing evaluated only where it has to be.
//!
//! Plain stepping ([`super::case::run_case_stepped`]) steps and stores every sample from the
//! first input to the proven horizon. Most of those samples are input-free: the long gaps
//! between one axle leaving the bump and the next reaching it, and the whole free phase after
//! the last tyre leaves. On an input-free stretch the motion in modal form
//! ([`super::modal::ModalForm`]) is known at any sample without stepping to it, and it bounds
//! every output. So this path
//!
//! - steps, in modal coordinates, only the windows in which some axle is on the bump (plus two
//!   samples either side), storing their outputs;
//! - jumps across each gap between windows with powers of the modal step, `R(2^k)`;
//! - scans an input-free stretch for peaks and tyre-force minima only while its bound says a
//!   sample there could still beat what has been seen; the bound never rises, so the rest of
//!   the stretch cannot;
//! - finds each signal's last crossing of `ε·P` by searching backward from the instant its
//!   bound falls below `ε·P` for good, evaluating only that signal and jumping where a bound on
//!   its second difference shows it cannot reach the band.
//!
//! Every reported number is the one plain stepping gives, up to round-off in the modal
//! transformation (the tests hold them to 1e-9 relative). The path applies whenever the modal
//! form is accurate for the plant. A weighing search or a kept time series needs every sample:
//! those samples are then produced in modal form too, one turn and one product per output.

use super::case::{
    CaseResult, LiftOff, NotSettled, Series, Settings, SignalResult, Timing, critical_speed,
    describe, road_input, weigh_case,
};
use super::kernel::{Lane, axpy};
use super::modal::{ModalForm, Stretch};
use super::plant::Plant;
use crate::model::Signal;
use crate::road::RoadPath;

/// Input-free gaps shorter than this many samples are stepped with the windows around them.
const MIN_GAP: usize = 16;
/// Samples between bound checks while scanning a stretch.
const CHECK_EVERY: usize = 8;
/// Shortest jump of the backward search; shorter stretches are stepped.
const MIN_SKIP: usize = 16;
/// Longest jump tried by the backward search.
const MAX_SKIP: usize = 1024;
/// Steps between flushes of decayed modal coordinates (see `ModalForm::flush_tiny`).
const FLUSH_EVERY: usize = 256;
/// Relative margin on the bound, against round-off in the modal coordinates.
const MARGIN: f64 = 1e-9;
/// Samples kept either side of an axle's time on the bump, so that every sample outside the
/// windows has an input of exactly zero.
const EDGE: f64 = 2.0;

#[derive(Debug, Clone, Copy)]
enum Segment {
    /// Samples `first..=last`, stepped; their outputs are stored sample-major from `offset`.
    Forced {
        first: usize,
        last: usize,
        offset: usize,
    },
    /// Samples `first..=last`, input-free, evolving from the state at sample `first - 1`,
    /// which `stretches[stretch]` holds.
    Free {
        first: usize,
        last: usize,
        stretch: usize,
    },
}

/// Buffers of the fast path, reused from case to case.
#[derive(Debug, Default)]
pub struct FastWorkspace {
    zeta: Vec<Lane>,
    scan: Vec<f64>,
    w0: Vec<f64>,
    w1: Vec<f64>,
    y: Vec<Lane>,
    ys: Vec<f64>,
    segments: Vec<Segment>,
    stretches: Vec<Stretch>,
    n_stretches: usize,
    windows: Vec<(usize, usize)>,
    own: Vec<(usize, usize)>,
    track: LaneExtremes,
    supports: Vec<(f64, f64)>,
    decay: Vec<f64>,
    growth: Vec<f64>,
    far: Vec<f64>,
    growth8: Vec<f64>,
    active: Vec<usize>,
}

/// Peaks, the samples they first occur at and largest negative excursions of the stepped
/// windows, kept in lanes as the samples are made (in time order, so a strict comparison keeps
/// the first sample of a peak).
#[derive(Debug, Default)]
struct LaneExtremes {
    peak: Vec<Lane>,
    at: Vec<Lane>,
    neg: Vec<Lane>,
}

impl LaneExtremes {
    fn reset(&mut self, nb: usize) {
        for v in [&mut self.peak, &mut self.at, &mut self.neg] {
            v.clear();
            v.resize(nb, [0.0; 4]);
        }
    }

    #[inline(always)]
    fn see(&mut self, k: usize, y: &[Lane]) {
        let kf = k as f64;
        for (((y, p), a), n) in y
            .iter()
            .zip(&mut self.peak)
            .zip(&mut self.at)
            .zip(&mut self.neg)
        {
            for l in 0..4 {
                let v = y[l].abs();
                let up = v > p[l];
                p[l] = if up { v } else { p[l] };
                a[l] = if up { kf } else { a[l] };
                n[l] = if -y[l] > n[l] { -y[l] } else { n[l] };
            }
        }
    }

    /// Into the per-output extremes.
    fn copy_to(&self, ext: &mut Extremes) {
        let (p, a, n) = (
            self.peak.as_flattened(),
            self.at.as_flattened(),
            self.neg.as_flattened(),
        );
        for r in 0..ext.peak.len() {
            ext.peak[r] = p[r];
            ext.at[r] = a[r] as usize;
            ext.neg[r] = n[r];
        }
    }
}

/// Peaks (with the first sample they occur at) and largest negative excursions seen so far.
struct Extremes {
    peak: Vec<f64>,
    at: Vec<usize>,
    neg: Vec<f64>,
}

impl Extremes {
    fn new(ny: usize) -> Self {
        Self {
            peak: vec![0.0; ny],
            at: vec![0; ny],
            neg: vec![0.0; ny],
        }
    }

    #[inline(always)]
    fn see_row(&mut self, r: usize, k: usize, v: f64) {
        let a = v.abs();
        if a > self.peak[r] || (a == self.peak[r] && k < self.at[r]) {
            self.peak[r] = a;
            self.at[r] = k;
        }
        self.neg[r] = if -v > self.neg[r] { -v } else { self.neg[r] };
    }
}

/// Simulates one crossing as [`super::case::run_case_stepped`] does, evaluating only the samples
/// that can change a reported number. The caller checks that the path applies.
///
/// On an x86-64 processor with AVX2 the path runs as code compiled for it (the lanes of four
/// become single vector operations); elsewhere as code for the baseline target. Both do the same
/// floating-point operations in the same order, so they give the same bits.
pub(super) fn run(job: Job<'_>, ws: &mut FastWorkspace) -> CaseResult {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has the one feature `run_avx2` is compiled for.
            return unsafe { run_avx2(job, ws) };
        }
    }
    run_any(job, ws)
}

/// One crossing for the fast path: what [`super::case::run_case`] was given, with the plant's
/// modal form.
#[derive(Clone, Copy)]
pub(super) struct Job<'a> {
    pub plant: &'a Plant,
    pub form: &'a ModalForm,
    pub paths: &'a [RoadPath],
    pub speed: f64,
    pub settings: &'a Settings,
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn run_avx2(job: Job<'_>, ws: &mut FastWorkspace) -> CaseResult {
    run_any(job, ws)
}

// Everything the path calls in its loops is inlined into it, so that it is compiled for the
// caller's target features.
#[inline(always)]
fn run_any(job: Job<'_>, ws: &mut FastWorkspace) -> CaseResult {
    let Job {
        plant,
        form,
        paths,
        speed,
        settings,
    } = job;
    let dt = plant.disc.dt;
    let n = plant.disc.n_states();
    let nw = plant.disc.n_inputs();
    let ny = plant.n_outputs();
    let na = plant.vehicle.n_axles();
    let Timing {
        axle_x,
        t_exit,
        t_start,
    } = Timing::new(plant, paths, speed);
    let time = |k: usize| t_start + k as f64 * dt;
    // The last forced sample: the first at or after t_exit, as plain stepping finds it.
    let mut k_f = (((t_exit - t_start) / dt).floor() as usize)
        .saturating_sub(1)
        .max(1);
    while time(k_f) < t_exit {
        k_f += 1;
    }
    while k_f > 1 && time(k_f - 1) >= t_exit {
        k_f -= 1;
    }

    // Windows of samples with some axle on the bump, merged across short gaps.
    ws.windows.clear();
    ws.supports.clear();
    for (x, p) in axle_x.iter().zip(paths) {
        let (s0, s1) = p.support();
        let lo = (((x + s0) / speed - t_start) / dt).floor() - EDGE;
        let hi = (((x + s1) / speed - t_start) / dt).ceil() + EDGE;
        ws.windows
            .push((lo.max(0.0) as usize, (hi.max(0.0) as usize).min(k_f)));
        ws.supports.push((s0, s1));
    }
    // Each axle's own window: outside it, its input is exactly zero.
    ws.own.clear();
    ws.own.extend_from_slice(&ws.windows);
    ws.windows.sort_unstable();
    let mut merged: Vec<(usize, usize)> = Vec::with_capacity(ws.windows.len());
    for &(lo, hi) in &ws.windows {
        match merged.last_mut() {
            Some(last) if lo <= last.1 + MIN_GAP => last.1 = last.1.max(hi),
            _ => merged.push((lo, hi)),
        }
    }
    merged[0].0 = 0;
    merged.last_mut().expect("one window per axle").1 = k_f;

    // Step the windows in modal coordinates; jump the gaps.
    let nbz = n.div_ceil(4);
    ws.zeta.clear();
    ws.zeta.resize(nbz, [0.0; 4]);
    ws.w0.clear();
    ws.w0.resize(nw, 0.0);
    ws.w1.clear();
    ws.w1.resize(nw, 0.0);
    ws.y.clear();
    ws.y.resize(form.g_cols.nb, [0.0; 4]);
    ws.track.reset(form.g_cols.nb);
    ws.ys.clear();
    ws.ys
        .reserve(ny * merged.iter().map(|(lo, hi)| hi + 1 - lo).sum::<usize>());
    ws.segments.clear();
    ws.n_stretches = 0;
    let mut k = 0usize;
    ws.ys.extend(std::iter::repeat_n(0.0, ny));
    for (w, &(lo, hi)) in merged.iter().enumerate() {
        let offset = if w == 0 {
            0
        } else {
            let stretch = push_stretch(form, ws);
            ws.segments.push(Segment::Free {
                first: k + 1,
                last: lo - 1,
                stretch,
            });
            form.advance(ws.zeta.as_flattened_mut(), lo - k);
            k = lo;
            road_input(paths, &axle_x, speed, time(k), &mut ws.w0);
            let offset = ws.ys.len();
            outputs(form, ws.zeta.as_flattened(), &ws.w0, &mut ws.y);
            ws.ys.extend_from_slice(&ws.y.as_flattened()[..ny]);
            ws.track.see(k, &ws.y);
            offset
        };
        ws.segments.push(Segment::Forced {
            first: k,
            last: hi,
            offset,
        });
        while k < hi {
            // The road under each axle as `road_input` gives it, evaluated only for the axles
            // whose own window holds the sample.
            let t1 = time(k + 1);
            for (i, path) in paths.iter().enumerate() {
                let (lo, hi) = ws.own[i];
                let (s0, s1) = ws.supports[i];
                let s = speed * t1 - axle_x[i];
                let (p, dp) = if (lo..=hi).contains(&(k + 1)) && s > s0 && s < s1 {
                    path.eval(s)
                } else {
                    (0.0, 0.0)
                };
                ws.w1[i] = p;
                ws.w1[na + i] = speed * dp;
            }
            let zeta = ws.zeta.as_flattened_mut();
            form.step(zeta);
            for i in 0..nw {
                let (a, b) = (ws.w0[i], ws.w1[i]);
                if a != 0.0 {
                    axpy(&mut ws.zeta, form.sg0.col(i), a);
                }
                if b != 0.0 {
                    axpy(&mut ws.zeta, form.sg1.col(i), b);
                }
            }
            outputs(form, ws.zeta.as_flattened(), &ws.w1, &mut ws.y);
            ws.ys.extend_from_slice(&ws.y.as_flattened()[..ny]);
            k += 1;
            ws.track.see(k, &ws.y);
            std::mem::swap(&mut ws.w0, &mut ws.w1);
        }
    }
    debug_assert_eq!(k, k_f);

    let tyre_rows: Vec<usize> = (0..na)
        .map(|i| {
            plant
                .outputs
                .row(Signal::TyreForce(i))
                .expect("tyre force row")
        })
        .collect();
    let mut ext = Extremes::new(ny);
    ws.track.copy_to(&mut ext);
    for s in 0..ws.segments.len() {
        if let Segment::Free { .. } = ws.segments[s] {
            scan(form, ws, s, &mut ext, &tyre_rows);
        }
    }

    // The horizon, from the bound at the last forced sample, exactly as plain stepping sets it.
    let stretch = push_stretch(form, ws);
    let settle: Vec<_> = (0..ny)
        .map(|r| {
            form.settle_time(
                r,
                &ws.stretches[stretch],
                settings.epsilon * ext.peak[r],
                settings.max_horizon,
            )
        })
        .collect();
    let tau = settle
        .iter()
        .filter_map(|s| s.as_ref().ok())
        .fold(0.0, |a: f64, b| a.max(*b));
    let mut n_free = ((settings.horizon_safety * tau) / dt).ceil() as usize + 1;
    if let Some(scale) = &settings.scale {
        // As plain stepping: the last axle must have crossed the farthest platform of the search.
        let t_need = (scale.d_max + scale.platform + plant.vehicle.wheelbase()) / speed + dt;
        n_free = n_free.max(((t_need - time(k_f)) / dt).ceil().max(0.0) as usize + 1);
    }
    let k_end = k_f + n_free;
    ws.segments.push(Segment::Free {
        first: k_f + 1,
        last: k_end,
        stretch,
    });
    scan(form, ws, ws.segments.len() - 1, &mut ext, &tyre_rows);

    let min_tyre_force: Vec<f64> = (0..na)
        .map(|i| plant.static_loads.tyre_force[i] - ext.neg[tyre_rows[i]])
        .collect();
    let lift_off = if min_tyre_force.iter().any(|f| *f < 0.0) {
        first_lift_off(plant, form, ws, &tyre_rows, t_start, dt)
    } else {
        None
    };

    // A plain loop rather than an iterator chain, so that the search is inlined here and
    // compiled for this function's target features.
    let mut signals: Vec<SignalResult> = Vec::with_capacity(ny);
    for (r, sig) in plant.outputs.signals.iter().enumerate() {
        let p = ext.peak[r];
        let decay = match &settle[r] {
            Err(why) => Err(NotSettled {
                signal: sig.name(),
                reason: describe(why, settings.epsilon),
            }),
            Ok(_) if p == 0.0 => Ok(0.0),
            Ok(_) => match decay_time(form, ws, r, settings.epsilon * p, k_end, dt) {
                Some(kc) => Ok(t_start + kc * dt),
                None => Err(NotSettled {
                    signal: sig.name(),
                    reason: "still outside its band at the end of the proven horizon".into(),
                }),
            },
        };
        signals.push(SignalResult {
            signal: *sig,
            peak: p,
            peak_time: time(ext.at[r]),
            decay,
        });
    }

    let weighing = settings.scale.as_ref().map(|scale| {
        let force = sampled(form, ws, &tyre_rows, &plant.static_loads.tyre_force, k_end);
        weigh_case(plant, &force, t_start, speed, scale, &signals, settings)
    });
    let series = settings.keep_series.then(|| {
        let all_rows: Vec<usize> = (0..ny).collect();
        // The road as plain stepping records it: zero at the first sample and after the last
        // forced one, `road_input` in between.
        let mut road = vec![vec![0.0; k_end + 1]; na];
        for k in 1..=k_f {
            road_input(paths, &axle_x, speed, time(k), &mut ws.w0);
            for (i, r) in road.iter_mut().enumerate() {
                r[k] = ws.w0[i];
            }
        }
        Series {
            time: (0..=k_end).map(time).collect(),
            road,
            outputs: sampled(form, ws, &all_rows, &vec![0.0; ny], k_end),
        }
    });
    let critical_speed = critical_speed(paths);
    let criterion = signals
        .iter()
        .find(|s| s.signal == settings.criterion)
        .expect("the criterion is one of the plant's signals");
    let required_distance = criterion.decay.clone().map(|t| speed * t);
    CaseResult {
        speed,
        critical_speed,
        jumps: speed > critical_speed,
        lift_off,
        min_tyre_force,
        signals,
        required_distance,
        t_exit,
        t_end: time(k_end),
        series,
        weighing,
    }
}

/// Outputs `rows` at every sample `0..=k_end`, each plus `add[i]`, for a weighing search or a
/// kept time series: stored in the forced windows, stepped in modal form (one turn and one
/// product per row and sample) elsewhere.
#[inline(always)]
fn sampled(
    form: &ModalForm,
    ws: &mut FastWorkspace,
    rows: &[usize],
    add: &[f64],
    k_end: usize,
) -> Vec<Vec<f64>> {
    let ny = form.n_outputs();
    let mut out: Vec<Vec<f64>> = rows.iter().map(|_| Vec::with_capacity(k_end + 1)).collect();
    for s in 0..ws.segments.len() {
        match ws.segments[s] {
            Segment::Forced {
                first,
                last,
                offset,
            } => {
                let n = last + 1 - first;
                for y in ws.ys[offset..offset + n * ny].chunks_exact(ny) {
                    for ((o, r), a) in out.iter_mut().zip(rows).zip(add) {
                        o.push(a + y[*r]);
                    }
                }
            }
            Segment::Free {
                first,
                last,
                stretch,
            } => {
                ws.scan.clear();
                ws.scan.extend_from_slice(&ws.stretches[stretch].zeta);
                for k in first..=last {
                    if k % FLUSH_EVERY == 0 {
                        form.flush_tiny(&mut ws.scan);
                    }
                    form.step(&mut ws.scan);
                    for ((o, r), a) in out.iter_mut().zip(rows).zip(add) {
                        o.push(a + form.output(*r, &ws.scan));
                    }
                }
            }
        }
    }
    debug_assert!(out.iter().all(|o| o.len() == k_end + 1));
    out
}

/// `y = G·ζ + Dy·w` in lanes, skipping zero inputs.
#[inline(always)]
fn outputs(form: &ModalForm, zeta: &[f64], w: &[f64], y: &mut [Lane]) {
    form.g_cols.mul(zeta, y);
    for (i, &v) in w.iter().enumerate() {
        if v != 0.0 {
            axpy(y, form.d_cols.col(i), v);
        }
    }
}

/// Records the current modal state as the base of a stretch; returns its index.
#[inline(always)]
fn push_stretch(form: &ModalForm, ws: &mut FastWorkspace) -> usize {
    let i = ws.n_stretches;
    if ws.stretches.len() == i {
        ws.stretches.push(Stretch::default());
    }
    let (zeta, stretches) = (&ws.zeta, &mut ws.stretches);
    form.stretch_from_modal(zeta.as_flattened(), &mut stretches[i]);
    ws.n_stretches += 1;
    i
}

/// Scans free segment `s` from its start for as long as its bound lets a sample beat a peak or
/// a tyre-force minimum. Outputs that can no longer beat theirs drop out of the scan; where
/// the bound on the change per step shows that no output can reach its peak (or minimum) for
/// a while, those samples are jumped.
#[inline(always)]
fn scan(
    form: &ModalForm,
    ws: &mut FastWorkspace,
    s: usize,
    ext: &mut Extremes,
    tyre_rows: &[usize],
) {
    let Segment::Free {
        first,
        last,
        stretch,
    } = ws.segments[s]
    else {
        return;
    };
    let st = &ws.stretches[stretch];
    let base = first - 1;
    let len = (last + 1).saturating_sub(first);
    let up = 1.0 + MARGIN;
    ws.scan.clear();
    ws.scan.extend_from_slice(&st.zeta);
    ws.growth.clear();
    ws.growth.extend(form.part_decay(1));
    ws.growth8.clear();
    ws.growth8.extend(form.part_decay(CHECK_EVERY));
    let mut j = 0;
    let mut norms_at = usize::MAX;
    while j < len {
        // Part norms at sample j + 1, the next to evaluate; the bound never rises after it.
        if norms_at != j + 1 {
            ws.decay.clear();
            ws.decay.extend_from_slice(&st.norm);
            form.shrink(&mut ws.decay, j + 1);
            norms_at = j + 1;
        }
        ws.active.clear();
        for r in 0..ext.peak.len() {
            let b = form.bound_from(r, &ws.decay) * up;
            if b > ext.peak[r] || (tyre_rows.contains(&r) && b > ext.neg[r]) {
                ws.active.push(r);
            }
        }
        if ws.active.is_empty() {
            return;
        }
        if j % FLUSH_EVERY < CHECK_EVERY {
            form.flush_tiny(&mut ws.scan);
        }
        let all = ws.active.len() > 3;
        for _ in 0..CHECK_EVERY.min(len - j) {
            form.step(&mut ws.scan);
            j += 1;
            if all {
                // Every output at once in lanes is cheaper than one dot product each.
                form.g_cols.mul(&ws.scan, &mut ws.y);
                let y = ws.y.as_flattened();
                for &r in &ws.active {
                    ext.see_row(r, base + j, y[r]);
                }
            } else {
                for &r in &ws.active {
                    ext.see_row(r, base + j, form.output(r, &ws.scan));
                }
            }
        }
        if norms_at + CHECK_EVERY == j + 1 {
            for (d, g) in ws.decay.iter_mut().zip(&ws.growth8) {
                *d *= g;
            }
            norms_at = j + 1;
        }
    }
}

/// The first sample, in time order, at which a tyre's total force is below zero.
#[inline(always)]
fn first_lift_off(
    plant: &Plant,
    form: &ModalForm,
    ws: &mut FastWorkspace,
    tyre_rows: &[usize],
    t_start: f64,
    dt: f64,
) -> Option<LiftOff> {
    let ny = plant.n_outputs();
    let w = &plant.static_loads.tyre_force;
    let at = |k: usize, i: usize| LiftOff {
        axle: i,
        time: t_start + k as f64 * dt,
    };
    for seg in &ws.segments {
        match *seg {
            Segment::Forced {
                first,
                last,
                offset,
            } => {
                for k in first..=last {
                    let y = &ws.ys[offset + (k - first) * ny..];
                    for i in 0..w.len() {
                        if w[i] + y[tyre_rows[i]] < 0.0 {
                            return Some(at(k, i));
                        }
                    }
                }
            }
            Segment::Free {
                first,
                last,
                stretch,
            } => {
                let st = &ws.stretches[stretch];
                ws.scan.clear();
                ws.scan.extend_from_slice(&st.zeta);
                ws.decay.clear();
                ws.decay.extend_from_slice(&st.norm);
                for j in 0..(last + 1).saturating_sub(first) {
                    if j % FLUSH_EVERY == 0 {
                        form.flush_tiny(&mut ws.scan);
                    }
                    if j % CHECK_EVERY == 0 {
                        // Part norms at sample j + 1, the next to evaluate.
                        form.shrink(&mut ws.decay, if j == 0 { 1 } else { CHECK_EVERY });
                        let mut possible = false;
                        for i in 0..w.len() {
                            let b = form.bound_from(tyre_rows[i], &ws.decay);
                            possible |= b * (1.0 + MARGIN) > w[i];
                        }
                        if !possible {
                            break;
                        }
                    }
                    form.step(&mut ws.scan);
                    for i in 0..w.len() {
                        if w[i] + form.output(tyre_rows[i], &ws.scan) < 0.0 {
                            return Some(at(first + j, i));
                        }
                    }
                }
            }
        }
    }
    None
}

/// Where the last exceedance of `threshold` by `|y_row|` ends, as a fractional sample index, as
/// [`super::metrics::last_crossing`] finds it on the whole record `0..=k_end`; `None` if it
/// never ends before the last sample.
#[inline(always)]
fn decay_time(
    form: &ModalForm,
    ws: &mut FastWorkspace,
    row: usize,
    threshold: f64,
    k_end: usize,
    dt: f64,
) -> Option<f64> {
    let (q, a) = last_exceedance(form, ws, row, threshold, dt)?;
    if q >= k_end {
        return None;
    }
    let b = value_at(form, ws, row, q + 1).abs();
    let kc = q as f64 + (a - threshold) / (a - b);
    (kc < k_end as f64).then_some(kc)
}

/// The last sample at which `|y_row| > threshold`, with `|y_row|` there.
#[inline(always)]
fn last_exceedance(
    form: &ModalForm,
    ws: &mut FastWorkspace,
    row: usize,
    threshold: f64,
    dt: f64,
) -> Option<(usize, f64)> {
    let ny = form.n_outputs();
    for s in (0..ws.segments.len()).rev() {
        match ws.segments[s] {
            Segment::Forced {
                first,
                last,
                offset,
            } => {
                for k in (first..=last).rev() {
                    let v = ws.ys[offset + (k - first) * ny + row].abs();
                    if v > threshold {
                        return Some((k, v));
                    }
                }
            }
            Segment::Free {
                first,
                last,
                stretch,
            } => {
                let st = &ws.stretches[stretch];
                let len = (last + 1).saturating_sub(first);
                let base = first - 1;
                let reduced = threshold / (1.0 + MARGIN);
                if len == 0 || form.bound(row, st, dt) <= reduced {
                    continue;
                }
                let hi = match form.bound_time(row, st, reduced) {
                    None => len,
                    Some(tau) => len.min((tau / dt).floor() as usize + 2),
                };
                if let Some(found) = search_back(form, ws, row, stretch, base, hi, threshold) {
                    return Some(found);
                }
            }
        }
    }
    None
}

/// The last of samples `base + 1 ..= base + hi` of a free stretch at which
/// `|y_row| > threshold`, searching back from `base + hi`.
///
/// Where the signal is well inside the band, a bound on its second difference says how far back
/// it cannot leave it: with `d0 = y(j) - y(j + 1)`, every `|y(j - i)|`, `0 <= i <= m`, is at most
/// `max(|y(j)|, |y(j) + m·d0|) + D2·m(m + 1)/2`, `D2` the bound on `|Δ²y|` at `j - m` (it grows
/// going back). Those `m` samples are jumped with powers of the modal step back.
#[inline(always)]
fn search_back(
    form: &ModalForm,
    ws: &mut FastWorkspace,
    row: usize,
    stretch: usize,
    base: usize,
    hi: usize,
    threshold: f64,
) -> Option<(usize, f64)> {
    let st = &ws.stretches[stretch];
    let up = 1.0 + MARGIN;
    let mut j = hi;
    let mut next = 0.0;
    let mut cooldown = 0;
    let mut jumped = true;
    ws.scan.clear();
    ws.scan.extend_from_slice(&st.zeta);
    form.advance(&mut ws.scan, j);
    loop {
        if jumped {
            // y(j + 1), for the first difference.
            ws.far.clear();
            ws.far.extend_from_slice(&ws.scan);
            form.step(&mut ws.far);
            next = form.output(row, &ws.far);
            jumped = false;
        }
        let y = form.output(row, &ws.scan);
        if y.abs() > threshold {
            return Some((base + j, y.abs()));
        }
        if j == 1 {
            return None;
        }
        let mut skip = 0;
        if cooldown == 0 {
            let d0 = y - next;
            let mut m = (j - 1).min(MAX_SKIP);
            if m >= MIN_SKIP {
                ws.decay.clear();
                ws.decay.extend_from_slice(&st.norm);
                form.shrink(&mut ws.decay, j - m);
                let d2 = form.curvature_bound(row, &ws.decay) * up;
                while m >= MIN_SKIP {
                    let mf = m as f64;
                    let linear = y.abs().max((y + mf * d0).abs()) * up;
                    if linear + d2 * mf * (mf + 1.0) / 2.0 < threshold {
                        skip = m;
                        break;
                    }
                    m /= 2;
                }
            }
            if skip == 0 {
                cooldown = MIN_SKIP / 4;
            }
        } else {
            cooldown -= 1;
        }
        if skip > 0 {
            j -= skip;
            form.retreat(&mut ws.scan, skip);
            jumped = true;
        } else {
            next = y;
            form.step_back(&mut ws.scan);
            j -= 1;
        }
    }
}

/// `y_row` at sample `k`.
#[inline(always)]
fn value_at(form: &ModalForm, ws: &mut FastWorkspace, row: usize, k: usize) -> f64 {
    let ny = form.n_outputs();
    for seg in &ws.segments {
        match *seg {
            Segment::Forced {
                first,
                last,
                offset,
            } if (first..=last).contains(&k) => return ws.ys[offset + (k - first) * ny + row],
            Segment::Free {
                first,
                last,
                stretch,
            } if (first..=last).contains(&k) => {
                ws.scan.clear();
                ws.scan.extend_from_slice(&ws.stretches[stretch].zeta);
                form.advance(&mut ws.scan, k + 1 - first);
                return form.output(row, &ws.scan);
            }
            _ => {}
        }
    }
    unreachable!("sample {k} lies in no segment")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::samples::{sx3255dr434c, type_b};

    /// The AVX2 build of the path and the baseline build do the same operations in the same
    /// order: the same bits, not merely the same numbers to a tolerance.
    #[test]
    fn vector_and_baseline_builds_agree_bit_for_bit() {
        let plant = Plant::new(sx3255dr434c().with_payload(12_500.0), 1e-3).unwrap();
        let form = plant.modal.as_ref().expect("an accurate modal form");
        let paths = vec![type_b(); 3];
        let settings = Settings::default();
        let mut ws = FastWorkspace::default();
        for kmh in [1.8, 5.4, 7.0] {
            let job = Job {
                plant: &plant,
                form,
                paths: &paths,
                speed: kmh / 3.6,
                settings: &settings,
            };
            let base = run_any(job, &mut ws);
            #[cfg(target_arch = "x86_64")]
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the processor has AVX2.
                let vector = unsafe { run_avx2(job, &mut ws) };
                assert_eq!(vector, base, "{kmh} km/h");
            }
            assert_eq!(run(job, &mut ws), base);
        }
    }
}
