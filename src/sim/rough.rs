//! A crossing on a rough road (docs/physics.md section 14).
//!
//! On an ISO 8608 road the response never decays, so the decay time, the distance and the peaks
//! are those of the bump's own contribution: the response to road and bump minus the response
//! to the same road alone. Under linear tyres that difference is exactly the response to the
//! difference of the inputs (superposition), which is what [`run_case`] gives of the bump's own
//! paths: under point contact the bump itself (so the decay is the flat road's), under envelope
//! or rolling contact the effective road over road and bump less the effective road over the
//! road alone, zero wherever the cam does not reach the bump. The weighing errors of section 9
//! use the whole response: the bump's tyre forces plus the road's, the latter stepped on their
//! own from rest with the front axle at the start of the approach to the moment the last axle
//! leaves the platform at the end of the distance search.
//!
//! Under unilateral tyres a tyre that leaves the road makes road and bump interact, so the
//! crossing is run twice under the unilateral law over the same record, on the road alone and
//! on road and bump, and the bump's own response is their difference
//! (`unilateral::run_on_road`); the weighing and the tyre forces are those of the run on road
//! and bump.
//!
//! The road is faded in over the first third of the approach with a raised-cosine ramp, so that
//! starting at rest on a road that is not level sets off no transient: what reaches the bump
//! and the scale is the road's steady response. (A tyre's road is the profile under it, and
//! every axle meets the same road later by its own distance behind the front axle; under
//! envelope contact each tyre follows its own cam's effective road.)
//!
//! References: docs/physics.md sections 9 and 14; ISO 8608:2016.

use super::case::{Workspace, run_case, run_case_keeping_forces};
use super::discretize::dot;
use super::modal::{Held, ModalForm};
use super::plant::Plant;
use super::traversal::{CaseResult, Timing, Traversal, assemble, weigh_case};
use super::unilateral;
use super::{Settings, TyreLaw};
use crate::model::Signal;
use crate::road::RoadPath;
use crate::road::iso8608::{RoughProfile, Sloped};

/// The rough road of one case as each axle's tyre follows it: the profile (under point
/// contact) or its effective road (under envelope contact) over the bump's coordinate `s` (m
/// from the bump's leading edge), one per axle, and the length of road before the bump, m.
#[derive(Debug, Clone)]
pub struct RoughCase<'a> {
    pub roads: Vec<&'a RoughProfile>,
    pub approach: f64,
}

impl RoughCase<'_> {
    /// A road's height and slope `(h, dh)` at `s`, faded in over the first third of the
    /// approach.
    #[inline(always)]
    fn faded(&self, s: f64, (h, dh): (f64, f64)) -> (f64, f64) {
        let start = -self.approach;
        let fade = self.approach / 3.0;
        if fade <= 0.0 || s >= start + fade {
            return (h, dh);
        }
        if s <= start {
            return (0.0, 0.0);
        }
        let a = std::f64::consts::PI * (s - start) / fade;
        let (ramp, dramp) = (
            0.5 * (1.0 - a.cos()),
            0.5 * a.sin() * std::f64::consts::PI / fade,
        );
        (h * ramp, dh * ramp + h * dramp)
    }
}

/// Simulates one crossing of `paths` (the bump's own part of each axle's road: the bump under
/// point contact, the difference of the effective roads with and without it under envelope or
/// rolling contact) at `speed` (m/s) on the rough road `road`. Decay times, distance and peaks
/// are the bump's own; the weighing is of the whole tyre force. Under linear tyres the bump's
/// own response is run alone and the road's added (exact superposition); under unilateral ones
/// the crossing is run twice, on the road alone and on road and bump, and the bump's own
/// response is their difference (docs/physics.md section 14).
pub fn run_case_on_road(
    plant: &Plant,
    paths: &[RoadPath],
    speed: f64,
    settings: &Settings,
    ws: &mut Workspace,
    road: &RoughCase<'_>,
) -> CaseResult {
    let timing = Timing::new(plant, paths, speed);
    let c = Traversal {
        plant,
        paths,
        speed,
        settings,
    };
    let samples = match settings.scale.as_ref() {
        Some(scale) => {
            let x_last = timing.axle_x.iter().copied().fold(0.0, f64::max);
            let t_end = (scale.d_max + scale.platform + x_last) / speed;
            ((t_end - timing.t_start) / timing.dt).ceil().max(1.0) as usize + 1
        }
        None => timing.k_forced + 1,
    };
    if settings.tyre == TyreLaw::Unilateral {
        let input = RoadInput::new(&timing, speed, road);
        let lead = lead(&timing, speed, road);
        let (readings, forces) = unilateral::run_on_road(
            c,
            &timing,
            plant.modal.as_ref(),
            ws.unilateral(),
            &|k, w| input.at(k, w),
            lead,
            samples - 1,
        );
        let mut r = assemble(c, &timing, readings);
        if let Some(scale) = settings.scale.as_ref() {
            r.weighing = Some(weigh_case(c, &timing, &forces, scale, &r.signals));
        }
        return r;
    }
    let Some(scale) = settings.scale.as_ref() else {
        return run_case(plant, paths, speed, settings, ws);
    };
    let (mut r, bump) = run_case_keeping_forces(plant, paths, speed, settings, ws);
    let bump = bump.expect("a case with a scale samples its tyre forces");
    let mut force = road_forces(plant, speed, &timing, samples, road);
    let w = &plant.static_loads.tyre_force;
    // The bump's forces (static load included) end with its record; beyond, only the static
    // load is left of them.
    for ((f, b), wi) in force.iter_mut().zip(&bump).zip(w) {
        for (k, v) in f.iter_mut().enumerate() {
            *v += b.get(k).copied().unwrap_or(*wi);
        }
    }
    r.weighing = Some(weigh_case(c, &timing, &force, scale, &r.signals));
    r
}

/// Samples before the crossing's first (sample 0) at which the road starts: the first has the
/// front axle a step before the road's start, and so every axle on the faded-out level road,
/// at rest. (Starting earlier changes nothing: at rest under no input the state stays zero.)
fn lead(timing: &Timing, speed: f64, road: &RoughCase<'_>) -> usize {
    ((road.approach / speed + timing.t_start) / timing.dt)
        .ceil()
        .max(0.0) as usize
        + 1
}

/// The dynamic tyre force of every axle from the road alone, `force[i][k]` at the crossing's
/// sample times `t_start + k·dt`, `k < samples`: stepped from rest with the front axle at the
/// start of the approach.
fn road_forces(
    plant: &Plant,
    speed: f64,
    timing: &Timing,
    samples: usize,
    road: &RoughCase<'_>,
) -> Vec<Vec<f64>> {
    let (na, n) = (plant.vehicle.n_axles(), plant.disc.n_states());
    let lead = lead(timing, speed, road);
    let rows: Vec<usize> = (0..na)
        .map(|i| {
            plant
                .outputs
                .row(Signal::TyreForce(i))
                .expect("tyre force rows")
        })
        .collect();
    let input = RoadInput::new(timing, speed, road);
    let first = -(lead as i64);
    let mut force = vec![Vec::with_capacity(samples); na];
    match &plant.modal {
        Some(form) => held_steps(
            form,
            &form.held(&plant.d_rm, &rows),
            first,
            samples,
            &input,
            &mut force,
        ),
        None => {
            let (mut x, mut next) = (vec![0.0; n], vec![0.0; n]);
            let (mut w0, mut w1) = (vec![0.0; 2 * na], vec![0.0; 2 * na]);
            input.at(first, &mut w0);
            for k in first..samples as i64 {
                if k >= 0 {
                    for (f, &row) in force.iter_mut().zip(&rows) {
                        f.push(output(plant, row, &x, &w0));
                    }
                }
                input.at(k + 1, &mut w1);
                plant.disc.step(&x, &w0, &w1, &mut next);
                std::mem::swap(&mut x, &mut next);
                std::mem::swap(&mut w0, &mut w1);
            }
        }
    }
    force
}

/// The rough road's input `w = [u; u̇]` under every axle at a sample.
struct RoadInput<'a> {
    t_start: f64,
    dt: f64,
    speed: f64,
    axle_x: &'a [f64],
    road: &'a RoughCase<'a>,
    /// Each distinct road with its slopes, and the one under each axle.
    roads: Vec<Sloped<'a>>,
    of: Vec<usize>,
}

impl<'a> RoadInput<'a> {
    /// The input of `road` at the samples of `timing`. Each distinct road has its slopes worked
    /// out once: it is read some ten times a sample spacing's worth of road, at every step under
    /// every axle.
    fn new(timing: &'a Timing, speed: f64, road: &'a RoughCase<'a>) -> Self {
        let mut distinct: Vec<&RoughProfile> = Vec::new();
        let of = road
            .roads
            .iter()
            .map(|r| {
                distinct
                    .iter()
                    .position(|p| std::ptr::eq(*p, *r))
                    .unwrap_or_else(|| {
                        distinct.push(r);
                        distinct.len() - 1
                    })
            })
            .collect();
        RoadInput {
            t_start: timing.t_start,
            dt: timing.dt,
            speed,
            axle_x: &timing.axle_x,
            road,
            roads: distinct.iter().map(|r| r.with_slopes()).collect(),
            of,
        }
    }

    /// The input at sample `k` into `w`.
    #[inline(always)]
    fn at(&self, k: i64, w: &mut [f64]) {
        let na = self.axle_x.len();
        let t = self.t_start + k as f64 * self.dt;
        for (i, (x, &r)) in self.axle_x.iter().zip(&self.of).enumerate() {
            let s = self.speed * t - x;
            let (h, dh) = self.road.faded(s, self.roads[r].eval(s));
            w[i] = h;
            w[na + i] = self.speed * dh;
        }
    }
}

/// Steps samples `first..samples` in modal form under `input`, pushing the wanted outputs of
/// every sample `k >= 0` onto `force`. On an x86-64 processor with AVX2 the loop runs as code
/// compiled for it.
fn held_steps(
    form: &ModalForm,
    held: &Held,
    first: i64,
    samples: usize,
    input: &RoadInput<'_>,
    force: &mut [Vec<f64>],
) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has the one feature `held_steps_avx2` is compiled for.
            return unsafe { held_steps_avx2(form, held, first, samples, input, force) };
        }
    }
    held_steps_any(form, held, first, samples, input, force)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn held_steps_avx2(
    form: &ModalForm,
    held: &Held,
    first: i64,
    samples: usize,
    input: &RoadInput<'_>,
    force: &mut [Vec<f64>],
) {
    held_steps_any(form, held, first, samples, input, force)
}

#[inline(always)]
fn held_steps_any(
    form: &ModalForm,
    held: &Held,
    first: i64,
    samples: usize,
    input: &RoadInput<'_>,
    force: &mut [Vec<f64>],
) {
    let nw = held.input.cols();
    let lanes = form.n_pad / 4;
    let (mut xi, mut bw) = (vec![[0.0; 4]; lanes], vec![[0.0; 4]; lanes]);
    let (mut yg, mut ye) = (vec![[0.0; 4]; held.g.nb], vec![[0.0; 4]; held.g.nb]);
    let mut w = vec![0.0; nw];
    input.at(first, &mut w);
    // ξ = ζ - S·Γ1·w, at rest.
    held.later.mul(&w, &mut bw);
    for (x, b) in xi.iter_mut().zip(&bw) {
        for l in 0..4 {
            x[l] -= b[l];
        }
    }
    for k in first..samples as i64 {
        // The input's product does not wait on the state: only the turn and one sum do.
        held.input.mul(&w, &mut bw);
        if k >= 0 {
            held.g.mul(xi.as_flattened(), &mut yg);
            held.e.mul(&w, &mut ye);
            for ((f, g), e) in force
                .iter_mut()
                .zip(yg.as_flattened())
                .zip(ye.as_flattened())
            {
                f.push(g + e);
            }
        }
        form.step(xi.as_flattened_mut());
        for (x, b) in xi.iter_mut().zip(&bw) {
            for l in 0..4 {
                x[l] += b[l];
            }
        }
        input.at(k + 1, &mut w);
    }
}

/// Output `row` of state `x` under input `w`: `C_row·x + D_row·w`, from the plant's row-major
/// output matrices as plain stepping evaluates them.
fn output(plant: &Plant, row: usize, x: &[f64], w: &[f64]) -> f64 {
    let (nx, nw) = (x.len(), w.len());
    dot(&plant.c_rm[row * nx..(row + 1) * nx], x) + dot(&plant.d_rm[row * nw..(row + 1) * nw], w)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::road::iso8608::{DEFAULT_DX, RoughRoad};
    use crate::samples::{sx3255dr434c, type_b};

    /// The road's tyre forces stepped in modal form with the later input folded into the state
    /// are those of the dense first-order hold, `x ← Φ·x + Γ0·w_k + Γ1·w_{k+1}`, to round-off,
    /// over a class C road (a rougher one than the shipped studies cross).
    #[test]
    fn modal_road_forces_are_the_dense_holds() {
        let plant = Plant::new(sx3255dr434c().with_payload(12_500.0), 1e-3).unwrap();
        assert!(plant.modal.is_some());
        let mut dense = plant.clone();
        dense.modal = None;
        let paths = vec![type_b(); 3];
        let speed = 5.0 / 3.6;
        let timing = Timing::new(&plant, &paths, speed);
        let profile = RoughRoad::class("C")
            .unwrap()
            .realise(3, 0, -40.0, 70.0, DEFAULT_DX);
        let road = RoughCase {
            roads: vec![&profile; 3],
            approach: 30.0,
        };
        let samples = 20_000;
        let modal = road_forces(&plant, speed, &timing, samples, &road);
        let reference = road_forces(&dense, speed, &timing, samples, &road);
        for (i, (m, r)) in modal.iter().zip(&reference).enumerate() {
            assert_eq!(m.len(), samples);
            let scale = r.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            assert!(
                scale > 100.0,
                "axle {i}: the road moves the tyre ({scale} N)"
            );
            let worst = m
                .iter()
                .zip(r)
                .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
            assert!(worst <= 1e-9 * scale, "axle {i}: {worst} N of {scale} N");
        }
    }
}
