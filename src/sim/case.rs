//! One crossing, by the fastest path that applies to the plant: the fast modal path where the
//! plant's real modal form is accurate, plain stepping otherwise. Both give the same results to
//! round-off (tests/fast.rs holds them to 1e-9). Under the unilateral tyre law a crossing whose
//! linear solution could bring a tyre force to zero is stepped again by the unilateral path,
//! which lets the tyre leave the road (its free phase in modal form where the plant has one).
//!
//! References: docs/physics.md sections 3 and 6.

use super::fast::{self, FastWorkspace, Job};
use super::plant::Plant;
use super::stepped::{self, SteppedWorkspace};
use super::traversal::{CaseResult, Measured, Readings, Settings, Traversal, TyreLaw, assemble};
use super::unilateral::{self, UnilateralWorkspace};
use crate::road::RoadPath;

/// Reusable buffers, so that a sweep allocates once per thread, not once per case.
#[derive(Debug, Default)]
pub struct Workspace {
    fast: FastWorkspace,
    stepped: SteppedWorkspace,
    unilateral: UnilateralWorkspace,
}

impl Workspace {
    /// The unilateral path's buffers.
    pub(super) fn unilateral(&mut self) -> &mut UnilateralWorkspace {
        &mut self.unilateral
    }
}

/// Under the unilateral tyre law, the linear solution stands while every tyre's sampled force
/// stays above this many times the largest dip a force can make between two samples,
/// `dt²/8·|λ|²_max·(W_i + max|F_i - W_i|)` (within a step the hold's input is linear, so the
/// force's curvature is that of the free modes). Below it the case is stepped by the unilateral
/// path, which looks inside every step.
const DIP_SAFETY: f64 = 4.0;

/// Simulates one crossing at `speed` (m/s, > 0); axle i follows `paths[i]` (the same path for
/// every axle under point contact; under rolling contact each axle's own tyre radius).
///
/// Evaluates only the samples that can change a reported number (the fast path) when the
/// plant's modal form is accurate (a weighing search or a kept time series then has its samples
/// produced in modal form); otherwise it steps every sample ([`run_case_stepped`]).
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
    let c = Traversal::new(plant, paths, speed, settings);
    let (timing, readings) = measure(c, ws);
    assemble(c, &timing, readings)
}

/// [`run_case`] without the weighing search: the result (with no weighing) and, when
/// `settings.scale` asks for them, the total tyre forces `force[i][k]` (N, static load
/// included) at the crossing's samples `0..=k_end` that the search would have taken, for a
/// caller that adds more to them before it weighs (the rough road, [`super::rough`]).
pub(super) fn run_case_keeping_forces(
    plant: &Plant,
    paths: &[RoadPath],
    speed: f64,
    settings: &Settings,
    ws: &mut Workspace,
) -> (CaseResult, Option<Vec<Vec<f64>>>) {
    let c = Traversal::new(plant, paths, speed, settings);
    let (timing, mut readings) = measure(c, ws);
    let forces = readings.forces.take();
    (assemble(c, &timing, readings), forces)
}

/// The crossing by the fastest path that applies, as [`run_case`] describes it.
fn measure(c: Traversal<'_>, ws: &mut Workspace) -> Measured {
    let plant = c.plant;
    let linear = match &plant.modal {
        Some(form) => fast::run(Job { c, form }, &mut ws.fast),
        None => stepped::run(c, &mut ws.stepped),
    };
    if c.settings.tyre == TyreLaw::Unilateral && !clear_of_the_road(plant, &linear.1) {
        unilateral::run(c, plant.modal.as_ref(), &mut ws.unilateral)
    } else {
        linear
    }
}

/// Whether every tyre of the linear solution stays so far above zero force, sample after
/// sample, that it cannot touch zero between samples: then no tyre leaves the road and the
/// linear solution is the unilateral one.
fn clear_of_the_road(plant: &Plant, r: &Readings) -> bool {
    let dt = plant.disc.dt;
    let w = &plant.static_loads.tyre_force;
    r.min_tyre_force
        .iter()
        .zip(&r.peak_tyre_force)
        .zip(w)
        .all(|((lo, hi), wi)| {
            let swing = wi + (hi - wi).max(wi - lo);
            let dip = dt * dt / 8.0 * plant.omega_max * plant.omega_max * swing;
            *lo > DIP_SAFETY * dip
        })
}

/// [`run_case`] by plain stepping of every sample from the first input to the proven horizon,
/// whatever the plant: the reference the fast path is tested against.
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
    let c = Traversal::new(plant, paths, speed, settings);
    let linear = stepped::run(c, &mut ws.stepped);
    let (timing, readings) =
        if settings.tyre == TyreLaw::Unilateral && !clear_of_the_road(plant, &linear.1) {
            unilateral::run(c, None, &mut ws.unilateral)
        } else {
            linear
        };
    assemble(c, &timing, readings)
}
