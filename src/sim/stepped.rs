//! A crossing by plain stepping: every sample from the first input to the proven horizon is
//! stepped with `x_{k+1} = Φ·x_k + Γ0·w_k + Γ1·w_{k+1}`, stored and reduced. It serves every
//! plant (its free-response envelope comes from the complex eigen-decomposition), and it is the
//! reference the shortcuts of the fast path are tested against.
//!
//! References: docs/physics.md sections 3, 4 and 6.

use super::decay_bound::DecayBound;
use super::discretize::dot;
use super::plant::Plant;
use super::record::{Extremes, Record, Segment, Stored};
use super::traversal::{Measured, Timing, Traversal, envelope_times};

/// Buffers of plain stepping, reused from case to case.
#[derive(Debug, Default)]
pub(super) struct SteppedWorkspace {
    x: Vec<f64>,
    next: Vec<f64>,
    w0: Vec<f64>,
    w1: Vec<f64>,
    record: Record,
}

/// Simulates one crossing by plain stepping; see [`super::run_case_stepped`].
///
/// # Panics
/// If `paths` does not hold one path per axle.
pub(super) fn run(c: Traversal<'_>, ws: &mut SteppedWorkspace) -> Measured {
    let (plant, settings) = (c.plant, c.settings);
    let timing = Timing::new(plant, c.paths, c.speed);
    let ny = plant.n_outputs();
    let mut ext = Extremes::new(ny);
    ws.record.reset(ny);
    step_forced(c, &timing, ws, &mut ext);

    // The envelope of the free response from the last forced sample says how long each signal
    // can still leave its band.
    let z = plant.bound.modal_coordinates(&ws.x);
    let settle: Vec<_> = (0..ny)
        .map(|r| {
            let terms = plant.bound.terms(r, &z);
            DecayBound(&terms).settle(c.settle_threshold(r, ext.peak[r]), settings.max_horizon)
        })
        .collect();
    let n_free = c.free_samples(&timing, &settle);
    for k in timing.k_forced + 1..=timing.k_forced + n_free {
        plant.disc.step_free(&ws.x, &mut ws.next);
        std::mem::swap(&mut ws.x, &mut ws.next);
        push_outputs(plant, &ws.x, None, &mut ws.record.ys);
        see_last(&ws.record, k, &mut ext);
    }
    let k_end = timing.k_forced + n_free;
    ws.record.segments.push(Segment::Stored(Stored {
        first: 0,
        last: k_end,
        offset: 0,
    }));
    let mut readings = ws.record.measure(c, &timing, None, &ext, settle, k_end);
    readings.base = timing.k_forced;
    readings.envelope = envelope_times(&readings.peaks, settings.epsilon, |r, out| {
        *out = plant.bound.terms(r, &z);
    });
    (timing, readings)
}

/// Steps and stores samples `0..=k_forced`, from rest.
fn step_forced(c: Traversal<'_>, timing: &Timing, ws: &mut SteppedWorkspace, ext: &mut Extremes) {
    let plant = c.plant;
    let (nx, nw) = (plant.disc.n_states(), plant.disc.n_inputs());
    ws.x.clear();
    ws.x.resize(nx, 0.0);
    ws.next.resize(nx, 0.0);
    ws.w0.clear();
    ws.w0.resize(nw, 0.0);
    ws.w1.resize(nw, 0.0);
    push_outputs(plant, &ws.x, Some(&ws.w0), &mut ws.record.ys);
    see_last(&ws.record, 0, ext);
    for k in 1..=timing.k_forced {
        timing.road_input(c.paths, c.speed, k, &mut ws.w1);
        plant.disc.step(&ws.x, &ws.w0, &ws.w1, &mut ws.next);
        std::mem::swap(&mut ws.x, &mut ws.next);
        std::mem::swap(&mut ws.w0, &mut ws.w1);
        push_outputs(plant, &ws.x, Some(&ws.w0), &mut ws.record.ys);
        see_last(&ws.record, k, ext);
    }
}

/// `y = Cy·x + Dy·w` appended to `ys`; without `w` (the input-free phase) `Dy·w = 0`.
fn push_outputs(plant: &Plant, x: &[f64], w: Option<&[f64]>, ys: &mut Vec<f64>) {
    let nx = x.len();
    for r in 0..plant.n_outputs() {
        let c = &plant.c_rm[r * nx..(r + 1) * nx];
        let y = match w {
            Some(w) => dot(c, x) + dot(&plant.d_rm[r * w.len()..(r + 1) * w.len()], w),
            None => dot(c, x),
        };
        ys.push(y);
    }
}

/// The extremes see the last stored sample, sample `k`.
fn see_last(record: &Record, k: usize, ext: &mut Extremes) {
    let ny = record.ny;
    let y = &record.ys[record.ys.len() - ny..];
    for (r, v) in y.iter().enumerate() {
        ext.see_row(r, k, *v);
    }
}
