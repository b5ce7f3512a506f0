//! The record of a crossing: stored stretches of samples and input-free stretches known in modal
//! form, and what is read off it (peaks, the first lift-off, last crossings of the band, the
//! samples a weighing search or a kept series needs).
//!
//! A record is a sequence of [`Segment`]s covering samples `0..=k_end` in time order. A stored
//! segment holds its outputs sample by sample; a free segment holds only the modal state
//! ([`Stretch`]) at the sample before it, since on an input-free stretch every later sample is
//! `y_k = G·R(k)·ζ_0` ([`ModalForm`]). Plain stepping stores its whole record as one segment;
//! the fast path stores only the windows in which some axle is on the bump.
//!
//! What is read off a free segment is evaluated only where it can matter, by the bound its
//! envelope gives: a lift-off is sought only while the bound on a tyre's dynamic force exceeds
//! its static load, and a last crossing of `ε·P` is sought back from the instant the bound
//! falls below `ε·P` for good, jumping where a bound on the second difference shows that the
//! signal cannot reach the band. Every answer equals the one a scan of every sample gives, up to
//! round-off in the modal coordinates.
//!
//! References: docs/physics.md section 6.

use super::decay_bound::{DecayBound, Term, Unsettled};
use super::modal::{ModalForm, Stretch};
use super::traversal::{LiftOff, Readings, Timing, Traversal};

/// Samples between bound checks while scanning a stretch.
pub(super) const CHECK_EVERY: usize = 8;
/// Steps between flushes of decayed modal coordinates (see `ModalForm::flush_tiny`).
pub(super) const FLUSH_EVERY: usize = 256;
/// Relative margin on the bound, against round-off in the modal coordinates.
pub(super) const MARGIN: f64 = 1e-9;
/// Shortest jump of the backward search; shorter stretches are stepped.
const MIN_SKIP: usize = 16;
/// Longest jump tried by the backward search.
const MAX_SKIP: usize = 1024;

/// How far above the chord between two samples `m` apart any sample between them can lie for
/// output `row`: `D2·m²/8` from the second-difference bound at part norms `norms` (the norms at
/// the stretch's first sample), plus a margin for the rounding of the two ends against the size
/// `bound` of the terms they are summed from (the output's bound at those norms).
#[inline(always)]
pub(super) fn chord_margin(
    form: &ModalForm,
    row: usize,
    norms: &[f64],
    m: usize,
    bound: f64,
) -> f64 {
    let m = m as f64;
    form.curvature_bound(row, norms) * (1.0 + MARGIN) * m * m / 8.0 + MARGIN * bound
}

/// A stretch of consecutive samples of the record.
#[derive(Debug, Clone, Copy)]
pub(super) enum Segment {
    Stored(Stored),
    Free(Free),
}

/// Samples `first..=last`, stored sample-major in `Record::ys` from `offset`.
#[derive(Debug, Clone, Copy)]
pub(super) struct Stored {
    pub first: usize,
    pub last: usize,
    pub offset: usize,
}

/// Samples `first..=last`, input-free, evolving from the state at sample `first - 1`, which
/// `Record::stretches[stretch]` holds.
#[derive(Debug, Clone, Copy)]
pub(super) struct Free {
    pub first: usize,
    pub last: usize,
    pub stretch: usize,
}

impl Free {
    /// Number of samples.
    pub(super) fn len(&self) -> usize {
        (self.last + 1).saturating_sub(self.first)
    }
}

/// The modal form a free segment is evaluated in: every path that records free segments has one.
fn modal(form: Option<&ModalForm>) -> &ModalForm {
    form.expect("free segments are evaluated in modal form")
}

/// Peaks (with the first sample they occur at) and largest negative and positive excursions
/// seen so far.
pub(super) struct Extremes {
    pub peak: Vec<f64>,
    pub at: Vec<usize>,
    pub neg: Vec<f64>,
    pub pos: Vec<f64>,
}

impl Extremes {
    pub(super) fn new(ny: usize) -> Self {
        Self {
            peak: vec![0.0; ny],
            at: vec![0; ny],
            neg: vec![0.0; ny],
            pos: vec![0.0; ny],
        }
    }

    /// Sees `v` of output `r` at sample `k`; samples may come in any order, and a tie keeps
    /// the earlier sample.
    #[inline(always)]
    pub(super) fn see_row(&mut self, r: usize, k: usize, v: f64) {
        let a = v.abs();
        if a > self.peak[r] || (a == self.peak[r] && k < self.at[r]) {
            self.peak[r] = a;
            self.at[r] = k;
        }
        self.neg[r] = if -v > self.neg[r] { -v } else { self.neg[r] };
        self.pos[r] = if v > self.pos[r] { v } else { self.pos[r] };
    }

    /// Peaks with their samples, per output.
    pub(super) fn peaks(&self) -> Vec<(f64, usize)> {
        self.peak
            .iter()
            .copied()
            .zip(self.at.iter().copied())
            .collect()
    }
}

/// Working buffers of the reads, reused from case to case.
#[derive(Debug, Default)]
pub(super) struct Scratch {
    pub zeta: Vec<f64>,
    pub far: Vec<f64>,
    pub norms: Vec<f64>,
    pub terms: Vec<Term>,
}

/// The record of one crossing.
#[derive(Debug, Default)]
pub(super) struct Record {
    /// Outputs of the stored segments, sample-major: `ny` values per sample.
    pub ys: Vec<f64>,
    pub ny: usize,
    pub segments: Vec<Segment>,
    /// The base states of the free segments; only the first `n_stretches` are in use (the rest
    /// keep their buffers for the next case).
    pub stretches: Vec<Stretch>,
    pub n_stretches: usize,
    pub scratch: Scratch,
}

impl Record {
    /// Empties the record for a crossing with `ny` outputs.
    pub(super) fn reset(&mut self, ny: usize) {
        self.ys.clear();
        self.ny = ny;
        self.segments.clear();
        self.n_stretches = 0;
    }

    /// Records the modal state `zeta` as the base of a new stretch; returns its index.
    #[inline(always)]
    pub(super) fn push_stretch(&mut self, form: &ModalForm, zeta: &[f64]) -> usize {
        let i = self.n_stretches;
        if self.stretches.len() == i {
            self.stretches.push(Stretch::default());
        }
        form.stretch_from_modal(zeta, &mut self.stretches[i]);
        self.n_stretches += 1;
        i
    }

    /// Output `row` of sample `k` of a stored segment.
    #[inline(always)]
    fn stored(&self, seg: Stored, k: usize, row: usize) -> f64 {
        self.ys[seg.offset + (k - seg.first) * self.ny + row]
    }

    /// The first sample, in time order, at which a tyre's total force `w[i] + y_{rows[i]}` is
    /// below zero, with the axle.
    #[inline(always)]
    pub(super) fn first_lift_off(
        &mut self,
        form: Option<&ModalForm>,
        w: &[f64],
        rows: &[usize],
    ) -> Option<(usize, usize)> {
        for s in 0..self.segments.len() {
            let found = match self.segments[s] {
                Segment::Stored(seg) => {
                    let ny = self.ny;
                    let ys = &self.ys[seg.offset..][..(seg.last + 1 - seg.first) * ny];
                    ys.chunks_exact(ny).zip(seg.first..).find_map(|(y, k)| {
                        let below = |(&wi, &r): (&f64, &usize)| wi + y[r] < 0.0;
                        w.iter().zip(rows).position(below).map(|i| (k, i))
                    })
                }
                Segment::Free(seg) => self.free_lift_off(modal(form), w, rows, seg),
            };
            if found.is_some() {
                return found;
            }
        }
        None
    }

    /// [`Self::first_lift_off`] within one free segment, stepping only while the bound on some
    /// tyre's dynamic force exceeds its static load.
    #[inline(always)]
    fn free_lift_off(
        &mut self,
        form: &ModalForm,
        w: &[f64],
        rows: &[usize],
        seg: Free,
    ) -> Option<(usize, usize)> {
        let st = &self.stretches[seg.stretch];
        let Scratch { zeta, norms, .. } = &mut self.scratch;
        zeta.clear();
        zeta.extend_from_slice(&st.zeta);
        norms.clear();
        norms.extend_from_slice(&st.norm);
        for j in 0..seg.len() {
            if j % FLUSH_EVERY == 0 {
                form.flush_tiny(zeta);
            }
            if j % CHECK_EVERY == 0 {
                // Part norms at sample j + 1, the next to evaluate.
                form.shrink(norms, if j == 0 { 1 } else { CHECK_EVERY });
                let possible =
                    (0..w.len()).any(|i| form.bound_from(rows[i], norms) * (1.0 + MARGIN) > w[i]);
                if !possible {
                    return None;
                }
            }
            form.step(zeta);
            if let Some(i) = (0..w.len()).find(|&i| w[i] + form.output(rows[i], zeta) < 0.0) {
                return Some((seg.first + j, i));
            }
        }
        None
    }

    /// Where the last exceedance of `threshold` by `|y_row|` ends, as a fractional sample
    /// index interpolated linearly to the crossing; `None` if it never ends before the last
    /// sample `k_end` (or `|y_row|` never exceeds `threshold`).
    #[inline(always)]
    pub(super) fn last_crossing(
        &mut self,
        form: Option<&ModalForm>,
        row: usize,
        threshold: f64,
        k_end: usize,
        dt: f64,
    ) -> Option<f64> {
        let (q, a) = self.last_exceedance(form, row, threshold, dt)?;
        if q >= k_end {
            return None;
        }
        let b = self.value_at(form, row, q + 1).abs();
        let kc = q as f64 + (a - threshold) / (a - b);
        (kc < k_end as f64).then_some(kc)
    }

    /// The last sample at which `|y_row| > threshold`, with `|y_row|` there.
    #[inline(always)]
    fn last_exceedance(
        &mut self,
        form: Option<&ModalForm>,
        row: usize,
        threshold: f64,
        dt: f64,
    ) -> Option<(usize, f64)> {
        for s in (0..self.segments.len()).rev() {
            let found = match self.segments[s] {
                Segment::Stored(seg) => {
                    // The segment's samples read back whole, the row taken from each.
                    let n = seg.last + 1 - seg.first;
                    let samples =
                        self.ys[seg.offset..seg.offset + n * self.ny].chunks_exact(self.ny);
                    samples.rev().enumerate().find_map(|(j, y)| {
                        let v = y[row].abs();
                        (v > threshold).then_some((seg.last - j, v))
                    })
                }
                Segment::Free(seg) => self.free_exceedance(modal(form), row, threshold, dt, seg),
            };
            if found.is_some() {
                return found;
            }
        }
        None
    }

    /// [`Self::last_exceedance`] within one free segment: searched back from the instant its
    /// envelope falls below the threshold for good.
    #[inline(always)]
    fn free_exceedance(
        &mut self,
        form: &ModalForm,
        row: usize,
        threshold: f64,
        dt: f64,
        seg: Free,
    ) -> Option<(usize, f64)> {
        let len = seg.len();
        let reduced = threshold / (1.0 + MARGIN);
        let terms = &mut self.scratch.terms;
        form.terms(row, &self.stretches[seg.stretch], terms);
        let envelope = DecayBound(terms);
        if len == 0 || envelope.at(dt) <= reduced {
            return None;
        }
        let hi = match envelope.falls_to(reduced) {
            None => len,
            Some(tau) => len.min((tau / dt).floor() as usize + 2),
        };
        let back = Back {
            row,
            stretch: seg.stretch,
            base: seg.first - 1,
            hi,
            threshold,
        };
        self.search_back(form, back)
    }

    /// The last of samples `base + 1 ..= base + hi` of a free stretch at which
    /// `|y_row| > threshold`, searching back from `base + hi`.
    ///
    /// Where the signal is well inside the band, a bound on its second difference says that a
    /// stretch of it cannot leave it: every sample between `j - m` and `j` lies within
    /// `D2·m²/8` of the chord through `y(j - m)` and `y(j)`, `D2` the bound on `|Δ²y|` at
    /// `j - m` (it grows going back), so where `max(|y(j - m)|, |y(j)|) + D2·m²/8` is below
    /// the band the search jumps back to `j - m` with powers of the modal step back. A jump
    /// that lands doubles the next one (to [`MAX_SKIP`]); one that does not halves it, and
    /// below [`MIN_SKIP`] the search steps back a few samples one at a time.
    #[inline(always)]
    fn search_back(&mut self, form: &ModalForm, b: Back) -> Option<(usize, f64)> {
        let Back {
            row,
            stretch,
            base,
            hi,
            threshold,
        } = b;
        let st = &self.stretches[stretch];
        let Scratch {
            zeta, far, norms, ..
        } = &mut self.scratch;
        let up = 1.0 + MARGIN;
        let mut j = hi;
        let mut size = MIN_SKIP;
        let mut cooldown = 0;
        zeta.clear();
        zeta.extend_from_slice(&st.zeta);
        form.advance(zeta, j);
        let mut y = form.output(row, zeta);
        loop {
            if y.abs() > threshold {
                return Some((base + j, y.abs()));
            }
            if j == 1 {
                return None;
            }
            let mut landed = false;
            if cooldown == 0 {
                let m = size.min(j - 1);
                if m >= MIN_SKIP {
                    norms.clear();
                    norms.extend_from_slice(&st.norm);
                    form.shrink(norms, j - m);
                    far.clear();
                    far.extend_from_slice(zeta);
                    form.retreat(far, m);
                    let y_far = form.output(row, far);
                    let over = chord_margin(form, row, norms, m, form.bound_from(row, norms));
                    if y.abs().max(y_far.abs()) * up + over < threshold {
                        std::mem::swap(zeta, far);
                        j -= m;
                        y = y_far;
                        size = (2 * m).min(MAX_SKIP);
                        landed = true;
                    } else {
                        size = m / 2;
                    }
                }
                if !landed && size < MIN_SKIP {
                    cooldown = MIN_SKIP / 4;
                    size = MIN_SKIP;
                }
            } else {
                cooldown -= 1;
            }
            if !landed {
                form.step_back(zeta);
                j -= 1;
                y = form.output(row, zeta);
            }
        }
    }

    /// `y_row` at sample `k`.
    #[inline(always)]
    fn value_at(&mut self, form: Option<&ModalForm>, row: usize, k: usize) -> f64 {
        for s in 0..self.segments.len() {
            match self.segments[s] {
                Segment::Stored(seg) if (seg.first..=seg.last).contains(&k) => {
                    return self.stored(seg, k, row);
                }
                Segment::Free(seg) if (seg.first..=seg.last).contains(&k) => {
                    let form = modal(form);
                    let zeta = &mut self.scratch.zeta;
                    zeta.clear();
                    zeta.extend_from_slice(&self.stretches[seg.stretch].zeta);
                    form.advance(zeta, k + 1 - seg.first);
                    return form.output(row, zeta);
                }
                _ => {}
            }
        }
        unreachable!("sample {k} lies in no segment")
    }

    /// Outputs `rows` at every sample `0..=k_end`, each plus `add[i]`, for a weighing search or
    /// a kept time series: read from the stored segments, stepped in modal form (one turn and
    /// one product per row and sample) in the free ones.
    #[inline(always)]
    pub(super) fn sampled(
        &mut self,
        form: Option<&ModalForm>,
        rows: &[usize],
        add: &[f64],
        k_end: usize,
    ) -> Vec<Vec<f64>> {
        let ny = self.ny;
        let mut out: Vec<Vec<f64>> = rows.iter().map(|_| Vec::with_capacity(k_end + 1)).collect();
        for s in 0..self.segments.len() {
            match self.segments[s] {
                Segment::Stored(seg) => {
                    let n = seg.last + 1 - seg.first;
                    for y in self.ys[seg.offset..seg.offset + n * ny].chunks_exact(ny) {
                        for ((o, r), a) in out.iter_mut().zip(rows).zip(add) {
                            o.push(a + y[*r]);
                        }
                    }
                }
                Segment::Free(seg) => {
                    let form = modal(form);
                    let zeta = &mut self.scratch.zeta;
                    zeta.clear();
                    zeta.extend_from_slice(&self.stretches[seg.stretch].zeta);
                    for k in seg.first..=seg.last {
                        if k % FLUSH_EVERY == 0 {
                            form.flush_tiny(zeta);
                        }
                        form.step(zeta);
                        for ((o, r), a) in out.iter_mut().zip(rows).zip(add) {
                            o.push(a + form.output(*r, zeta));
                        }
                    }
                }
            }
        }
        debug_assert!(out.iter().all(|o| o.len() == k_end + 1));
        out
    }
}

/// A backward search of one free stretch: output `row`, samples `base + 1 ..= base + hi`.
#[derive(Clone, Copy)]
struct Back {
    row: usize,
    stretch: usize,
    base: usize,
    hi: usize,
    threshold: f64,
}

impl Record {
    /// What the record gives of a crossing: the decay searches of the outputs that settle, the
    /// minimum tyre forces and the first lift-off, and the samples a scale or a kept series
    /// needs. `ext` holds the peaks and negative excursions of every sample `0..=k_end`.
    #[inline(always)]
    pub(super) fn measure(
        &mut self,
        c: Traversal<'_>,
        timing: &Timing,
        form: Option<&ModalForm>,
        ext: &Extremes,
        settle: Vec<Result<f64, Unsettled>>,
        k_end: usize,
    ) -> Readings {
        let plant = c.plant;
        let na = plant.vehicle.n_axles();
        let w = &plant.static_loads.tyre_force;
        let tyre_rows = plant.outputs.tyre_rows();
        let min_tyre_force: Vec<f64> = (0..na).map(|i| w[i] - ext.neg[tyre_rows[i]]).collect();
        let peak_tyre_force = (0..na).map(|i| w[i] + ext.pos[tyre_rows[i]]).collect();
        let lift_off = if min_tyre_force.iter().any(|f| *f < 0.0) {
            self.first_lift_off(form, w, &tyre_rows)
                .map(|(k, axle)| LiftOff {
                    axle,
                    time: timing.time(k),
                })
        } else {
            None
        };
        // A plain loop rather than an iterator chain, so that the search is inlined here and
        // compiled for the caller's target features.
        let mut last_crossing = Vec::with_capacity(self.ny);
        for (r, s) in settle.iter().enumerate() {
            let p = ext.peak[r];
            last_crossing.push(match s {
                Ok(_) if p > 0.0 => {
                    self.last_crossing(form, r, c.threshold(p), k_end, plant.disc.dt)
                }
                _ => None,
            });
        }
        // Plain branches rather than closures, so that the sampling is inlined here and
        // compiled for the caller's target features.
        let forces = if c.settings.scale.is_some() {
            Some(self.sampled(form, &tyre_rows, w, k_end))
        } else {
            None
        };
        let outputs = if c.settings.keep_series {
            let all: Vec<usize> = (0..self.ny).collect();
            Some(self.sampled(form, &all, &vec![0.0; self.ny], k_end))
        } else {
            None
        };
        let mut seat = None;
        if let Some(rows) = plant.comfort {
            seat = Some(self.sampled(form, &[rows.seat, rows.weighted], &[0.0, 0.0], k_end));
        }
        Readings {
            peaks: ext.peaks(),
            settle,
            last_crossing,
            envelope: Vec::new(),
            base: 0,
            min_tyre_force,
            peak_tyre_force,
            lift_off,
            airborne: vec![0.0; na],
            switches: 0,
            k_end,
            forces,
            outputs,
            seat,
        }
    }
}
