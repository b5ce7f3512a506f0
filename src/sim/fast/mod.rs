//! A crossing evaluated only where it has to be.
//!
//! Plain stepping ([`super::stepped`]) steps and stores every sample from the first input to the
//! proven horizon. Most of those samples are input-free: the long gaps between one axle leaving
//! the bump and the next reaching it, and the whole free phase after the last tyre leaves. On an
//! input-free stretch the motion in modal form ([`super::modal::ModalForm`]) is known at any
//! sample without stepping to it, and it bounds every output. So this path, in four steps,
//!
//! 1. plans the windows in which some axle is on the bump (plus two samples either side);
//! 2. steps them in modal coordinates, storing their outputs, and jumps across each gap between
//!    windows with powers of the modal step, `R(2^k)` ([`windows`]);
//! 3. scans each input-free stretch for peaks and tyre-force minima only while its bound says a
//!    sample there could still beat what has been seen ([`super::scan`]);
//! 4. decides the horizon from the envelope at the last forced sample exactly as plain stepping
//!    does, and reads the decay times, the first lift-off and any samples a weighing search or a
//!    kept series needs off the record ([`super::record`]).
//!
//! Every reported number is the one plain stepping gives, up to round-off in the modal
//! transformation (the tests hold them to 1e-9 relative). The path applies whenever the modal
//! form is accurate for the plant.
//!
//! References: docs/physics.md sections 3 and 6.

mod windows;

use super::decay_bound::{DecayBound, Term};
use super::kernel::Lane;
use super::modal::ModalForm;
use super::record::{Extremes, Free, Record, Segment};
use super::scan::{ScanBuffers, scan};
use super::traversal::{Measured, Timing, Traversal, envelope_times};
use windows::LaneExtremes;

/// Buffers of the fast path, reused from case to case.
#[derive(Debug, Default)]
pub struct FastWorkspace {
    zeta: Vec<Lane>,
    w0: Vec<f64>,
    w1: Vec<f64>,
    y: Vec<Lane>,
    record: Record,
    /// Merged windows `(first, last)`, and each axle's own.
    windows: Vec<(usize, usize)>,
    own: Vec<(usize, usize)>,
    track: LaneExtremes,
    supports: Vec<(f64, f64)>,
    /// The axles on the bump in the window being stepped, and their input columns.
    active: Vec<usize>,
    columns: Vec<usize>,
    /// The window's inputs in those columns, a row per sample, and the columns' lanes of
    /// `S·Γ0`, `S·Γ1` and `Dy`.
    inputs: Vec<f64>,
    kept0: Vec<Lane>,
    kept1: Vec<Lane>,
    kept_d: Vec<Lane>,
    scan: ScanBuffers,
    terms: Vec<Term>,
    /// Steps every window sample by sample, for the test that the fixed-lane loop gives the
    /// same bits.
    #[cfg(test)]
    by_sample: bool,
}

/// One crossing for the fast path, with the plant's modal form.
#[derive(Clone, Copy)]
pub(super) struct Job<'a> {
    pub c: Traversal<'a>,
    pub form: &'a ModalForm,
}

/// Simulates one crossing as plain stepping does, evaluating only the samples that can change a
/// reported number. The caller checks that the path applies.
///
/// On an x86-64 processor with AVX2 the path runs as code compiled for it (the lanes of four
/// become single vector operations); elsewhere as code for the baseline target. Both do the same
/// floating-point operations in the same order, so they give the same bits.
pub(super) fn run(job: Job<'_>, ws: &mut FastWorkspace) -> Measured {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has the one feature `run_avx2` is compiled for.
            return unsafe { run_avx2(job, ws) };
        }
    }
    run_any(job, ws)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn run_avx2(job: Job<'_>, ws: &mut FastWorkspace) -> Measured {
    run_any(job, ws)
}

// Everything the path calls in its loops is inlined into it, so that it is compiled for the
// caller's target features.
#[inline(always)]
fn run_any(job: Job<'_>, ws: &mut FastWorkspace) -> Measured {
    let c = job.c;
    let timing = Timing::new(c.plant, c.paths, c.speed);
    windows::plan(job, &timing, ws);
    windows::step(job, &timing, ws);
    let tyre_rows = c.plant.outputs.tyre_rows();
    let mut ext = Extremes::new(c.plant.n_outputs());
    ws.track.copy_to(&mut ext);
    for s in 0..ws.record.segments.len() {
        scan(
            job.form,
            &mut ws.record,
            s,
            &mut ext,
            &tyre_rows,
            &mut ws.scan,
        );
    }
    let (settle, k_end, stretch) = free_phase(job, &timing, ws, &mut ext, &tyre_rows);
    let mut readings = ws
        .record
        .measure(c, &timing, Some(job.form), &ext, settle, k_end);
    readings.base = timing.k_forced;
    let free = &ws.record.stretches[stretch];
    readings.envelope = envelope_times(&readings.peaks, c.settings.epsilon, |r, out| {
        job.form.terms(r, free, out);
    });
    (timing, readings)
}

/// The free phase after the last forced sample: the horizon from the envelope there, exactly as
/// plain stepping sets it, recorded as the last free segment and scanned. Returns each output's
/// settling decision, the last sample and the free segment's stretch.
#[inline(always)]
fn free_phase(
    job: Job<'_>,
    timing: &Timing,
    ws: &mut FastWorkspace,
    ext: &mut Extremes,
    tyre_rows: &[usize],
) -> (
    Vec<Result<f64, super::decay_bound::Unsettled>>,
    usize,
    usize,
) {
    let (c, form) = (job.c, job.form);
    let stretch = ws.record.push_stretch(form, ws.zeta.as_flattened());
    let mut settle = Vec::with_capacity(ext.peak.len());
    for r in 0..ext.peak.len() {
        form.terms(r, &ws.record.stretches[stretch], &mut ws.terms);
        let threshold = c.settle_threshold(r, ext.peak[r]);
        settle.push(DecayBound(&ws.terms).settle(threshold, c.settings.max_horizon));
    }
    let k_end = timing.k_forced + c.free_samples(timing, &settle);
    ws.record.segments.push(Segment::Free(Free {
        first: timing.k_forced + 1,
        last: k_end,
        stretch,
    }));
    let last = ws.record.segments.len() - 1;
    scan(form, &mut ws.record, last, ext, tyre_rows, &mut ws.scan);
    (settle, k_end, stretch)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::samples::{sx3255dr434c, type_b};
    use crate::sim::traversal::assemble;
    use crate::sim::{Plant, Settings};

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
                c: Traversal {
                    plant: &plant,
                    paths: &paths,
                    speed: kmh / 3.6,
                    settings: &settings,
                },
                form,
            };
            let result = |(timing, readings)| assemble(job.c, &timing, readings);
            let base = result(run_any(job, &mut ws));
            #[cfg(target_arch = "x86_64")]
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the processor has AVX2.
                let vector = result(unsafe { run_avx2(job, &mut ws) });
                assert_eq!(vector, base, "{kmh} km/h");
            }
            assert_eq!(result(run(job, &mut ws)), base);
        }
    }

    /// The windows stepped with the lane counts fixed at compile time and sample by sample:
    /// the same bits, for the 6x4 and the tractor-semitrailer, under point and envelope
    /// contact.
    #[test]
    fn fixed_lane_windows_are_the_sample_by_sample_windows_bit_for_bit() {
        use crate::road::{Contact, Profile, RoadPath};
        use crate::samples::tractor_semitrailer;
        let arc = Profile::Arc {
            height: 0.05,
            width: 0.38,
        };
        for vehicle in [sx3255dr434c().with_payload(12_500.0), tractor_semitrailer()] {
            let plant = Plant::new(vehicle, 1e-3).unwrap();
            let form = plant.modal.as_ref().expect("an accurate modal form");
            let enveloped: Vec<RoadPath> = plant
                .vehicle
                .axles
                .iter()
                .map(|a| {
                    let cam = a.cam.expect("the preset's tyres have cams");
                    RoadPath::new(arc.clone(), Contact::Envelope { cam }).unwrap()
                })
                .collect();
            let point = vec![type_b(); plant.vehicle.n_axles()];
            let settings = Settings::default();
            let mut ws = FastWorkspace::default();
            for paths in [&point, &enveloped] {
                for kmh in [1.8, 7.0, 15.0] {
                    let job = Job {
                        c: Traversal {
                            plant: &plant,
                            paths,
                            speed: kmh / 3.6,
                            settings: &settings,
                        },
                        form,
                    };
                    let result = |(timing, readings)| assemble(job.c, &timing, readings);
                    ws.by_sample = false;
                    let fixed = result(run(job, &mut ws));
                    let ys = ws.record.ys.clone();
                    ws.by_sample = true;
                    let by_sample = result(run(job, &mut ws));
                    assert_eq!(ws.record.ys, ys, "{kmh} km/h");
                    assert_eq!(fixed, by_sample, "{kmh} km/h");
                }
            }
        }
    }
}
