//! The vehicle: a pitch-plane (1/2) truck model assembled from elements.
//!
//! A rigid sprung body (bounce `z_b`, pitch `theta`) rides on any number of axles through plain
//! suspensions or walking (balance) beams; each axle is an unsprung mass on a tyre spring and
//! damper. [`Vehicle`] holds the elements as written in a vehicle file, [`Vehicle::with_payload`]
//! applies a load state, and [`assembly`] builds `M`, `C`, `K`, the state-space pair `(A, B)` and
//! the output maps. [`statics`] gives the static axle loads and the load transfer under a steady
//! longitudinal acceleration; [`modes()`] the natural frequencies and damping ratios.
//!
//! References: the seed study (JIFS 2018, doi 10.3233/JIFS-169402), its 5-DOF model and
//! eqs. 1-8; docs/physics.md section 1.

pub mod assembly;
pub mod comfort;
pub mod modes;
mod parameters;
pub mod statics;
mod vehicle;

pub use assembly::{BodyMap, Matrices, OutputMap, Signal, StateSpace};
pub use modes::{Mode, modes};
pub use parameters::{ParamId, PathError, VehicleParameter};
pub use statics::{StaticLoads, static_loads};
pub use vehicle::{Axle, Body, ModelError, Mount, PayloadBay, Pin, Seat, Suspension, Vehicle};
