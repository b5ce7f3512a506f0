//! The forced part of a fast crossing: the windows of samples in which some axle is on the bump,
//! stepped in modal coordinates, and the input-free gaps between them jumped.
//!
//! A window spans an axle's time on the bump plus two samples either side
//! ([`Timing::own_window`]), so that every sample outside the windows has an input of exactly
//! zero; windows closer than [`MIN_GAP`] samples are merged. Inside a window each step is `ζ ← R(1)·ζ + S·Γ0·w_k + S·Γ1·w_{k+1}` with
//! the road evaluated only under the axles whose own window holds the sample; across a gap the
//! state jumps with the powers `R(2^k)`, and the gap becomes a free segment of the record.
//!
//! References: docs/physics.md section 3.

use super::FastWorkspace;
use super::Job;
use crate::road::AlongPath;
use crate::sim::kernel::{Lane, lanes_axpy, sum_columns};
use crate::sim::modal::{ModalForm, turn_lane};
use crate::sim::record::{Free, Segment, Stored};
use crate::sim::traversal::{Timing, on_path};

/// Input-free gaps shorter than this many samples are stepped with the windows around them.
const MIN_GAP: usize = 16;

/// Peaks, the samples they first occur at and largest negative and positive excursions of the stepped
/// windows, kept in lanes as the samples are made (in time order, so a strict comparison keeps
/// the first sample of a peak).
#[derive(Debug, Default)]
pub(super) struct LaneExtremes {
    peak: Vec<Lane>,
    at: Vec<Lane>,
    neg: Vec<Lane>,
    pos: Vec<Lane>,
}

impl LaneExtremes {
    fn reset(&mut self, nb: usize) {
        for v in [&mut self.peak, &mut self.at, &mut self.neg, &mut self.pos] {
            v.clear();
            v.resize(nb, [0.0; 4]);
        }
    }

    #[inline(always)]
    fn see(&mut self, k: usize, y: &[Lane]) {
        see_all(
            k,
            y,
            &mut self.peak,
            &mut self.at,
            &mut self.neg,
            &mut self.pos,
        );
    }

    /// The extremes as arrays of `NY` lanes, for [`window_fixed`].
    #[inline(always)]
    fn fixed<const NY: usize>(&self) -> FixedExtremes<NY> {
        let lanes = |v: &[Lane]| -> [Lane; NY] { v.try_into().expect("NY lanes") };
        FixedExtremes {
            peak: lanes(&self.peak),
            at: lanes(&self.at),
            neg: lanes(&self.neg),
            pos: lanes(&self.pos),
        }
    }

    /// Back from [`Self::fixed`].
    #[inline(always)]
    fn set_fixed<const NY: usize>(&mut self, e: &FixedExtremes<NY>) {
        self.peak.copy_from_slice(&e.peak);
        self.at.copy_from_slice(&e.at);
        self.neg.copy_from_slice(&e.neg);
        self.pos.copy_from_slice(&e.pos);
    }

    /// Into the per-output extremes.
    pub(super) fn copy_to(&self, ext: &mut crate::sim::record::Extremes) {
        let (p, a, n, q) = (
            self.peak.as_flattened(),
            self.at.as_flattened(),
            self.neg.as_flattened(),
            self.pos.as_flattened(),
        );
        for r in 0..ext.peak.len() {
            ext.peak[r] = p[r];
            ext.at[r] = a[r] as usize;
            ext.neg[r] = n[r];
            ext.pos[r] = q[r];
        }
    }
}

/// [`LaneExtremes`] with the lane count fixed at compile time, seen by [`see_all`] as they are:
/// a window's own copy, since through the workspace's vectors the compiler loads and stores
/// them at every sample (some 7 % more instructions a case).
struct FixedExtremes<const NY: usize> {
    peak: [Lane; NY],
    at: [Lane; NY],
    neg: [Lane; NY],
    pos: [Lane; NY],
}

/// The outputs `y` of sample `k` against their peaks (and the samples they were first
/// reached at) and their largest negative and positive excursions, lane by lane.
#[inline(always)]
fn see_all(
    k: usize,
    y: &[Lane],
    peak: &mut [Lane],
    at: &mut [Lane],
    neg: &mut [Lane],
    pos: &mut [Lane],
) {
    let kf = k as f64;
    for ((((y, p), a), n), q) in y.iter().zip(peak).zip(at).zip(neg).zip(pos) {
        see_lane(kf, y, p, a, n, q);
    }
}

/// One lane of outputs `y` at sample `kf` against its peaks `p` (first reached at `a`) and its
/// largest negative and positive excursions `n` and `q`.
#[inline(always)]
fn see_lane(kf: f64, y: &Lane, p: &mut Lane, a: &mut Lane, n: &mut Lane, q: &mut Lane) {
    // Whole lanes in, whole lanes out: written number by number, the compiler keeps the
    // lanes of a window with more than three lanes of outputs in memory and compares them one
    // number at a time, with a branch each.
    let (y, pl, al, nl, ql) = (*y, *p, *a, *n, *q);
    let v: Lane = std::array::from_fn(|l| y[l].abs());
    let up: [bool; 4] = std::array::from_fn(|l| v[l] > pl[l]);
    *p = std::array::from_fn(|l| if up[l] { v[l] } else { pl[l] });
    *a = std::array::from_fn(|l| if up[l] { kf } else { al[l] });
    *n = std::array::from_fn(|l| if -y[l] > nl[l] { -y[l] } else { nl[l] });
    *q = std::array::from_fn(|l| if y[l] > ql[l] { y[l] } else { ql[l] });
}

/// The windows of samples `(first, last)` with some axle on the bump, merged across short
/// gaps, into `ws.windows`; each axle's own window into `ws.own`.
#[inline(always)]
pub(super) fn plan(job: Job<'_>, timing: &Timing, ws: &mut FastWorkspace) {
    let k_f = timing.k_forced;
    ws.own.clear();
    ws.supports.clear();
    for (i, p) in job.c.paths.iter().enumerate() {
        let support = p.support();
        ws.own.push(timing.own_window(i, support, job.c.speed));
        ws.supports.push(support);
    }
    let mut sorted = ws.own.clone();
    sorted.sort_unstable();
    ws.windows.clear();
    for &(lo, hi) in &sorted {
        match ws.windows.last_mut() {
            Some(last) if lo <= last.1 + MIN_GAP => last.1 = last.1.max(hi),
            _ => ws.windows.push((lo, hi)),
        }
    }
    ws.windows[0].0 = 0;
    ws.windows.last_mut().expect("one window per axle").1 = k_f;
}

/// Steps the planned windows in modal coordinates from rest, storing their outputs as forced
/// segments of the record and tracking their extremes, and jumps the gaps between them as free
/// segments. Leaves the modal state at the last forced sample in `ws.zeta`.
#[inline(always)]
pub(super) fn step(job: Job<'_>, timing: &Timing, ws: &mut FastWorkspace) {
    let form = job.form;
    let plant = job.c.plant;
    let (ny, nw) = (plant.n_outputs(), plant.disc.n_inputs());
    ws.zeta.clear();
    ws.zeta.resize(plant.disc.n_states().div_ceil(4), [0.0; 4]);
    ws.w0.clear();
    ws.w0.resize(nw, 0.0);
    ws.w1.clear();
    ws.w1.resize(nw, 0.0);
    ws.y.clear();
    ws.y.resize(form.g_cols.nb, [0.0; 4]);
    ws.track.reset(form.g_cols.nb);
    ws.record.reset(ny);
    let stored: usize = ws.windows.iter().map(|(lo, hi)| hi + 1 - lo).sum();
    ws.record.ys.reserve(ny * stored + 4 * form.g_cols.nb);
    ws.record.ys.extend(std::iter::repeat_n(0.0, ny));
    let mut k = 0usize;
    for w in 0..ws.windows.len() {
        let (lo, hi) = ws.windows[w];
        let offset = if w == 0 {
            0
        } else {
            jump_gap(job, timing, ws, k, lo);
            k = lo;
            ws.record.ys.len() - ny
        };
        ws.record.segments.push(Segment::Stored(Stored {
            first: k,
            last: hi,
            offset,
        }));
        window(job, timing, ws, k, hi);
        k = hi;
    }
    debug_assert_eq!(k, timing.k_forced);
}

/// Jumps from sample `k` to the window starting at `lo`, recording the gap as a free segment,
/// and stores the outputs of sample `lo`.
#[inline(always)]
fn jump_gap(job: Job<'_>, timing: &Timing, ws: &mut FastWorkspace, k: usize, lo: usize) {
    let form = job.form;
    let stretch = ws.record.push_stretch(form, ws.zeta.as_flattened());
    ws.record.segments.push(Segment::Free(Free {
        first: k + 1,
        last: lo - 1,
        stretch,
    }));
    form.advance(ws.zeta.as_flattened_mut(), lo - k);
    let c = job.c;
    timing.road_input(c.paths, c.speed, lo, &mut ws.w0);
    outputs(form, ws.zeta.as_flattened(), &ws.w0, &mut ws.y);
    ws.record
        .ys
        .extend_from_slice(&ws.y.as_flattened()[..c.plant.n_outputs()]);
    ws.track.see(lo, &ws.y);
}

/// Steps a window from sample `k` to `hi`, storing the outputs of `k + 1 ..= hi` and tracking
/// their extremes: with the lane counts of the state and the outputs fixed at compile time where
/// a vehicle's sizes allow ([`window_fixed`]), else sample by sample ([`step_once`]). Both do
/// the same operations in the same order, so they give the same bits.
#[inline(always)]
fn window(job: Job<'_>, timing: &Timing, ws: &mut FastWorkspace, k: usize, hi: usize) {
    macro_rules! by_outputs {
        ($NS:literal) => {
            match job.form.g_cols.nb {
                1 => window_fixed::<$NS, 1>(job, timing, ws, k, hi),
                2 => window_fixed::<$NS, 2>(job, timing, ws, k, hi),
                3 => window_fixed::<$NS, 3>(job, timing, ws, k, hi),
                4 => window_fixed::<$NS, 4>(job, timing, ws, k, hi),
                5 => window_fixed::<$NS, 5>(job, timing, ws, k, hi),
                6 => window_fixed::<$NS, 6>(job, timing, ws, k, hi),
                _ => window_by_sample(job, timing, ws, k, hi),
            }
        };
    }
    #[cfg(test)]
    if ws.by_sample {
        return window_by_sample(job, timing, ws, k, hi);
    }
    match ws.zeta.len() {
        1 => by_outputs!(1),
        2 => by_outputs!(2),
        3 => by_outputs!(3),
        4 => by_outputs!(4),
        5 => by_outputs!(5),
        6 => by_outputs!(6),
        _ => window_by_sample(job, timing, ws, k, hi),
    }
}

/// [`window`] one sample at a time, for any size.
#[inline(always)]
fn window_by_sample(job: Job<'_>, timing: &Timing, ws: &mut FastWorkspace, k: usize, hi: usize) {
    for k in k..hi {
        step_once(job, timing, ws, k);
        ws.track.see(k + 1, &ws.y);
    }
}

/// [`window`] with `NS` lanes of modal state and `NY` lanes of outputs, in two loops: the road
/// under the axles on the bump first, for every sample of the window, then the stepping, with
/// the state, the outputs and the loop's matrices held as arrays of known size and only the
/// input columns that can contribute (an axle on the bump, a column not zero throughout: the
/// rate columns of an undamped tyre are). Each sample is [`step_once`] and
/// [`LaneExtremes::see`] term for term; a zero input adds a zero product where those skip it,
/// which leaves every number as it was.
#[inline(always)]
fn window_fixed<const NS: usize, const NY: usize>(
    job: Job<'_>,
    timing: &Timing,
    ws: &mut FastWorkspace,
    k0: usize,
    hi: usize,
) {
    let (form, c) = (job.form, job.c);
    let (sg0, sg1) = (form.sg0.fixed::<NS>(), form.sg1.fixed::<NS>());
    let (g, d) = (form.g_cols.fixed::<NY>(), form.d_cols.fixed::<NY>());
    let (turn_c, turn_s) = form.forward_turn();
    let turn_c: &[Lane; NS] = turn_c.try_into().expect("NS lanes");
    let turn_s: &[Lane; NS] = turn_s.try_into().expect("NS lanes");
    window_inputs(job, timing, ws, k0, hi);
    let nc = ws.columns.len();
    for v in [&mut ws.kept0, &mut ws.kept1, &mut ws.kept_d] {
        v.clear();
    }
    for &col in &ws.columns {
        ws.kept0.extend_from_slice(&sg0[col]);
        ws.kept1.extend_from_slice(&sg1[col]);
        ws.kept_d.extend_from_slice(&d[col]);
    }
    let (kept0, kept1) = (ws.kept0.as_chunks::<NS>().0, ws.kept1.as_chunks::<NS>().0);
    let kept_d = ws.kept_d.as_chunks::<NY>().0;
    // The state stays in the workspace: each of its coordinates is read on its own for the
    // outputs, which a copy in registers would have to take apart and put together every step.
    let z: &mut [Lane; NS] = (&mut ws.zeta[..]).try_into().expect("NS lanes");
    let mut ext = ws.track.fixed::<NY>();
    let ny = c.plant.n_outputs();
    let y: &mut [Lane; NY] = (&mut ws.y[..]).try_into().expect("NY lanes");
    // `step` has reserved every window's outputs and the padding of one sample.
    let ys = &mut ws.record.ys;
    let rows = ws.inputs.chunks_exact(nc);
    for ((w0, w1), k) in rows.clone().zip(rows.skip(1)).zip(k0..hi) {
        // The step in a local, stored whole, as the outputs below: summed in place the state
        // is updated one number at a time.
        let mut next = *z;
        for ((z, c), s) in next.iter_mut().zip(turn_c).zip(turn_s) {
            turn_lane(z, c, s);
        }
        for (((c0, c1), &a), &b) in kept0.iter().zip(kept1).zip(w0).zip(w1) {
            lanes_axpy(&mut next, c0, a);
            lanes_axpy(&mut next, c1, b);
        }
        *z = next;
        // The sums in a local, stored whole: with the outputs themselves held as a local the
        // compiler may take them apart into single numbers.
        let mut acc = [[0.0f64; 4]; NY];
        sum_columns(&mut acc, g, z.as_flattened());
        for (col, &s) in kept_d.iter().zip(w1) {
            lanes_axpy(&mut acc, col, s);
        }
        *y = acc;
        // All NY lanes are written, a copy of known length, and the padding beyond the `ny`
        // outputs cut off again.
        ys.extend_from_slice(y.as_flattened());
        ys.truncate(ys.len() - (4 * NY - ny));
        see_all(
            k + 1,
            y,
            &mut ext.peak,
            &mut ext.at,
            &mut ext.neg,
            &mut ext.pos,
        );
    }
    ws.track.set_fixed(&ext);
}

/// The axles on the bump somewhere in the window from `k0` to `hi` into `ws.active`, their
/// input columns (heights, then rates) that are not zero throughout into `ws.columns`, and
/// those inputs at every sample `k0 ..= hi` into `ws.inputs`, one row of `ws.columns.len()` per
/// sample: the first from `ws.w0`, the others as [`road_under`] gives them, each axle evaluated
/// over its own window only. Out of line, once a window: the road's evaluation does not depend
/// on the sizes [`window_fixed`] is compiled for.
#[inline(never)]
fn window_inputs(job: Job<'_>, timing: &Timing, ws: &mut FastWorkspace, k0: usize, hi: usize) {
    let silent = &job.form.silent;
    let na = job.c.plant.vehicle.n_axles();
    // The other axles' inputs are zero throughout the window.
    ws.active.clear();
    ws.active
        .extend((0..na).filter(|&i| ws.own[i].0 <= hi && ws.own[i].1 >= k0));
    ws.columns.clear();
    ws.columns.extend(ws.active.iter().copied());
    ws.columns.extend(ws.active.iter().map(|i| na + i));
    ws.columns.retain(|&col| !silent[col]);
    if ws.columns.is_empty() {
        // A row of one zero input, so that every row has a column to step over.
        ws.columns.push(ws.active.first().copied().unwrap_or(0));
    }
    let nc = ws.columns.len();
    ws.inputs.clear();
    ws.inputs.extend(ws.columns.iter().map(|&col| ws.w0[col]));
    ws.inputs.resize((hi + 1 - k0) * nc, 0.0);
    for &i in &ws.active {
        let at = |col| ws.columns.iter().position(|&c| c == col);
        let (height, rate) = (at(i), at(na + i));
        let (own, support) = (ws.own[i], ws.supports[i]);
        let (first, last) = ((k0 + 1).max(own.0), hi.min(own.1));
        if first > last {
            continue;
        }
        let rows = ws.inputs[(first - k0) * nc..(last + 1 - k0) * nc].chunks_exact_mut(nc);
        job.c.paths[i].with_eval(AxleRows {
            rows,
            first,
            columns: (height, rate),
            timing,
            speed: job.c.speed,
            x: timing.axle_x[i],
            support,
        });
    }
}

/// One axle's inputs in the rows of a window's samples `first ..` (all within its own
/// window), at its columns `(height, rate)`, as [`input_at`] gives them; run by
/// [`crate::road::RoadPath::with_eval`], so that the path's kind is picked once for the run.
struct AxleRows<'a> {
    rows: std::slice::ChunksExactMut<'a, f64>,
    first: usize,
    columns: (Option<usize>, Option<usize>),
    timing: &'a Timing,
    speed: f64,
    x: f64,
    support: (f64, f64),
}

impl AlongPath for AxleRows<'_> {
    type Output = ();

    #[inline(always)]
    fn run<F: Fn(f64) -> (f64, f64)>(self, eval: F) {
        for (row, k) in self.rows.zip(self.first..) {
            let (p, dp) = input_at(self.timing, self.speed, (self.x, self.support), k, &eval);
            if let Some(h) = self.columns.0 {
                row[h] = p;
            }
            if let Some(r) = self.columns.1 {
                row[r] = dp;
            }
        }
    }
}

/// One step from sample `k` to `k + 1` inside a window, storing the outputs of `k + 1` in
/// `ws.y` and the record.
#[inline(always)]
fn step_once(job: Job<'_>, timing: &Timing, ws: &mut FastWorkspace, k: usize) {
    let (form, c) = (job.form, job.c);
    // The road under each axle, evaluated only for the axles whose own window holds the sample.
    for i in 0..c.plant.vehicle.n_axles() {
        road_under(
            job,
            timing,
            (ws.own[i], ws.supports[i]),
            i,
            k + 1,
            &mut ws.w1,
        );
    }
    form.step(ws.zeta.as_flattened_mut());
    form.sg0.add_pairs(&ws.w0, &form.sg1, &ws.w1, &mut ws.zeta);
    outputs(form, ws.zeta.as_flattened(), &ws.w1, &mut ws.y);
    ws.record
        .ys
        .extend_from_slice(&ws.y.as_flattened()[..c.plant.n_outputs()]);
    std::mem::swap(&mut ws.w0, &mut ws.w1);
}

/// The road under axle `i` at sample `k` into `w`, its height at `i` and its rate at
/// `n_axles + i`, as `road_input` gives it: evaluated only where the axle's own window holds
/// the sample, given with its path's support as `(own, support)`.
#[inline(always)]
fn road_under(
    job: Job<'_>,
    timing: &Timing,
    (own, support): ((usize, usize), (f64, f64)),
    i: usize,
    k: usize,
    w: &mut [f64],
) {
    let (p, dp) = road_at(job, timing, (own, support), i, k);
    w[i] = p;
    w[job.c.plant.vehicle.n_axles() + i] = dp;
}

/// The road's height and rate under axle `i` at sample `k`, as [`road_under`] stores them.
#[inline(always)]
fn road_at(
    job: Job<'_>,
    timing: &Timing,
    (own, support): ((usize, usize), (f64, f64)),
    i: usize,
    k: usize,
) -> (f64, f64) {
    let c = job.c;
    if (own.0..=own.1).contains(&k) {
        let at = (timing.axle_x[i], support);
        input_at(timing, c.speed, at, k, |s| c.paths[i].eval(s))
    } else {
        (0.0, 0.0)
    }
}

/// The road's height and rate at sample `k` under an axle `x` m behind the front one, on a
/// path of support `support` evaluated by `eval` (`s ↦ (p, p')`): zero off the path.
#[inline(always)]
fn input_at(
    timing: &Timing,
    speed: f64,
    (x, support): (f64, (f64, f64)),
    k: usize,
    eval: impl Fn(f64) -> (f64, f64),
) -> (f64, f64) {
    let t = timing.time(k);
    let s = speed * t - x;
    let (p, dp) = if on_path(s, support, t, timing.t_exit) {
        eval(s)
    } else {
        (0.0, 0.0)
    };
    (p, speed * dp)
}

/// `y = G·ζ + Dy·w` in lanes, skipping zero inputs.
#[inline(always)]
fn outputs(form: &ModalForm, zeta: &[f64], w: &[f64], y: &mut [Lane]) {
    form.g_cols.mul_add(zeta, &form.d_cols, w, y);
}
