//! Static axle loads and the load transfer under a steady longitudinal acceleration.
//!
//! Static tyre loads come from static equilibrium with gravity on every mass: solve
//! `K·q = f_g`, `f_g = -g·[m_b, 0, m_1, ..., m_n]`, and read the tyre forces `W_i = -kt_i·z_i`
//! (compression positive). This holds for statically indeterminate vehicles too (two steered
//! front axles, say), where the springs decide the split. For the seed study's 6x4 it reduces to
//! `W_1 = m_b·g·(x_t - a)/x_t + m_1·g`, `W_2 = W_3 = m_b·g·a/(2·x_t) + m_i·g`.
//!
//! A steady longitudinal acceleration `a_x` acts as a pitch moment `m·a_x·h` on the body (all of
//! the vehicle's inertia at its CoG height `h`): on the seed study's truck the front axle loses,
//! and the tandem gains, `m·a_x·h/x_t` (the paper's eqs. 1-8). The weighing errors a driver
//! causes that way, at one acceleration or over a range of them, are [`cheating_errors`] and
//! [`cheating_sweep`].
//!
//! References: the seed study (JIFS 2018, doi 10.3233/JIFS-169402), eqs. 1-8; docs/physics.md
//! section 1.

use faer::Mat;
use faer::linalg::solvers::Solve;

use super::assembly::Matrices;
use super::vehicle::{ModelError, Vehicle};
use crate::G;
use crate::keypath::KeyPath;

/// Static tyre loads of a vehicle (in its load state).
#[derive(Debug, Clone, PartialEq)]
pub struct StaticLoads {
    /// Static tyre force of each axle, N.
    pub tyre_force: Vec<f64>,
    /// Static displacement of each coordinate from the unloaded springs, m or rad.
    pub q: Vec<f64>,
}

impl StaticLoads {
    /// Axle loads in kg (force / g).
    pub fn axle_mass(&self) -> Vec<f64> {
        self.tyre_force.iter().map(|f| f / G).collect()
    }

    /// Sum of the tyre forces, N.
    pub fn total(&self) -> f64 {
        self.tyre_force.iter().sum()
    }
}

/// Tyre forces under a generalised force `f` applied statically: solves `K·q = f`.
fn tyre_forces_under(m: &Matrices, f: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let rhs = Mat::<f64>::from_fn(f.len(), 1, |r, _| f[r]);
    let q = m.stiffness.partial_piv_lu().solve(&rhs);
    let q: Vec<f64> = (0..f.len()).map(|r| q[(r, 0)]).collect();
    let w = (0..m.n_axles())
        .map(|i| -m.tyre_stiffness[i] * q[m.axle_dof(i)])
        .collect();
    (w, q)
}

impl Vehicle {
    /// Whether the vehicle stands on its tyres: `K·q = f_g` has a solution that balances its
    /// weight (to 1e-9 of it), and every axle's static load is positive. A body whose pitch
    /// nothing holds (a semitrailer whose pin and axles are at one `x`) leaves `K` singular; a
    /// body whose weight lies beyond its supports (a fifth wheel behind the drive axle) tips
    /// the vehicle, and some axle would have to pull on the road. The error names the body whose
    /// motion nothing holds, or the axle that would pull.
    pub fn check_statically_stable(&self) -> Result<(), ModelError> {
        self.standing_loads(&Matrices::new(self)).map(|_| ())
    }

    /// Whether the vehicle is one a vehicle file may describe: valid, and standing
    /// ([`Vehicle::check_statically_stable`]) both as it is and laden to its rating, since a
    /// payload whose weight lies beyond the axles that carry it tips the vehicle only when it
    /// is aboard.
    pub fn check_stands(&self) -> Result<(), ModelError> {
        self.validate()?;
        self.check_statically_stable()?;
        let rated = self.payload_bay.rated;
        if rated > self.payload {
            self.with_payload(rated).check_statically_stable()?;
        }
        Ok(())
    }

    /// The static loads of [`static_loads`] from the vehicle's matrices `m`, once
    /// [`Vehicle::check_statically_stable`]'s conditions hold; its error otherwise.
    pub fn standing_loads(&self, m: &Matrices) -> Result<StaticLoads, ModelError> {
        let (w, q) = tyre_forces_under(m, &m.gravity);
        let weight = self.total_mass() * G;
        let total: f64 = w.iter().sum();
        let residual: f64 = (0..q.len())
            .map(|r| {
                let kq: f64 = (0..q.len()).map(|c| m.stiffness[(r, c)] * q[c]).sum();
                (kq - m.gravity[r]).abs()
            })
            .fold(0.0, f64::max);
        let holds = q.iter().all(|x| x.is_finite())
            && (total - weight).abs() <= 1e-9 * weight
            && residual <= 1e-9 * weight;
        if !holds {
            return Err(self.unheld(m));
        }
        match w.iter().position(|f| *f <= 0.0 || f.is_nan()) {
            None => Ok(StaticLoads { tyre_force: w, q }),
            Some(i) => Err(ModelError::OutOfRange {
                key: KeyPath::root().key("axle").index(i),
                value: w[i] / G,
                range: format!(
                    "the static load of axle `{}` must be > 0 kg, and with {} kg of payload \
                     the vehicle tips over its other axles (move the bodies' or the payload's \
                     CoG, or a pin, between the axles that carry them)",
                    self.axles[i].name, self.payload
                ),
            }),
        }
    }

    /// The error of a vehicle whose springs cannot hold its weight: the coordinate the
    /// stiffness matrix's null direction moves most (its eigenvector of the smallest
    /// eigenvalue), and the body or axle it belongs to.
    fn unheld(&self, m: &Matrices) -> ModelError {
        let names = self.dof_names();
        let weakest = m
            .stiffness
            .self_adjoint_eigen(faer::Side::Lower)
            .ok()
            .and_then(|evd| {
                let s = evd.S();
                let n = names.len();
                let j = (0..n).min_by(|&a, &b| s[a].abs().total_cmp(&s[b].abs()))?;
                let u = evd.U();
                (0..n).max_by(|&a, &b| u[(a, j)].abs().total_cmp(&u[(b, j)].abs()))
            })
            .unwrap_or(0);
        let nb = self.bodies.len();
        let (key, what) = if weakest < 1 + nb {
            let k = weakest.saturating_sub(1);
            let body = &self.bodies[k];
            let held_by = match &body.pin {
                Some(pin) => format!(
                    "a body on a pin needs an axle of its own, or a body hung on it, away from \
                     its pin at x = {} m",
                    pin.x
                ),
                None => "the first body needs axles at two different x, or a body hung on \
                         it that stands on axles of its own"
                    .to_string(),
            };
            (
                self.body_key(k),
                format!("body `{}` ({held_by})", body.name),
            )
        } else {
            let i = weakest - 1 - nb;
            (
                KeyPath::root().key("axle").index(i),
                format!("axle `{}`", self.axles[i].name),
            )
        };
        ModelError::Invalid {
            key,
            reason: format!(
                "vehicle `{}` cannot stand: its springs do not hold the motion `{}` of {what}, \
                 so its stiffness matrix is singular",
                self.name, names[weakest]
            ),
        }
    }
}

/// Static axle loads from static equilibrium under gravity.
///
/// ```
/// let v = speedbump::samples::sx3255dr434c();
/// let w = speedbump::model::static_loads(&v);
/// let weight = v.total_mass() * speedbump::G;
/// assert!((w.total() - weight).abs() < 1e-6 * weight);
/// ```
pub fn static_loads(v: &Vehicle) -> StaticLoads {
    let m = Matrices::new(v);
    let (tyre_force, q) = tyre_forces_under(&m, &m.gravity);
    StaticLoads { tyre_force, q }
}

/// Change of each tyre load, N, under a steady longitudinal acceleration `ax` (m/s², positive
/// forwards): the inertial pitch moment `m·ax·h` lifts the front.
///
/// ```
/// // Seed study's 6x4: the front axle loses m·a_x·h/x_t, the tandem gains it.
/// let v = speedbump::samples::sx3255dr434c().with_payload(12_500.0);
/// let dw = speedbump::model::statics::load_transfer(&v, 2.0);
/// let closed = v.total_mass() * 2.0 * v.cog_height() / 5.0;
/// assert!((dw[0] + closed).abs() < 1e-6 * closed);
/// assert!((dw[1] + dw[2] - closed).abs() < 1e-6 * closed);
/// ```
pub fn load_transfer(v: &Vehicle, ax: f64) -> Vec<f64> {
    let m = Matrices::new(v);
    let mut f = vec![0.0; m.n_dof()];
    if v.is_articulated() {
        for (k, moment) in pitch_moments(v, ax).into_iter().enumerate() {
            for (c, fc) in f.iter_mut().enumerate() {
                *fc += m.bodies.l[(2 * k + 1, c)] * moment;
            }
        }
    } else {
        f[1] = v.total_mass() * ax * v.cog_height();
    }
    tyre_forces_under(&m, &f).0
}

/// The inertial pitch moment on each body of an articulated vehicle under `ax`, N·m: its own
/// inertia (with its axles' and, on the carrier, the payload's) at its CoG height, the pull of
/// each pin it tows at that pin's height, less the pull of its own pin (docs/physics.md
/// section 13). A force `F` backwards at height `h` is a moment `F·h` that lifts the front.
fn pitch_moments(v: &Vehicle, ax: f64) -> Vec<f64> {
    let nb = v.bodies.len();
    let bay = &v.payload_bay;
    let (mut mass, mut moment) = (vec![0.0; nb], vec![0.0; nb]);
    for (k, b) in v.bodies.iter().enumerate() {
        let carried = if k == bay.body { v.payload } else { 0.0 };
        let axles: f64 = v.axles.iter().filter(|a| a.body == k).map(|a| a.mass).sum();
        let curb = b.mass - carried + axles;
        mass[k] = curb + carried;
        moment[k] = ax * (curb * b.cog_height + carried * bay.cog_height);
    }
    // The mass each pin pulls: its body's and everything that hangs behind it.
    let mut towed = mass.clone();
    for (k, &m) in mass.iter().enumerate() {
        let mut at = k;
        while let Some(pin) = &v.bodies[at].pin {
            at = pin.carrier;
            towed[at] += m;
        }
    }
    let mut out = moment;
    for (k, b) in v.bodies.iter().enumerate() {
        if let Some(pin) = &b.pin {
            let pull = ax * towed[k] * pin.height;
            out[k] -= pull;
            out[pin.carrier] += pull;
        }
    }
    out
}

/// How wrong a scale reads a vehicle whose driver accelerates or brakes on the platform, as
/// fractions of the static loads.
#[derive(Debug, Clone, PartialEq)]
pub struct CheatingErrors {
    /// Each axle weighed under a steady `a_x`: `ΔW_i(a_x)/W_i`.
    pub axles: Vec<f64>,
    /// The vehicle, its front axle weighed accelerating at `a_x` and the rest braking at `-a_x`
    /// (the cheat a bump before the scale exists to stop): `(ΔW_1(a_x) + Σ_{i>1} ΔW_i(-a_x))/ΣW`.
    pub vehicle: f64,
}

/// The weighing errors a driver causes by a steady longitudinal acceleration `ax` (m/s²,
/// positive forwards) on the platform, through [`load_transfer`].
///
/// ```
/// // Seed study's 6x4: the front axle alone loses m·a_x·h/x_t.
/// let v = speedbump::samples::sx3255dr434c().with_payload(12_500.0);
/// let e = speedbump::model::statics::cheating_errors(&v, 3.0);
/// let w = speedbump::model::static_loads(&v).tyre_force;
/// let closed = v.total_mass() * 3.0 * v.cog_height() / 5.0;
/// assert!((e.axles[0] + closed / w[0]).abs() < 1e-9);
/// // Accelerating with the front on the platform, braking with the tandem: read light.
/// assert!((e.vehicle + 2.0 * closed / w.iter().sum::<f64>()).abs() < 1e-9);
/// ```
pub fn cheating_errors(v: &Vehicle, ax: f64) -> CheatingErrors {
    cheating_errors_against(v, &static_loads(v).tyre_force, ax)
}

/// [`cheating_errors`] against the static tyre loads `w` (N) of `v`, solved once by the caller.
fn cheating_errors_against(v: &Vehicle, w: &[f64], ax: f64) -> CheatingErrors {
    let up = load_transfer(v, ax);
    let down = load_transfer(v, -ax);
    CheatingErrors {
        axles: up.iter().zip(w).map(|(d, wi)| d / wi).collect(),
        vehicle: (up[0] + down[1..].iter().sum::<f64>()) / w.iter().sum::<f64>(),
    }
}

/// [`cheating_errors`] over a range of steady accelerations: what a table or a chart of the
/// cheat shows.
#[derive(Debug, Clone, PartialEq)]
pub struct CheatingSweep {
    /// The longitudinal accelerations, m/s² (positive forwards).
    pub ax: Vec<f64>,
    /// The errors at each of them, fractions of the static loads.
    pub errors: Vec<CheatingErrors>,
}

impl CheatingSweep {
    /// `(a_x, ΔW_i(a_x)/W_i)` of axle `i` (0 at the front) at each acceleration.
    pub fn axle(&self, i: usize) -> Vec<(f64, f64)> {
        self.ax
            .iter()
            .zip(&self.errors)
            .map(|(a, e)| (*a, e.axles[i]))
            .collect()
    }

    /// `(a_x, vehicle error)` under the cheat at each acceleration.
    pub fn vehicle(&self) -> Vec<(f64, f64)> {
        self.ax
            .iter()
            .zip(&self.errors)
            .map(|(a, e)| (*a, e.vehicle))
            .collect()
    }
}

/// The weighing errors of [`cheating_errors`] at each longitudinal acceleration of `ax` (m/s²,
/// positive forwards), the static loads solved once.
///
/// ```
/// // Load transfer is linear in a_x (docs/physics.md section 1.8): the error at 2 m/s² is
/// // twice the error at 1 m/s², and nothing moves at rest.
/// let v = speedbump::samples::sx3255dr434c().with_payload(12_500.0);
/// let sweep = speedbump::model::statics::cheating_sweep(&v, [0.0, 1.0, 2.0]);
/// let front = sweep.axle(0);
/// assert_eq!(front[0], (0.0, 0.0));
/// assert!((front[2].1 - 2.0 * front[1].1).abs() < 1e-12);
/// assert_eq!(sweep.errors[1], speedbump::model::statics::cheating_errors(&v, 1.0));
/// ```
pub fn cheating_sweep(v: &Vehicle, ax: impl IntoIterator<Item = f64>) -> CheatingSweep {
    let w = static_loads(v).tyre_force;
    let ax: Vec<f64> = ax.into_iter().collect();
    let errors = ax
        .iter()
        .map(|a| cheating_errors_against(v, &w, *a))
        .collect();
    CheatingSweep { ax, errors }
}
