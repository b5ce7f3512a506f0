//! Vehicle assembly, statics and loads against hand-derived references.

// Index loops mirror the equations they check.
#![allow(clippy::needless_range_loop)]

use std::path::Path;

use speedbump::G;
use speedbump::model::{Matrices, Mount, StateSpace, static_loads, statics::load_transfer};
use speedbump::samples::sx3255dr434c;
use speedbump::study::load_vehicle;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

/// The 5-DOF equations of the seed study's truck written out by hand (its eqs. 12-19 with
/// tyre damping ignored): front suspension deflection `d_f = z_b + a·θ - z_1`, walking-beam
/// deflection `d_r = z_b - (x_t - a)·θ - (z_2 + z_3)/2`; the beam shares its force equally.
fn hand_k(kf: f64, kr: f64, a: f64, xt: f64, kt: [f64; 3]) -> [[f64; 5]; 5] {
    let lr = xt - a;
    let mut k = [[0.0; 5]; 5];
    k[0][0] = kf + kr;
    k[0][1] = kf * a - kr * lr;
    k[0][2] = -kf;
    k[0][3] = -kr / 2.0;
    k[0][4] = -kr / 2.0;
    k[1][1] = kf * a * a + kr * lr * lr;
    k[1][2] = -kf * a;
    k[1][3] = kr * lr / 2.0;
    k[1][4] = kr * lr / 2.0;
    k[2][2] = kf + kt[0];
    k[3][3] = kr / 4.0 + kt[1];
    k[3][4] = kr / 4.0;
    k[4][4] = kr / 4.0 + kt[2];
    for r in 0..5 {
        for c in 0..r {
            k[r][c] = k[c][r];
        }
    }
    k
}

#[test]
fn assembled_matrices_equal_the_hand_written_5dof_equations() {
    for payload in [0.0, 12_500.0] {
        // The hand-written equations are the seed study's: no tyre damping.
        let v = speedbump::samples::paper_tyres(sx3255dr434c()).with_payload(payload);
        let m = Matrices::new(&v);
        let a = v.bodies[0].cog_x;
        let k = hand_k(600e3, 2.6e6, a, 5.0, [1.75e6, 3.5e6, 3.5e6]);
        let c = hand_k(24e3, 30e3, a, 5.0, [0.0; 3]);
        for r in 0..5 {
            for col in 0..5 {
                let scale = 1e-12 * k[r][r].abs().max(1.0);
                assert!(
                    (m.stiffness[(r, col)] - k[r][col]).abs() < scale,
                    "K[{r}][{col}]"
                );
                let scale = 1e-12 * c[r][r].abs().max(1.0);
                assert!(
                    (m.damping[(r, col)] - c[r][col]).abs() < scale,
                    "C[{r}][{col}]"
                );
            }
        }
        assert_eq!(
            m.mass,
            vec![
                v.bodies[0].mass,
                v.bodies[0].pitch_inertia,
                650.0,
                1100.0,
                1100.0
            ]
        );
        // A = [[0, I], [-M⁻¹K, -M⁻¹C]], B's lower block carries kt_i/m_i.
        let ss = StateSpace::new(&m);
        assert_eq!(ss.a[(0, 5)], 1.0);
        assert!(rel(ss.a[(5, 0)], -k[0][0] / m.mass[0]) < 1e-14);
        assert!(rel(ss.a[(6, 9)], -c[1][4] / m.mass[1]) < 1e-14);
        assert!(rel(ss.b[(8, 1)], 3.5e6 / 1100.0) < 1e-14);
    }
}

/// docs/physics.md section 7: laden with the rated 12 500 kg, the preset's axle loads are about
/// 7.0 t (front) and 18.0 t (tandem), within 0.5 %.
#[test]
fn laden_static_axle_loads_are_7_and_18_tonnes() {
    let v = sx3255dr434c().with_payload(12_500.0);
    let w = static_loads(&v).axle_mass();
    assert!(rel(w[0], 7000.0) < 5e-3, "front {}", w[0]);
    assert!(rel(w[1] + w[2], 18000.0) < 5e-3, "tandem {}", w[1] + w[2]);
    // And the closed form of docs/physics.md section 1: W_1 = m_b·g·(x_t - a)/x_t + m_1·g.
    let (mb, a, xt) = (v.bodies[0].mass, v.bodies[0].cog_x, 5.0);
    let w1 = mb * G * (xt - a) / xt + 650.0 * G;
    let w2 = mb * G * a / (2.0 * xt) + 1100.0 * G;
    let f = static_loads(&v).tyre_force;
    assert!(rel(f[0], w1) < 1e-9 && rel(f[1], w2) < 1e-9 && rel(f[2], w2) < 1e-9);
}

/// docs/physics.md section 1 ("Loads"): payload combination by hand for the rated payload.
#[test]
fn payload_combines_mass_cog_and_inertia() {
    let v = sx3255dr434c();
    let l = v.with_payload(12_500.0);
    let a = (9650.0 * 2.487 + 12_500.0 * 4.40) / 22_150.0;
    let j = 29_550.0
        + 9650.0 * (2.487f64 - a).powi(2)
        + 12_500.0 * 5.6f64.powi(2) / 12.0
        + 12_500.0 * (4.40f64 - a).powi(2);
    assert_eq!(l.bodies[0].mass, 22_150.0);
    assert!(rel(l.bodies[0].cog_x, a) < 1e-14);
    assert!(rel(l.bodies[0].pitch_inertia, j) < 1e-14);
    // CoG height: (12 500·1.0 + 12 500·2.0)/25 000 = 1.5 m (docs/physics.md section 7).
    assert!(rel(l.cog_height(), 1.5) < 1e-14);
}

/// The paper's eqs. 1-8: under a steady acceleration a_x the front axle loses, and the tandem
/// gains, m·a_x·h/x_t.
#[test]
fn load_transfer_matches_closed_form() {
    let v = sx3255dr434c().with_payload(12_500.0);
    for ax in [-3.0, -1.0, 1.5, 3.0] {
        let dw = load_transfer(&v, ax);
        let closed = v.total_mass() * ax * v.cog_height() / 5.0;
        assert!((dw[0] + closed).abs() < 1e-9 * closed.abs());
        assert!((dw[1] + dw[2] - closed).abs() < 1e-9 * closed.abs());
    }
}

fn vehicle_file(name: &str) -> speedbump::model::Vehicle {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("studies/vehicles")
        .join(name);
    load_vehicle(&p).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn preset_file_equals_the_code_sample() {
    assert_eq!(vehicle_file("sx3255dr434c.toml"), sx3255dr434c());
}

/// Static equilibrium: the tyre loads of every shipped vehicle sum to its weight, in every load
/// state, including the statically indeterminate 8x4 (two steered front axles).
#[test]
fn static_loads_sum_to_the_weight() {
    for name in ["sx3255dr434c.toml", "truck_4x2.toml", "truck_8x4.toml"] {
        let v = vehicle_file(name);
        for frac in [0.0, 0.5, 1.0] {
            let l = v.with_payload(frac * v.payload_bay.rated);
            let w = static_loads(&l);
            assert!(rel(w.total(), l.total_mass() * G) < 1e-9, "{name} {frac}");
            assert!(w.tyre_force.iter().all(|f| *f > 0.0), "{name} {frac}");
        }
    }
}

/// The 8x4 really exercises the generality: four axles, two plain front suspensions, a walking
/// beam at the rear: six degrees of freedom.
#[test]
fn eight_by_four_is_four_axles_with_a_rear_walking_beam() {
    let v = vehicle_file("truck_8x4.toml");
    assert_eq!(v.n_axles(), 4);
    assert_eq!(v.n_dof(), 6);
    let mounts: Vec<Mount> = v.suspensions.iter().map(|s| s.mount).collect();
    assert_eq!(
        mounts,
        vec![Mount::Axle(0), Mount::Axle(1), Mount::WalkingBeam(2, 3)]
    );
    let v2 = vehicle_file("truck_4x2.toml");
    assert_eq!(v2.n_axles(), 2);
}
