//! Articulated vehicles (docs/physics.md section 13): a tractor and a semitrailer joined by a
//! fifth wheel, against the section's check values, against two bodies joined by a stiff spring
//! instead of the pin, against the conservation of energy, and against an independent RK4
//! integration of the section's equations assembled here from the vehicle's fields. A rigid
//! vehicle written in the new `[[body]]` form must give the same numbers bit for bit, and a
//! vehicle file whose bodies and pins do not make one vehicle must be refused as bad input.

// Index loops mirror the equations they check.
#![allow(clippy::needless_range_loop)]

mod common;

use std::path::Path;

use nalgebra::{DMatrix, DVector, SMatrix, SVector};
use speedbump::model::{Mount, Signal, Vehicle};
use speedbump::road::{Contact, Profile, RoadPath};
use speedbump::samples::{tractor_semitrailer, type_b};
use speedbump::sim::{CaseResult, Plant, Settings, TyreLaw, Workspace, run_case};
use speedbump::study::Source;
use speedbump::study::vehicle_file::vehicle_from_source;

/// The preset's rated payload, kg (docs/physics.md section 13: 40 000 kg laden).
const RATED: f64 = 23_200.0;

/// The preset from `samples` and from its vehicle file, which must mean the same vehicle.
fn both_presets() -> [(&'static str, Vehicle); 2] {
    let file = common::studies_dir().join("vehicles/tractor_semitrailer.toml");
    let from_file = speedbump::study::load_vehicle(&file).unwrap_or_else(|e| panic!("{e}"));
    [("sample", tractor_semitrailer()), ("file", from_file)]
}

/// `v` with every damper removed: suspensions and tyres.
fn undamped(mut v: Vehicle) -> Vehicle {
    for a in &mut v.axles {
        a.tyre_damping = 0.0;
    }
    for s in &mut v.suspensions {
        s.damping = 0.0;
    }
    v
}

/// The plant's natural frequencies `|λ|/2π`, Hz, lowest first.
fn frequencies(v: Vehicle) -> Vec<f64> {
    let plant = Plant::new(v, 1e-3).unwrap_or_else(|e| panic!("{e}"));
    plant.modes.iter().map(|m| m.frequency_hz).collect()
}

/// Checks `got` against the printed `want`, each within `tol`.
fn check_all(what: &str, got: &[f64], want: &[f64], tol: f64) {
    assert!(got.len() >= want.len(), "{what}: {got:?}");
    for (g, w) in got.iter().zip(want) {
        assert!(
            (g - w).abs() <= tol,
            "{what}: {g} vs {w} (tolerance {tol}); all {got:?}"
        );
    }
}

/// docs/physics.md section 13, check values (from an independent implementation of the
/// section): the static axle loads, laden and unladen, from the sample and from the shipped
/// file. They are printed to 0.1 kg; the tolerance is that last digit (twice the rounding, so
/// that last-bit differences between two implementations cannot fail it). Measured worst
/// errors: 0.047 kg laden, 0.049 kg unladen (the drive axle, 5 551.749 against 5 551.7).
#[test]
fn static_axle_loads_match_the_check_values() {
    let laden = [6_823.3, 11_771.4, 7_062.4, 7_135.1, 7_207.7];
    let unladen = [5_372.1, 5_551.7, 2_205.2, 1_958.7, 1_712.3];
    for (name, v) in both_presets() {
        for (payload, want) in [(RATED, laden), (0.0, unladen)] {
            let loads = speedbump::model::static_loads(&v.with_payload(payload)).axle_mass();
            check_all(&format!("{name}, {payload} kg"), &loads, &want, 0.1);
            let total: f64 = loads.iter().sum();
            let mass = v.with_payload(payload).total_mass();
            // The tyres carry the whole weight, to round-off.
            assert!(
                (total - mass).abs() < 1e-9 * mass,
                "{name}: {total} vs {mass}"
            );
        }
        // Laden it is the 40 t combination of the section's table.
        assert!((v.with_payload(RATED).total_mass() - 40_000.0).abs() < 1e-9);
    }
}

/// docs/physics.md section 13, check values: the modes `|λ|/2π` of `A` with every damper in,
/// laden (three bodies, five axles) and unladen (the three bodies), from the sample and from
/// the file; and with every damper removed, the laden bodies' three. Printed to 1e-3 Hz
/// (1e-4 Hz undamped); the tolerance is that last digit. Measured worst errors: 4.7e-4 Hz
/// (laden 1.19753 against 1.198), 3.0e-4 Hz unladen, 3.6e-5 Hz undamped.
#[test]
fn mode_frequencies_match_the_check_values() {
    let laden = [1.198, 1.354, 1.831, 9.385, 9.870, 10.677, 10.759, 10.761];
    let unladen = [1.454, 2.371, 3.068];
    let laden_undamped = [1.1855, 1.3398, 1.7986];
    for (name, v) in both_presets() {
        let f = frequencies(v.with_payload(RATED));
        // Every mode is a vibration (no overdamped real pair): one per degree of freedom.
        assert_eq!(f.len(), 8, "{name}: {f:?}");
        check_all(&format!("{name}, laden"), &f, &laden, 1e-3);
        let f = frequencies(v.clone());
        check_all(&format!("{name}, unladen"), &f, &unladen, 1e-3);
        let f = frequencies(undamped(v.with_payload(RATED)));
        check_all(
            &format!("{name}, laden undamped"),
            &f,
            &laden_undamped,
            1e-4,
        );
    }
}

/// `modes` names the part that holds most of each mode's kinetic energy. Checked here against
/// the energy split without the engine's map `L`: `φᵀ·M·φ` with the engine's full mass matrix,
/// less the tractor's `m·z² + J·θ²` (its own coordinates are the first two) and each axle's
/// `m_i·φ_i²`, leaves the semitrailer's. The laden preset's lowest mode is a bounce of the
/// tractor's coordinate (its shape's largest entry) that is mostly the semitrailer's energy.
#[test]
fn modes_name_the_part_that_holds_the_energy() {
    use speedbump::report::modes::{mode_rows, parts};
    let plant = Plant::new(tractor_semitrailer().with_payload(RATED), 1e-3).unwrap();
    let v = &plant.vehicle;
    let m = &plant.matrices.mass_matrix;
    let rows = mode_rows(v, &plant.modes);
    let names = parts(v);
    for (mode, row) in plant.modes.iter().zip(&rows) {
        let phi = &mode.shape;
        let n = phi.len();
        let total: f64 = (0..n)
            .flat_map(|i| (0..n).map(move |j| (i, j)))
            .map(|(i, j)| phi[i] * m[(i, j)] * phi[j])
            .sum();
        let tractor = &v.bodies[0];
        let mut energy = vec![
            tractor.mass * phi[0].powi(2) + tractor.pitch_inertia * phi[1].powi(2),
            0.0,
        ];
        energy.extend(
            v.axles
                .iter()
                .enumerate()
                .map(|(i, a)| a.mass * phi[v.axle_dof(i)].powi(2)),
        );
        energy[1] = total - energy.iter().sum::<f64>();
        let (best, top) = energy
            .iter()
            .copied()
            .enumerate()
            .fold((0, f64::MIN), |b, (i, e)| if e > b.1 { (i, e) } else { b });
        assert_eq!(
            names[row.dominant_part], names[best],
            "{} Hz",
            mode.frequency_hz
        );
        assert!(
            (row.energy_share - top / total).abs() < 1e-9,
            "{} Hz: {} vs {}",
            mode.frequency_hz,
            row.energy_share,
            top / total
        );
    }
    assert_eq!(
        rows[0].dominant, 0,
        "the lowest mode's largest entry is z_tractor"
    );
    assert_eq!(names[rows[0].dominant_part], "semitrailer");
}

/// The two bodies as four free coordinates `[z_1, θ_1, z_2, θ_2]`, then the axles, joined by a
/// vertical spring of stiffness `spring` between their points at the pin, with no dampers:
/// `M` (diagonal) and `K`, written here from the elements (docs/physics.md section 1), not the
/// engine's assembly. The point of body b at x moves `z_b + (a_b - x)·θ_b`.
fn spring_joined(v: &Vehicle, spring: f64) -> (DVector<f64>, DMatrix<f64>) {
    assert_eq!(v.bodies.len(), 2, "a tractor and its semitrailer");
    let n = 4 + v.n_axles();
    let mut mass = DVector::zeros(n);
    for (b, body) in v.bodies.iter().enumerate() {
        mass[2 * b] = body.mass;
        mass[2 * b + 1] = body.pitch_inertia;
    }
    for (i, a) in v.axles.iter().enumerate() {
        mass[4 + i] = a.mass;
    }
    let point = |b: usize, x: f64| {
        let mut row = DVector::zeros(n);
        row[2 * b] = 1.0;
        row[2 * b + 1] = v.bodies[b].cog_x - x;
        row
    };
    let mut k = DMatrix::zeros(n, n);
    for s in &v.suspensions {
        let Mount::Axle(i) = s.mount else {
            panic!("the preset has plain suspensions only")
        };
        let mut d = point(v.axles[i].body, v.axles[i].x);
        d[4 + i] -= 1.0;
        k += s.stiffness * &d * d.transpose();
    }
    for (i, a) in v.axles.iter().enumerate() {
        k[(4 + i, 4 + i)] += a.tyre_stiffness;
    }
    let pin = v.bodies[1].pin.as_ref().unwrap();
    let d = point(pin.carrier, pin.x) - point(1, pin.x);
    k += spring * &d * d.transpose();
    (mass, k)
}

/// The lowest `count` natural frequencies, Hz, of `M·q̈ + K·q = 0` with `M` diagonal: the
/// eigenvalues `ω²` of the symmetric `M^-1/2·K·M^-1/2`.
fn lowest_frequencies(mass: &DVector<f64>, k: &DMatrix<f64>, count: usize) -> Vec<f64> {
    let s = DMatrix::from_fn(k.nrows(), k.ncols(), |r, c| {
        k[(r, c)] / (mass[r] * mass[c]).sqrt()
    });
    let mut w2: Vec<f64> = s.symmetric_eigen().eigenvalues.iter().copied().collect();
    w2.sort_by(f64::total_cmp);
    w2.iter()
        .take(count)
        .map(|w| w.sqrt() / std::f64::consts::TAU)
        .collect()
}

/// docs/physics.md section 13: two bodies joined by a vertical spring instead of the pin
/// converge to the pinned vehicle's modes as the spring stiffens. The engine's pinned,
/// undamped body modes against the spring-joined model assembled here at 1e6, 1e7 and 1e8 N/m:
/// the distance shrinks with every decade, and at 1e8 N/m it is within 3e-3 Hz (the section:
/// 1.1847, 1.3394, 1.7959 Hz against 1.1855, 1.3398, 1.7986 Hz pinned, so 2.7e-3 Hz apart) and
/// the spring-joined frequencies are the section's to their printed 1e-4 Hz. Measured: worst
/// distance 1.8e-1, 2.6e-2 and 2.6e-3 Hz (the error falls as 1/k), the 1e8 values within
/// 4.4e-5 Hz of the section's.
#[test]
fn stiff_spring_between_the_bodies_converges_to_the_pin() {
    let v = undamped(tractor_semitrailer().with_payload(RATED));
    let pinned = frequencies(v.clone());
    let mut last = f64::INFINITY;
    let mut distances = Vec::new();
    for spring in [1e6, 1e7, 1e8] {
        let (mass, k) = spring_joined(&v, spring);
        let f = lowest_frequencies(&mass, &k, 3);
        let distance = (0..3).map(|j| (f[j] - pinned[j]).abs()).fold(0.0, f64::max);
        assert!(
            distance < last,
            "{spring:e} N/m: {distance} Hz, not below {last} Hz"
        );
        last = distance;
        distances.push(distance);
        if spring == 1e8 {
            check_all("spring 1e8 N/m", &f, &[1.1847, 1.3394, 1.7959], 1e-4);
        }
    }
    assert!(last < 3e-3, "at 1e8 N/m: {distances:?}");
}

/// The mechanical energy `E = q̇ᵀ·M·q̇/2 + qᵀ·K·q/2` of state `x = [q; q̇]`, with the engine's
/// full (not diagonal) mass matrix.
fn energy(m: &speedbump::model::Matrices, x: &[f64]) -> f64 {
    let n = m.n_dof();
    let (q, v) = x.split_at(n);
    let mut e = 0.0;
    for i in 0..n {
        for j in 0..n {
            e += v[i] * m.mass_matrix[(i, j)] * v[j] + q[i] * m.stiffness[(i, j)] * q[j];
        }
    }
    0.5 * e
}

/// With every damper removed and no road input, the free motion `x_{k+1} = Φ·x_k` of the
/// pinned vehicle keeps its energy: the exact discretisation of a conservative system is
/// exact, so only the round-off of `Φ` (about 1e-15 per step) accumulates. 5 000 steps of
/// 1 ms from centimetres and decimetres per second in every coordinate. Measured drift:
/// 3.9e-12 of E; the tolerance 1e-9 leaves a wide margin, while the energy taken with the
/// diagonal of `M` alone (the pin's coupling `Lᵀ·diag·L` left out) swings by 3 times E.
#[test]
fn undamped_free_motion_keeps_its_energy() {
    let plant = Plant::new(undamped(tractor_semitrailer().with_payload(RATED)), 1e-3).unwrap();
    let n = plant.matrices.n_dof();
    let mut x: Vec<f64> = (0..2 * n)
        .map(|k| {
            let s = if k % 2 == 0 { 1.0 } else { -1.0 };
            if k < n {
                0.01 * s * (1.0 + k as f64 / 7.0)
            } else {
                0.1 * (k as f64).cos()
            }
        })
        .collect();
    let mut next = vec![0.0; x.len()];
    let e0 = energy(&plant.matrices, &x);
    let mut worst: f64 = 0.0;
    for _ in 0..5_000 {
        plant.disc.step_free(&x, &mut next);
        std::mem::swap(&mut x, &mut next);
        worst = worst.max((energy(&plant.matrices, &x) - e0).abs() / e0);
    }
    assert!(worst < 1e-9, "relative energy drift {worst:e}");
    // The motion went somewhere: the state is not its start (a Φ = I would keep E too).
    let moved = (0..n).map(|k| x[k].abs()).fold(0.0, f64::max);
    assert!(moved > 1e-3, "{x:?}");
}

/// Degrees of freedom of the preset (tractor bounce and pitch, semitrailer pitch, five axles).
const N: usize = 8;
type Mat8 = SMatrix<f64, N, N>;
type Vec8 = SVector<f64, N>;

/// How a tyre meets the road in the reference: its dynamic force from the total force it
/// would carry in contact, `F = W + kt·(u - z) + ct·(u̇ - ż)`, and its compression force
/// `kt·δ = W + kt·(u - z)`.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Law {
    /// Bilateral: `F - W`, whatever its sign.
    Linear,
    /// `max(0, F) - W`: the tyre pushes, never pulls.
    Clamped,
    /// The engine's contract (docs/physics.md section 10, `src/sim/contact.rs`): in contact
    /// while both `kt·δ` and `F` are positive, so a tyre lands when its compression returns
    /// to zero, not earlier with its damper pushing.
    Contact,
}

/// The preset's second-order model written here from docs/physics.md section 13: the pin
/// fixes the semitrailer's bounce, `z_2 = z_1 + (a_1 - x_k)·θ_1 - (a_2 - x_k)·θ_2`, so
/// `q = [z_1, θ_1, θ_2, z_axle...]`, the bodies' coordinates are `r = L·q`,
/// `M = Lᵀ·diag(m_1, J_1, m_2, J_2)·L + diag(axle masses)`, each suspension's row is its body
/// point's row of `L` less its axle's unit row. `K` and `C` hold the suspensions only: the
/// tyres act as forces, by the [`Law`].
struct Reference {
    m_inv: Mat8,
    k: Mat8,
    c: Mat8,
    /// `z_2` as a row over `q`.
    trailer: Vec8,
    axle_x: [f64; 5],
    kt: [f64; 5],
    ct: [f64; 5],
    /// Static tyre loads, N, from `K·q = f_g` with the tyres in `K`.
    w: [f64; 5],
}

impl Reference {
    fn new(v: &Vehicle) -> Self {
        assert_eq!((v.bodies.len(), v.n_axles()), (2, 5), "the preset");
        let (tractor, trailer) = (&v.bodies[0], &v.bodies[1]);
        let pin = trailer.pin.as_ref().unwrap();
        let mut l = SMatrix::<f64, 4, N>::zeros();
        l[(0, 0)] = 1.0;
        l[(1, 1)] = 1.0;
        l[(2, 0)] = 1.0;
        l[(2, 1)] = tractor.cog_x - pin.x;
        l[(2, 2)] = -(trailer.cog_x - pin.x);
        l[(3, 2)] = 1.0;
        let inertia = SVector::<f64, 4>::new(
            tractor.mass,
            tractor.pitch_inertia,
            trailer.mass,
            trailer.pitch_inertia,
        );
        let mut m = l.transpose() * SMatrix::<f64, 4, 4>::from_diagonal(&inertia) * l;
        let mut f_g =
            l.transpose() * SVector::<f64, 4>::new(-tractor.mass, 0.0, -trailer.mass, 0.0);
        let (mut k, mut c) = (Mat8::zeros(), Mat8::zeros());
        for s in &v.suspensions {
            let Mount::Axle(i) = s.mount else {
                panic!("the preset has plain suspensions only")
            };
            let b = v.axles[i].body;
            let lever = v.bodies[b].cog_x - v.axles[i].x;
            let mut d: Vec8 = (l.row(2 * b) + lever * l.row(2 * b + 1)).transpose();
            d[3 + i] -= 1.0;
            k += s.stiffness * d * d.transpose();
            c += s.damping * d * d.transpose();
        }
        let mut with_tyres = k;
        let mut r = Self {
            m_inv: Mat8::zeros(),
            k,
            c,
            trailer: l.row(2).transpose(),
            axle_x: [0.0; 5],
            kt: [0.0; 5],
            ct: [0.0; 5],
            w: [0.0; 5],
        };
        for (i, a) in v.axles.iter().enumerate() {
            m[(3 + i, 3 + i)] += a.mass;
            f_g[3 + i] -= a.mass;
            with_tyres[(3 + i, 3 + i)] += a.tyre_stiffness;
            (r.axle_x[i], r.kt[i], r.ct[i]) = (a.x, a.tyre_stiffness, a.tyre_damping);
        }
        r.m_inv = m.try_inverse().expect("M is positive definite");
        let q_s = with_tyres.lu().solve(&(speedbump::G * f_g)).unwrap();
        for i in 0..5 {
            r.w[i] = -r.kt[i] * q_s[3 + i];
        }
        r
    }

    /// The force tyre i carries at `t` by `law`, N, or `None` while it is off the road.
    fn tyre(&self, i: usize, t: f64, q: &Vec8, qd: &Vec8, law: Law, bump: &Arc) -> Option<f64> {
        let (u, ud) = bump.input(t, self.axle_x[i]);
        let compression = self.w[i] + self.kt[i] * (u - q[3 + i]);
        let total = compression + self.ct[i] * (ud - qd[3 + i]);
        match law {
            Law::Linear => Some(total),
            Law::Clamped => (total > 0.0).then_some(total),
            Law::Contact => (compression > 0.0 && total > 0.0).then_some(total),
        }
    }

    /// `q̈ = M⁻¹·(-K·q - C·q̇ + Σ e_i·(F_i - W_i))` at `t`.
    fn acc(&self, t: f64, q: &Vec8, qd: &Vec8, law: Law, bump: &Arc) -> Vec8 {
        let mut f = -(self.k * q + self.c * qd);
        for i in 0..5 {
            f[3 + i] += self.tyre(i, t, q, qd, law, bump).unwrap_or(0.0) - self.w[i];
        }
        self.m_inv * f
    }
}

/// The arc of docs/physics.md section 2 under point contact, met at `speed`:
/// `h(s) = sqrt(r² - (s - B/2)²) - (r - A)` on `0 < s < B`, `r = (A² + B²/4)/(2A)`, and the
/// road under an axle at `x` is `u(t) = h(v·t - x)`, `u̇ = v·h'(v·t - x)`.
#[derive(Debug, Clone, Copy)]
struct Arc {
    height: f64,
    width: f64,
    speed: f64,
}

impl Arc {
    fn input(&self, t: f64, x: f64) -> (f64, f64) {
        let (a, b) = (self.height, self.width);
        let s = self.speed * t - x;
        if s <= 0.0 || s >= b {
            return (0.0, 0.0);
        }
        let r = (a * a + b * b / 4.0) / (2.0 * a);
        let d = s - b / 2.0;
        let root = (r * r - d * d).sqrt();
        (root - (r - a), -self.speed * d / root)
    }

    /// Whether an edge of the bump is under an axle at `t` (to 1e-9 m): there the road's slope
    /// jumps, and which side's `u̇` a sample takes is a convention.
    fn at_an_edge(&self, t: f64, axles: &[f64]) -> bool {
        let s = |x: f64| self.speed * t - x;
        axles
            .iter()
            .any(|&x| s(x).abs() < 1e-9 || (s(x) - self.width).abs() < 1e-9)
    }

    /// The engine's road path of the same bump.
    fn path(&self) -> RoadPath {
        let profile = Profile::Arc {
            height: self.height,
            width: self.width,
        };
        RoadPath::new(profile, Contact::Point).unwrap()
    }
}

/// The compared signals: the tractor's bounce acceleration, the semitrailer's at its CoG, and
/// the five axles', m/s².
const SIGNALS: [Signal; 7] = [
    Signal::BodyAcc,
    Signal::BodyAccOf(1),
    Signal::AxleAcc(0),
    Signal::AxleAcc(1),
    Signal::AxleAcc(2),
    Signal::AxleAcc(3),
    Signal::AxleAcc(4),
];

/// What the reference integration gives: the [`SIGNALS`] every `every` steps from t = 0, each
/// tyre's time off the road and its largest force.
struct Integrated {
    samples: Vec<[f64; 7]>,
    airborne: [f64; 5],
    peak_force: [f64; 5],
}

/// Classical fixed-step RK4 of the [`Reference`] from rest at t = 0 (the front tyre meets the
/// bump) to `t_end`, the road evaluated exactly at every stage. Written here independently of
/// the engine's matrix exponential and first-order hold.
fn rk4(r: &Reference, bump: &Arc, law: Law, h: f64, every: usize, t_end: f64) -> Integrated {
    let (mut q, mut qd) = (Vec8::zeros(), Vec8::zeros());
    let mut out = Integrated {
        samples: Vec::new(),
        airborne: [0.0; 5],
        peak_force: [0.0; 5],
    };
    let acc = |t: f64, q: &Vec8, qd: &Vec8| r.acc(t, q, qd, law, bump);
    for k in 0..=(t_end / h).round() as usize {
        let t = k as f64 * h;
        for i in 0..5 {
            match r.tyre(i, t, &q, &qd, law, bump) {
                Some(f) => out.peak_force[i] = out.peak_force[i].max(f),
                None => out.airborne[i] += h,
            }
        }
        let a1 = acc(t, &q, &qd);
        if k % every == 0 {
            let mut s = [a1[0], r.trailer.dot(&a1), 0.0, 0.0, 0.0, 0.0, 0.0];
            s[2..].copy_from_slice(&a1.as_slice()[3..]);
            out.samples.push(s);
        }
        let (q2, v2) = (q + h / 2.0 * qd, qd + h / 2.0 * a1);
        let a2 = acc(t + h / 2.0, &q2, &v2);
        let (q3, v3) = (q + h / 2.0 * v2, qd + h / 2.0 * a2);
        let a3 = acc(t + h / 2.0, &q3, &v3);
        let (q4, v4) = (q + h * v3, qd + h * a3);
        let a4 = acc(t + h, &q4, &v4);
        q += h / 6.0 * (qd + 2.0 * v2 + 2.0 * v3 + v4);
        qd += h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
    }
    out
}

/// The engine's crossing of `bump` by `v` at `dt`, with its series, under `tyre`.
fn engine(v: &Vehicle, bump: &Arc, dt: f64, tyre: TyreLaw) -> (Plant, CaseResult) {
    let plant = Plant::new(v.clone(), dt).unwrap();
    let s = Settings {
        dt,
        keep_series: true,
        tyre,
        ..Settings::default()
    };
    let paths = vec![bump.path(); v.n_axles()];
    let r = run_case(&plant, &paths, bump.speed, &s, &mut Workspace::default());
    (plant, r)
}

/// The engine's [`SIGNALS`] at the reference's sample times `k·step` (k = 0, 1, ...), as far
/// as both go.
fn engine_samples(plant: &Plant, r: &CaseResult, step: f64) -> Vec<[f64; 7]> {
    let series = r.series.as_ref().unwrap();
    let rows: Vec<usize> = SIGNALS
        .iter()
        .map(|s| plant.outputs.row(*s).unwrap())
        .collect();
    let j0 = series.time.iter().position(|t| t.abs() < 1e-12).unwrap();
    let stride = (step / plant.disc.dt).round() as usize;
    (j0..series.time.len())
        .step_by(stride)
        .enumerate()
        .map(|(k, j)| {
            assert!((series.time[j] - k as f64 * step).abs() < 1e-9);
            std::array::from_fn(|c| series.outputs[rows[c]][j])
        })
        .collect()
}

/// Each signal's largest `|y|`.
fn peaks(samples: &[[f64; 7]]) -> [f64; 7] {
    let mut p = [0.0f64; 7];
    for s in samples {
        for c in 0..7 {
            p[c] = p[c].max(s[c].abs());
        }
    }
    p
}

/// Engine step and reference step, s, for the comparisons with the RK4 reference.
const DT: f64 = 1e-4;
const H: f64 = 1e-5;

/// Each signal's worst difference over the common samples (every `DT`), as a fraction of its
/// reference peak, leaving out the samples with a bump edge under an axle.
fn worst_relative(
    engine: &[[f64; 7]],
    reference: &Integrated,
    bump: &Arc,
    axles: &[f64],
) -> [f64; 7] {
    let p = peaks(&reference.samples);
    let mut worst = [0.0f64; 7];
    for (k, (e, r)) in engine.iter().zip(&reference.samples).enumerate() {
        if bump.at_an_edge(k as f64 * DT, axles) {
            continue;
        }
        for c in 0..7 {
            worst[c] = worst[c].max((e[c] - r[c]).abs() / p[c]);
        }
    }
    worst
}

/// Each signal's peak difference, as a fraction of the reference's peak.
fn peak_differences(engine: &[[f64; 7]], reference: &[[f64; 7]]) -> [f64; 7] {
    let (pe, pr) = (peaks(engine), peaks(reference));
    std::array::from_fn(|c| (pe[c] - pr[c]).abs() / pr[c])
}

/// The laden preset with its dampers over type B (docs/physics.md section 2: a 50 × 380 mm arc)
/// under point contact at 5 km/h, linear tyres: the engine at 0.1 ms and at 0.05 ms against
/// the RK4 reference at 0.01 ms, every 0.1 ms over the whole run (12 s, to where the engine's
/// bound stops it), for the tractor's and the semitrailer's bounce and the five axles.
///
/// Tolerance: at each edge of the bump the road's slope jumps, by v·h'(0) = 0.78 m/s, and the
/// damped tyre feeds `u̇` straight into the axle (`ct/m` = 2.7-5.0 1/s): a first-order hold
/// cannot follow a jump inside a step, an error of about `ct·Δu̇·dt/2` of impulse, first order
/// in dt (RK4's own is O(h²) at the kink). So the engine's error must be below 1e-3 of each
/// peak at 0.1 ms (measured: 4.0e-4 at worst, the steer axle) and halve with dt (measured
/// ratio 0.48-0.50, asserted below 0.6): a model difference would not shrink. At a sample that
/// falls exactly on an edge (5 km/h puts every edge on the 0.1 ms grid) the one-sided `u̇` is a
/// convention of up to `ct·Δu̇/m` = 3.9 m/s²; those samples are left out.
#[test]
fn crossing_matches_an_independent_rk4_under_linear_tyres() {
    let v = tractor_semitrailer().with_payload(RATED);
    let bump = Arc {
        height: 0.05,
        width: 0.38,
        speed: 5.0 / 3.6,
    };
    let reference = Reference::new(&v);
    let (plant, r) = engine(&v, &bump, DT, TyreLaw::Linear);
    for i in 0..5 {
        let w = plant.static_loads.tyre_force[i];
        assert!((reference.w[i] - w).abs() < 1e-9 * w, "axle {i}: {w} N");
    }
    // The sample's path is the same arc as the reference's.
    for s in [0.01, 0.1, 0.19, 0.3] {
        assert!((type_b().eval(s).0 - bump.input(s / bump.speed, 0.0).0).abs() < 1e-12);
    }
    let ours = rk4(&reference, &bump, Law::Linear, H, 10, r.t_end);
    let theirs = engine_samples(&plant, &r, DT);
    assert!(theirs.len() > 100_000, "{} samples", theirs.len());
    let worst = worst_relative(&theirs, &ours, &bump, &reference.axle_x);
    let (plant, r) = engine(&v, &bump, DT / 2.0, TyreLaw::Linear);
    let halved = worst_relative(
        &engine_samples(&plant, &r, DT),
        &ours,
        &bump,
        &reference.axle_x,
    );
    for (c, s) in SIGNALS.iter().enumerate() {
        assert!(worst[c] < 1e-3, "{s:?}: {:e} of its peak", worst[c]);
        let ratio = halved[c] / worst[c];
        assert!(
            ratio < 0.6,
            "{s:?}: {:e} at dt/2, {:e} at dt",
            halved[c],
            worst[c]
        );
    }
}

/// Type B at 20 km/h, laden, unilateral tyres: every tyre leaves the road (the engine says so:
/// 12-27 ms off the road each, ten switches). Against the RK4 reference under two tyre laws:
/// - the engine's own (docs/physics.md section 10: in contact while both the compression and
///   the force are positive): every signal sample by sample and every peak within the linear
///   case's 1e-3 of its peak (the same first-order hold error; measured 4.0e-4 and 1.1e-4),
///   each peak tyre force within 1e-3 (measured 1.3e-4), each time off the road within 3e-5 s
///   (the reference counts whole steps of 1e-5 s at each of its two switches, and the hold
///   moves a switch by a fraction of that; measured 1.2e-5 s);
/// - `F = max(0, W + kt·(u - z) + ct·(u̇ - ż))`: its damper lets a tyre land while the road is
///   still below it, earlier by about `ct/kt` (1.7 ms steer, 0.86 ms drive, 1.07 ms trailer),
///   which the times off the road must show (within 10 %: measured 0.9-3.7 %); its landing is
///   softer by the damper force the engine's law adds at once, so its peaks differ more:
///   within 5e-3 of each peak (measured 1.6e-3, the tractor's bounce). Linear tyres, which
///   never leave the road, miss the axles' peaks by 7-9 %: the tolerance sees a lift-off that
///   is not made.
#[test]
fn crossing_matches_an_independent_rk4_when_tyres_leave_the_road() {
    let v = tractor_semitrailer().with_payload(RATED);
    let bump = Arc {
        height: 0.05,
        width: 0.38,
        speed: 20.0 / 3.6,
    };
    let reference = Reference::new(&v);
    let (plant, r) = engine(&v, &bump, DT, TyreLaw::Unilateral);
    assert!(r.switches >= 10, "{} switches", r.switches);
    assert!(r.airborne.iter().all(|a| *a > 0.01), "{:?}", r.airborne);
    let theirs = engine_samples(&plant, &r, DT);
    let contact = rk4(&reference, &bump, Law::Contact, H, 10, r.t_end);
    let worst = worst_relative(&theirs, &contact, &bump, &reference.axle_x);
    let peaks = peak_differences(&theirs, &contact.samples);
    for (c, s) in SIGNALS.iter().enumerate() {
        assert!(worst[c] < 1e-3, "{s:?}: {:e} of its peak", worst[c]);
        assert!(peaks[c] < 1e-3, "{s:?}: peak {:e} off", peaks[c]);
    }
    for i in 0..5 {
        let (f, want) = (r.peak_tyre_force[i], contact.peak_force[i]);
        assert!(
            (f - want).abs() < 1e-3 * want,
            "axle {i}: {f} N vs {want} N"
        );
        let (t, want) = (r.airborne[i], contact.airborne[i]);
        assert!(
            (t - want).abs() < 3e-5,
            "axle {i}: {t} s vs {want} s off the road"
        );
    }
    let clamped = rk4(&reference, &bump, Law::Clamped, H, 10, r.t_end);
    for i in 0..5 {
        let lead = r.airborne[i] - clamped.airborne[i];
        let ct_kt = reference.ct[i] / reference.kt[i];
        assert!(
            (lead - ct_kt).abs() < 0.1 * ct_kt,
            "axle {i}: {lead} s vs {ct_kt} s"
        );
    }
    let peaks = peak_differences(&theirs, &clamped.samples);
    for (c, s) in SIGNALS.iter().enumerate() {
        assert!(peaks[c] < 5e-3, "{s:?}: peak {:e} off", peaks[c]);
    }
    let linear = rk4(&reference, &bump, Law::Linear, H, 10, r.t_end);
    let peaks = peak_differences(&theirs, &linear.samples);
    assert!(peaks.iter().any(|p| *p > 5e-3), "{peaks:?}");
}

/// `text` with `from` replaced once by `to`, which must be there.
fn edit(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "no `{from}` in the file");
    text.replacen(from, to, 1)
}

/// The shipped 6x4 rewritten in the new form: one named `[[body]]`, every axle and the payload
/// naming it, the vehicle renamed so that the tables show which file was read.
fn one_body_in_the_new_form() -> String {
    let text = common::shipped("vehicles/sx3255dr434c.toml");
    assert_eq!(text.matches("[[axle]]\n").count(), 3);
    let text = edit(&text, "[body]\n", "[[body]]\nname = \"truck\"\n");
    let text = text.replace("[[axle]]\n", "[[axle]]\nbody = \"truck\"\n");
    let text = edit(&text, "[payload]\n", "[payload]\nbody = \"truck\"\n");
    edit(
        &text,
        "name = \"sx3255dr434c\"",
        "name = \"sx3255dr434c_bodies\"",
    )
}

/// Every entry of two matrices, bit for bit.
fn same_bits(what: &str, a: faer::MatRef<'_, f64>, b: faer::MatRef<'_, f64>) {
    assert_eq!((a.nrows(), a.ncols()), (b.nrows(), b.ncols()), "{what}");
    for r in 0..a.nrows() {
        for c in 0..a.ncols() {
            assert_eq!(
                a[(r, c)].to_bits(),
                b[(r, c)].to_bits(),
                "{what}[({r}, {c})]"
            );
        }
    }
}

/// docs/physics.md section 13: "a single-body vehicle is the special case L = I, and every
/// existing vehicle file must mean what it means today". The 6x4 written as one `[[body]]`
/// with every axle and the payload naming it gives, curb and laden, a plant whose `A`, `B`
/// and exact discretisation are the old form's bit for bit, and the seed study run on it
/// writes the same summary table, every column but the vehicle's name bit for bit.
#[test]
fn one_body_in_the_new_form_gives_bit_identical_results() {
    let old_text = common::shipped("vehicles/sx3255dr434c.toml");
    let new_text = one_body_in_the_new_form();
    let old = vehicle_from_source(&Source::from_text("old.toml", &old_text)).unwrap();
    let new = vehicle_from_source(&Source::from_text("new.toml", &new_text))
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        (new.bodies.len(), new.bodies[0].name.as_str()),
        (1, "truck")
    );
    for payload in [0.0, old.payload_bay.rated] {
        let a = Plant::new(old.with_payload(payload), 1e-3).unwrap();
        let b = Plant::new(new.with_payload(payload), 1e-3).unwrap();
        same_bits("A", a.state_space.a.as_ref(), b.state_space.a.as_ref());
        same_bits("B", a.state_space.b.as_ref(), b.state_space.b.as_ref());
        let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(a.disc.phi()), bits(b.disc.phi()), "Φ");
        assert_eq!(bits(a.disc.gamma0()), bits(b.disc.gamma0()), "Γ0");
        assert_eq!(bits(a.disc.gamma1()), bits(b.disc.gamma1()), "Γ1");
    }

    let dir = common::workdir();
    let studies = dir.path().join("studies");
    std::fs::write(studies.join("vehicles/sx3255dr434c_bodies.toml"), &new_text).unwrap();
    let study = edit(
        &common::shipped("paper.toml"),
        "vehicles/sx3255dr434c.toml",
        "vehicles/sx3255dr434c_bodies.toml",
    );
    let study = edit(&study, "name = \"paper\"\n", "name = \"paper_bodies\"\n");
    std::fs::write(studies.join("paper_bodies.toml"), study).unwrap();
    let tables = ["paper", "paper_bodies"].map(|name| {
        let out = common::run_in(dir.path(), ["study", &format!("studies/{name}.toml"), "-q"]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{name}: {err}");
        common::read_csv(&dir.path().join(format!("results/{name}/summary.csv")))
    });
    let [(h_old, rows_old), (h_new, rows_new)] = tables;
    assert_eq!(h_old, h_new);
    assert_eq!(rows_old.len(), rows_new.len());
    assert!(!rows_old.is_empty());
    for (a, b) in rows_old.iter().zip(&rows_new) {
        for (c, name) in h_old.iter().enumerate() {
            if name == "vehicle" {
                assert_eq!(
                    (a[c].as_str(), b[c].as_str()),
                    ("sx3255dr434c", "sx3255dr434c_bodies")
                );
            } else {
                assert_eq!(a[c], b[c], "column {name}, case {}", a[0]);
            }
        }
    }
}

/// A small study of the tractor-semitrailer, laden, over type B at 5 km/h.
const ARTICULATED_STUDY: &str = r#"
name = "articulated"
vehicles = ["vehicles/tractor_semitrailer.toml"]
speeds_kmh = [5.0]
[[load]]
name = "laden"
payload_fraction = 1.0
[[bump]]
name = "type-B"
kind = "arc"
height = 0.05
width = 0.38
"#;

/// Where a refusal must point: the line carrying this marker (appended by the edit).
const HERE: &str = "  # <- here";

/// A temporary folder with the small study and `vehicle` as its vehicle file.
fn study_dir(vehicle: &str) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let studies = dir.path().join("studies");
    std::fs::create_dir_all(studies.join("vehicles")).unwrap();
    std::fs::write(studies.join("articulated.toml"), ARTICULATED_STUDY).unwrap();
    std::fs::write(studies.join("vehicles/tractor_semitrailer.toml"), vehicle).unwrap();
    dir
}

/// Runs `args` in `dir`, which must be refused as bad input: exit code 2, no results folder.
/// Returns the error output.
fn refused(dir: &Path, args: &[&str]) -> String {
    let out = common::run_in(dir, args);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert!(
        !dir.join("results").exists(),
        "{args:?} wrote results: {err}"
    );
    err
}

/// Runs `study` as the folder's `studies/articulated.toml`, which must succeed.
fn runs(dir: &Path, study: &str) {
    std::fs::write(dir.join("studies/articulated.toml"), study).unwrap();
    let out = common::run_in(dir, ["study", "studies/articulated.toml", "-q"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
}

/// The preset's text with its `[[pin]]` table cut out.
fn without_the_pin(text: &str) -> String {
    let start = text.find("[[pin]]").unwrap();
    let end = start + text[start..].find("\n\n").unwrap() + 2;
    format!("{}{}", &text[..start], &text[end..])
}

/// A third body, `dolly`, on no axle, inserted before the pin; its header marked if `mark`.
fn with_a_dolly(text: &str, mark: bool) -> String {
    let dolly = format!(
        "[[body]]{}\nname = \"dolly\"\nmass = 500.0\npitch_inertia = 300.0\ncog_x = 9.0\n\
         cog_height = 1.0\n\n[[pin]]",
        if mark { HERE } else { "" }
    );
    edit(text, "[[pin]]", &dolly)
}

/// `text` with each of `axles` moved to `body`.
fn on_axles(text: &str, axles: &[&str], body: &str) -> String {
    axles.iter().fold(text.to_string(), |t, a| {
        let from = format!("name = \"{a}\"\nbody = ");
        let at = t.find(&from).unwrap() + from.len();
        let end = at + t[at..].find('\n').unwrap();
        format!("{}\"{body}\"{}", &t[..at], &t[end..])
    })
}

/// The preset's file broken in each way a set of bodies and pins can fail to make a vehicle:
/// what is wrong, the text, and the key the refusal must name (on the marked line).
fn bad_vehicles() -> Vec<(&'static str, String, &'static str)> {
    let text = common::shipped("vehicles/tractor_semitrailer.toml");
    let trailer = "[[body]]\nname = \"semitrailer\"";
    let marked_trailer = format!("[[body]]{HERE}\nname = \"semitrailer\"");
    let fifth_on = "on = \"tractor\"           # the body that carries it";
    let fifth_body = "body = \"semitrailer\"     # the body that hangs on it";
    let second_pin = format!(
        "[[pin]]\nname = \"second_wheel\"\nbody = \"semitrailer\"{HERE}\non = \"tractor\"\n\
         x = 3.2\nheight = 1.15\n\n[[axle]]"
    );
    let cycle = edit(&with_a_dolly(&text, false), fifth_on, "on = \"dolly\"");
    let cycle = edit(&cycle, "[[pin]]", &format!("[[pin]]{HERE}"));
    let cycle = edit(
        &cycle,
        "\n[[axle]]",
        "\n[[pin]]\nname = \"dolly_pin\"\nbody = \"dolly\"\non = \"semitrailer\"\nx = 9.0\n\
         height = 1.0\n\n[[axle]]",
    );
    vec![
        (
            "a second body on no pin",
            edit(&without_the_pin(&text), trailer, &marked_trailer),
            "body[1]",
        ),
        (
            "a body on no axle and no pin",
            with_a_dolly(&text, true),
            "body[2]",
        ),
        (
            "the first body on no axle",
            edit(
                &on_axles(&text, &["steer", "drive"], "semitrailer"),
                "[[body]]\nname = \"tractor\"",
                &format!("[[body]]{HERE}\nname = \"tractor\""),
            ),
            "body[0]",
        ),
        (
            "a pin on an unknown body",
            edit(&text, fifth_on, &format!("on = \"tractr\"{HERE}")),
            "pin[0].on",
        ),
        (
            "a pin carrying an unknown body",
            edit(&text, fifth_body, &format!("body = \"semitrailr\"{HERE}")),
            "pin[0].body",
        ),
        (
            "two pins carrying one body",
            edit(&text, "\n[[axle]]", &format!("\n{second_pin}")),
            "pin[1].body",
        ),
        ("a cycle of pins", cycle, "pin[0]"),
        (
            // Checked with the bodies, named where the file writes it.
            "a pin beyond the wheelbase",
            edit(
                &text,
                "x = 3.00                 # m behind the steer axle, x_k",
                &format!("x = 30.0{HERE}"),
            ),
            "pin[0].x",
        ),
        (
            "an axle on an unknown body",
            edit(
                &text,
                "name = \"trailer2\"\nbody = \"semitrailer\"",
                &format!("name = \"trailer2\"\nbody = \"semitrailr\"{HERE}"),
            ),
            "axle[3].body",
        ),
        (
            "a payload on an unknown body",
            edit(
                &text,
                "[payload]\nbody = \"semitrailer\"",
                &format!("[payload]\nbody = \"trailer\"{HERE}"),
            ),
            "payload.body",
        ),
        (
            "a walking beam across the fifth wheel",
            edit(
                &edit(
                    &text,
                    "name = \"drive_suspension\"\nkind = \"plain\"\naxles = [\"drive\"]",
                    &format!(
                        "name = \"beam\"\nkind = \"walking_beam\"\n\
                         axles = [\"drive\", \"trailer1\"]{HERE}"
                    ),
                ),
                "[[suspension]]\nname = \"trailer1_suspension\"\nkind = \"plain\"\n\
                 axles = [\"trailer1\"]\nstiffness = 400e3\ndamping = 20e3\n\n",
                "",
            ),
            "suspension[1].axles",
        ),
        (
            "a seat behind the tractor's last axle",
            edit(
                &text,
                "x = 0.2                  # m behind the steer axle, on the tractor (an assumption, as on \
                 the 6x4)",
                &format!("x = 5.0{HERE}"),
            ),
            "seat.x",
        ),
    ]
}

/// docs/physics.md section 13, bad input: each way bodies and pins can fail to make one
/// vehicle is refused by `study` and by `modes` with exit code 2, the file, the line and the
/// key, and nothing written. The untouched file runs (so each refusal is the edit's).
#[test]
fn bad_articulated_vehicles_are_refused_with_file_line_and_key() {
    let dir = study_dir(&common::shipped("vehicles/tractor_semitrailer.toml"));
    let out = common::run_in(dir.path(), ["study", "studies/articulated.toml", "-q"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(dir.path().join("results/articulated/summary.csv").is_file());
    for (what, text, key) in bad_vehicles() {
        assert_refused_at_the_mark(what, &text, key);
    }
}

/// `study` and `modes` on a study of vehicle file `text` are refused, naming the file, the
/// line marked [`HERE`] and `key`; returns the message.
fn assert_refused_at_the_mark(what: &str, text: &str, key: &str) -> String {
    let dir = study_dir(text);
    let line = text.lines().position(|l| l.ends_with(HERE)).unwrap() + 1;
    let at = format!("tractor_semitrailer.toml:{line}: key `{key}`: ");
    let mut message = String::new();
    for args in [
        &["study", "studies/articulated.toml"][..],
        &["modes", "studies/vehicles/tractor_semitrailer.toml"],
    ] {
        message = refused(dir.path(), args);
        assert!(
            message.contains(&at),
            "{what}, {}: expected `{at}` in: {message}",
            args[0]
        );
    }
    message
}

/// A semitrailer on its pin with none of its axles (they are moved to the tractor): nothing
/// holds its pitch, the stiffness matrix is singular and the vehicle cannot stand. Refused as
/// bad input, the refusal naming the body nothing holds, at its table.
#[test]
fn a_body_whose_pitch_nothing_holds_is_refused_by_name() {
    let text = common::shipped("vehicles/tractor_semitrailer.toml");
    let text = on_axles(&text, &["trailer1", "trailer2", "trailer3"], "tractor");
    let text = edit(
        &text,
        "[[body]]\nname = \"semitrailer\"",
        &format!("[[body]]{HERE}\nname = \"semitrailer\""),
    );
    let message = assert_refused_at_the_mark("statically unstable", &text, "body[1]");
    assert!(message.contains("`semitrailer`"), "{message}");
}

/// A semitrailer whose one axle stands under its pin (the other two moved to the tractor, the
/// pin moved to the remaining axle's x): two supports at one point leave its pitch free, the
/// stiffness matrix singular. Refused at the body's table, naming the motion nothing holds and
/// what would hold it.
#[test]
fn a_body_held_at_one_point_is_refused_naming_its_free_motion() {
    let text = common::shipped("vehicles/tractor_semitrailer.toml");
    let text = on_axles(&text, &["trailer2", "trailer3"], "tractor");
    let text = edit(
        &text,
        "x = 3.00                 # m behind the steer axle, x_k",
        "x = 10.60",
    );
    let text = edit(
        &text,
        "[[body]]\nname = \"semitrailer\"",
        &format!("[[body]]{HERE}\nname = \"semitrailer\""),
    );
    let message = assert_refused_at_the_mark("held at one point", &text, "body[1]");
    for words in [
        "cannot stand",
        "theta_semitrailer",
        "away from its pin at x = 10.6 m",
    ] {
        assert!(message.contains(words), "`{words}` not in: {message}");
    }
}

/// A fifth wheel behind the tractor's drive axle tips the tractor backwards: by the moment
/// balance of the tractor about its drive axle, the laden steer axle would carry
/// `(m_t·g·(x_d - a_t) - F_k·(x_k - x_d))/x_d + m_s·g`, which is negative for the preset's
/// kingpin load at `x_k = 6.5 m`. A vehicle whose axle would have to pull on the road cannot
/// stand: refused at that axle, with the valid range; the same pin swept in a study is that
/// case's outcome (`invalid`), beside the shipped position's valid case.
#[test]
fn a_vehicle_that_would_tip_is_refused_and_a_swept_one_is_an_invalid_case() {
    let text = common::shipped("vehicles/tractor_semitrailer.toml");
    let tipped = edit(
        &text,
        "x = 3.00                 # m behind the steer axle, x_k",
        "x = 6.50",
    );
    let tipped = edit(
        &tipped,
        "[[axle]]\nname = \"steer\"",
        &format!("[[axle]]{HERE}\nname = \"steer\""),
    );
    let message = assert_refused_at_the_mark("tipped", &tipped, "axle[0]");
    assert!(
        message.contains("the static load of axle `steer` must be > 0 kg"),
        "{message}"
    );
    let dir = study_dir(&text);
    let sweep = format!("{ARTICULATED_STUDY}[overrides]\nfifth_wheel.x = [3.0, 6.5]\n");
    std::fs::write(dir.path().join("studies/articulated.toml"), sweep).unwrap();
    let out = common::run_in(dir.path(), ["study", "studies/articulated.toml", "-q"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    let csv = std::fs::read_to_string(dir.path().join("results/articulated/summary.csv")).unwrap();
    let tipped_rows = csv.lines().filter(|l| l.contains("must be > 0 kg")).count();
    let rows = csv.lines().count() - 1;
    assert!(rows >= 2 && tipped_rows * 2 == rows, "{csv}");
}

/// An override that leaves no valid vehicle is refused at the override, and the value at fault
/// is named as `[overrides]` writes it, by its element's name (`fifth_wheel.x`), not by the
/// model's place for it (`body[1].pin.x`).
#[test]
fn an_invalid_override_is_named_as_the_override_writes_it() {
    let dir = study_dir(&common::shipped("vehicles/tractor_semitrailer.toml"));
    for (line, named) in [
        (
            "fifth_wheel.x = [25.0]",
            "`fifth_wheel.x` = 25 is out of range",
        ),
        (
            "semitrailer.cog_x = [20.0]",
            "`semitrailer.cog_x` = 20 is out of range",
        ),
        // Past any road vehicle: a slip, whose results would be nonsense marked `ok`.
        (
            "semitrailer.mass = [1e300]",
            "`semitrailer.mass` = 1e300 is out of range: must be > 0 and at most 1e6",
        ),
        (
            "trailer2.tyre_stiffness = [3.5e12]",
            "`trailer2.tyre_stiffness` = 3500000000000 is out of range: must be > 0 and at most 1e10",
        ),
    ] {
        let study = format!("{ARTICULATED_STUDY}[overrides]\n{line}\n");
        std::fs::write(dir.path().join("studies/articulated.toml"), study).unwrap();
        let err = refused(dir.path(), &["study", "studies/articulated.toml"]);
        assert!(
            err.contains("articulated.toml:") && err.contains(named),
            "{err}"
        );
    }
}

/// The default time step under the default model (envelope contact, unilateral damped tyres)
/// on both tractor-semitrailers of the library, empty and laden, at 3, 5 and 7 km/h, against
/// `dt/4`. The distance and every decay time are within 0.1 % (measured: 7e-5 at worst); body
/// and pitch peaks within 0.2 % (1.4e-3); the axles' peaks within 0.5 % (2.5e-3): with damped
/// tyres an axle's acceleration carries `ct·u̇/m_i`, which jumps where the effective road's
/// slope has a kink, and the sampled maximum of a jump converges only as `O(dt)`
/// (docs/physics.md section 3.3).
#[test]
fn default_dt_is_converged_for_the_distance_under_the_defaults() {
    let text = |dt: f64| {
        format!(
            r#"name = "t"
vehicles = ["vehicles/tractor_semitrailer.toml", "vehicles/tractor_semitrailer_6x4_49t.toml"]
speeds_kmh = [3.0, 5.0, 7.0]
[[load]]
name = "empty"
payload = 0.0
[[load]]
name = "laden"
payload_fraction = 1.0
[[bump]]
name = "b"
kind = "arc"
height = 0.05
width = 0.38
[settings]
dt = {dt}
"#
        )
    };
    let run = |dt: f64| {
        speedbump::run::run_study(&common::study(&text(dt)), speedbump::run::Par::Threads(0))
            .unwrap()
    };
    let (coarse, fine) = (run(1e-3), run(2.5e-4));
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs().max(1e-12);
    for (ra, rb) in coarse.iter().zip(&fine) {
        let (a, b) = (ra.result.as_ref().unwrap(), rb.result.as_ref().unwrap());
        let at = format!(
            "vehicle {} at {} km/h with {} kg",
            ra.case.vehicle, ra.case.speed_kmh, ra.payload_kg
        );
        let (da, db) = (
            a.required_distance.clone().unwrap(),
            b.required_distance.clone().unwrap(),
        );
        assert!(rel(da, db) < 1e-3, "{at}: distance {da} vs {db}");
        for (sa, sb) in a.signals.iter().zip(&b.signals) {
            if let (Ok(ta), Ok(tb)) = (&sa.decay, &sb.decay) {
                assert!(
                    rel(*ta, *tb) < 1e-3,
                    "{at} {:?}: decay {ta} vs {tb}",
                    sa.signal
                );
            }
            let tol = match sa.signal {
                Signal::AxleAcc(_) => 5e-3,
                s if s.is_acceleration() => 2e-3,
                _ => continue,
            };
            assert!(
                rel(sa.peak, sb.peak) < tol,
                "{at} {:?}: peak {} vs {}",
                sa.signal,
                sa.peak,
                sb.peak
            );
        }
    }
}

/// A criterion that names a body the vehicle does not have is refused, and the message lists
/// the signals it has: with two bodies, `body2` and `pitch2`, and no range of one.
#[test]
fn a_criterion_beyond_the_bodies_is_refused_with_the_signals_there_are() {
    let dir = study_dir(&common::shipped("vehicles/tractor_semitrailer.toml"));
    let study = dir.path().join("studies/articulated.toml");
    let text = format!("{ARTICULATED_STUDY}[settings]\ncriterion = \"body3\"\n");
    let line = text.lines().count();
    std::fs::write(&study, text).unwrap();
    let err = refused(dir.path(), &["study", "studies/articulated.toml"]);
    assert!(
        err.contains(&format!("articulated.toml:{line}:"))
            && err.contains("`settings.criterion`")
            && err.contains("use `body`, `pitch`, `body2`, `pitch2` or `axle1` to `axle5`"),
        "{err}"
    );
}

/// A traffic without a scale has no weighing and so no `d_class`: the console and the report
/// say so instead of "not weighed within the class", the traffic's `v·t_s` is the case's own
/// distance from `summary.csv`, and `traffic.csv` leaves both weighing figures empty.
#[test]
fn a_traffic_without_a_scale_says_why_it_has_no_d_class() {
    let dir = study_dir(&common::shipped("vehicles/tractor_semitrailer.toml"));
    let study = dir.path().join("studies/articulated.toml");
    std::fs::write(
        &study,
        format!("traffic_shares = [1.0]\n{ARTICULATED_STUDY}"),
    )
    .unwrap();
    let out = common::run_in(dir.path(), ["study", "studies/articulated.toml"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{stdout}");
    let results = dir.path().join("results/articulated");
    let (header, rows) = common::read_csv(&results.join("summary.csv"));
    let col = |h: &[String], name: &str| h.iter().position(|c| c == name).unwrap();
    let distance: f64 = rows[0][col(&header, "required_distance_m")]
        .parse()
        .unwrap();
    assert!(
        stdout.contains(&format!(
            "traffic: bump `type-B` at 5 km/h: v·t_s {distance:.2} m, set by \
             tractor_semitrailer; no [scale], so no d_class"
        )),
        "{stdout}"
    );
    let report = std::fs::read_to_string(results.join("report.md")).unwrap();
    assert!(report.contains("This study has no `[scale]`"), "{report}");
    assert!(report.contains("**— (no scale)**"), "{report}");
    assert!(
        report.contains(&format!(
            "| 5 | tractor_semitrailer | 100 % | {distance:.2} | — | — |"
        )),
        "{report}"
    );
    let (header, rows) = common::read_csv(&results.join("traffic.csv"));
    for row in &rows {
        assert_eq!(row[col(&header, "d_class_m")], "", "{row:?}");
        assert_eq!(row[col(&header, "served_at_own_d_class")], "", "{row:?}");
        let d: f64 = row[col(&header, "distance_m")].parse().unwrap();
        assert_eq!(d, distance, "{row:?}");
    }
}

/// A study of an articulated vehicle without a traffic says in its report how `v·t_s`, which
/// includes driving the vehicle's own length over the bump, relates to `d_class`: the
/// preset's last axle is 13.22 m behind its first (docs/physics.md section 13).
#[test]
fn an_articulated_vehicles_report_says_which_distance_to_build() {
    let dir = study_dir(&common::shipped("vehicles/tractor_semitrailer.toml"));
    let out = common::run_in(dir.path(), ["study", "studies/articulated.toml"]);
    assert_eq!(out.status.code(), Some(0));
    let report = std::fs::read_to_string(dir.path().join("results/articulated/report.md")).unwrap();
    assert!(
        report.contains(
            "the last axle of `tractor_semitrailer` meets the bump 13.2 m after its first"
        ) && report.contains("A `[scale]` gives `d_class`"),
        "{report}"
    );
}

/// A traffic's bad shares are refused with the file, the line and the key: too many shares for
/// the files, a negative one, vehicle shares or load shares that add up to zero, and a load
/// state without a share beside one with.
#[test]
fn bad_traffic_shares_are_refused_at_their_key() {
    let laden = "payload_fraction = 1.0\n";
    let cases = [
        (
            "traffic_shares = [1.0, 2.0]\n",
            "",
            "traffic_shares",
            "2 shares for 1 vehicle",
        ),
        ("traffic_shares = [-1.0]\n", "", "traffic_shares[0]", ">= 0"),
        (
            "traffic_shares = [0.0]\n",
            "",
            "traffic_shares",
            "vehicle files' shares add up to 0",
        ),
        (
            "",
            "share = 0.0\n",
            "load[0].share",
            "load states' shares add up to 0",
        ),
        (
            "",
            "share = 1.0\n[[load]]\nname = \"empty\"\npayload = 0.0\n",
            "load",
            "load `empty` has no `share`",
        ),
    ];
    for (top, load, key, words) in cases {
        let dir = study_dir(&common::shipped("vehicles/tractor_semitrailer.toml"));
        let text = format!(
            "{top}{}",
            ARTICULATED_STUDY.replacen(laden, &format!("{laden}{load}"), 1)
        );
        std::fs::write(dir.path().join("studies/articulated.toml"), &text).unwrap();
        let err = refused(dir.path(), &["study", "studies/articulated.toml"]);
        assert!(
            err.contains("articulated.toml:") && err.contains(&format!("key `{key}`")),
            "{key}: {err}"
        );
        assert!(err.contains(words), "{key}: `{words}` not in {err}");
    }
}

/// `export` of a tractor-semitrailer's case writes the semitrailer's bounce and pitch beside
/// the tractor's and the axles', and their peaks under the case's own tyre law are the
/// summary's (case 11 of the fleet study: the 40 t combination laden at 7.0 km/h,
/// results/fleet/summary.csv).
#[test]
fn export_of_a_semitrailer_case_holds_every_bodys_signals() {
    let study = speedbump::study::load_study(&common::studies_dir().join("fleet.toml")).unwrap();
    let e = speedbump::export::export(&study, 11, 1).unwrap();
    let names = [
        "body", "pitch", "axle1", "axle2", "axle3", "axle4", "axle5", "body2",
    ];
    assert_eq!(e.outputs[..8], names);
    assert_eq!(e.outputs.len(), 9);
    assert_eq!(e.outputs[8], "pitch2");
    assert_eq!(e.c.len(), 9);
    let peak = |row: usize| e.y_model.iter().map(|y| y[row].abs()).fold(0.0, f64::max);
    let summary =
        std::fs::read_to_string(common::studies_dir().join("../results/fleet/summary.csv"))
            .unwrap();
    let mut lines = summary.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let row: Vec<&str> = lines.nth(11).unwrap().split(',').collect();
    let column = |name: &str| -> f64 {
        row[head.iter().position(|h| *h == name).unwrap()]
            .parse()
            .unwrap()
    };
    assert_eq!(column("case"), 11.0);
    for (i, name) in [
        (7, "peak_acc_body2_ms2"),
        (8, "peak_acc_pitch2_rads2"),
        (0, "peak_acc_body_ms2"),
    ] {
        let want = column(name);
        assert!(
            (peak(i) - want).abs() <= 1e-9 * want,
            "{name}: {} against {want}",
            peak(i)
        );
    }
}

/// The root body answers to its own name and to `body`: an override, a drawn input or a
/// calibration parameter that gives both for one field would set one field twice, the second
/// silently winning. Each is refused at the second path. And a criterion's number is written
/// as a number is: `body02` is not `body2`.
#[test]
fn one_field_under_two_names_and_a_padded_criterion_are_refused() {
    let dir = study_dir(&common::shipped("vehicles/tractor_semitrailer.toml"));
    let sections = [
        "[overrides]\ntractor.mass = [7000.0, 9000.0]\nbody.mass = [8000.0]\n",
        "[sampling]\nn = 8\n\n[[random]]\npath = \"tractor.mass\"\ndist = \"uniform\"\n\
         min = 7000.0\nmax = 9000.0\n\n[[random]]\npath = \"body.mass\"\ndist = \"uniform\"\n\
         min = 7000.0\nmax = 9000.0\n",
    ];
    for section in sections {
        let study = format!("{ARTICULATED_STUDY}{section}");
        std::fs::write(dir.path().join("studies/articulated.toml"), &study).unwrap();
        let err = refused(dir.path(), &["study", "studies/articulated.toml"]);
        assert!(err.contains("name the same parameter"), "{section}: {err}");
    }
    let study = format!("{ARTICULATED_STUDY}[settings]\ncriterion = \"body02\"\n");
    std::fs::write(dir.path().join("studies/articulated.toml"), &study).unwrap();
    let err = refused(dir.path(), &["study", "studies/articulated.toml"]);
    assert!(err.contains("settings.criterion"), "{err}");
}

/// The screening of a tractor-semitrailer gives the elasticities of every body's peaks, the
/// semitrailer's bounce and pitch among them, and its base case must be a vehicle that stands:
/// one that tips is refused at `sensitivity.case`, with exit code 2 and nothing written.
#[test]
fn screening_a_semitrailer_covers_every_body_and_needs_a_standing_base_case() {
    let dir = study_dir(&common::shipped("vehicles/tractor_semitrailer.toml"));
    let sweep = format!(
        "{ARTICULATED_STUDY}[overrides]\nfifth_wheel.x = [3.0, 6.5]\n[sensitivity]\ncase = 1\n"
    );
    std::fs::write(dir.path().join("studies/articulated.toml"), &sweep).unwrap();
    let err = refused(dir.path(), &["study", "studies/articulated.toml"]);
    assert!(
        err.contains("key `sensitivity.case`") && err.contains("steer"),
        "{err}"
    );
    runs(dir.path(), &sweep.replace("case = 1", "case = 0"));
    let (head, rows) = common::read_csv(&dir.path().join("results/articulated/sensitivity.csv"));
    for column in ["elasticity_peak_body2", "elasticity_peak_pitch2"] {
        let at = head
            .iter()
            .position(|h| h == column)
            .unwrap_or_else(|| panic!("{column}"));
        let speed = rows.iter().find(|r| r[0] == "speed_kmh").unwrap();
        let e: f64 = speed[at].parse().unwrap();
        assert!(e.is_finite() && e != 0.0, "{column}: {e}");
    }
    // About a pin 5 % short of tipping the laden tractor, the pin's row has no elasticity of
    // the distance, and the report says why.
    let edge = sweep
        .replace("fifth_wheel.x = [3.0, 6.5]", "fifth_wheel.x = [5.1]")
        .replace("case = 1", "case = 0");
    runs(dir.path(), &edge);
    let report = std::fs::read_to_string(dir.path().join("results/articulated/report.md")).unwrap();
    assert!(
        report.contains("no elasticity of the distance for `fifth_wheel.x`"),
        "{report}"
    );
}

/// `modes` of a study gives every variant of its overrides by its values; a variant that
/// cannot stand (the pin at 6.5 m tips the laden tractor) is said to have no modes, as the
/// study runs it as an `invalid` case, and the others are still given (it stopped at it with
/// an error).
#[test]
fn modes_of_a_study_name_each_variant_and_pass_over_one_that_cannot_stand() {
    let dir = study_dir(&common::shipped("vehicles/tractor_semitrailer.toml"));
    let sweep = format!("{ARTICULATED_STUDY}[overrides]\nfifth_wheel.x = [6.5, 3.0]\n");
    std::fs::write(dir.path().join("studies/articulated.toml"), sweep).unwrap();
    let out = common::run_in(dir.path(), ["modes", "studies/articulated.toml"]);
    let said = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(said.contains("fifth_wheel.x = 6.5: no modes"), "{said}");
    assert!(said.contains("fifth_wheel.x = 3"), "{said}");
    assert!(said.contains("Hz"), "{said}");
}
