//! Decisions from the model: bump design optimisation, sensitivity of the results to every
//! parameter, and calibration of vehicle parameters to measurements.

pub mod calibrate;
pub mod design;
pub mod outputs;
pub mod sensitivity;
