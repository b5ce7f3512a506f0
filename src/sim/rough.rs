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
//! The road is faded in over the first third of the approach, its heights scaled by a raised
//! cosine and linearly interpolated between them as the road is, so that starting at rest on a
//! road that is not level sets off no transient: what reaches the bump and the scale is the
//! road's steady response. (A tyre's road is the profile under it, and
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
    /// `profile` faded in over the first third of the approach: each height times a raised
    /// cosine of its position, rising from 0 at the approach's start to 1 a third of the way
    /// in. Between its nodes the faded road is their linear interpolant, as the road itself is,
    /// so that its slope is the interpolant's; beyond the fade it is the profile, bit for bit.
    fn faded(&self, profile: &RoughProfile) -> RoughProfile {
        let start = -self.approach;
        let fade = self.approach / 3.0;
        let ramp = |s: f64| {
            if fade <= 0.0 || s >= start + fade {
                1.0
            } else if s <= start {
                0.0
            } else {
                0.5 * (1.0 - (std::f64::consts::PI * (s - start) / fade).cos())
            }
        };
        let heights = (profile.heights.iter().enumerate())
            .map(|(j, &h)| h * ramp(profile.x0 + j as f64 * profile.dx))
            .collect();
        RoughProfile {
            heights,
            ..profile.clone()
        }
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
        let both = b.len().min(f.len());
        for (v, b) in f[..both].iter_mut().zip(b) {
            *v += b;
        }
        for v in &mut f[both..] {
            *v += wi;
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
    /// Each distinct road, faded in and with its slopes, and the one under each axle.
    roads: Vec<Sloped>,
    of: Vec<usize>,
}

impl<'a> RoadInput<'a> {
    /// The input of `road` at the samples of `timing`. Each distinct road is faded in and has
    /// its slopes worked out once: it is read some ten times a sample spacing's worth of road,
    /// at every step under every axle.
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
            roads: (distinct.iter())
                .map(|r| road.faded(r).with_slopes())
                .collect(),
            of,
        }
    }

    /// The inputs at samples `k0..k0 + len` into `block`, input `c` of sample `k0 + j` at
    /// `block[c·BLOCK + j]`: the same values as [`Self::at`], bit for bit.
    #[inline(always)]
    fn fill(&self, k0: i64, len: usize, block: &mut [f64]) {
        let na = self.axle_x.len();
        // `v·t` of each sample, once for every axle. `k0 + j` as a float is `k0` plus `j` as
        // floats, exactly (both are integers far below 2^53), and so it runs four lanes at a
        // time.
        let (mut vt, mut s) = ([0.0; BLOCK], [0.0; BLOCK]);
        let k0 = k0 as f64;
        for (vt, j) in vt[..len].iter_mut().zip(&OFFSETS) {
            *vt = self.speed * (self.t_start + (k0 + j) * self.dt);
        }
        let (heights, slopes) = block.split_at_mut(na * BLOCK);
        for (i, (x, &r)) in self.axle_x.iter().zip(&self.of).enumerate() {
            for (s, vt) in s[..len].iter_mut().zip(&vt) {
                *s = vt - x;
            }
            let slopes = &mut slopes[i * BLOCK..i * BLOCK + len];
            let heights = &mut heights[i * BLOCK..i * BLOCK + len];
            self.roads[r].eval_rising(&s[..len], heights, slopes);
            for d in slopes {
                *d *= self.speed;
            }
        }
    }

    /// The input at sample `k` into `w`.
    #[inline(always)]
    fn at(&self, k: i64, w: &mut [f64]) {
        let na = self.axle_x.len();
        let t = self.t_start + k as f64 * self.dt;
        for (i, (x, &r)) in self.axle_x.iter().zip(&self.of).enumerate() {
            let s = self.speed * t - x;
            let (h, dh) = self.roads[r].eval(s);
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
    let s = Steps {
        form,
        held,
        first,
        samples,
        input,
    };
    // The state and the outputs held in registers, for the lane counts of two to six axles.
    // The state and the outputs held in registers, in the fewest lanes of those compiled that
    // hold them (the lanes beyond stay zero).
    match (form.n_pad / 4, held.g.nb) {
        (1, 1) => s.fixed::<1, 1>(force),
        (2, 1) => s.fixed::<2, 1>(force),
        (3, 1) => s.fixed::<3, 1>(force),
        (4, 1) => s.fixed::<4, 1>(force),
        (..=4, ..=2) => s.fixed::<4, 2>(force),
        (..=6, ..=2) => s.fixed::<6, 2>(force),
        (..=8, ..=4) => s.fixed::<8, 4>(force),
        _ => s.any(force),
    }
}

/// The road alone's stepping in modal form (see [`held_steps`]).
struct Steps<'a> {
    form: &'a ModalForm,
    held: &'a Held,
    first: i64,
    samples: usize,
    input: &'a RoadInput<'a>,
}

impl Steps<'_> {
    /// `ξ_first = -S·Γ1·w_first` (rest), with `w_first` into `w`.
    #[inline(always)]
    fn at_rest(&self, w: &mut [f64], xi: &mut [[f64; 4]]) {
        self.input.at(self.first, w);
        let mut bw = vec![[0.0; 4]; xi.len()];
        self.held.later.mul(w, &mut bw);
        for (x, b) in xi.iter_mut().zip(&bw) {
            for l in 0..4 {
                x[l] = 0.0 - b[l];
            }
        }
    }

    /// Each block of samples from the first, `(k0, len)`: samples `k0..k0 + len`, whose
    /// inputs are worked out together. No block holds samples on both sides of 0, so that a
    /// block either only steps (the approach) or also records.
    fn blocks(&self) -> impl Iterator<Item = (i64, usize)> + use<> {
        let (first, samples) = (self.first, self.samples as i64);
        let split = |from: i64, to: i64| {
            (from..to)
                .step_by(BLOCK)
                .map(move |k0| (k0, (to - k0).min(BLOCK as i64) as usize))
        };
        split(first, 0.min(samples)).chain(split(0.max(first), samples))
    }

    /// With `NB` lanes of state and `NY` of outputs, all on the stack.
    #[inline(always)]
    fn fixed<const NB: usize, const NY: usize>(&self, force: &mut [Vec<f64>]) {
        let (held, nw) = (self.held, self.held.input.cols());
        let (turn_c, turn_s) = self.form.forward_turn();
        let mut turn = ([[0.0; 4]; NB], [[0.0; 4]; NB]);
        turn.0[..turn_c.len()].copy_from_slice(turn_c);
        turn.1[..turn_s.len()].copy_from_slice(turn_s);
        let (mut xi, mut bw) = ([[0.0; 4]; NB], [[0.0; 4]; NB]);
        let (mut yg, mut ye) = ([[0.0; 4]; NY], [[0.0; 4]; NY]);
        let mut w = vec![0.0; nw];
        self.at_rest(&mut w, &mut xi);
        let mut block = vec![0.0; nw * BLOCK];
        let mut out = vec![[0.0; BLOCK]; force.len()];
        for (k0, len) in self.blocks() {
            // The inputs of samples k0 + 1 ..= k0 + len: each step needs the next sample's.
            self.input.fill(k0 + 1, len, &mut block);
            if k0 < 0 {
                for j in 0..len {
                    held.input.mul(&w, &mut bw);
                    turn_and_add(&mut xi, &bw, &turn);
                    next_input(&mut w, &block, j);
                }
                continue;
            }
            for j in 0..len {
                // The input's product does not wait on the state: only the turn and one sum do.
                held.input.mul(&w, &mut bw);
                held.g.mul(xi.as_flattened(), &mut yg);
                held.e.mul(&w, &mut ye);
                for ((o, g), e) in out.iter_mut().zip(yg.as_flattened()).zip(ye.as_flattened()) {
                    o[j] = g + e;
                }
                turn_and_add(&mut xi, &bw, &turn);
                next_input(&mut w, &block, j);
            }
            for (f, o) in force.iter_mut().zip(&out) {
                f.extend_from_slice(&o[..len]);
            }
        }
    }

    /// Any number of lanes.
    fn any(&self, force: &mut [Vec<f64>]) {
        let (form, held, nw) = (self.form, self.held, self.held.input.cols());
        let lanes = form.n_pad / 4;
        let (mut xi, mut bw) = (vec![[0.0; 4]; lanes], vec![[0.0; 4]; lanes]);
        let (mut yg, mut ye) = (vec![[0.0; 4]; held.g.nb], vec![[0.0; 4]; held.g.nb]);
        let mut w = vec![0.0; nw];
        self.at_rest(&mut w, &mut xi);
        let mut block = vec![0.0; nw * BLOCK];
        for (k0, len) in self.blocks() {
            self.input.fill(k0 + 1, len, &mut block);
            for j in 0..len {
                held.input.mul(&w, &mut bw);
                if k0 + j as i64 >= 0 {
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
                next_input(&mut w, &block, j);
            }
        }
    }
}

/// `ξ ← R(1)·ξ + b`, the turn's lanes `(c, s)` as [`ModalForm::step`] applies them.
#[inline(always)]
fn turn_and_add<const NB: usize>(
    xi: &mut [[f64; 4]; NB],
    b: &[[f64; 4]; NB],
    (c, s): &([[f64; 4]; NB], [[f64; 4]; NB]),
) {
    for i in 0..NB {
        let (z, c, s, b) = (xi[i], c[i], s[i], b[i]);
        xi[i] = [
            (c[0] * z[0] + s[0] * z[1]) + b[0],
            (c[1] * z[1] + s[1] * z[0]) + b[1],
            (c[2] * z[2] + s[2] * z[3]) + b[2],
            (c[3] * z[3] + s[3] * z[2]) + b[3],
        ];
    }
}

/// The inputs of sample `j` of `block` into `w`.
#[inline(always)]
fn next_input(w: &mut [f64], block: &[f64], j: usize) {
    for (c, v) in w.iter_mut().enumerate() {
        *v = block[c * BLOCK + j];
    }
}

/// Samples whose road inputs [`held_steps`] works out together.
const BLOCK: usize = 256;

/// `0, 1, ..., BLOCK - 1` as floats.
const OFFSETS: [f64; BLOCK] = {
    let mut o = [0.0; BLOCK];
    let mut j = 0;
    while j < BLOCK {
        o[j] = j as f64;
        j += 1;
    }
    o
};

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

    /// The stepping in the fewest lanes, in padded lanes and in lanes on the heap gives the
    /// same tyre forces, bit for bit.
    #[test]
    fn every_lane_layout_gives_the_same_bits() {
        let plant = Plant::new(sx3255dr434c().with_payload(12_500.0), 1e-3).unwrap();
        let form = plant.modal.as_ref().expect("a modal form");
        let paths = vec![type_b(); 3];
        let speed = 4.0 / 3.6;
        let timing = Timing::new(&plant, &paths, speed);
        let profile = RoughRoad::class("B")
            .unwrap()
            .realise(1, 2, -40.0, 70.0, DEFAULT_DX);
        let road = RoughCase {
            roads: vec![&profile; 3],
            approach: 30.0,
        };
        let rows: Vec<usize> = (0..3)
            .map(|i| plant.outputs.row(Signal::TyreForce(i)).unwrap())
            .collect();
        let held = form.held(&plant.d_rm, &rows);
        let input = RoadInput::new(&timing, speed, &road);
        let steps = Steps {
            form,
            held: &held,
            first: -(lead(&timing, speed, &road) as i64),
            samples: 5_000,
            input: &input,
        };
        assert_eq!((form.n_pad / 4, held.g.nb), (3, 1), "the 6x4's lanes");
        let run = |f: &dyn Fn(&mut [Vec<f64>])| {
            let mut force = vec![Vec::new(); 3];
            f(&mut force);
            force
        };
        let fewest = run(&|f| steps.fixed::<3, 1>(f));
        assert_eq!(fewest[0].len(), 5_000);
        assert!(
            fewest[0].iter().any(|v| v.abs() > 1.0),
            "the road moves the tyre"
        );
        assert_eq!(fewest, run(&|f| steps.fixed::<8, 4>(f)));
        assert_eq!(fewest, run(&|f| steps.any(f)));
    }
}
