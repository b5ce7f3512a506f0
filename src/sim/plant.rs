//! Everything about one vehicle in one load state at one time step that does not depend on the
//! crossing: matrices, state space, outputs, static loads, modes, the free-response bound and the
//! discretisation. Built once and shared read-only by every speed and bump.

use super::bound::ModalBound;
use super::contact::ContactSets;
use super::discretize::Discretized;
use super::kernel::row_major;
use super::modal::ModalForm;
use crate::model::comfort::{SeatRows, append_seat};
use crate::model::{
    Matrices, Mode, ModelError, OutputMap, Signal, StateSpace, StaticLoads, Vehicle, modes,
};

/// A vehicle in a load state, ready to simulate at a fixed `dt`.
#[derive(Debug, Clone)]
pub struct Plant {
    pub vehicle: Vehicle,
    pub matrices: Matrices,
    pub state_space: StateSpace,
    pub outputs: OutputMap,
    pub static_loads: StaticLoads,
    pub modes: Vec<Mode>,
    pub disc: Discretized,
    pub(crate) bound: ModalBound,
    /// The free motion in real modal form, when it reproduces `Φ` accurately enough for the
    /// fast path of [`super::run_case`].
    pub modal: Option<ModalForm>,
    /// `Cy` and `Dy` row-major, for the stepping loop.
    pub(crate) c_rm: Vec<f64>,
    pub(crate) d_rm: Vec<f64>,
    /// The models with some tyres off the road, built as a crossing first needs them.
    pub(crate) contacts: ContactSets,
    /// The largest `|λ|` of the vehicle's own `A`, 1/s: how fast a tyre force can turn between
    /// samples (the comfort filter, which no tyre force sees, is left out).
    pub(crate) omega_max: f64,
    /// The rows of the seat outputs, when the plant carries the ISO 2631-1 filter.
    pub comfort: Option<SeatRows>,
}

impl Plant {
    /// Validates the vehicle, checks that it stands on its tyres (every static axle load
    /// positive, `Vehicle::standing_loads`) and builds its model at time step `dt` (s).
    pub fn new(vehicle: Vehicle, dt: f64) -> Result<Self, ModelError> {
        Self::build(vehicle, dt, false)
    }

    /// As [`Plant::new`], with the driver's seat and the ISO 2631-1 Wk filter appended to the
    /// model (docs/physics.md section 11): two more outputs, the seat's acceleration and its
    /// weighted value, stepped by the same exact exponential on every path. The vehicle needs
    /// a seat.
    pub fn with_comfort(vehicle: Vehicle, dt: f64) -> Result<Self, ModelError> {
        Self::build(vehicle, dt, true)
    }

    fn build(vehicle: Vehicle, dt: f64, comfort: bool) -> Result<Self, ModelError> {
        vehicle.validate()?;
        let lever = if comfort {
            Some(seat_lever(&vehicle)?)
        } else {
            None
        };
        let matrices = Matrices::new(&vehicle);
        let static_loads = vehicle.standing_loads(&matrices)?;
        let mechanical = StateSpace::new(&matrices);
        let outputs = OutputMap::new(&matrices, &mechanical);
        let modes = modes(&mechanical, matrices.n_dof());
        let (lambda, v) = crate::model::modes::eigen(&mechanical);
        let omega_max = lambda.iter().map(|l| l.norm()).fold(0.0, f64::max);
        let (state_space, outputs, comfort, lambda, v) = match lever {
            None => (mechanical, outputs, None, lambda, v),
            Some(lever) => {
                let aug = append_seat(
                    &mechanical.a,
                    &mechanical.b,
                    &outputs.c,
                    &outputs.d,
                    matrices.n_dof(),
                    lever,
                );
                let mut signals = outputs.signals;
                signals.extend([Signal::SeatAcc, Signal::SeatWeighted]);
                let ss = StateSpace { a: aug.a, b: aug.b };
                let (lambda, v) = crate::model::modes::eigen(&ss);
                let out = OutputMap {
                    signals,
                    c: aug.c,
                    d: aug.d,
                };
                (ss, out, Some(aug.rows), lambda, v)
            }
        };
        let bound = ModalBound::new(lambda.clone(), v.as_ref(), outputs.c.as_ref());
        let disc = Discretized::new(state_space.a.as_ref(), state_space.b.as_ref(), dt);
        let modal = ModalForm::new(
            &lambda,
            v.as_ref(),
            outputs.c.as_ref(),
            outputs.d.as_ref(),
            &disc,
        );
        let c_rm = row_major(outputs.c.as_ref());
        let d_rm = row_major(outputs.d.as_ref());
        let contacts = ContactSets::new(&vehicle, &static_loads, dt, lever);
        Ok(Self {
            vehicle,
            matrices,
            state_space,
            outputs,
            static_loads,
            modes,
            disc,
            bound,
            modal,
            c_rm,
            d_rm,
            contacts,
            omega_max,
            comfort,
        })
    }

    /// Names of the output signals a vehicle's plant gives, in output order, without building
    /// the plant.
    pub fn signal_names(v: &Vehicle) -> Vec<String> {
        OutputMap::signals(v.bodies.len(), v.n_axles(), v.suspensions.len())
            .iter()
            .map(Signal::name)
            .collect()
    }

    /// Number of output signals.
    pub fn n_outputs(&self) -> usize {
        self.outputs.signals.len()
    }
}

/// The seat's lever about the root body's centre of gravity, `a - x_s`, m (the seat is on the
/// root body: a rigid truck's cab, a tractor's); an error naming
/// `seat.x` when the vehicle has no seat.
fn seat_lever(v: &Vehicle) -> Result<f64, ModelError> {
    let seat = v.seat.ok_or_else(|| ModelError::Invalid {
        key: crate::keypath::KeyPath::root().key("seat").key("x"),
        reason: format!(
            "ride comfort needs the driver's seat: add `[seat] x = ...` (m behind the front \
             axle) to the file of vehicle `{}`",
            v.name
        ),
    })?;
    Ok(v.root().cog_x - seat.x)
}
