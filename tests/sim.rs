//! Stepping, horizon and metrics against independent references.

// Index loops mirror the equations they check.
#![allow(clippy::needless_range_loop)]

mod common;

use speedbump::model::{Matrices, Signal};
use speedbump::road::RoadPath;
use speedbump::samples::{sx3255dr434c, type_b};
use speedbump::sim::{
    CaseResult, Discretized, Plant, Settings, Workspace, run_case, run_case_stepped,
};

/// The preset laden, with the seed study's undamped tyres (the model these tests are about).
fn laden() -> speedbump::model::Vehicle {
    speedbump::samples::paper_tyres(sx3255dr434c()).with_payload(12_500.0)
}

fn run(v: speedbump::model::Vehicle, path: &RoadPath, kmh: f64, s: &Settings) -> CaseResult {
    let plant = Plant::new(v, s.dt).unwrap();
    let paths = vec![path.clone(); plant.vehicle.n_axles()];
    run_case(&plant, &paths, kmh / 3.6, s, &mut Workspace::default())
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

/// Single-degree-of-freedom base excitation under a ramp `u = r·t`: with `e = z - u`,
/// `m·ë + c·ė + k·e = 0`, `e(0) = 0`, `ė(0) = -r`, so
/// `z(t) = r·t - (r/ω_d)·e^{-ζω t}·sin(ω_d t)` (any vibrations text, e.g. Rao, Mechanical
/// Vibrations, 6th ed., section 4.5). The first-order hold is exact for piecewise-linear inputs,
/// so the discrete response must match the closed form to round-off.
#[test]
fn foh_matches_closed_form_ramp_response() {
    let (m, k, c, r): (f64, f64, f64, f64) = (500.0, 2.0e5, 3.0e3, 0.2);
    let wn = (k / m).sqrt();
    let zeta = c / (2.0 * (k * m).sqrt());
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    let a = faer::mat![[0.0, 1.0], [-k / m, -c / m]];
    let b = faer::mat![[0.0, 0.0], [k / m, c / m]];
    let dt = 2e-3;
    let d = Discretized::new(a.as_ref(), b.as_ref(), dt);
    let mut x = vec![0.0, 0.0];
    let mut next = vec![0.0, 0.0];
    let mut worst: f64 = 0.0;
    for k_step in 0..2000 {
        let t0 = k_step as f64 * dt;
        let w0 = [r * t0, r];
        let w1 = [r * (t0 + dt), r];
        d.step(&x, &w0, &w1, &mut next);
        std::mem::swap(&mut x, &mut next);
        let t = t0 + dt;
        let z = r * t - (r / wd) * (-zeta * wn * t).exp() * (wd * t).sin();
        worst = worst.max((x[0] - z).abs());
    }
    // Round-off only: the response reaches 0.8 m, so 1e-12 m is ~1e-12 relative.
    assert!(worst < 1e-12, "worst error {worst:e} m");
}

/// A classical fixed-step RK4 integration of `M·q̈ + C·q̇ + K·q = Kt·u + Ct·u̇` at a tiny step,
/// written here independently of the matrix exponential, with the road input evaluated
/// exactly at every stage.
fn rk4_body_acc(
    v: &speedbump::model::Vehicle,
    path: &RoadPath,
    speed: f64,
    h: f64,
    t_end: f64,
    every: usize,
) -> Vec<f64> {
    let m = Matrices::new(v);
    let nd = m.n_dof();
    let xs: Vec<f64> = v.axles.iter().map(|a| a.x).collect();
    let (s0, s1) = path.support();
    let input = |t: f64| -> Vec<(f64, f64)> {
        xs.iter()
            .map(|x| {
                let s = speed * t - x;
                if s > s0 && s < s1 {
                    let (p, dp) = path.eval(s);
                    (p, speed * dp)
                } else {
                    (0.0, 0.0)
                }
            })
            .collect()
    };
    let acc = |t: f64, q: &[f64], qd: &[f64]| -> Vec<f64> {
        let u = input(t);
        (0..nd)
            .map(|r| {
                let mut f = 0.0;
                for c in 0..nd {
                    f -= m.stiffness[(r, c)] * q[c] + m.damping[(r, c)] * qd[c];
                }
                if r >= 2 {
                    let i = r - 2;
                    f += m.tyre_stiffness[i] * u[i].0 + m.tyre_damping[i] * u[i].1;
                }
                f / m.mass[r]
            })
            .collect()
    };
    let mut q = vec![0.0; nd];
    let mut qd = vec![0.0; nd];
    let mut out = Vec::new();
    let n = (t_end / h).round() as usize;
    let axpy = |a: &[f64], s: f64, b: &[f64]| -> Vec<f64> {
        a.iter().zip(b).map(|(x, y)| x + s * y).collect()
    };
    for k in 0..=n {
        let t = k as f64 * h;
        if k % every == 0 {
            out.push(acc(t, &q, &qd)[0]);
        }
        let k1q = qd.clone();
        let k1v = acc(t, &q, &qd);
        let q2 = axpy(&q, h / 2.0, &k1q);
        let v2 = axpy(&qd, h / 2.0, &k1v);
        let k2v = acc(t + h / 2.0, &q2, &v2);
        let q3 = axpy(&q, h / 2.0, &v2);
        let v3 = axpy(&qd, h / 2.0, &k2v);
        let k3v = acc(t + h / 2.0, &q3, &v3);
        let q4 = axpy(&q, h, &v3);
        let v4 = axpy(&qd, h, &k3v);
        let k4v = acc(t + h, &q4, &v4);
        for i in 0..nd {
            q[i] += h / 6.0 * (k1q[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i]);
            qd[i] += h / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i]);
        }
    }
    out
}

/// FOH stepping at a fine step against the independent RK4 at a tiny step: body acceleration
/// of the laden truck over type B at 5.4 km/h, sampled every 1 ms over 6 s.
#[test]
fn foh_matches_rk4_on_the_paper_vehicle() {
    let v = laden();
    let path = type_b();
    let speed = 5.4 / 3.6;
    let reference = rk4_body_acc(&v, &path, speed, 1e-5, 6.0, 100);
    let s = Settings {
        dt: 1e-4,
        keep_series: true,
        ..common::linear()
    };
    let r = run(v, &path, 5.4, &s);
    let series = r.series.unwrap();
    let row = 0; // body acceleration is the first output
    let peak = reference.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    let mut worst: f64 = 0.0;
    for (k, want) in reference.iter().enumerate() {
        // FOH samples at t_start + j·dt with t_start = -dt; RK4 at k·1 ms.
        let j = 1 + 10 * k;
        if j >= series.time.len() {
            break;
        }
        assert!((series.time[j] - k as f64 * 1e-3).abs() < 1e-9);
        worst = worst.max((series.outputs[row][j] - want).abs());
    }
    // Measured: 8e-7 of the peak. The hold error of FOH at 0.1 ms on an input with slope jumps
    // at the bump edges is O(dt²); 1e-5 of the peak leaves a tenfold margin. (A swapped Γ0/Γ1
    // split is an O(dt) error too small to see here; the closed-form ramp test catches it.)
    assert!(worst < 1e-5 * peak, "worst {worst:e} vs peak {peak:e}");
}

/// Twice the bump height (same width, point contact, arc scaled as a whole) is not linear in
/// the profile, so linearity is tested on the cosine, whose profile is exactly proportional to
/// its height: every acceleration peak doubles, every decay time stays.
#[test]
fn response_is_linear_in_bump_height() {
    use speedbump::road::{Contact, Profile};
    let p1 = RoadPath::new(
        Profile::Cosine {
            height: 0.02,
            width: 0.5,
        },
        Contact::Point,
    )
    .unwrap();
    let p2 = RoadPath::new(
        Profile::Cosine {
            height: 0.04,
            width: 0.5,
        },
        Contact::Point,
    )
    .unwrap();
    let s = common::linear();
    let r1 = run(laden(), &p1, 3.6, &s);
    let r2 = run(laden(), &p2, 3.6, &s);
    for (a, b) in r1.signals.iter().zip(&r2.signals) {
        assert!(rel(b.peak, 2.0 * a.peak) < 1e-9, "{:?}", a.signal);
        if let (Ok(ta), Ok(tb)) = (&a.decay, &b.decay) {
            assert!((ta - tb).abs() < 1e-9, "{:?}", a.signal);
        }
    }
}

/// Time invariance, through the public path: a bump met later only delays. A flat-top bump
/// written as a polyline, then the same polyline behind a flat run of road `L = v·n·dt` long,
/// so that the second crossing is the first delayed by exactly `n` samples: every output of
/// the second, sample by sample, is the first's `n` samples earlier (to round-off), every peak
/// is the same, every decay time is `n·dt` later. The fast path and plain stepping both.
#[test]
fn a_bump_met_later_only_delays_every_output() {
    let s = Settings {
        keep_series: true,
        ..common::linear()
    };
    let plant = Plant::new(laden(), s.dt).unwrap();
    let (speed, n) = (1.5, 400);
    let lead = speed * n as f64 * s.dt;
    let bump = [(0.0, 0.0), (0.1, 0.04), (0.3, 0.04), (0.4, 0.0)];
    let path = |shift: f64| {
        let mut points = vec![(0.0, 0.0)];
        points.extend(
            bump.iter()
                .skip(usize::from(shift == 0.0))
                .map(|&(x, h)| (x + shift, h)),
        );
        let profile = speedbump::road::Profile::Polyline { points };
        let rolling = speedbump::road::Contact::Rolling { radius: 0.53 };
        vec![RoadPath::new(profile, rolling).unwrap(); 3]
    };
    let (early, late) = (path(0.0), path(lead));
    let mut ws = Workspace::default();
    type Run = fn(&Plant, &[RoadPath], f64, &Settings, &mut Workspace) -> CaseResult;
    for (name, run) in [
        ("fast", run_case as Run),
        ("plain", run_case_stepped as Run),
    ] {
        let a = run(&plant, &early, speed, &s, &mut ws);
        let b = run(&plant, &late, speed, &s, &mut ws);
        let (ya, yb) = (
            &a.series.as_ref().unwrap().outputs,
            &b.series.as_ref().unwrap().outputs,
        );
        // The rolling path over the lead starts its rise the same distance before each bump.
        let offset =
            (b.series.as_ref().unwrap().time[0] - a.series.as_ref().unwrap().time[0]) / s.dt;
        let shift = n - offset.round() as usize;
        for (r, (ya, yb)) in ya.iter().zip(yb).enumerate() {
            let peak = a.signals[r].peak;
            for (k, y) in ya.iter().enumerate().take(yb.len().saturating_sub(shift)) {
                let delayed = yb[k + shift];
                assert!(
                    (y - delayed).abs() <= 1e-9 * peak.max(1e-300),
                    "{name}: output {r} sample {k}: {y} vs {delayed}"
                );
            }
        }
        for (sa, sb) in a.signals.iter().zip(&b.signals) {
            assert!((sa.peak - sb.peak).abs() <= 1e-9 * sa.peak, "{name}");
            if let (Ok(ta), Ok(tb)) = (&sa.decay, &sb.decay) {
                assert!(
                    (tb - ta - n as f64 * s.dt).abs() <= 1e-9,
                    "{name}: {ta} {tb}"
                );
            }
        }
    }
}

/// With no input, the mechanical energy `E = q̇ᵀ·M·q̇/2 + qᵀ·K·q/2` of a free vehicle never rises:
/// the exact discretisation of a dissipative system loses energy between samples, and keeps
/// it (to round-off) where a mode is undamped (docs/physics.md sections 1 and 3).
mod energy {
    use super::*;

    fn energy(m: &speedbump::model::Matrices, x: &[f64]) -> f64 {
        let n = m.n_dof();
        let (q, v) = x.split_at(n);
        let kinetic: f64 = (0..n).map(|i| m.mass[i] * v[i] * v[i]).sum();
        let potential: f64 = (0..n)
            .flat_map(|i| (0..n).map(move |j| (i, j)))
            .map(|(i, j)| q[i] * m.stiffness[(i, j)] * q[j])
            .sum();
        0.5 * (kinetic + potential)
    }

    proptest::proptest! {
        // Fixed seed: CI sees the same vehicles on every run.
        #![proptest_config(proptest::prelude::ProptestConfig {
            cases: 64,
            rng_seed: proptest::test_runner::RngSeed::Fixed(0x0e4e_26f1),
            ..proptest::prelude::ProptestConfig::default()
        })]

        /// Random vehicles (every mass, stiffness and damping of the 6x4 scaled by 0.3 to 3,
        /// tyre damping zero in some: undamped modes), random payloads, steps and initial
        /// states.
        #[test]
        fn free_motion_never_gains_energy(
            scale in proptest::collection::vec(0.3f64..3.0, 12),
            tyre_damping in proptest::prop_oneof![proptest::strategy::Just(0.0), 0.0f64..5e3],
            payload in 0.0f64..1.0,
            dt in 2e-4f64..5e-3,
            x0 in proptest::collection::vec(-1.0f64..1.0, 10),
        ) {
            let mut v = laden();
            v.bodies[0].mass *= scale[0];
            v.bodies[0].pitch_inertia *= scale[1];
            for (i, a) in v.axles.iter_mut().enumerate() {
                a.mass *= scale[2 + i];
                a.tyre_stiffness *= scale[5 + i];
                a.tyre_damping = tyre_damping * scale[8 + i % 2];
            }
            for (j, s) in v.suspensions.iter_mut().enumerate() {
                s.stiffness *= scale[10 + j];
                s.damping *= scale[8 + j];
            }
            let v = v.with_payload(payload * v.payload_bay.rated);
            let plant = Plant::new(v, dt).unwrap();
            // Displacements of centimetres (and milliradians), velocities of decimetres/s.
            let mut x: Vec<f64> = x0
                .iter()
                .enumerate()
                .map(|(k, u)| if k < 5 { 0.02 * u } else { 0.2 * u })
                .collect();
            let mut next = vec![0.0; x.len()];
            let mut e = energy(&plant.matrices, &x);
            for k in 0..2000 {
                plant.disc.step_free(&x, &mut next);
                std::mem::swap(&mut x, &mut next);
                let e1 = energy(&plant.matrices, &x);
                proptest::prop_assert!(e1 <= e * (1.0 + 1e-11), "step {k}: {e} -> {e1}");
                e = e1;
            }
        }
    }
}

/// The undamped oscillator's exact discretisation is its closed-form rotation, step after step
/// (docs/physics.md section 3): one step to round-off, and 10 000 steps within the round-off
/// they accumulate.
#[test]
fn oscillator_steps_follow_the_closed_form() {
    use speedbump::samples::Oscillator;
    for omega in [2.0, 9.4, 56.0] {
        let o = Oscillator { omega };
        let dt = 1e-3;
        let b = faer::Mat::<f64>::zeros(2, 1);
        let d = Discretized::new(o.a().as_ref(), b.as_ref(), dt);
        let one = o.exact(dt);
        for r in 0..2 {
            for c in 0..2 {
                assert!((d.phi()[r * 2 + c] - one[r][c]).abs() <= 1e-14 * omega.max(1.0));
            }
        }
        let mut x = vec![1.0, 0.0];
        let mut next = vec![0.0; 2];
        for _ in 0..10_000 {
            d.step_free(&x, &mut next);
            std::mem::swap(&mut x, &mut next);
        }
        let exact = o.exact(10.0);
        assert!((x[0] - exact[0][0]).abs() <= 1e-10, "{omega}: {x:?}");
        assert!(
            (x[1] - exact[1][0]).abs() <= 1e-10 * omega,
            "{omega}: {x:?}"
        );
    }
}

/// The quarter car (docs/physics.md section 5): the modes of its undamped state matrix are the
/// closed-form natural frequencies, and a steady sine through its exact discretisation gives the
/// closed-form transmissibility.
#[test]
fn quarter_car_matches_its_closed_forms() {
    use speedbump::samples::QuarterCar;
    let q = QuarterCar {
        suspension_damping: 0.0,
        ..QuarterCar::truck_corner()
    };
    let (a, b) = q.state_space();
    let ss = speedbump::model::StateSpace { a, b };
    let modes = speedbump::model::modes(&ss, 2);
    let (low, high) = q.natural_frequencies_hz();
    assert!(
        (modes[0].frequency_hz - low).abs() <= 1e-9 * low,
        "{modes:?}"
    );
    assert!((modes[1].frequency_hz - high).abs() <= 1e-9 * high);

    let q = QuarterCar::truck_corner();
    let (a, b) = q.state_space();
    let dt = 1e-4;
    let d = Discretized::new(a.as_ref(), b.as_ref(), dt);
    for f in [0.7, 1.6, 4.0, 11.0] {
        let w = std::f64::consts::TAU * f;
        let (mut x, mut next) = (vec![0.0; 4], vec![0.0; 4]);
        // 20 s: the body mode (ζ ≈ 0.17 at 1.3 Hz) has forgotten the start by 1e-10.
        let settle = (20.0 / dt) as usize;
        let period = (1.0 / f / dt).round() as usize;
        let mut amplitude: f64 = 0.0;
        for k in 0..settle + 2 * period {
            let (u0, u1) = ((w * k as f64 * dt).sin(), (w * (k + 1) as f64 * dt).sin());
            d.step(&x, &[u0], &[u1], &mut next);
            std::mem::swap(&mut x, &mut next);
            if k >= settle {
                amplitude = amplitude.max(x[0].abs());
            }
        }
        // The hold's piecewise-linear input and the sampled peak each err by O((ω·dt)²).
        let want = q.transmissibility(f);
        assert!(
            (amplitude - want).abs() <= 2e-5 * want,
            "{f} Hz: {amplitude} vs {want}"
        );
    }
}

/// The default dt keeps every reported figure within 0.1 % of its value at dt/4
/// (docs/physics.md section 3), on the paper's cases.
#[test]
fn default_dt_is_converged() {
    let coarse = common::linear();
    let fine = Settings {
        dt: coarse.dt / 4.0,
        ..coarse.clone()
    };
    for kmh in [1.8, 3.6, 5.4, 7.0] {
        for payload in [0.0, 12_500.0] {
            let v = speedbump::samples::paper_tyres(sx3255dr434c()).with_payload(payload);
            let a = run(v.clone(), &type_b(), kmh, &coarse);
            let b = run(v, &type_b(), kmh, &fine);
            for (sa, sb) in a.signals.iter().zip(&b.signals) {
                if !sa.signal.is_acceleration() {
                    continue;
                }
                assert!(
                    rel(sa.peak, sb.peak) < 1e-3,
                    "{kmh} km/h {payload} kg {:?} peak {} vs {}",
                    sa.signal,
                    sa.peak,
                    sb.peak
                );
                if let (Ok(ta), Ok(tb)) = (&sa.decay, &sb.decay) {
                    assert!(
                        rel(*ta, *tb) < 1e-3,
                        "{kmh} km/h {payload} kg {:?} decay {ta} vs {tb}",
                        sa.signal
                    );
                }
            }
            let (da, db) = (a.required_distance.unwrap(), b.required_distance.unwrap());
            assert!(rel(da, db) < 1e-3, "{kmh} km/h distance {da} vs {db}");
        }
    }
}

/// With ct = 0 the walking beam's anti-phase mode (z_2 = -z_3) is undamped and invisible to the
/// body (docs/physics.md section 1): axles 2 and 3 never settle, the body's decay time is finite.
#[test]
fn undamped_walking_beam_mode_is_reported_not_hidden() {
    let plant = Plant::new(laden(), 1e-3).unwrap();
    let undamped: Vec<_> = plant
        .modes
        .iter()
        .filter(|m| m.damping_ratio.abs() < 1e-9)
        .collect();
    assert_eq!(undamped.len(), 1);
    let m = undamped[0];
    // Anti-phase of the tandem axles: sqrt(kt/m) = sqrt(3.5e6/1100) rad/s = 8.978 Hz.
    let f = (3.5e6f64 / 1100.0).sqrt() / std::f64::consts::TAU;
    assert!(rel(m.frequency_hz, f) < 1e-9);
    assert!((m.shape[3] + m.shape[4]).abs() < 1e-9 && m.shape[0].abs() < 1e-9);

    let r = run(laden(), &type_b(), 5.4, &common::linear());
    for s in [Signal::AxleAcc(1), Signal::AxleAcc(2)] {
        let e = r.signal(s).unwrap().decay.clone().unwrap_err();
        assert!(
            e.reason.contains("undamped mode at 8.978 Hz"),
            "{}",
            e.reason
        );
    }
    for s in [Signal::BodyAcc, Signal::PitchAcc, Signal::AxleAcc(0)] {
        assert!(r.signal(s).unwrap().decay.is_ok(), "{s:?}");
    }
    assert!(r.required_distance.is_ok());
}

/// Tyre damping removes the undamped mode: every signal then settles.
#[test]
fn tyre_damping_lets_every_signal_settle() {
    let mut v = laden();
    for a in &mut v.axles {
        a.tyre_damping = 2.0e3;
    }
    let r = run(v, &type_b(), 5.4, &common::linear());
    for s in &r.signals {
        assert!(s.decay.is_ok(), "{:?}", s.signal);
    }
}

/// The decay time never depends on the horizon: the run stops where the modal bound proves
/// the band can no longer be left, so extending the simulation by hand changes nothing.
#[test]
fn horizon_is_long_enough() {
    let s = Settings {
        keep_series: true,
        ..common::linear()
    };
    let plant = Plant::new(laden(), s.dt).unwrap();
    let paths = vec![type_b(); 3];
    let r = run_case(&plant, &paths, 7.0 / 3.6, &s, &mut Workspace::default());
    let series = r.series.as_ref().unwrap();
    let body = &series.outputs[0];
    let peak = r.signal(Signal::BodyAcc).unwrap().peak;
    // Re-step the same crossing by hand and carry the free response on 60 s past the case's
    // horizon: |body| must stay inside the band ε·P all along.
    let d = &plant.disc;
    let nx = d.n_states();
    let mut x = vec![0.0; nx];
    let mut next = vec![0.0; nx];
    let nw = d.n_inputs();
    let mut w0 = vec![0.0; nw];
    let mut w1 = vec![0.0; nw];
    let input = |t: f64, w: &mut [f64]| {
        for (i, a) in plant.vehicle.axles.iter().enumerate() {
            let sp = 7.0 / 3.6 * t - a.x;
            let (p, dp) = if sp > 0.0 && sp < 0.38 {
                paths[i].eval(sp)
            } else {
                (0.0, 0.0)
            };
            w[i] = p;
            w[3 + i] = 7.0 / 3.6 * dp;
        }
    };
    for j in 1..series.time.len() + 60_000 {
        let t1 = series.time[0] + j as f64 * d.dt;
        input(t1, &mut w1);
        d.step(&x, &w0, &w1, &mut next);
        std::mem::swap(&mut x, &mut next);
        std::mem::swap(&mut w0, &mut w1);
        let y: f64 = (0..nx).map(|k| plant.outputs.c[(0, k)] * x[k]).sum();
        if j < body.len() {
            continue;
        }
        assert!(
            y.abs() < 0.05 * peak,
            "t = {t1}: |y| = {} above band {}",
            y.abs(),
            0.05 * peak
        );
    }
}

/// The free motion starts at the last forced sample, the first at or after `t_exit`, with no
/// input: there every axle's road input is zero, even where the sample lands on the last
/// tyre's exit instant (within rounding, `v·t - x` may fall a hair inside its path's support).
/// The grid's speeds and widths put many exits on a sample: at 1.8 km/h (0.5 m/s) a 0.30 m arc
/// under envelope contact does (case 0), whose end slope once reached the step into it. Every
/// tenth case of the grid, with its series kept (the engine's own sample times).
#[test]
fn the_last_forced_sample_has_no_input() {
    let study = speedbump::study::load_study(std::path::Path::new("studies/grid.toml")).unwrap();
    let mut ws = Workspace::default();
    let mut on_exit = 0;
    for case in study.cases().into_iter().step_by(10) {
        let mut setup = speedbump::run::case_setup(&study, &case).unwrap();
        setup.settings.keep_series = true;
        let r = setup.run(&mut ws);
        let time = &r.series.as_ref().expect("kept").time;
        let k = time
            .iter()
            .position(|&t| t >= r.t_exit)
            .expect("a forced end");
        let x: Vec<f64> = setup.plant.vehicle.axles.iter().map(|a| a.x).collect();
        let mut w = vec![1.0; 2 * x.len()];
        speedbump::sim::road_input(&setup.paths, &x, setup.speed(), time[k], &mut w);
        assert!(w.iter().all(|v| *v == 0.0), "case {}: {w:?}", case.index);
        // Samples whose own `v·t - x` is inside the last tyre's support by rounding.
        let (last, path) = x
            .iter()
            .zip(&setup.paths)
            .max_by(|a, b| (a.0 + a.1.support().1).total_cmp(&(b.0 + b.1.support().1)))
            .unwrap();
        if setup.speed() * time[k] - last < path.support().1 {
            on_exit += 1;
        }
    }
    assert!(on_exit > 0, "some exits land on a sample, within rounding");
}
