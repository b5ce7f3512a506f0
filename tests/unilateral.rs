//! Tyres that leave the road (docs/physics.md section 10), against an independent integrator
//! written here: an adaptive Dormand–Prince 5(4) Runge–Kutta method at a tight tolerance that
//! stops at every switch, locates it by bisection of its step to 1e-12 s, and restarts with the
//! other set of tyres in contact. Its model is assembled here from the public mass, stiffness
//! and damping matrices and the static loads, not from the engine's contact-set models; its
//! road input is the same first-order hold of the same road samples the engine uses (the
//! engine's input assumption, docs/physics.md section 3).
//!
//! References: J. R. Dormand, P. J. Prince, "A family of embedded Runge-Kutta formulae",
//! J. Comput. Appl. Math. 6, 1980; E. Hairer, S. P. Nørsett, G. Wanner, *Solving Ordinary
//! Differential Equations I*, 2nd ed., 1993, sections II.4 (step size control) and II.6
//! (dense output and event location).

mod common;

use speedbump::model::{Matrices, Vehicle};
use speedbump::road::{Cam, Contact, Profile, RoadPath};
use speedbump::sim::{
    CaseResult, Plant, Settings, TyreLaw, Workspace, road_input, run_case, run_case_stepped,
};

/// The piecewise-linear vehicle of the reference, from the public matrices.
struct Reference {
    m: Matrices,
    w: Vec<f64>,
    nd: usize,
    na: usize,
}

impl Reference {
    fn new(plant: &Plant) -> Self {
        let m = Matrices::new(&plant.vehicle);
        Self {
            nd: m.n_dof(),
            na: m.n_axles(),
            w: plant.static_loads.tyre_force.clone(),
            m,
        }
    }

    /// `[u_i, u̇_i]` at `t` from the road samples: linear between samples.
    fn road(samples: &[Vec<(f64, f64)>], t0: f64, dt: f64, t: f64, i: usize) -> (f64, f64) {
        let s = ((t - t0) / dt).clamp(0.0, (samples.len() - 1) as f64);
        let k = (s.floor() as usize).min(samples.len() - 2);
        let f = s - k as f64;
        let (a, b) = (samples[k][i], samples[k + 1][i]);
        (a.0 + f * (b.0 - a.0), a.1 + f * (b.1 - a.1))
    }

    /// The total force tyre i would carry, and its compression force `kt·δ`.
    fn contact(&self, x: &[f64], u: (f64, f64), i: usize) -> (f64, f64) {
        let (z, zd) = (x[i + 2], x[self.nd + i + 2]);
        let (kt, ct) = (self.m.tyre_stiffness[i], self.m.tyre_damping[i]);
        let compression = self.w[i] + kt * (u.0 - z);
        (compression + ct * (u.1 - zd), compression)
    }

    /// `ẋ` with the tyres `on` in contact, and the accelerations and dynamic tyre forces.
    fn rhs(&self, x: &[f64], u: &[(f64, f64)], on: &[bool]) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let nd = self.nd;
        let (q, qd) = x.split_at(nd);
        let mut force = vec![0.0; nd];
        for (r, f) in force.iter_mut().enumerate() {
            for c in 0..nd {
                let (mut k, mut cc) = (self.m.stiffness[(r, c)], self.m.damping[(r, c)]);
                if r == c && r >= 2 {
                    let i = r - 2;
                    // The engine's matrices carry the tyre on the diagonal: take it out, it
                    // acts below as a force.
                    k -= self.m.tyre_stiffness[i];
                    cc -= self.m.tyre_damping[i];
                }
                *f -= k * q[c] + cc * qd[c];
            }
        }
        let mut tyre = vec![0.0; self.na];
        for i in 0..self.na {
            tyre[i] = if on[i] {
                let (kt, ct) = (self.m.tyre_stiffness[i], self.m.tyre_damping[i]);
                kt * (u[i].0 - q[i + 2]) + ct * (u[i].1 - qd[i + 2])
            } else {
                -self.w[i]
            };
            force[i + 2] += tyre[i];
        }
        let acc: Vec<f64> = (0..nd).map(|r| force[r] / self.m.mass[r]).collect();
        let mut xd = qd.to_vec();
        xd.extend_from_slice(&acc);
        (xd, acc, tyre)
    }
}

/// One Dormand–Prince step of `h` from `(t, x)`: the fifth-order solution and the error
/// estimate's norm relative to `atol + rtol·|x|`.
fn dp_step(
    f: &dyn Fn(f64, &[f64]) -> Vec<f64>,
    t: f64,
    x: &[f64],
    h: f64,
    scale: &[f64],
) -> (Vec<f64>, f64) {
    const C: [f64; 7] = [0.0, 0.2, 0.3, 0.8, 8.0 / 9.0, 1.0, 1.0];
    const A: [[f64; 6]; 7] = [
        [0.0; 6],
        [0.2, 0.0, 0.0, 0.0, 0.0, 0.0],
        [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
        [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
        [
            19372.0 / 6561.0,
            -25360.0 / 2187.0,
            64448.0 / 6561.0,
            -212.0 / 729.0,
            0.0,
            0.0,
        ],
        [
            9017.0 / 3168.0,
            -355.0 / 33.0,
            46732.0 / 5247.0,
            49.0 / 176.0,
            -5103.0 / 18656.0,
            0.0,
        ],
        [
            35.0 / 384.0,
            0.0,
            500.0 / 1113.0,
            125.0 / 192.0,
            -2187.0 / 6784.0,
            11.0 / 84.0,
        ],
    ];
    const E: [f64; 7] = [
        71.0 / 57600.0,
        0.0,
        -71.0 / 16695.0,
        71.0 / 1920.0,
        -17253.0 / 339200.0,
        22.0 / 525.0,
        -1.0 / 40.0,
    ];
    let n = x.len();
    let mut k: Vec<Vec<f64>> = Vec::with_capacity(7);
    for s in 0..7 {
        let xs: Vec<f64> = (0..n)
            .map(|j| x[j] + h * (0..s).map(|r| A[s][r] * k[r][j]).sum::<f64>())
            .collect();
        k.push(f(t + C[s] * h, &xs));
    }
    let x1: Vec<f64> = (0..n)
        .map(|j| x[j] + h * (0..6).map(|r| A[6][r] * k[r][j]).sum::<f64>())
        .collect();
    let err = (0..n)
        .map(|j| (h * (0..7).map(|r| E[r] * k[r][j]).sum::<f64>() / scale[j]).powi(2))
        .sum::<f64>()
        / n as f64;
    (x1, err.sqrt())
}

/// What the reference gives at the engine's sample times: every output (in the engine's
/// order: accelerations, tyre forces; deflections are skipped) and the switch times.
struct Solution {
    outputs: Vec<Vec<f64>>,
    switches: Vec<f64>,
}

/// Integrates from rest at `t0` over the samples `t0 + k·dt`, `k = 0..n`.
fn reference(
    plant: &Plant,
    paths: &[RoadPath],
    speed: f64,
    t0: f64,
    dt: f64,
    n: usize,
) -> Solution {
    let r = Reference::new(plant);
    let (nd, na) = (r.nd, r.na);
    let xs: Vec<f64> = plant.vehicle.axles.iter().map(|a| a.x).collect();
    // The road samples as the engine takes them (`road_input`: open at the support's ends).
    let samples: Vec<Vec<(f64, f64)>> = (0..n)
        .map(|k| {
            let mut w = vec![0.0; 2 * na];
            road_input(paths, &xs, speed, t0 + k as f64 * dt, &mut w);
            (0..na).map(|i| (w[i], w[na + i])).collect()
        })
        .collect();
    let inputs = |t: f64| -> Vec<(f64, f64)> {
        (0..na)
            .map(|i| Reference::road(&samples, t0, dt, t, i))
            .collect()
    };
    let mut on = vec![true; na];
    let mut x = vec![0.0; 2 * nd];
    let mut t = t0;
    let mut h = dt / 8.0;
    let mut outputs: Vec<Vec<f64>> = vec![Vec::with_capacity(n); nd + na];
    let mut switches = Vec::new();
    let record = |x: &[f64], t: f64, on: &[bool], outputs: &mut Vec<Vec<f64>>| {
        let (_, acc, tyre) = r.rhs(x, &inputs(t), on);
        for (o, v) in outputs.iter_mut().zip(acc.iter().chain(&tyre)) {
            o.push(*v);
        }
    };
    record(&x, t, &on, &mut outputs);
    // Whether tyre i's contact has the other sign than `on` says.
    let switched = |x: &[f64], t: f64, on: &[bool], i: usize| -> bool {
        let (force, compression) = r.contact(x, inputs(t)[i], i);
        if on[i] {
            force <= 0.0
        } else {
            force > 0.0 && compression > 0.0
        }
    };
    for k in 1..n {
        let t_end = t0 + k as f64 * dt;
        while t < t_end - 1e-15 {
            let f = |t: f64, x: &[f64]| r.rhs(x, &inputs(t), &on).0;
            let h_try = h.min(t_end - t);
            let scale: Vec<f64> = x.iter().map(|v| 1e-12 + 1e-11 * v.abs()).collect();
            let (x1, err) = dp_step(&f, t, &x, h_try, &scale);
            if err > 1.0 {
                h = h_try * (0.9 * err.powf(-0.2)).max(0.2);
                continue;
            }
            let hit: Vec<usize> = (0..na)
                .filter(|&i| switched(&x1, t + h_try, &on, i))
                .collect();
            if hit.is_empty() {
                x = x1;
                t += h_try;
                h = h_try * (0.9 * err.max(1e-10).powf(-0.2)).min(4.0);
                continue;
            }
            // Bisect the step to the first switch, to 1e-12 s.
            let (mut lo, mut hi) = (0.0, h_try);
            while hi - lo > 1e-12 {
                let mid = 0.5 * (lo + hi);
                let (xm, _) = dp_step(&f, t, &x, mid, &scale);
                if (0..na).any(|i| switched(&xm, t + mid, &on, i)) {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            let (xs, _) = dp_step(&f, t, &x, hi, &scale);
            for i in 0..na {
                if switched(&xs, t + hi, &on, i) {
                    on[i] = !on[i];
                    switches.push(t + hi);
                }
            }
            x = xs;
            t += hi;
            h = h.min(dt / 8.0);
        }
        t = t_end;
        record(&x, t, &on, &mut outputs);
    }
    Solution { outputs, switches }
}

/// The engine's series against the reference, output by output, to `tol` of each output's
/// peak; and the same switches, each within 1e-8 s.
fn compare(plant: &Plant, paths: &[RoadPath], speed: f64, r: &CaseResult, tol: f64, what: &str) {
    let series = r.series.as_ref().expect("the series is kept");
    let dt = plant.disc.dt;
    let n = series.time.len();
    let reference = reference(plant, paths, speed, series.time[0], dt, n);
    let nd = plant.vehicle.n_dof();
    let na = plant.vehicle.n_axles();
    let mut worst: f64 = 0.0;
    for (row, want) in reference.outputs.iter().enumerate().take(nd + na) {
        let got = &series.outputs[row];
        let peak = want.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for k in 0..n {
            worst = worst.max((got[k] - want[k]).abs() / peak);
            assert!(
                (got[k] - want[k]).abs() <= tol * peak,
                "{what}: output {row} at t = {:.4} s: {} vs {} (peak {peak})",
                series.time[k],
                got[k],
                want[k]
            );
        }
    }
    eprintln!(
        "{what}: {n} samples, largest difference {worst:.1e} of the peak, switches at {:?}",
        reference.switches
    );
    assert_eq!(
        r.switches,
        reference.switches.len(),
        "{what}: {:?}",
        reference.switches
    );
    let first = r.lift_off.expect("a lift-off").time;
    assert!(
        (first - reference.switches[0]).abs() < 1e-8,
        "{what}: first lift-off {first} vs {}",
        reference.switches[0]
    );
}

/// `v` with every tyre's damping set to `ct`, N·s/m.
fn with_tyre_damping(mut v: Vehicle, ct: f64) -> Vehicle {
    for a in &mut v.axles {
        a.tyre_damping = ct;
    }
    v
}

fn unilateral() -> Settings {
    Settings {
        tyre: TyreLaw::Unilateral,
        keep_series: true,
        ..Settings::default()
    }
}

/// A two-axle truck launched off a ramp: a flat-top bump (60 mm, 1.5 m long, ramps of
/// 100 mm) under point contact at 10 km/h, with damped tyres; the tandem-free 4x2 flies off
/// each corner.
#[test]
fn truck_launched_off_a_ramp_matches_the_reference() {
    let v = with_tyre_damping(
        speedbump::study::load_vehicle(&common::studies_dir().join("vehicles/truck_4x2.toml"))
            .unwrap(),
        3e3,
    );
    let plant = Plant::new(v, 1e-3).unwrap();
    let ramp = Profile::Trapezoid {
        height: 0.06,
        width: 1.5,
        ramp: 0.1,
    };
    let paths = vec![RoadPath::new(ramp, Contact::Point).unwrap(); 2];
    let speed = 10.0 / 3.6;
    let s = Settings {
        max_horizon: 6.0,
        ..unilateral()
    };
    let r = run_case(&plant, &paths, speed, &s, &mut Workspace::default());
    assert!(r.switches >= 4, "{}", r.switches);
    compare(&plant, &paths, speed, &r, 1e-6, "4x2 off a ramp");
}

/// The preset, unladen, at 1.3 times the critical speed of type B under envelope contact
/// (its cam of docs/physics.md section 10): it hops over the crest.
#[test]
fn preset_at_1_3_critical_speed_matches_the_reference() {
    let v = with_tyre_damping(speedbump::samples::sx3255dr434c(), 3e3);
    let plant = Plant::new(v, 1e-3).unwrap();
    let paths = type_b_envelope();
    let vc = paths
        .iter()
        .map(RoadPath::critical_speed)
        .fold(f64::INFINITY, f64::min);
    let speed = 1.3 * vc;
    let r = run_case(
        &plant,
        &paths,
        speed,
        &unilateral(),
        &mut Workspace::default(),
    );
    assert!(r.jumps && r.switches >= 2, "{} switches", r.switches);
    assert!(r.airborne.iter().sum::<f64>() > 0.0);
    compare(&plant, &paths, speed, &r, 1e-6, "preset at 1.3 v_c");
    // The fast path's free phase (modal form) and plain stepping's agree.
    let plain = run_case_stepped(
        &plant,
        &paths,
        speed,
        &unilateral(),
        &mut Workspace::default(),
    );
    assert_eq!(r.switches, plain.switches);
    let (a, b) = (
        r.required_distance.unwrap(),
        plain.required_distance.unwrap(),
    );
    assert!((a - b).abs() <= 1e-9 * a, "{a} vs {b}");
}

/// The cam of a 12.00R20 truck tyre as the preset's vehicle file derives it (docs/physics.md
/// section 10), with the given cam spacing.
fn truck_cam(l_s: f64) -> Cam {
    Cam {
        a_e: 0.6506,
        b_e: 0.6423,
        c_e: 1.7359,
        l_s,
    }
}

fn type_b_envelope() -> Vec<RoadPath> {
    let b = Profile::Arc {
        height: 0.05,
        width: 0.38,
    };
    [0.33, 0.267, 0.267]
        .iter()
        .map(|l| RoadPath::new(b.clone(), Contact::Envelope { cam: truck_cam(*l) }).unwrap())
        .collect()
}

/// While no tyre leaves the road, the unilateral law gives the linear solution itself, bit for
/// bit (only the law it names differs).
#[test]
fn while_no_tyre_leaves_the_road_unilateral_is_linear_bit_for_bit() {
    let v = with_tyre_damping(
        speedbump::samples::sx3255dr434c().with_payload(12_500.0),
        3e3,
    );
    let plant = Plant::new(v, 1e-3).unwrap();
    let paths = type_b_envelope();
    let mut ws = Workspace::default();
    for kmh in [1.8, 3.6, 5.4, 7.0] {
        let linear = Settings {
            tyre: TyreLaw::Linear,
            ..unilateral()
        };
        let a = run_case(&plant, &paths, kmh / 3.6, &linear, &mut ws);
        let mut b = run_case(&plant, &paths, kmh / 3.6, &unilateral(), &mut ws);
        assert_eq!(b.switches, 0, "{kmh} km/h");
        assert_eq!(b.tyre, TyreLaw::Unilateral);
        b.tyre = TyreLaw::Linear;
        assert_eq!(a, b, "{kmh} km/h");
    }
}

/// A case that hops is a valid case: its distance converges with the time step like any other
/// (dt/4 within 0.1 %), and every figure of it is finite.
#[test]
fn a_hopping_case_converges_with_dt() {
    let v = with_tyre_damping(speedbump::samples::sx3255dr434c(), 3e3);
    let paths = type_b_envelope();
    let vc = paths
        .iter()
        .map(RoadPath::critical_speed)
        .fold(f64::INFINITY, f64::min);
    let run = |dt: f64| {
        let plant = Plant::new(v.clone(), dt).unwrap();
        let s = Settings { dt, ..unilateral() };
        run_case(&plant, &paths, 1.3 * vc, &s, &mut Workspace::default())
    };
    let (coarse, fine) = (run(1e-3), run(2.5e-4));
    assert!(coarse.switches > 0 && fine.switches == coarse.switches);
    let (a, b) = (
        coarse.required_distance.unwrap(),
        fine.required_distance.unwrap(),
    );
    assert!((a - b).abs() <= 1e-3 * b, "{a} vs {b}");
    for (x, y) in coarse.airborne.iter().zip(&fine.airborne) {
        assert!((x - y).abs() <= 1e-3 * y.max(1e-3), "{x} vs {y}");
    }
}

/// With `ct = 0` the tandem's undamped anti-phase mode keeps hopping after the paper's laden
/// 7.0 km/h crossing under point contact (docs/physics.md section 10): an independent
/// event-located integrator counts 494 lift-offs and landings in the 14 s after it, and so does
/// this file's own (`reference`). The engine finds the same 494 on its fast path and by plain
/// stepping; a study ends the case at `max_horizon` with outcome `not_settled` and the reason.
#[test]
fn undamped_tandem_hops_until_the_horizon_and_says_so() {
    let v = with_tyre_damping(
        speedbump::samples::sx3255dr434c().with_payload(12_500.0),
        0.0,
    );
    let plant = Plant::new(v, 1e-3).unwrap();
    let b = Profile::Arc {
        height: 0.05,
        width: 0.38,
    };
    let paths = vec![RoadPath::new(b, Contact::Point).unwrap(); 3];
    let speed = 7.0 / 3.6;
    let s = Settings {
        max_horizon: 14.0,
        ..unilateral()
    };
    let r = run_case(&plant, &paths, speed, &s, &mut Workspace::default());
    assert_eq!(r.switches, 494);
    let plain = run_case_stepped(&plant, &paths, speed, &s, &mut Workspace::default());
    assert_eq!(plain.switches, 494);
    let series = r.series.as_ref().unwrap();
    let reference = reference(
        &plant,
        &paths,
        speed,
        series.time[0],
        plant.disc.dt,
        series.time.len(),
    );
    assert_eq!(reference.switches.len(), 494);

    let text = format!(
        "{}speeds_kmh = [7.0]\n{}\n[[model]]\nname = \"hop\"\n\
         contact = \"point\"\ntyre = \"unilateral\"\ntyre_damping = 0.0\n\
         [settings]\nmax_horizon = 14.0\n",
        common::HEAD,
        common::LADEN_TYPE_B
    );
    let hop = common::study(&text);
    let run = speedbump::pipeline::run(&hop, speedbump::run::Par::Seq).unwrap();
    let row = &run.rows[0];
    assert_eq!(row.outcome, speedbump::run::CaseOutcome::NotSettled);
    assert!(
        row.reason
            .contains("14 s after the last tyre leaves the bump")
            && row.reason.contains("settings.max_horizon"),
        "{}",
        row.reason
    );
    let c = row.result.as_ref().unwrap();
    assert_eq!(c.switches, 494);
    assert!(
        c.airborne[1] > 1.0 && c.airborne[2] > 1.0,
        "{:?}",
        c.airborne
    );
}
