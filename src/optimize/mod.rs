//! Decisions from the model: bump design optimisation, sensitivity of the results to every
//! parameter, and calibration of vehicle parameters to measurements.

pub mod calibrate;
