//! A crossing whose tyres may leave the road: the piecewise-linear system of
//! [`super::contact`], stepped exactly, each switch located inside its step.
//!
//! Each step from sample `k` to `k + 1` is taken with the discretisation of the set of tyres in
//! contact. Whether a tyre switches inside it is read off its two contact functions (its
//! compression force and the force it would carry) at the start, the middle and the end of the
//! step, the middle by the set's half-step discretisation: a wrong sign at the middle or the
//! end brackets a switch; where the signs are right, the cubic through the values and slopes at
//! each half's ends (the slopes from `ẋ = A·x + B·w`) shows whether the function could dip to
//! zero between them, and where it could it is evaluated exactly there. So a lift-off and a
//! landing within one step are both found. The cubic's error over half a step is
//! `(ω·dt/2)⁴/384` of the function's amplitude for a mode of `ω` rad/s, a few parts in 1e8 for
//! a truck at dt = 1 ms; a dip closer to zero than [`MARGIN`] of the static load is evaluated
//! exactly in any case. A bracketed switch is located by the Illinois method on the exact
//! solution of the step (a matrix exponential over the fraction of the step) to
//! [`SWITCH_TOL`]; the step then resumes from the switch with the new set's model.
//!
//! Stepping goes on after the last tyre has left the bump until every tyre is on the road and
//! the envelope of the free response (docs/physics.md section 6) proves that no dynamic tyre
//! force can reach its static load again: from there the motion is linear, and its free phase
//! is bounded, scanned and searched as on the other paths (in modal form where the plant has
//! one). The same proof in an input-free gap between axles lets the gap be jumped in modal form
//! as the fast path jumps it (`jump_gap`). A case still switching `settings.max_horizon` after
//! the last tyre left the bump ends there and does not settle.
//!
//! References: docs/physics.md section 10; L. F. Shampine, S. Thompson, "Event location for
//! ordinary differential equations", Computers & Mathematics with Applications 39, 2000
//! (locating events on the exact or dense solution); M. Dowell, P. Jarratt, "A modified regula
//! falsi method for computing the root of an equation", BIT 11, 1971 (the Illinois method).

use super::bound::ModalBound;
use super::contact::{ContactModel, ContactSets, Mask};
use super::decay_bound::{DecayBound, Term, Unsettled};
use super::discretize::{Discretized, dot};
use super::kernel::{block_dot, store_rows};
use super::modal::ModalForm;
use super::record::{Extremes, Free, Record, Segment, Stored};
use super::scan::{ScanBuffers, scan};
use super::traversal::{LiftOff, Measured, Readings, Timing, Traversal, envelope_times};

/// Switch times are located to this, s.
pub(crate) const SWITCH_TOL: f64 = 1e-10;
/// A contact function whose cubic comes within this fraction of the tyre's static load of
/// zero inside a half step is evaluated exactly there.
const MARGIN: f64 = 1e-6;
/// A quarter of the parts into which a half step is cut to find where two cubics cross.
const PROBES: usize = 8;
/// Samples between the checks of whether the free response can still lift a tyre.
const CHECK_EVERY: usize = 8;
/// Most switches located within one step; a tyre chattering faster than that finishes the step
/// in its last state.
const MAX_SWITCHES_PER_STEP: usize = 64;
/// Safety factor on the curvature of a contact function across a step (see `Step::quiet`).
const CURVATURE_SAFETY: f64 = 4.0;

/// Buffers of a step.
#[derive(Debug, Default)]
struct Scratch {
    end: Vec<f64>,
    wdot: Vec<f64>,
    /// `ẍ` at the step's start and end.
    da: Vec<f64>,
    db: Vec<f64>,
    /// `ẋ` on the way to `ẍ`.
    xdot: Vec<f64>,
    /// Each contact function (compression, force in contact) of every tyre at the step's
    /// start and end and the larger `|f''|` there: `[start.., end.., curvature..]`.
    contact: [Vec<f64>; 2],
    /// What the last quiet step worked out at its end, which is the next step's start.
    carry: Carry,
}

/// The end of a quiet step as the next step's start needs it: the state and input there,
/// under which model, and `A·ẋ` there, row by row (`ẍ` wants only `B·ẇ` of the next step's
/// hold added). Used only where model, state and input are those, bit for bit, so `ẍ` is the
/// number [`derivatives`] gives.
#[derive(Debug, Default)]
struct Carry {
    /// The model's address, only ever compared.
    model: Option<usize>,
    x: Vec<f64>,
    w: Vec<f64>,
    a_xdot: Vec<f64>,
}

impl Carry {
    /// `A·ẋ` at state `x` and input `w` under `model`, if it is the carried end.
    #[inline(always)]
    fn at(&self, model: &ContactModel, x: &[f64], w: &[f64]) -> Option<&[f64]> {
        let same = |a: &[f64], b: &[f64]| {
            a.len() == b.len() && a.iter().zip(b).all(|(p, q)| p.to_bits() == q.to_bits())
        };
        (self.model == Some(address(model)) && same(&self.x, x) && same(&self.w, w))
            .then_some(&self.a_xdot[..])
    }

    /// The end of a quiet step under `model`, at state `x` and input `w`, whose `A·ẋ` is
    /// already in `a_xdot`.
    #[inline(always)]
    fn keep(&mut self, model: &ContactModel, x: &[f64], w: &[f64]) {
        self.model = Some(address(model));
        self.x.clear();
        self.x.extend_from_slice(x);
        self.w.clear();
        self.w.extend_from_slice(w);
    }

    fn forget(&mut self) {
        self.model = None;
    }
}

/// Where `model` is, to tell one model from another.
fn address(model: &ContactModel) -> usize {
    model as *const ContactModel as usize
}

/// `ẋ = A·x + B·w` into `xdot`, `A·ẋ` into `a_xdot` and `ẍ = A·ẋ + B·ẇ` into `xddot` (the
/// hold's input is linear: `ẅ = 0`).
#[inline(always)]
fn derivatives(
    model: &ContactModel,
    (x, w, wdot): (&[f64], &[f64], &[f64]),
    xdot: &mut Vec<f64>,
    a_xdot: &mut Vec<f64>,
    xddot: &mut Vec<f64>,
) {
    // Plain loops rather than iterator adaptors, so that nothing is left to a call that would
    // not be compiled for the caller's target features; four rows at a time, with the bits of
    // the row-by-row dot products (`RowBlocks`).
    let nx = x.len();
    let (a, b) = (&model.blocks.a, &model.blocks.b);
    xdot.resize(nx, 0.0);
    for k in 0..a.n_blocks() {
        let (p, q) = (block_dot(a.block(k), x), block_dot(b.block(k), w));
        store_rows(&std::array::from_fn(|l| p[l] + q[l]), k, xdot, nx);
    }
    a_xdot.resize(nx, 0.0);
    a.mul(xdot, a_xdot);
    second_derivative(model, a_xdot, wdot, xddot);
}

/// `ẍ = A·ẋ + B·ẇ` from `A·ẋ`, into `xddot`.
#[inline(always)]
fn second_derivative(model: &ContactModel, a_xdot: &[f64], wdot: &[f64], xddot: &mut Vec<f64>) {
    xddot.resize(a_xdot.len(), 0.0);
    model.blocks.b.mul(wdot, xddot);
    for (out, ax) in xddot.iter_mut().zip(a_xdot) {
        *out += ax;
    }
}

/// Buffers of the unilateral path, reused from case to case.
#[derive(Debug, Default)]
pub(super) struct UnilateralWorkspace {
    x: Vec<f64>,
    w0: Vec<f64>,
    w1: Vec<f64>,
    record: Record,
    scan: ScanBuffers,
    terms: Vec<Term>,
    step: Scratch,
    /// The second run's, on a rough road.
    step_with: Scratch,
}

/// Which tyres are on the road, and what they did.
#[derive(Debug, Clone)]
struct Tyres {
    mask: Mask,
    /// Since when each tyre off the road has been off it, s.
    since: Vec<Option<f64>>,
    airborne: Vec<f64>,
    switches: usize,
    first: Option<LiftOff>,
    /// Every switch: time, axle, and the axle's vertical velocity there.
    log: Vec<(f64, usize, f64)>,
    /// Where the first axle's vertical velocity is in the state.
    first_axle_velocity: usize,
}

impl Tyres {
    fn new(sets: &ContactSets, n: usize) -> Self {
        Self {
            mask: sets.all(),
            since: vec![None; n],
            airborne: vec![0.0; n],
            switches: 0,
            first: None,
            log: Vec::new(),
            first_axle_velocity: sets.vehicle.n_dof() + sets.vehicle.axle_dof(0),
        }
    }

    fn on_road(&self, i: usize) -> bool {
        self.mask & (1 << i) != 0
    }

    /// Tyres `axles` switch at time `t`, with the state `x` there.
    fn switch(&mut self, axles: Mask, t: f64, x: &[f64]) {
        for i in (0..self.since.len()).filter(|i| axles & (1 << i) != 0) {
            self.switches += 1;
            self.log.push((t, i, x[self.first_axle_velocity + i]));
            match self.since[i].take() {
                Some(t0) => self.airborne[i] += t - t0,
                None => {
                    self.since[i] = Some(t);
                    self.first.get_or_insert(LiftOff { axle: i, time: t });
                }
            }
        }
        self.mask ^= axles;
    }

    /// Closes the time off the road of every tyre still off it at `t`.
    fn close(&mut self, t: f64) {
        for (since, air) in self.since.iter_mut().zip(&mut self.airborne) {
            if let Some(t0) = since.take() {
                *air += t - t0;
            }
        }
    }
}

/// Simulates one crossing under the unilateral tyre law; `form` is the plant's modal form, for
/// the free phase, when it has an accurate one.
///
/// On an x86-64 processor with AVX2 the stepping runs as code compiled for it; elsewhere as
/// code for the baseline target. Both do the same floating-point operations in the same order
/// (no fused multiply-add), so they give the same bits.
pub(super) fn run(
    c: Traversal<'_>,
    form: Option<&ModalForm>,
    ws: &mut UnilateralWorkspace,
) -> Measured {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has the one feature `run_avx2` is compiled for.
            return unsafe { run_avx2(c, form, ws) };
        }
    }
    run_any(c, form, ws)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn run_avx2(c: Traversal<'_>, form: Option<&ModalForm>, ws: &mut UnilateralWorkspace) -> Measured {
    run_any(c, form, ws)
}

// The stepping loop and what it calls at every step are inlined into it, so that they are
// compiled for the caller's target features.
#[inline(always)]
fn run_any(c: Traversal<'_>, form: Option<&ModalForm>, ws: &mut UnilateralWorkspace) -> Measured {
    let plant = c.plant;
    let sets = &plant.contacts;
    let timing = Timing::new(plant, c.paths, c.speed);
    let (ny, na) = (plant.n_outputs(), plant.vehicle.n_axles());
    let mut ext = Extremes::new(ny);
    let mut tyres = Tyres::new(sets, na);
    ws.record.reset(ny);
    ws.x.clear();
    ws.x.resize(plant.disc.n_states(), 0.0);
    ws.step.carry.forget();
    input(c, &timing, 0, &mut ws.w0);
    push_outputs(sets.model(tyres.mask), &ws.x, &ws.w0, &mut ws.record.ys);
    see_last(&ws.record, 0, &mut ext);
    let limit = timing.k_forced + (c.settings.max_horizon / timing.dt).ceil() as usize;
    let owns: Vec<(usize, usize)> = (c.paths.iter().enumerate())
        .map(|(i, p)| timing.own_window(i, p.support(), c.speed))
        .collect();
    // The stored segment being written: its first sample and where its outputs begin.
    let mut stored = (0, 0);
    let mut k = 0;
    let free = loop {
        let checked = tyres.mask == sets.all() && k % CHECK_EVERY == 0;
        let on_road =
            |ws: &mut UnilateralWorkspace| stays_on_road(&plant.bound, plant, &ws.x, &mut ws.terms);
        if checked && k >= timing.k_forced && on_road(ws) {
            break true;
        }
        // An input-free gap ahead with every tyre on the road for good: jumped in modal form.
        let gap = if checked && k < timing.k_forced {
            form.zip(gap_end(&owns, k, timing.k_forced))
        } else {
            None
        };
        if let Some((form, to)) = gap
            && on_road(ws)
        {
            stored = jump_gap(c, &timing, form, (k, to), stored, &mut ext, ws);
            k = to;
            continue;
        }
        if k >= limit {
            break false;
        }
        input(c, &timing, k + 1, &mut ws.w1);
        let step = Step {
            sets,
            w0: &ws.w0,
            w1: &ws.w1,
            t0: timing.time(k),
            dt: timing.dt,
        };
        step.take(&mut ws.x, &mut tyres, &mut ws.step);
        std::mem::swap(&mut ws.w0, &mut ws.w1);
        push_outputs(sets.model(tyres.mask), &ws.x, &ws.w0, &mut ws.record.ys);
        k += 1;
        see_last(&ws.record, k, &mut ext);
    };
    tyres.close(timing.time(k));
    ws.record.segments.push(Segment::Stored(Stored {
        first: stored.0,
        last: k,
        offset: stored.1,
    }));
    let base = ws.x.clone();
    let mut readings = finish(c, &timing, form, ws, &mut ext, k, free, (k, &base));
    readings.lift_off = tyres.first;
    readings.airborne = tyres.airborne;
    readings.switches = tyres.switches;
    (timing, readings)
}

/// Input-free gaps shorter than this many samples are stepped.
const MIN_JUMP: usize = 16;

/// The sample `to` that ends an input-free gap after sample `k`, if the gap is worth a jump:
/// no axle's own window ([`Timing::own_window`]) holds any of the samples `k + 1 .. to`, and
/// `to` is the next window's first sample (or the last forced one).
fn gap_end(owns: &[(usize, usize)], k: usize, k_forced: usize) -> Option<usize> {
    if owns.iter().any(|&(lo, hi)| (lo..=hi).contains(&(k + 1))) {
        return None;
    }
    let to = owns
        .iter()
        .map(|&(lo, _)| lo)
        .filter(|&lo| lo > k + 1)
        .fold(k_forced, usize::min);
    (to >= k + MIN_JUMP).then_some(to)
}

/// Jumps the input-free gap from sample `k` to `to` in modal form, as the fast path does
/// between its windows: every tyre is on the road and, by [`stays_on_road`], stays there
/// with no input, so the motion in the gap is the linear plant's free response. Closes the
/// stored segment begun at `stored = (first sample, offset of its outputs)`, records the gap as
/// a free segment scanned for extremes, and stores sample `to`; returns the stored segment that
/// begins there.
#[inline(always)]
fn jump_gap(
    c: Traversal<'_>,
    timing: &Timing,
    form: &ModalForm,
    (k, to): (usize, usize),
    stored: (usize, usize),
    ext: &mut Extremes,
    ws: &mut UnilateralWorkspace,
) -> (usize, usize) {
    let plant = c.plant;
    let ny = plant.n_outputs();
    ws.record.segments.push(Segment::Stored(Stored {
        first: stored.0,
        last: k,
        offset: stored.1,
    }));
    let mut zeta = vec![0.0; form.n_pad];
    form.to_modal(&ws.x, &mut zeta);
    let stretch = ws.record.push_stretch(form, &zeta);
    ws.record.segments.push(Segment::Free(Free {
        first: k + 1,
        last: to - 1,
        stretch,
    }));
    let last = ws.record.segments.len() - 1;
    let tyre_rows = plant.outputs.tyre_rows();
    scan(form, &mut ws.record, last, ext, &tyre_rows, &mut ws.scan);
    form.advance(&mut zeta, to - k);
    form.to_state(&zeta, &mut ws.x);
    ws.step.carry.forget();
    input(c, timing, to, &mut ws.w0);
    let offset = ws.record.ys.len();
    push_outputs(
        plant.contacts.model(plant.contacts.all()),
        &ws.x,
        &ws.w0,
        &mut ws.record.ys,
    );
    see_last(&ws.record, to, ext);
    debug_assert_eq!(ws.record.ys.len(), offset + ny);
    (to, offset)
}

/// The road inputs `w = [u; u̇; 1]` at sample `k`: zero before the first sample and after the
/// last forced one, as on the other paths.
#[inline(always)]
fn input(c: Traversal<'_>, timing: &Timing, k: usize, w: &mut Vec<f64>) {
    let na = c.plant.vehicle.n_axles();
    w.clear();
    w.resize(2 * na + 1, 0.0);
    if (1..=timing.k_forced).contains(&k) {
        timing.road_input(c.paths, c.speed, k, &mut w[..2 * na]);
    }
    w[2 * na] = 1.0;
}

/// The readings of a record stepped to sample `k`: its free phase from `ws.x` there when
/// every tyre is on the road for good (`free`), each output's settling decision, and its
/// envelope times from the state `x` at sample `from` on (the free response's start).
#[allow(clippy::too_many_arguments)]
fn finish(
    c: Traversal<'_>,
    timing: &Timing,
    form: Option<&ModalForm>,
    ws: &mut UnilateralWorkspace,
    ext: &mut Extremes,
    k: usize,
    free: bool,
    (from, x): (usize, &[f64]),
) -> Readings {
    let plant = c.plant;
    let ny = plant.n_outputs();
    let (settle, k_end) = if free {
        free_phase(c, timing, form, k, ext, ws)
    } else {
        let why = Unsettled::StillSwitching {
            horizon_s: c.settings.max_horizon,
        };
        (vec![Err(why); ny], k)
    };
    let mut readings = ws.record.measure(c, timing, form, ext, settle, k_end);
    readings.base = from;
    readings.envelope = if free {
        let z = plant.bound.modal_coordinates(x);
        envelope_times(&readings.peaks, c.settings.epsilon, |r, out| {
            *out = plant.bound.terms(r, &z);
        })
    } else {
        vec![None; ny]
    };
    readings
}

/// Whether, with every tyre on the road and no more input, the envelope of each dynamic tyre
/// force stays below the tyre's static load for all later time: then no tyre can leave the
/// road again.
fn stays_on_road(
    bound: &ModalBound,
    plant: &super::Plant,
    x: &[f64],
    terms: &mut Vec<Term>,
) -> bool {
    let z = bound.modal_coordinates(x);
    let w = &plant.static_loads.tyre_force;
    plant.outputs.tyre_rows().iter().zip(w).all(|(&r, &wi)| {
        *terms = bound.terms(r, &z);
        DecayBound(terms).at(0.0) < wi * (1.0 - 1e-9)
    })
}

/// The free phase after sample `base`: each output's settling decision from the envelope there
/// (thresholds from the peaks so far), then the free samples to the horizon, in modal form when
/// the plant has one, stepped and stored otherwise. Returns the decisions and the last sample.
fn free_phase(
    c: Traversal<'_>,
    timing: &Timing,
    form: Option<&ModalForm>,
    base: usize,
    ext: &mut Extremes,
    ws: &mut UnilateralWorkspace,
) -> (Vec<Result<f64, Unsettled>>, usize) {
    let plant = c.plant;
    let ny = plant.n_outputs();
    let tyre_rows = plant.outputs.tyre_rows();
    let settle: Vec<_> = match form {
        Some(form) => {
            let mut zeta = vec![0.0; form.n_pad];
            form.to_modal(&ws.x, &mut zeta);
            let stretch = ws.record.push_stretch(form, &zeta);
            (0..ny)
                .map(|r| {
                    form.terms(r, &ws.record.stretches[stretch], &mut ws.terms);
                    DecayBound(&ws.terms)
                        .settle(c.settle_threshold(r, ext.peak[r]), c.settings.max_horizon)
                })
                .collect()
        }
        None => {
            let z = plant.bound.modal_coordinates(&ws.x);
            (0..ny)
                .map(|r| {
                    let terms = plant.bound.terms(r, &z);
                    DecayBound(&terms)
                        .settle(c.settle_threshold(r, ext.peak[r]), c.settings.max_horizon)
                })
                .collect()
        }
    };
    let k_end = base + c.free_samples_from(timing, base, &settle);
    match form {
        Some(form) => {
            let stretch = ws.record.n_stretches - 1;
            ws.record.segments.push(Segment::Free(Free {
                first: base + 1,
                last: k_end,
                stretch,
            }));
            let last = ws.record.segments.len() - 1;
            scan(form, &mut ws.record, last, ext, &tyre_rows, &mut ws.scan);
        }
        None => {
            let mut next = vec![0.0; ws.x.len()];
            for k in base + 1..=k_end {
                plant.disc.step_free(&ws.x, &mut next);
                std::mem::swap(&mut ws.x, &mut next);
                let nx = ws.x.len();
                for r in 0..ny {
                    let y = dot(&plant.c_rm[r * nx..(r + 1) * nx], &ws.x);
                    ws.record.ys.push(y);
                }
                see_last(&ws.record, k, ext);
            }
            let Segment::Stored(seg) = ws.record.segments.last_mut().expect("the stored record")
            else {
                unreachable!("the record so far is one stored segment")
            };
            seg.last = k_end;
        }
    }
    (settle, k_end)
}

/// `y = Cy·x + Dy·w` of the set's model, appended to `ys`.
#[inline(always)]
fn push_outputs(m: &ContactModel, x: &[f64], w: &[f64], ys: &mut Vec<f64>) {
    let (c, d) = (&m.blocks.c, &m.blocks.d);
    let ny = c.rows();
    for k in 0..c.n_blocks() {
        let (p, q) = (block_dot(c.block(k), x), block_dot(d.block(k), w));
        let v: [f64; 4] = std::array::from_fn(|l| p[l] + q[l]);
        ys.extend_from_slice(&v[..(ny - 4 * k).min(4)]);
    }
}

/// The extremes see the last stored sample, sample `k`.
#[inline(always)]
fn see_last(record: &Record, k: usize, ext: &mut Extremes) {
    let ny = record.ny;
    for (r, v) in record.ys[record.ys.len() - ny..].iter().enumerate() {
        ext.see_row(r, k, *v);
    }
}

/// One step from sample `k` (time `t0`, input `w0`) to `k + 1` (input `w1`).
struct Step<'a> {
    sets: &'a ContactSets,
    w0: &'a [f64],
    w1: &'a [f64],
    t0: f64,
    dt: f64,
}

/// A point of the step: its time from the step's start, state and input.
#[derive(Clone)]
struct Point {
    tau: f64,
    x: Vec<f64>,
    w: Vec<f64>,
}

/// A switch found inside a step.
struct Switch {
    axles: Mask,
    at: Point,
}

impl Step<'_> {
    /// The input at `tau` into the step: the first-order hold's line from `w0` to `w1`.
    fn w_at(&self, tau: f64) -> Vec<f64> {
        let f = tau / self.dt;
        self.w0
            .iter()
            .zip(self.w1)
            .map(|(a, b)| a + f * (b - a))
            .collect()
    }

    /// Advances `x` to the end of the step, switching `tyres` at every switch inside it.
    #[inline(always)]
    fn take(&self, x: &mut Vec<f64>, tyres: &mut Tyres, scratch: &mut Scratch) {
        let model = self.sets.model(tyres.mask);
        scratch.end.resize(x.len(), 0.0);
        model.disc.step(x, self.w0, self.w1, &mut scratch.end);
        if self.quiet(model, tyres, x, scratch) {
            std::mem::swap(x, &mut scratch.end);
            return;
        }
        self.take_switching(x, tyres);
    }

    /// [`Step::take`] of a step in which a tyre may switch.
    #[inline(never)]
    fn take_switching(&self, x: &mut Vec<f64>, tyres: &mut Tyres) {
        let mut from = Point {
            tau: 0.0,
            x: std::mem::take(x),
            w: self.w0.to_vec(),
        };
        for n in 0..=MAX_SWITCHES_PER_STEP {
            let model = self.sets.model(tyres.mask);
            let end = self.advance(model, &from, self.dt, &model.disc);
            let found = if n < MAX_SWITCHES_PER_STEP {
                self.first_switch(model, tyres, &from, &end)
            } else {
                None
            };
            match found {
                Some(sw) => {
                    tyres.switch(sw.axles, self.t0 + sw.at.tau, &sw.at.x);
                    from = sw.at;
                }
                None => {
                    *x = end.x;
                    return;
                }
            }
        }
    }

    /// Whether no tyre can switch within the whole step, by a bound: a function with
    /// `|f''| <= M` over a step of `dt` stays at or above `min(f(0), f(dt)) - M·dt²/8`, and
    /// `M` is taken as [`CURVATURE_SAFETY`] times the larger `|f''|` at the two ends (over a
    /// step `|f''|` changes by about `ω·dt` of itself). A tyre on the road is quiet while its
    /// force stays positive by the bound; a tyre off the road while its compression or the
    /// force it would carry stays negative. `scratch.end` holds the state at the step's end.
    ///
    /// The start's `A·ẋ` is the last quiet step's end's where that step ended here
    /// ([`Carry`]); a quiet step carries its end's on for the next step, another forgets it.
    #[inline(always)]
    fn quiet(&self, model: &ContactModel, tyres: &Tyres, x: &[f64], scratch: &mut Scratch) -> bool {
        let wdot = &mut scratch.wdot;
        wdot.resize(self.w0.len(), 0.0);
        for ((d, a), b) in wdot.iter_mut().zip(self.w0).zip(self.w1) {
            *d = (b - a) / self.dt;
        }
        let carry = &mut scratch.carry;
        match carry.at(model, x, self.w0) {
            Some(a_xdot) => second_derivative(model, a_xdot, wdot, &mut scratch.da),
            None => derivatives(
                model,
                (x, self.w0, wdot),
                &mut scratch.xdot,
                &mut carry.a_xdot,
                &mut scratch.da,
            ),
        }
        derivatives(
            model,
            (&scratch.end, self.w1, wdot),
            &mut scratch.xdot,
            &mut carry.a_xdot,
            &mut scratch.db,
        );
        let na = tyres.since.len();
        self.contact_values(scratch, x, 1);
        if (0..na).any(|i| !tyres.on_road(i)) {
            self.contact_values(scratch, x, 0);
        }
        let quiet = (0..na).all(|i| {
            if tyres.on_road(i) {
                self.stays(scratch, (i, 1), true)
            } else {
                self.stays(scratch, (i, 0), false) || self.stays(scratch, (i, 1), false)
            }
        });
        if quiet {
            scratch.carry.keep(model, &scratch.end, self.w1);
        } else {
            scratch.carry.forget();
        }
        quiet
    }

    /// Contact function `f` of every tyre, from state `x` at the step's start to
    /// `scratch.end`, into `scratch.contact[f]`: its values at both ends and the larger
    /// `|f''|` there (from `scratch.da`, `scratch.db`), four tyres at a time, with the bits of
    /// the tyre-by-tyre dot products.
    #[inline(always)]
    fn contact_values(&self, scratch: &mut Scratch, x: &[f64], f: usize) {
        let (cx, dw) = &self.sets.event_blocks[f];
        let na = self.sets.events.len();
        let out = &mut scratch.contact[f];
        out.resize(3 * na, 0.0);
        let (start, rest) = out.split_at_mut(na);
        let (end, curv) = rest.split_at_mut(na);
        for k in 0..cx.n_blocks() {
            let (c, d) = (cx.block(k), dw.block(k));
            let (p, q) = (block_dot(c, x), block_dot(d, self.w0));
            store_rows(&std::array::from_fn(|l| p[l] + q[l]), k, start, na);
            let (p, q) = (block_dot(c, &scratch.end), block_dot(d, self.w1));
            store_rows(&std::array::from_fn(|l| p[l] + q[l]), k, end, na);
            let (a, b) = (block_dot(c, &scratch.da), block_dot(c, &scratch.db));
            store_rows(
                &std::array::from_fn(|l| a[l].abs().max(b[l].abs())),
                k,
                curv,
                na,
            );
        }
    }

    /// Whether contact function `f` of tyre `i` keeps its sign (positive or negative) over the
    /// step by the bound of [`Step::quiet`], from its values in `scratch.contact[f]`.
    #[inline(always)]
    fn stays(&self, scratch: &Scratch, (i, f): (usize, usize), positive: bool) -> bool {
        let reach = CURVATURE_SAFETY * self.dt * self.dt / 8.0;
        let v = &scratch.contact[f];
        let na = v.len() / 3;
        let (fa, fb, curv) = (v[i], v[na + i], v[2 * na + i]);
        if positive {
            fa.min(fb) - reach * curv > 0.0
        } else {
            fa.max(fb) + reach * curv < 0.0
        }
    }

    /// The exact state at `tau` from `from` under `model`; `disc` is the model's
    /// discretisation over `tau - from.tau` when it is at hand (a whole or a half step).
    fn advance(&self, model: &ContactModel, from: &Point, tau: f64, disc: &Discretized) -> Point {
        let h = tau - from.tau;
        let owned;
        let d = if from.tau == 0.0 && (h == self.dt || h == 0.5 * self.dt) {
            if h == self.dt { disc } else { &model.half }
        } else {
            owned = model.over(h);
            &owned
        };
        let w = if tau == self.dt {
            self.w1.to_vec()
        } else {
            self.w_at(tau)
        };
        let mut x = vec![0.0; from.x.len()];
        d.step(&from.x, &from.w, &w, &mut x);
        Point { tau, x, w }
    }

    /// The earliest switch in `(from, end]` under `model`, located; `None` if no tyre switches.
    fn first_switch(
        &self,
        model: &ContactModel,
        tyres: &Tyres,
        from: &Point,
        end: &Point,
    ) -> Option<Switch> {
        let mid = self.advance(model, from, 0.5 * (from.tau + end.tau), &model.half);
        for (a, b) in [(from, &mid), (&mid, end)] {
            let brackets: Vec<(usize, f64)> = (0..tyres.since.len())
                .filter_map(|i| self.bracket(model, tyres, i, from, a, b).map(|hi| (i, hi)))
                .collect();
            if brackets.is_empty() {
                continue;
            }
            let located: Vec<(usize, f64)> = brackets
                .iter()
                .map(|&(i, hi)| (i, self.locate(model, tyres, i, from, a.tau, hi)))
                .collect();
            let first = located.iter().map(|l| l.1).fold(f64::INFINITY, f64::min);
            let axles = located
                .iter()
                .filter(|l| l.1 <= first + SWITCH_TOL)
                .fold(0, |m, l| m | (1 << l.0));
            let at = self.advance(model, from, first, &model.disc);
            return Some(Switch { axles, at });
        }
        None
    }

    /// Whether tyre i switches within `[a, b]`: the time of a point of the half step past its
    /// switch, or `None`.
    fn bracket(
        &self,
        model: &ContactModel,
        tyres: &Tyres,
        i: usize,
        from: &Point,
        a: &Point,
        b: &Point,
    ) -> Option<f64> {
        if self.switched(tyres, i, b) {
            return Some(b.tau);
        }
        // A dip of a contact function between two points of the right sign: on the road, the
        // force's lowest point; off it, the highest point of the smaller of the two functions.
        let funcs: &[usize] = if tyres.on_road(i) { &[1] } else { &[0, 1] };
        let cubics: Vec<[f64; 4]> = funcs
            .iter()
            .map(|&f| {
                let (ya, da) = self.value_and_slope(model, i, f, a);
                let (yb, db) = self.value_and_slope(model, i, f, b);
                [ya, da, yb, db]
            })
            .collect();
        let len = b.tau - a.tau;
        let mut candidates: Vec<f64> = cubics.iter().flat_map(|c| turning_points(c, len)).collect();
        if cubics.len() == 2 {
            candidates.extend(crossings(&cubics[0], &cubics[1], len));
        }
        let worst = |s: f64| -> f64 {
            let v = cubics.iter().map(|c| hermite(c, len, s));
            if tyres.on_road(i) {
                -v.fold(f64::INFINITY, f64::min)
            } else {
                v.fold(f64::INFINITY, f64::min)
            }
        };
        let (s, depth) =
            candidates
                .into_iter()
                .map(|s| (s, worst(s)))
                .fold(
                    (0.0, f64::NEG_INFINITY),
                    |m, c| if c.1 > m.1 { c } else { m },
                );
        // `depth` > 0 is past the switch; within the margin of it, look exactly.
        if depth < -MARGIN * self.sets.static_load(i) {
            return None;
        }
        let probe = self.advance(model, from, a.tau + s * len, &model.disc);
        self.switched(tyres, i, &probe).then_some(probe.tau)
    }

    /// Whether tyre i's contact has the other sign at `p` than its state says.
    fn switched(&self, tyres: &Tyres, i: usize, p: &Point) -> bool {
        let force = self.value(i, 1, p);
        if tyres.on_road(i) {
            force <= 0.0
        } else {
            force > 0.0 && self.value(i, 0, p) > 0.0
        }
    }

    /// Contact function `f` (0: compression force, 1: force in contact) of tyre i at `p`, N.
    fn value(&self, i: usize, f: usize, p: &Point) -> f64 {
        let (cx, dw) = &self.sets.events[i][f];
        dot(cx, &p.x) + dot(dw, &p.w)
    }

    /// The value and its time derivative, from `ẋ = A·x + B·w` and the hold's `ẇ`.
    fn value_and_slope(&self, model: &ContactModel, i: usize, f: usize, p: &Point) -> (f64, f64) {
        let (cx, dw) = &self.sets.events[i][f];
        let (nx, nw) = (p.x.len(), p.w.len());
        let xdot: Vec<f64> = (0..nx)
            .map(|r| {
                dot(&model.a_rm[r * nx..(r + 1) * nx], &p.x)
                    + dot(&model.b_rm[r * nw..(r + 1) * nw], &p.w)
            })
            .collect();
        let wdot: Vec<f64> = self
            .w0
            .iter()
            .zip(self.w1)
            .map(|(a, b)| (b - a) / self.dt)
            .collect();
        (
            dot(cx, &p.x) + dot(dw, &p.w),
            dot(cx, &xdot) + dot(dw, &wdot),
        )
    }

    /// The switch of tyre i between `lo` (its contact as its state says) and `hi` (switched),
    /// by the Illinois method on the exact solution; returns a time at most [`SWITCH_TOL`]
    /// past the switch, on its far side.
    fn locate(
        &self,
        model: &ContactModel,
        tyres: &Tyres,
        i: usize,
        from: &Point,
        lo: f64,
        hi: f64,
    ) -> f64 {
        // The signed distance to the switch: positive once switched.
        let g = |tau: f64| -> f64 {
            let p = self.advance(model, from, tau, &model.disc);
            if tyres.on_road(i) {
                -self.value(i, 1, &p)
            } else {
                self.value(i, 0, &p).min(self.value(i, 1, &p))
            }
        };
        let (mut a, mut b) = (lo, hi);
        let (mut ga, mut gb) = (g(a), g(b));
        let mut side = 0;
        while b - a > SWITCH_TOL {
            let mut t = b - gb * (b - a) / (gb - ga);
            if !(t > a && t < b && t.is_finite()) {
                t = 0.5 * (a + b);
            }
            // Never shrink the bracket by less than a tolerance from either end.
            t = t.clamp(a + 0.25 * SWITCH_TOL, b - 0.25 * SWITCH_TOL);
            let gt = g(t);
            if gt > 0.0 || (gt == 0.0 && tyres.on_road(i)) {
                b = t;
                gb = gt;
                if side == 1 {
                    ga *= 0.5;
                }
                side = 1;
            } else {
                a = t;
                ga = gt;
                if side == -1 {
                    gb *= 0.5;
                }
                side = -1;
            }
        }
        b
    }
}

/// The fractions `s` in `(0, 1)` at which the cubic Hermite interpolant of `c` turns: the roots
/// of its derivative, a quadratic.
fn turning_points(c: &[f64; 4], len: f64) -> Vec<f64> {
    // H'(s) = 6(s² - s)·y_a + (3s² - 4s + 1)·len·y'_a + 6(s - s²)·y_b + (3s² - 2s)·len·y'_b.
    let (ya, da, yb, db) = (c[0], c[1] * len, c[2], c[3] * len);
    let qa = 6.0 * ya + 3.0 * da - 6.0 * yb + 3.0 * db;
    let qb = -6.0 * ya - 4.0 * da + 6.0 * yb - 2.0 * db;
    let qc = da;
    let roots: Vec<f64> = if qa.abs() <= 1e-14 * (qb.abs() + qc.abs()) {
        if qb == 0.0 {
            Vec::new()
        } else {
            vec![-qc / qb]
        }
    } else {
        let disc = qb * qb - 4.0 * qa * qc;
        if disc < 0.0 {
            Vec::new()
        } else {
            // The numerically stable pair of roots.
            let q = -0.5 * (qb + disc.sqrt().copysign(qb));
            let mut r = vec![q / qa];
            if q != 0.0 {
                r.push(qc / q);
            }
            r
        }
    };
    roots.into_iter().filter(|s| *s > 0.0 && *s < 1.0).collect()
}

/// Where two cubics cross inside `(0, 1)`, by bisection of sign changes of their difference
/// over a fine partition.
fn crossings(c1: &[f64; 4], c2: &[f64; 4], len: f64) -> Vec<f64> {
    let d = |s: f64| hermite(c1, len, s) - hermite(c2, len, s);
    let n = 4 * PROBES;
    let mut out = Vec::new();
    for k in 0..n {
        let (mut lo, mut hi) = (k as f64 / n as f64, (k + 1) as f64 / n as f64);
        let (dl, dh) = (d(lo), d(hi));
        if dl == 0.0 {
            out.push(lo);
            continue;
        }
        if dl.signum() == dh.signum() {
            continue;
        }
        for _ in 0..50 {
            let mid = 0.5 * (lo + hi);
            if d(mid).signum() == dl.signum() {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        out.push(0.5 * (lo + hi));
    }
    out
}

/// The cubic Hermite interpolant of `[y_a, y'_a, y_b, y'_b]` over an interval of length `len`,
/// at the fraction `s` of it.
fn hermite(c: &[f64; 4], len: f64, s: f64) -> f64 {
    let (s2, s3) = (s * s, s * s * s);
    (2.0 * s3 - 3.0 * s2 + 1.0) * c[0]
        + (s3 - 2.0 * s2 + s) * len * c[1]
        + (-2.0 * s3 + 3.0 * s2) * c[2]
        + (s3 - s2) * len * c[3]
}

/// One run of the unilateral law under an input that never stops: its state, the input at
/// its last sample and its tyres.
#[derive(Debug, Clone)]
struct OnRoad {
    x: Vec<f64>,
    w0: Vec<f64>,
    w1: Vec<f64>,
    tyres: Tyres,
}

impl OnRoad {
    /// From sample `k` to `k + 1` under `input`.
    fn step(
        &mut self,
        sets: &ContactSets,
        timing: &Timing,
        k: i64,
        input: &dyn Fn(i64, &mut Vec<f64>),
        scratch: &mut Scratch,
    ) {
        input(k + 1, &mut self.w1);
        let step = Step {
            sets,
            w0: &self.w0,
            w1: &self.w1,
            t0: timing.t_start + k as f64 * timing.dt,
            dt: timing.dt,
        };
        step.take(&mut self.x, &mut self.tyres, scratch);
        std::mem::swap(&mut self.w0, &mut self.w1);
    }
}

/// The two runs of a crossing on a rough road, recorded: see [`run_on_road`].
struct TwoRuns {
    alone: OnRoad,
    with: OnRoad,
    /// The last recorded sample, and whether both runs then hold every tyre on the road.
    k: usize,
    free: bool,
    /// Where the bump's own free response starts, with its state there.
    quiet: Option<(usize, Vec<f64>)>,
    /// The run on road and bump: total tyre forces at samples `0..=last`, and their extremes.
    forces: Vec<Vec<f64>>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// Buffers of each sample's outputs, and the rows of the tyre forces.
    ya: Vec<f64>,
    yb: Vec<f64>,
    tyre_rows: Vec<usize>,
}

/// A crossing on a rough road under the unilateral law (docs/physics.md section 14): two runs
/// from rest at sample `-lead`, one on the road alone (`road(k, w)` writes its `[u; u̇]` at
/// sample `k`) and one on road and bump (the road's input plus the bump's own paths
/// `c.paths`), stepped to sample `last` and on until every tyre of both is on the road. The
/// readings are those of the bump's own response, the difference of the two; the tyre forces,
/// the lift-offs and the times off the road are those of the run on road and bump, and so are
/// the total tyre forces returned for a weighing (static load included, samples `0..=last`).
/// The free phase after the last stored sample takes both runs to keep every tyre on the road,
/// as the road beyond the search is level.
pub(super) fn run_on_road(
    c: Traversal<'_>,
    timing: &Timing,
    form: Option<&ModalForm>,
    ws: &mut UnilateralWorkspace,
    road: &dyn Fn(i64, &mut [f64]),
    lead: usize,
    last: usize,
) -> (Readings, Vec<Vec<f64>>) {
    let plant = c.plant;
    let ny = plant.n_outputs();
    let mut ext = Extremes::new(ny);
    let mut runs = record_two_runs(c, timing, ws, road, lead, last, &mut ext);
    let k = runs.k;
    runs.with.tyres.close(timing.time(k));
    ws.record.segments.push(Segment::Stored(Stored {
        first: 0,
        last: k,
        offset: 0,
    }));
    // From here both runs hold every tyre on the road under the same input, so their
    // difference, the bump's own response, follows the free dynamics.
    ws.x.clear();
    ws.x.extend(runs.with.x.iter().zip(&runs.alone.x).map(|(b, a)| b - a));
    let end = ws.x.clone();
    let (from, dx) = runs.quiet.take().unwrap_or((k, end));
    let mut readings = finish(c, timing, form, ws, &mut ext, k, runs.free, (from, &dx));
    readings.forces = None;
    readings.min_tyre_force = runs.lo;
    readings.peak_tyre_force = runs.hi;
    readings.lift_off = runs.with.tyres.first;
    readings.airborne = runs.with.tyres.airborne;
    readings.switches = runs.with.tyres.switches;
    (readings, runs.forces)
}

/// The inputs of the two runs: the road alone's `[u; u̇; 1]` at a sample, and with the bump's
/// own paths added over the crossing's forced samples.
struct RoughInputs<'a> {
    c: Traversal<'a>,
    timing: &'a Timing,
    road: &'a dyn Fn(i64, &mut [f64]),
    /// The bump's own input at a sample.
    bump: std::cell::RefCell<Vec<f64>>,
}

impl RoughInputs<'_> {
    fn alone(&self, k: i64, w: &mut Vec<f64>) {
        let na = self.timing.axle_x.len();
        w.clear();
        w.resize(2 * na + 1, 0.0);
        (self.road)(k, &mut w[..2 * na]);
        w[2 * na] = 1.0;
    }

    fn with(&self, k: i64, w: &mut Vec<f64>) {
        self.alone(k, w);
        let (c, timing) = (self.c, self.timing);
        if k >= 1 && k as usize <= timing.k_forced {
            let mut bump = self.bump.borrow_mut();
            bump.resize(2 * timing.axle_x.len(), 0.0);
            timing.road_input(c.paths, c.speed, k as usize, &mut bump);
            for (a, b) in w.iter_mut().zip(bump.iter()) {
                *a += b;
            }
        }
    }
}

/// Steps the two runs of [`run_on_road`], the road alone's over the approach and both from
/// sample 0 on, recording the difference of their outputs in `ws.record` (seen by `ext`) and
/// the run on road and bump's tyre forces.
fn record_two_runs(
    c: Traversal<'_>,
    timing: &Timing,
    ws: &mut UnilateralWorkspace,
    road: &dyn Fn(i64, &mut [f64]),
    lead: usize,
    last: usize,
    ext: &mut Extremes,
) -> TwoRuns {
    let plant = c.plant;
    let sets = &plant.contacts;
    let inputs = RoughInputs {
        c,
        timing,
        road,
        bump: Default::default(),
    };
    let alone_input = |k: i64, w: &mut Vec<f64>| inputs.alone(k, w);
    let with_input = |k: i64, w: &mut Vec<f64>| inputs.with(k, w);
    ws.step.carry.forget();
    ws.step_with.carry.forget();
    let mut runs = TwoRuns::start(plant, timing, ws, &alone_input, lead, last);
    ws.record.reset(plant.n_outputs());
    let stop = last.max(timing.k_forced);
    let limit = stop + (c.settings.max_horizon / timing.dt).ceil() as usize;
    let switches = |r: &TwoRuns| r.alone.tyres.switches + r.with.tyres.switches;
    let mut seen = switches(&runs);
    let all = sets.all();
    loop {
        let k = runs.k;
        let on = runs.alone.tyres.mask == all && runs.with.tyres.mask == all;
        if switches(&runs) != seen {
            seen = switches(&runs);
            runs.quiet = None;
        }
        // The first sample from the bump's last forced one on (of every `CHECK_EVERY`) at which
        // both runs hold every tyre on the road, switch no more, and the bump's own free
        // response cannot bring a tyre force to zero by itself: where its envelope starts, as
        // on a flat road.
        if runs.quiet.is_none() && k >= timing.k_forced && on && k.is_multiple_of(CHECK_EVERY) {
            let dx: Vec<f64> = runs
                .with
                .x
                .iter()
                .zip(&runs.alone.x)
                .map(|(b, a)| b - a)
                .collect();
            if stays_on_road(&plant.bound, plant, &dx, &mut ws.terms) {
                runs.quiet = Some((k, dx));
            }
        }
        runs.record(plant, &mut ws.record, ext, last);
        runs.free = k >= stop && on && k.is_multiple_of(CHECK_EVERY);
        if runs.free || k >= limit {
            return runs;
        }
        runs.alone
            .step(sets, timing, k as i64, &alone_input, &mut ws.step);
        runs.with
            .step(sets, timing, k as i64, &with_input, &mut ws.step_with);
        runs.k += 1;
    }
}

impl TwoRuns {
    /// The run on the road alone stepped over the approach to sample 0, and the run on road and
    /// bump, the same run until then.
    fn start(
        plant: &super::Plant,
        timing: &Timing,
        ws: &mut UnilateralWorkspace,
        alone_input: &dyn Fn(i64, &mut Vec<f64>),
        lead: usize,
        last: usize,
    ) -> Self {
        let sets = &plant.contacts;
        let na = plant.vehicle.n_axles();
        let first = -(lead as i64);
        let mut alone = OnRoad {
            x: vec![0.0; plant.disc.n_states()],
            w0: Vec::new(),
            w1: Vec::new(),
            tyres: Tyres::new(sets, na),
        };
        alone_input(first, &mut alone.w0);
        for k in first..0 {
            alone.step(sets, timing, k, alone_input, &mut ws.step);
        }
        let w = &plant.static_loads.tyre_force;
        TwoRuns {
            with: alone.clone(),
            alone,
            k: 0,
            free: false,
            quiet: None,
            forces: vec![Vec::with_capacity(last + 1); na],
            lo: w.clone(),
            hi: w.clone(),
            ya: Vec::new(),
            yb: Vec::new(),
            tyre_rows: plant.outputs.tyre_rows(),
        }
    }

    /// Records sample `self.k`: the difference of the two runs' outputs, and the run on road and
    /// bump's total tyre forces (kept to sample `last`).
    fn record(
        &mut self,
        plant: &super::Plant,
        record: &mut Record,
        ext: &mut Extremes,
        last: usize,
    ) {
        let sets = &plant.contacts;
        let (ya, yb) = (&mut self.ya, &mut self.yb);
        ya.clear();
        yb.clear();
        push_outputs(
            sets.model(self.alone.tyres.mask),
            &self.alone.x,
            &self.alone.w0,
            ya,
        );
        push_outputs(
            sets.model(self.with.tyres.mask),
            &self.with.x,
            &self.with.w0,
            yb,
        );
        record
            .ys
            .extend(yb.iter().zip(ya.iter()).map(|(b, a)| b - a));
        see_last(record, self.k, ext);
        let w = &plant.static_loads.tyre_force;
        for (i, &r) in self.tyre_rows.iter().enumerate() {
            let total = w[i] + yb[r];
            self.lo[i] = self.lo[i].min(total);
            self.hi[i] = self.hi[i].max(total);
            if self.k <= last {
                self.forces[i].push(total);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::G;
    use crate::model::{Axle, Body, Mount, PayloadBay, Suspension, Vehicle};
    use crate::sim::Plant;

    /// The empty 6x4 over a 61 x 390 mm arc at 7 km/h under envelope contact: its front tyre
    /// leaves the road, and then every tyre is on the road for good long before the tandem
    /// reaches the bump. With the modal form the gap is jumped, without it stepped sample by
    /// sample: the same crossing, to round-off in the modal transformation.
    #[test]
    fn a_gap_jumped_in_modal_form_is_the_gap_stepped() {
        use crate::road::{Contact, Profile, RoadPath};
        use crate::samples::sx3255dr434c;
        use crate::sim::traversal::assemble;
        let plant = Plant::new(sx3255dr434c(), 1e-3).unwrap();
        let arc = Profile::Arc {
            height: 0.061,
            width: 0.39,
        };
        let paths: Vec<RoadPath> = (plant.vehicle.axles.iter())
            .map(|a| {
                let cam = a.cam.expect("the preset's tyres have cams");
                RoadPath::new(arc.clone(), Contact::Envelope { cam }).unwrap()
            })
            .collect();
        let settings = crate::sim::Settings {
            tyre: crate::sim::TyreLaw::Unilateral,
            ..Default::default()
        };
        let c = Traversal {
            plant: &plant,
            paths: &paths,
            speed: 7.0 / 3.6,
            settings: &settings,
        };
        let form = plant.modal.as_ref().expect("an accurate modal form");
        let mut ws = UnilateralWorkspace::default();
        let (timing, readings) = run(c, Some(form), &mut ws);
        let segments = &ws.record.segments;
        let jumped = (segments.windows(2))
            .any(|s| matches!((s[0], s[1]), (Segment::Free(_), Segment::Stored(_))));
        assert!(jumped, "a gap was jumped: {segments:?}");
        let fast = assemble(c, &timing, readings);
        let (timing, readings) = run(c, None, &mut UnilateralWorkspace::default());
        let plain = assemble(c, &timing, readings);
        assert!(fast.switches >= 2 && fast.switches == plain.switches);
        let close = |a: f64, b: f64, what: &str| {
            assert!(
                (a - b).abs() <= 1e-9 * a.abs().max(b.abs()),
                "{what}: {a} vs {b}"
            );
        };
        for (f, p) in fast.signals.iter().zip(&plain.signals) {
            close(f.peak, p.peak, "peak");
            assert_eq!(f.peak_time, p.peak_time);
            match (&f.decay, &p.decay) {
                (Ok(a), Ok(b)) => close(*a, *b, "decay"),
                (a, b) => assert_eq!(a.is_ok(), b.is_ok()),
            }
        }
        for i in 0..3 {
            close(
                fast.min_tyre_force[i],
                plain.min_tyre_force[i],
                "least tyre force",
            );
            close(fast.airborne[i], plain.airborne[i], "time off the road");
        }
        close(
            fast.required_distance.unwrap(),
            plain.required_distance.unwrap(),
            "distance",
        );
    }

    /// Two axles 4 m apart; the body's centre of gravity over the front axle, so that the rear
    /// axle carries its own weight alone, `W_2 = m_2·g`, on a suspension of 1 N/m without
    /// damping: off the road the rear axle falls freely, `z̈ = -g`.
    fn decoupled() -> Vehicle {
        let axle = |name: &str, x: f64| Axle {
            name: name.into(),
            x,
            mass: 1100.0,
            tyre_stiffness: 3.5e6,
            tyre_damping: 0.0,
            tyre_radius: 0.53,
            cam: None,
            body: 0,
        };
        let plain = |name: &str, i: usize, k: f64, c: f64| Suspension {
            name: name.into(),
            mount: Mount::Axle(i),
            stiffness: k,
            damping: c,
        };
        Vehicle {
            name: "decoupled".into(),
            bodies: vec![Body::rigid(8000.0, 20_000.0, 0.0, 1.0)],
            axles: vec![axle("front", 0.0), axle("rear", 4.0)],
            suspensions: vec![
                plain("front_s", 0, 600e3, 20e3),
                plain("rear_s", 1, 1.0, 0.0),
            ],
            payload_bay: PayloadBay {
                body: 0,
                x: 2.0,
                length: 4.0,
                rated: 0.0,
                cog_height: 1.5,
            },
            seat: None,
            payload: 0.0,
        }
    }

    /// Steps the plant from state `x` with the road flat (no input) for `n` samples, returning
    /// what the tyres did and the state after each sample.
    fn fly(plant: &Plant, mut x: Vec<f64>, n: usize) -> (Tyres, Vec<Vec<f64>>) {
        let sets = &plant.contacts;
        let na = plant.vehicle.n_axles();
        let mut w = vec![0.0; 2 * na + 1];
        w[2 * na] = 1.0;
        let mut tyres = Tyres::new(sets, na);
        let mut scratch = Scratch::default();
        let mut states = Vec::with_capacity(n);
        for k in 0..n {
            let step = Step {
                sets,
                w0: &w,
                w1: &w,
                t0: k as f64 * plant.disc.dt,
                dt: plant.disc.dt,
            };
            step.take(&mut x, &mut tyres, &mut scratch);
            states.push(x.clone());
        }
        (tyres, states)
    }

    /// A flight shorter than one step: the rear tyre, compressed by 0.1 µm and its axle rising
    /// at 2 mm/s, leaves the road and lands again inside the first step of 1 ms. Both switches
    /// are found, and the flight is the free fall's parabola: airborne `2·v_z/g`, `v_z` the
    /// axle's speed at take-off (any mechanics text; the landing is at the take-off height,
    /// zero compression on the flat road).
    #[test]
    fn a_lift_off_and_a_landing_inside_one_step_fly_a_parabola() {
        let plant = Plant::new(decoupled(), 1e-3).unwrap();
        let w = plant.static_loads.tyre_force[1];
        assert!((w - 1100.0 * G).abs() < 1e-6 * w, "{w}");
        let nd = plant.vehicle.n_dof();
        let mut x = vec![0.0; 2 * nd];
        x[plant.vehicle.axle_dof(1)] = w / 3.5e6 - 1e-7;
        x[nd + plant.vehicle.axle_dof(1)] = 2e-3;
        let (tyres, _) = fly(&plant, x, 3);
        assert_eq!(tyres.switches, 2, "{:?}", tyres.log);
        let (up, down) = (tyres.log[0], tyres.log[1]);
        assert!(up.0 > 0.0 && down.0 < 1e-3, "{:?}", tyres.log);
        let want = 2.0 * up.2 / G;
        assert!(
            (tyres.airborne[1] - want).abs() <= 1e-6 * want,
            "{} vs {want}",
            tyres.airborne[1]
        );
        // Landing at the take-off speed, downwards.
        assert!((down.2 + up.2).abs() <= 1e-6 * up.2, "{:?}", tyres.log);
    }

    /// The same free fall over many steps: launched at 0.3 m/s, the axle flies for 61 ms.
    #[test]
    fn a_long_flight_is_the_same_parabola() {
        let plant = Plant::new(decoupled(), 1e-3).unwrap();
        let w = plant.static_loads.tyre_force[1];
        let nd = plant.vehicle.n_dof();
        let mut x = vec![0.0; 2 * nd];
        x[plant.vehicle.axle_dof(1)] = w / 3.5e6 - 1e-9;
        x[nd + plant.vehicle.axle_dof(1)] = 0.3;
        let (tyres, _) = fly(&plant, x, 100);
        assert_eq!(tyres.switches, 2, "{:?}", tyres.log);
        let want = 2.0 * tyres.log[0].2 / G;
        assert!((tyres.airborne[1] - want).abs() <= 1e-6 * want);
    }

    /// Without damping the mechanical energy of the piecewise-linear system is conserved
    /// through lift-offs and landings (docs/physics.md section 10): kinetic, the suspensions'
    /// `k·d²/2`, and each tyre's `kt·(z - u)²/2` on the road, `W·(z - u) - W²/(2·kt)` off it
    /// (the potential of a force that is `-kt·(z - u)` until it reaches `-W`, then stays).
    #[test]
    fn energy_balances_through_the_flights() {
        let mut v = decoupled();
        v.suspensions[0].damping = 0.0;
        v.suspensions[1].stiffness = 400e3;
        let plant = Plant::new(v, 1e-3).unwrap();
        let m = &plant.matrices;
        let nd = m.n_dof();
        let w = plant.static_loads.tyre_force.clone();
        let energy = |x: &[f64]| -> f64 {
            let (q, qd) = x.split_at(nd);
            let kinetic: f64 = (0..nd).map(|i| 0.5 * m.mass[i] * qd[i] * qd[i]).sum();
            let springs: f64 = (0..m.deflection.nrows())
                .map(|s| {
                    let d: f64 = (0..nd).map(|j| m.deflection[(s, j)] * q[j]).sum();
                    0.5 * plant.vehicle.suspensions[s].stiffness * d * d
                })
                .sum();
            let tyres: f64 = (0..2)
                .map(|i| {
                    let (kt, z) = (m.tyre_stiffness[i], q[plant.vehicle.axle_dof(i)]);
                    if z * kt <= w[i] {
                        0.5 * kt * z * z
                    } else {
                        w[i] * z - 0.5 * w[i] * w[i] / kt
                    }
                })
                .sum();
            kinetic + springs + tyres
        };
        let mut x = vec![0.0; 2 * nd];
        x[nd + plant.vehicle.axle_dof(0)] = 0.5;
        x[nd + plant.vehicle.axle_dof(1)] = 0.4;
        let e0 = energy(&x);
        let (tyres, states) = fly(&plant, x, 2000);
        assert!(tyres.switches >= 6, "{:?}", tyres.log);
        for (k, s) in states.iter().enumerate() {
            let e = energy(s);
            assert!((e - e0).abs() <= 1e-9 * e0, "sample {k}: {e} vs {e0}");
        }
    }
}
